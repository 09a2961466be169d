//! `microrobot._microrobot`: the co-simulation master as a CPython extension module. The
//! public, documented API is the pure-Python package `microrobot` (python/microrobot/), which
//! wraps this module: it turns the raw columns returned here into NumPy arrays and a result
//! object. Everything a run does goes through `microrobot::master::api`, the code path of
//! `microrobot run`, with the GIL released for the whole load-initialize-step sequence.

use microrobot::master::api::{self, Simulated};
use microrobot::master::api::{Perturbation, RunOptions};
use microrobot::master::ssd::Value;
use microrobot::master::{Error, Method, Scenario as MasterScenario};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyByteArray, PyDict, PyFloat, PyString};
use std::path::PathBuf;

/// Whether this build has the master's Model Exchange method (`run(method="model-exchange")`).
const MODEL_EXCHANGE: bool = cfg!(feature = "model-exchange");

/// Why `method="model-exchange"` is refused by a wheel built without it, and how to get it.
const MODEL_EXCHANGE_MISSING: &str = "method \"model-exchange\": this microrobot wheel was built without the \
    master's Model Exchange method (the default Rust feature `model-exchange`, which builds SUNDIALS' CVODE \
    in; it needs cmake); rebuild the wheel with scripts/python-package.sh (or `maturin build` in python/ \
    without --no-default-features), or use method=\"gauss-seidel\" or \"jacobi\"";

/// The Python exception (defined in `microrobot._errors`) for a master error.
fn to_py_err(py: Python<'_>, e: Error, partial: Option<Simulated>) -> PyErr {
    let raise = || -> PyResult<PyErr> {
        let errors = py.import("microrobot._errors")?;
        let message = e.to_string();
        Ok(match &e {
            Error::Config(_) => PyErr::from_value(errors.getattr("ConfigError")?.call1((message,))?),
            Error::Io(_) => PyErr::new::<pyo3::exceptions::PyOSError, _>(message),
            // The model-exchange solver stopped (chattering events, a failed step).
            Error::Simulation(_) => PyErr::new::<pyo3::exceptions::PyRuntimeError, _>(message),
            Error::Fmu(f) => {
                let raw = match partial {
                    Some(s) => raw_result(py, s)?.into_any(),
                    None => py.None().into_bound(py),
                };
                let args = (message, f.instance.clone(), f.call, f.time, f.status, f.messages.clone(), raw);
                PyErr::from_value(errors.getattr("FmuError")?.call1(args)?)
            }
        })
    };
    raise().unwrap_or_else(|err| err)
}

/// A value from Python as the master's typed value: bool -> Boolean, str -> String, float
/// (and anything with `__float__` but no `__index__`) -> Real, int (anything with `__index__`)
/// -> Integer, which the master takes as Real for a Real variable.
fn to_value(name: &str, v: &Bound<'_, PyAny>) -> PyResult<Value> {
    if v.is_instance_of::<PyBool>() {
        return Ok(Value::Boolean(v.extract::<bool>()?));
    }
    if v.is_instance_of::<PyString>() {
        return Ok(Value::String(v.extract::<String>()?));
    }
    if v.is_instance_of::<PyFloat>() {
        return Ok(Value::Real(v.extract::<f64>()?));
    }
    if let Ok(n) = v.extract::<i64>() {
        return i32::try_from(n).map(Value::Integer).map_err(|_| {
            pyo3::exceptions::PyOverflowError::new_err(format!(
                "parameter {name}: {n} does not fit an FMI Integer (32 bits)"
            ))
        });
    }
    if let Ok(x) = v.extract::<f64>() {
        return Ok(Value::Real(x));
    }
    let type_name = v.get_type().name().map(|n| n.to_string()).unwrap_or_else(|_| "?".into());
    Err(pyo3::exceptions::PyTypeError::new_err(format!(
        "parameter {name}: a value of type {type_name} is neither a number, a bool nor a str"
    )))
}

/// The raw result handed to the Python layer: a dict of plain values, the columns as
/// bytearrays of native f64 (NumPy reads them without a copy).
fn raw_result(py: Python<'_>, s: Simulated) -> PyResult<Bound<'_, PyDict>> {
    let d = PyDict::new(py);
    let columns: Vec<Bound<'_, PyByteArray>> = s
        .recording
        .data
        .iter()
        .map(|col| {
            let bytes: Vec<u8> = col.iter().flat_map(|x| x.to_ne_bytes()).collect();
            PyByteArray::new(py, &bytes)
        })
        .collect();
    d.set_item("names", s.recording.columns.clone())?;
    d.set_item("columns", columns)?;
    d.set_item("steps", s.steps)?;
    d.set_item("step", s.step)?;
    d.set_item("method", method_name(s.method))?;
    d.set_item("interpolation", s.interpolation)?;
    d.set_item("order", s.order)?;
    d.set_item("end_time", s.end_time)?;
    d.set_item("load_time", s.load.as_secs_f64())?;
    d.set_item("wall_time", s.wall.as_secs_f64())?;
    d.set_item("warnings", s.warnings)?;
    d.set_item("solver", s.solver)?;
    Ok(d)
}

fn method_name(m: Method) -> &'static str {
    match m {
        Method::GaussSeidel => "gauss-seidel",
        Method::Jacobi => "jacobi",
        Method::ModelExchange => "model-exchange",
    }
}

/// An opened system description (an `.ssp`, or a scenario folder plus its FMU folder), kept
/// unpacked so that it can be run many times.
#[pyclass(frozen, module = "microrobot._microrobot")]
struct Scenario {
    inner: MasterScenario,
    path: PathBuf,
    fmus: Option<PathBuf>,
}

#[pymethods]
impl Scenario {
    #[new]
    #[pyo3(signature = (path, fmus=None))]
    fn new(py: Python<'_>, path: PathBuf, fmus: Option<PathBuf>) -> PyResult<Scenario> {
        let opened = py.detach(|| MasterScenario::open(&path, fmus.as_deref()));
        match opened {
            Ok(inner) => Ok(Scenario { inner, path, fmus }),
            Err(e) => Err(to_py_err(py, e, None)),
        }
    }

    #[getter]
    fn path(&self) -> PathBuf {
        self.path.clone()
    }

    #[getter]
    fn fmus(&self) -> Option<PathBuf> {
        self.fmus.clone()
    }

    #[getter]
    fn name(&self) -> String {
        self.inner.spec.name.clone()
    }

    #[getter]
    fn components(&self) -> Vec<String> {
        self.inner.spec.components.iter().map(|c| c.name.clone()).collect()
    }

    /// The ssd's recorded signals by default: every output connector.
    #[getter]
    fn outputs(&self) -> Vec<String> {
        let spec = &self.inner.spec;
        spec.components
            .iter()
            .flat_map(|c| {
                c.connectors.iter().filter(|k| k.kind == "output").map(move |k| format!("{}.{}", c.name, k.name))
            })
            .collect()
    }

    /// The parameter values the ssd binds, `Component.variable` -> value, in application order.
    #[getter]
    fn parameters<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        let spec = &self.inner.spec;
        for p in &spec.parameters {
            let key = format!("{}.{}", spec.components[p.component].name, p.variable);
            match &p.value {
                Value::Real(x) => d.set_item(key, *x)?,
                Value::Integer(x) => d.set_item(key, *x)?,
                Value::Boolean(x) => d.set_item(key, *x)?,
                Value::String(x) => d.set_item(key, x)?,
            }
        }
        Ok(d)
    }

    /// (start, stop, step, output_interval, method) from the ssd; None where it sets none.
    #[getter]
    fn experiment(&self) -> (f64, Option<f64>, Option<f64>, Option<f64>, Option<&'static str>) {
        let e = &self.inner.spec.experiment;
        (e.start, e.stop, e.step, e.output_interval, e.method.map(method_name))
    }

    /// Runs the scenario; see `microrobot.run`. Returns the raw result dict.
    #[pyo3(signature = (parameters=None, stop=None, step=None, method=None, signals=None, output_interval=None, set_at=None, interpolation=None, rtol=None, atol=None))]
    #[allow(clippy::too_many_arguments)]
    fn _run<'py>(
        &self,
        py: Python<'py>,
        parameters: Option<&Bound<'py, PyAny>>,
        stop: Option<f64>,
        step: Option<f64>,
        method: Option<&str>,
        signals: Option<Vec<String>>,
        output_interval: Option<f64>,
        set_at: Option<Vec<(f64, String, f64)>>,
        interpolation: Option<u32>,
        rtol: Option<f64>,
        atol: Option<f64>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let mut values: Vec<(String, Value)> = Vec::new();
        if let Some(p) = parameters {
            for item in p.call_method0("items")?.try_iter()? {
                let (name, v): (String, Bound<'py, PyAny>) = item?.extract()?;
                let value = to_value(&name, &v)?;
                values.push((name, value));
            }
        }
        let method = match method {
            None => None,
            Some(m) => Some(m.parse::<Method>().map_err(|e| to_py_err(py, Error::Config(e), None))?),
        };
        if !MODEL_EXCHANGE && method.or(self.inner.spec.experiment.method) == Some(Method::ModelExchange) {
            return Err(to_py_err(py, Error::Config(MODEL_EXCHANGE_MISSING.into()), None));
        }
        let opts = RunOptions {
            fmu_dir: self.fmus.clone(),
            method,
            step,
            interpolation,
            rtol,
            atol,
            stop,
            output_interval,
            signals,
            no_plot: true,
            perturbations: set_at
                .unwrap_or_default()
                .into_iter()
                .map(|(time, signal, value)| Perturbation { time, signal, value })
                .collect(),
            ..Default::default()
        };
        let scenario = &self.inner;
        let outcome = py.detach(|| api::simulate(scenario, &opts, &values));
        match outcome {
            Err(e) => Err(to_py_err(py, e, None)),
            Ok(mut s) => match s.failure.take() {
                Some(f) => Err(to_py_err(py, Error::Fmu(f.clone()), Some(Simulated { failure: Some(f), ..s }))),
                None => raw_result(py, s),
            },
        }
    }
}

#[pymodule]
fn _microrobot(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<Scenario>()?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("MODEL_EXCHANGE", MODEL_EXCHANGE)?;
    Ok(())
}

//! The master as a library: the checks and the step loop of `microrobot run`, with extra
//! parameter values and without files. [`run_scenario`](super::run_scenario) (the CLI) and
//! [`simulate`] (the Python package in `python/`) both go through [`Prepared`], so they apply
//! the same options, check the same things with the same messages and record the same rows.

use super::output::Recording;
use super::ssd::{Method, ParameterSpec, Scenario, SystemSpec, Value};
use super::system::{steps_between, OrderUse, System};
use super::{config, Error, FmuError};
use std::io::Read as _;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

pub use super::system::Perturbation;

#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Where FMUs named by a scenario folder's ssd are looked up (not needed for a `.ssp`).
    pub fmu_dir: Option<PathBuf>,
    /// Output folder: gets `results.csv` and `plot.png`.
    pub out_dir: PathBuf,
    pub method: Option<Method>,
    pub step: Option<f64>,
    /// Input interpolation order (0 = hold; default: the ssd annotation, else 0).
    pub interpolation: Option<u32>,
    pub stop: Option<f64>,
    pub output_interval: Option<f64>,
    /// Signals to record; default: every output connector declared in the ssd.
    pub signals: Option<Vec<String>>,
    /// Signals to plot; default: the ssd annotation's `plot`, else the first four recorded.
    pub plot: Option<Vec<String>>,
    /// Skip the PNG.
    pub no_plot: bool,
    /// Show a progress bar (only drawn when stderr is a terminal).
    pub progress: bool,
    pub perturbations: Vec<Perturbation>,
    /// The model-exchange method's relative and absolute tolerances (default 1e-6, 1e-11).
    pub rtol: Option<f64>,
    pub atol: Option<f64>,
}

/// Where parameter values given to [`simulate`] come from, in error messages.
pub const PARAMETERS_ORIGIN: &str = "parameters";

/// A scenario loaded and checked for one run: the system (instantiated, not yet initialized),
/// the recorder, the resolved step, stop time and output interval, the pending perturbations.
pub struct Prepared {
    pub system: System,
    pub recording: Recording,
    /// The signals to plot (empty when `opts.no_plot`).
    pub to_plot: Vec<String>,
    pub step: f64,
    pub stop: f64,
    /// Steps between two recorded rows.
    pub every: u64,
    /// The output interval (the model-exchange method records on it).
    pub interval: f64,
    /// The model-exchange method's relative and absolute tolerances, where given.
    pub solver: (Option<f64>, Option<f64>),
    /// The model-exchange method's counts once it has run.
    solver_summary: Option<String>,
    perturbations: Vec<Perturbation>,
}

impl Prepared {
    /// Loads `scenario` with `parameters` (`Component.variable` = value) applied after the
    /// ssd's own bindings, then resolves and checks `opts` (method, step, stop, interval,
    /// signals, plot, perturbations; `out_dir` and `progress` are not used here). A parameter
    /// value goes through the same checks as an ssd binding (the variable exists, is a parameter
    /// or input, has the value's type); an Integer value for a Real variable is taken as Real.
    pub fn new(scenario: &Scenario, opts: &RunOptions, parameters: &[(String, Value)]) -> Result<Prepared, Error> {
        let exp = &scenario.spec.experiment;
        let default_recorded: Vec<String> = scenario
            .spec
            .components
            .iter()
            .flat_map(|c| {
                c.connectors.iter().filter(|k| k.kind == "output").map(move |k| format!("{}.{}", c.name, k.name))
            })
            .collect();
        // The method decides the interface each FMU is instantiated for.
        let mut spec = scenario.spec.clone();
        spec.experiment.method = opts.method.or(spec.experiment.method);
        for (name, value) in parameters {
            spec.parameters.push(parameter_spec(&spec, name, value)?);
        }
        let mut system = System::load_spec(&spec)?;
        // Model Exchange has no communication step, so no input extrapolation over one.
        let interpolation = match system.method {
            Method::ModelExchange => 0,
            _ => opts.interpolation.or(exp.interpolation).unwrap_or(0),
        };
        system.set_interpolation(interpolation)?;
        // Interpolation turned off where the ssd turns it on: the step made for holding inputs.
        let hold_step = (interpolation == 0 && exp.interpolation.is_some_and(|k| k > 0)).then_some(exp.hold_step);
        let h = opts
            .step
            .or(hold_step.flatten())
            .or(system.default_step)
            .ok_or_else(|| Error::Config("no communication step size: give --step".into()))?;
        let stop = opts
            .stop
            .or(exp.stop)
            .ok_or_else(|| Error::Config("no stop time: give --stop or a DefaultExperiment stopTime".into()))?;
        if !(h > 0.0 && h.is_finite()) {
            return config(format!("communication step {h} must be a finite number > 0"));
        }
        if !(stop >= system.start && stop.is_finite()) {
            return config(format!("stop time {stop} must be finite and >= the start time {}", system.start));
        }
        system.stop = Some(stop);
        let recorded = opts.signals.clone().unwrap_or(default_recorded);
        let recording = Recording::new(&system, &recorded)?;
        let to_plot: Vec<String> = if opts.no_plot {
            Vec::new()
        } else {
            opts.plot
                .clone()
                .or_else(|| (!exp.plot.is_empty()).then(|| exp.plot.clone()))
                .unwrap_or_else(|| recorded.iter().take(4).cloned().collect())
        };
        for p in to_plot.iter().chain(opts.perturbations.iter().map(|p| &p.signal)) {
            system.signal(p)?;
        }
        for p in &opts.perturbations {
            if system.is_connected_input(&p.signal) {
                return config(format!(
                    "cannot override {}: it is a connected input, its connection sets it every step",
                    p.signal
                ));
            }
        }
        for p in &to_plot {
            if !recording.columns.contains(p) {
                return config(format!("plot signal {p} is not recorded"));
            }
        }
        let interval = opts.output_interval.or(exp.output_interval).unwrap_or(h.max((stop - system.start) / 1000.0));
        let every = ((interval / h).round() as u64).max(1);
        let mut perturbations = opts.perturbations.clone();
        perturbations.sort_by(|a, b| a.time.total_cmp(&b.time));
        let solver = (opts.rtol, opts.atol);
        Ok(Prepared {
            system,
            recording,
            to_plot,
            step: h,
            stop,
            every,
            interval,
            solver,
            solver_summary: None,
            perturbations,
        })
    }

    /// The run's result once `advance` is done: `load` and `wall` are the wall times of
    /// loading and of initializing plus stepping, `failure` what `advance` returned.
    pub fn finish(self, load: Duration, wall: Duration, failure: Option<FmuError>) -> Simulated {
        let system = &self.system;
        Simulated {
            steps: system.steps(),
            step: self.step,
            method: system.method,
            interpolation: system.interpolation(),
            interpolation_use: system.interpolation_use(),
            order: system.order().into_iter().map(String::from).collect(),
            end_time: system.time(),
            load,
            wall,
            warnings: system.warnings(),
            failure,
            recording: self.recording,
            solver: self.solver_summary,
        }
    }

    /// The number of communication steps from the start to the stop time.
    pub fn total_steps(&self) -> u64 {
        steps_between(self.system.start, self.stop, self.step)
    }

    /// Steps the (initialized) system to the stop time, recording a row at the start, every
    /// `every` steps and at the end, and applying each perturbation at the first communication
    /// point at or after its time. Each recorded row goes to `on_row`; `on_progress` gets the step
    /// count after each stretch of steps (up to an output point or a perturbation). Returns the FMU failure that ended the run early, if any
    /// (the rows up to it are recorded); `Err` only for what `on_row` or a perturbation refuses.
    pub fn advance(
        &mut self,
        on_row: &mut dyn FnMut(&[f64]) -> Result<(), Error>,
        on_progress: &mut dyn FnMut(u64, &System),
    ) -> Result<Option<FmuError>, Error> {
        #[cfg(feature = "model-exchange")]
        if self.system.method == Method::ModelExchange {
            return self.advance_model_exchange(on_row);
        }
        let (system, recording) = (&mut self.system, &mut self.recording);
        let (h, stop, every) = (self.step, self.stop, self.every);
        let mut failure = None;
        match recording.sample(system) {
            Ok(row) => on_row(row)?,
            Err(e) => failure = Some(e),
        }
        let n = steps_between(system.start, stop, h);
        let mut pending = std::mem::take(&mut self.perturbations).into_iter().peekable();
        let t0 = system.start;
        let mut k = 0u64;
        while failure.is_none() && k < n {
            while pending.peek().is_some_and(|p| p.time <= system.time() + 1e-12) {
                let p = pending.next().unwrap();
                system.set_real(&p.signal, p.value)?;
            }
            // Step until the next output point (or the next perturbation).
            let mut chunk_end = ((k / every) + 1) * every;
            chunk_end = chunk_end.min(n);
            if let Some(p) = pending.peek() {
                let at = ((p.time - t0) / h).ceil().max(0.0) as u64;
                if at > k && at < chunk_end {
                    chunk_end = at;
                }
            }
            while k < chunk_end {
                k += 1;
                let next = if k == n { stop } else { t0 + k as f64 * h };
                if let Err(e) = system.step(next - system.time()) {
                    failure = Some(e);
                    break;
                }
            }
            if failure.is_some() {
                break;
            }
            if k.is_multiple_of(every) || k == n {
                match recording.sample(system) {
                    Ok(row) => on_row(row)?,
                    Err(e) => failure = Some(e),
                }
            }
            on_progress(k, system);
        }
        Ok(failure)
    }
}

/// `Component.variable` = value as an ssd system-level binding would give it, with the same
/// errors for a name that is not `Component.variable` or names no component.
#[cfg(feature = "model-exchange")]
impl Prepared {
    /// The whole run with the model-exchange method: rows at the output interval, each
    /// perturbation a time event; an FMU failure ends it as in Co-Simulation (the rows so far
    /// kept), a solver failure is an error.
    pub fn advance_model_exchange(
        &mut self,
        on_row: &mut dyn FnMut(&[f64]) -> Result<(), Error>,
    ) -> Result<Option<FmuError>, Error> {
        let defaults = super::model_exchange::SolverOptions::default();
        let options = super::model_exchange::SolverOptions {
            rtol: self.solver.0.unwrap_or(defaults.rtol),
            atol: self.solver.1.unwrap_or(defaults.atol),
            // The root finder sees the indicators' signs only at step ends, and the error control
            // does not see an indicator driven by inputs (a stuck leg's, by the motors' forces):
            // no step longer than the communication step, the system looked at as often as in
            // Co-Simulation (docs/model-exchange-master.md, "Largest step").
            max_step: Some(self.step),
            ..defaults
        };
        let recording = &mut self.recording;
        let mut on_record = |system: &mut System| -> Result<(), Error> {
            let row = recording.sample(system)?;
            on_row(row)
        };
        let perturbations = std::mem::take(&mut self.perturbations);
        match super::system::me::run(
            &mut self.system,
            self.stop,
            self.interval,
            &options,
            perturbations,
            &mut on_record,
        ) {
            Ok(stats) => {
                self.solver_summary = Some(stats.summary());
                Ok(None)
            }
            Err(Error::Fmu(e)) => Ok(Some(e)),
            Err(e) => Err(e),
        }
    }
}

fn parameter_spec(spec: &SystemSpec, name: &str, value: &Value) -> Result<ParameterSpec, Error> {
    let origin = PARAMETERS_ORIGIN;
    let Some((comp, var)) = name.split_once('.') else {
        return config(format!("{origin}: parameter {name:?} must be named Component.variable at system level"));
    };
    let Some(i) = spec.component_index(comp) else {
        return config(format!("{origin}: parameter {name:?}: there is no component {comp:?}"));
    };
    let value = match value {
        Value::Integer(n) if declared_type(&spec.components[i].fmu, var) == Some("Real") => Value::Real(*n as f64),
        v => v.clone(),
    };
    Ok(ParameterSpec { component: i, variable: var.to_string(), value, origin: origin.to_string() })
}

/// The type of `variable` in the FMU's modelDescription.xml (read from the archive, nothing
/// unpacked); `None` when it cannot be told (the full check reports why).
fn declared_type(fmu: &Path, variable: &str) -> Option<&'static str> {
    let mut zip = zip::ZipArchive::new(std::fs::File::open(fmu).ok()?).ok()?;
    let mut xml = String::new();
    zip.by_name("modelDescription.xml").ok()?.read_to_string(&mut xml).ok()?;
    let md = fmi_model_description::ModelDescription::from_any_xml(&xml).ok()?;
    md.variable(variable).map(|v| v.type_name())
}

/// What a run produced, for [`simulate`] (the Python package) and inside
/// [`RunReport`](super::RunReport) (`microrobot run`). `failure` is set when an FMU failed
/// mid-run: `recording` then holds the rows up to the failure.
pub struct Simulated {
    pub recording: Recording,
    pub steps: u64,
    pub step: f64,
    pub method: Method,
    /// The input interpolation order asked for.
    pub interpolation: u32,
    /// The order each connection actually passed (see [`System::interpolation_use`]).
    pub interpolation_use: Vec<OrderUse>,
    pub order: Vec<String>,
    pub end_time: f64,
    /// Wall time of reading the description, unpacking and checking the FMUs, loading the
    /// libraries and instantiating.
    pub load: Duration,
    /// Wall time of initialization plus the step loop (no file unpacking, no plotting).
    pub wall: Duration,
    /// Warnings each instance logged: (instance, count, first few).
    pub warnings: Vec<(String, usize, Vec<String>)>,
    pub failure: Option<FmuError>,
    /// The model-exchange method: the solver's steps, evaluations and events.
    pub solver: Option<String>,
}

/// Runs an opened scenario in memory: `opts` as for `microrobot run` (its `out_dir`, `plot`,
/// `no_plot` and `progress` are ignored; nothing is written, nothing printed), plus
/// `parameters` applied after the ssd's bindings. `Err` for an invalid description, option or
/// parameter (before any FMU is instantiated) and for a failed initialization.
pub fn simulate(scenario: &Scenario, opts: &RunOptions, parameters: &[(String, Value)]) -> Result<Simulated, Error> {
    let load_start = Instant::now();
    let opts = RunOptions { no_plot: true, ..opts.clone() };
    let mut run = Prepared::new(scenario, &opts, parameters)?;
    let load = load_start.elapsed();
    let started = Instant::now();
    run.system.initialize()?;
    let failure = run.advance(&mut |_| Ok(()), &mut |_, _| ())?;
    Ok(run.finish(load, started.elapsed(), failure))
}

//! The composed system: static checks, execution order, initialization and the step loop.
//!
//! The step loop is allocation-free: every connection is resolved at load time into flat
//! arrays (value references per instance, indices into one buffer of connected outputs), so a
//! step is, per instance, at most one fmi2SetReal with all its connected inputs, one
//! fmi2DoStep and one fmi2GetReal with all its connected outputs.

use super::importer::{FmiVersion, FmuPackage, Instance, Interface, Library};
use super::ssd::{Method, Scenario, SystemSpec, Value, MAX_INTERPOLATION};
use super::{config, Error, FmuError};
use fmi_model_description::{BaseType, Causality, Initial, Variability};
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::Arc;

mod interpolation;
#[cfg(feature = "model-exchange")]
pub(crate) mod me;
mod plan;
use interpolation::Interpolation;
pub use interpolation::OrderUse;
use plan::Plan;

/// An override applied during a run: at the first communication point >= `time`, set the Real
/// variable `signal` (`Component.variable`, an unconnected input or a tunable parameter) to
/// `value`. Meant for what-if experiments and for testing the master's failure handling.
#[derive(Clone, Debug)]
pub struct Perturbation {
    pub time: f64,
    pub signal: String,
    pub value: f64,
}

/// The type of a variable of one instance.
pub use fmi_model_description::BaseType as VarType;

/// A signal the master can read: `Component.variable`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SignalRef {
    node: usize,
    vr: u32,
    ty: VarType,
    /// Index into the connected-output buffer, if the signal is a connected output.
    slot: Option<usize>,
}

struct Node {
    instance: Instance,
    /// Connected Real inputs: value references, source slots, staging buffer.
    in_vrs: Vec<u32>,
    in_src: Vec<usize>,
    in_buf: Vec<f64>,
    /// Connected Real outputs: value references; their values live in
    /// `System::values[out_start..out_start + out_vrs.len()]`.
    out_vrs: Vec<u32>,
    out_start: usize,
    /// The node each connected input comes from.
    in_src_node: Vec<usize>,
    /// Input interpolation (empty without it): see [`Interpolation`].
    interp: Interpolation,
}

impl Node {
    /// One fmi2SetReal with all connected inputs, from the connected-output buffer.
    #[inline(always)]
    fn set_inputs(&mut self, values: &[f64]) -> Result<(), FmuError> {
        if self.in_vrs.is_empty() {
            return Ok(());
        }
        for (b, &src) in self.in_buf.iter_mut().zip(&self.in_src) {
            *b = values[src];
        }
        self.instance.set_real(&self.in_vrs, &self.in_buf)
    }

    /// One fmi2GetReal with all connected outputs, into the connected-output buffer.
    #[inline(always)]
    fn get_outputs(&mut self, values: &mut [f64]) -> Result<(), FmuError> {
        let n = self.out_vrs.len();
        self.instance.get_real(&self.out_vrs, &mut values[self.out_start..self.out_start + n])
    }
}

/// Parameters grouped per instance and type, applied right after fmi2Instantiate.
#[derive(Default)]
struct Bindings {
    real: (Vec<u32>, Vec<f64>),
    integer: (Vec<u32>, Vec<i32>),
    boolean: (Vec<u32>, Vec<i32>),
    string: (Vec<u32>, Vec<String>),
}

/// A system of FMU instances with its connections resolved.
pub struct System {
    pub name: String,
    nodes: Vec<Node>,
    names: Vec<String>,
    /// Execution order (indices into nodes).
    order: Vec<usize>,
    /// Connected output values, all instances.
    values: Vec<f64>,
    /// Their time derivatives of order 1 and 2 (`2 slot`, `2 slot + 1`), where interpolated.
    derivatives: Vec<f64>,
    /// The derivative order passed from outputs to inputs (0: every input held).
    interpolation: u32,
    signals: HashMap<String, SignalRef>,
    connected_inputs: Vec<String>,
    bindings: Vec<Bindings>,
    pub method: Method,
    pub start: f64,
    pub stop: Option<f64>,
    /// The communication step from the ssd annotation or the FMUs' DefaultExperiment.
    pub default_step: Option<f64>,
    time: f64,
    steps: u64,
    initialized: bool,
    /// The model-exchange method: each instance's (continuous states, event indicators).
    #[cfg_attr(not(feature = "model-exchange"), allow(dead_code))]
    model_exchange: Vec<(usize, usize)>,
    /// Keeps unpacked FMUs and loaded libraries alive.
    _libraries: Vec<Arc<Library>>,
}

fn describe_cycle(cycle: &[(usize, String)], names: &[String]) -> String {
    cycle.iter().map(|(c, v)| format!("{}.{v}", names[*c])).collect::<Vec<_>>().join(" -> ")
}

impl System {
    /// Unpacks and checks everything, then loads the libraries and instantiates every
    /// component (no FMU is instantiated if any check fails).
    pub fn load(scenario: &Scenario) -> Result<System, Error> {
        Self::load_spec(&scenario.spec)
    }

    /// Checks a description against its FMUs (unpacked, nothing loaded or instantiated).
    pub fn check(spec: &SystemSpec) -> Result<(), Error> {
        Plan::check(spec).map(|_| ())
    }

    pub fn load_spec(spec: &SystemSpec) -> Result<System, Error> {
        let (plan, packages) = Plan::check(spec)?;
        let (interface, model_exchange) = Self::interface(spec, &packages)?;
        // Load each distinct FMU library once; instances of the same FMU share it.
        let mut libraries: HashMap<PathBuf, Arc<Library>> = HashMap::new();
        let mut libs = Vec::new();
        for p in &packages {
            let lib = match libraries.get(&p.path) {
                Some(l) => l.clone(),
                None => {
                    let l = Arc::new(Library::load(p.clone())?);
                    libraries.insert(p.path.clone(), l.clone());
                    l
                }
            };
            libs.push(lib);
        }
        let mut nodes = Vec::new();
        for (i, comp) in spec.components.iter().enumerate() {
            let instance = Instance::instantiate_for(libs[i].clone(), &comp.name, interface)?;
            let p = &plan.nodes[i];
            nodes.push(Node {
                instance,
                in_buf: vec![0.0; p.in_vrs.len()],
                in_vrs: p.in_vrs.clone(),
                in_src: p.in_src.clone(),
                out_vrs: p.out_vrs.clone(),
                out_start: p.out_start,
                in_src_node: p.in_src_node.clone(),
                interp: Interpolation::default(),
            });
        }
        let mut unique: Vec<Arc<Library>> = libraries.into_values().collect();
        unique.sort_by_key(|l| l.package.path.clone());
        Ok(System {
            name: spec.name.clone(),
            nodes,
            names: spec.components.iter().map(|c| c.name.clone()).collect(),
            order: plan.order,
            values: vec![0.0; plan.n_values],
            derivatives: vec![0.0; 2 * plan.n_values],
            interpolation: 0,
            signals: plan.signals,
            connected_inputs: spec
                .connections
                .iter()
                .map(|k| format!("{}.{}", spec.components[k.end.0].name, k.end.1))
                .collect(),
            bindings: plan.bindings,
            method: spec.experiment.method.unwrap_or(Method::GaussSeidel),
            start: spec.experiment.start,
            stop: spec.experiment.stop,
            default_step: spec.experiment.step.or(plan.fmu_step),
            time: spec.experiment.start,
            steps: 0,
            initialized: false,
            model_exchange,
            _libraries: unique,
        })
    }

    /// The interface the method needs, and for Model Exchange each component's dimensions
    /// (a component without it is refused before anything is instantiated).
    fn interface(spec: &SystemSpec, packages: &[Arc<FmuPackage>]) -> Result<(Interface, Vec<(usize, usize)>), Error> {
        if spec.experiment.method != Some(Method::ModelExchange) {
            return Ok((Interface::CoSimulation, Vec::new()));
        }
        #[cfg(feature = "model-exchange")]
        return Ok((Interface::ModelExchange, me::model_exchange_dimensions(spec, packages)?));
        #[cfg(not(feature = "model-exchange"))]
        {
            let _ = packages;
            config("the model-exchange method is not in this build: build without --no-default-features (the feature model-exchange builds SUNDIALS in; it needs cmake, scripts/setup.sh)")
        }
    }

    /// The instance names, in ssd order.
    pub fn instance_names(&self) -> &[String] {
        &self.names
    }

    /// The execution order, as instance names.
    pub fn order(&self) -> Vec<&str> {
        self.order.iter().map(|&i| self.names[i].as_str()).collect()
    }

    pub fn time(&self) -> f64 {
        self.time
    }

    pub fn steps(&self) -> u64 {
        self.steps
    }

    /// Warnings each instance logged: (instance, count, first few).
    pub fn warnings(&self) -> Vec<(String, usize, Vec<String>)> {
        self.nodes
            .iter()
            .map(|n| {
                let (c, w) = n.instance.warnings();
                (n.instance.name.clone(), c, w)
            })
            .filter(|(_, c, _)| *c > 0)
            .collect()
    }

    /// Looks up `Component.variable` (any variable of the FMU).
    pub fn signal(&self, name: &str) -> Result<SignalRef, Error> {
        if let Some(s) = self.signals.get(name) {
            return Ok(*s);
        }
        let Some((comp, var)) = name.split_once('.') else {
            return config(format!("signal {name:?}: expected Component.variable"));
        };
        let Some(node) = self.names.iter().position(|n| n == comp) else {
            return config(format!("signal {name:?}: there is no component {comp:?}"));
        };
        let package = &self.nodes[node].instance.library.package;
        let Some((_, v)) = package.variable(var) else {
            return config(format!("signal {name:?}: FMU {} has no variable {var:?}", package.model_identifier));
        };
        Ok(SignalRef { node, vr: v.value_reference, ty: v.base_type(), slot: None })
    }

    /// The current value of a signal as f64 (Booleans as 0/1). Connected outputs come from the
    /// master's buffer; anything else is read from the FMU.
    pub fn get(&mut self, s: SignalRef) -> Result<f64, Error> {
        if let Some(slot) = s.slot {
            return Ok(self.values[slot]);
        }
        let inst = &mut self.nodes[s.node].instance;
        Ok(match s.ty {
            VarType::Real => {
                let mut v = [0.0];
                inst.get_real(&[s.vr], &mut v)?;
                v[0]
            }
            VarType::Integer | VarType::Enumeration => {
                let mut v = [0];
                inst.get_integer(&[s.vr], &mut v)?;
                v[0] as f64
            }
            VarType::Boolean => {
                let mut v = [0];
                inst.get_boolean(&[s.vr], &mut v)?;
                (v[0] != 0) as i32 as f64
            }
            VarType::String => return config("String signals have no numeric value"),
        })
    }

    /// The current value of `Component.variable`.
    pub fn value(&mut self, name: &str) -> Result<f64, Error> {
        let s = self.signal(name)?;
        self.get(s)
    }

    /// Whether `Component.variable` is an input fed by a connection.
    pub fn is_connected_input(&self, name: &str) -> bool {
        self.connected_inputs.iter().any(|n| n == name)
    }

    /// Sets a Real input or tunable variable of one instance (e.g. an unconnected input; a
    /// connected input would be overwritten at the next step, so that is refused).
    pub fn set_real(&mut self, name: &str, value: f64) -> Result<(), Error> {
        if self.is_connected_input(name) {
            return config(format!("{name} is a connected input: its connection sets it every step"));
        }
        let s = self.signal(name)?;
        if s.ty != VarType::Real {
            return config(format!("{name} is not a Real"));
        }
        self.nodes[s.node].instance.set_real(&[s.vr], &[value])?;
        Ok(())
    }

    /// Reads several signals of one instance type at once (used by the recorder).
    pub(crate) fn read_real(&mut self, node: usize, vrs: &[u32], out: &mut [f64]) -> Result<(), FmuError> {
        self.nodes[node].instance.get_real(vrs, out)
    }
    pub(crate) fn read_integer(&mut self, node: usize, vrs: &[u32], out: &mut [i32]) -> Result<(), FmuError> {
        self.nodes[node].instance.get_integer(vrs, out)
    }
    pub(crate) fn read_boolean(&mut self, node: usize, vrs: &[u32], out: &mut [i32]) -> Result<(), FmuError> {
        self.nodes[node].instance.get_boolean(vrs, out)
    }
    pub(crate) fn signal_parts(s: &SignalRef) -> (usize, u32, VarType) {
        (s.node, s.vr, s.ty)
    }

    fn set_inputs(&mut self, i: usize) -> Result<(), FmuError> {
        self.nodes[i].set_inputs(&self.values)
    }

    fn get_outputs(&mut self, i: usize) -> Result<(), FmuError> {
        self.nodes[i].get_outputs(&mut self.values)
    }

    /// Applies the parameter bindings, fmi2SetupExperiment, fmi2EnterInitializationMode, two
    /// passes of input/output propagation in execution order (the second one leaving
    /// Initialization Mode instance by instance), so each instance starts from its
    /// predecessors' initial outputs.
    pub fn initialize(&mut self) -> Result<(), Error> {
        if self.initialized {
            return config("the system is already initialized");
        }
        for (i, b) in std::mem::take(&mut self.bindings).into_iter().enumerate() {
            let inst = &mut self.nodes[i].instance;
            inst.set_real(&b.real.0, &b.real.1)?;
            inst.set_integer(&b.integer.0, &b.integer.1)?;
            inst.set_boolean(&b.boolean.0, &b.boolean.1)?;
            let strings: Vec<&str> = b.string.1.iter().map(|s| s.as_str()).collect();
            inst.set_string(&b.string.0, &strings)?;
        }
        for n in &mut self.nodes {
            n.instance.setup_experiment(self.start, self.stop)?;
        }
        for n in &mut self.nodes {
            n.instance.enter_initialization_mode()?;
        }
        let order = self.order.clone();
        for &i in &order {
            self.set_inputs(i)?;
            self.get_outputs(i)?;
        }
        for &i in &order {
            self.set_inputs(i)?;
            self.nodes[i].instance.exit_initialization_mode()?;
            // Out of Initialization Mode, output derivatives may be asked for.
            self.nodes[i].get_outputs_and_derivatives(&mut self.values, &mut self.derivatives)?;
        }
        self.time = self.start;
        self.initialized = true;
        Ok(())
    }

    /// One communication step of size `h` from the current time.
    #[inline]
    pub fn step(&mut self, h: f64) -> Result<(), FmuError> {
        if self.interpolation > 0 {
            return self.step_interpolated(h);
        }
        let t = self.time;
        match self.method {
            // A model-exchange system is not stepped (its instances refuse fmiXDoStep).
            Method::GaussSeidel | Method::ModelExchange => {
                let values = &mut self.values;
                for &i in &self.order {
                    let node = &mut self.nodes[i];
                    node.set_inputs(values)?;
                    node.instance.do_step(t, h)?;
                    node.get_outputs(values)?;
                }
            }
            Method::Jacobi => {
                for k in 0..self.order.len() {
                    let i = self.order[k];
                    self.set_inputs(i)?;
                }
                for k in 0..self.order.len() {
                    let i = self.order[k];
                    self.nodes[i].instance.do_step(t, h)?;
                }
                for k in 0..self.order.len() {
                    let i = self.order[k];
                    self.get_outputs(i)?;
                }
            }
        }
        self.steps += 1;
        self.time = t + h;
        Ok(())
    }

    /// Steps with the fixed step `h` until `stop` (the last step is shortened to land on it).
    /// Communication points are `t0 + n h`, computed from n, so they do not drift.
    pub fn run_with_step(&mut self, stop: f64, h: f64) -> Result<(), FmuError> {
        let t0 = self.time;
        let n = steps_between(t0, stop, h);
        for k in 1..=n {
            let next = if k == n { stop } else { t0 + k as f64 * h };
            self.step(next - self.time)?;
        }
        Ok(())
    }

    /// Steps with the default step until `stop`.
    pub fn run(&mut self, stop: f64) -> Result<(), Error> {
        let Some(h) = self.default_step else {
            return config("no communication step: give one (ssd annotation stepSize or --step)");
        };
        Ok(self.run_with_step(stop, h)?)
    }
}

/// The number of steps of size `h` (the last possibly shorter) from `t0` to `stop`.
pub fn steps_between(t0: f64, stop: f64, h: f64) -> u64 {
    if stop <= t0 {
        return 0;
    }
    let n = (stop - t0) / h;
    let r = n.round();
    if (n - r).abs() <= 1e-9 * n.max(1.0) {
        r as u64
    } else {
        n.ceil() as u64
    }
}

//! The composed system: static checks, execution order, initialization and the step loop.
//!
//! The step loop is allocation-free: every connection is resolved at load time into flat
//! arrays (value references per instance, indices into one buffer of connected outputs), so a
//! step is, per instance, at most one fmi2SetReal with all its connected inputs, one
//! fmi2DoStep and one fmi2GetReal with all its connected outputs.

use super::importer::{FmuPackage, Instance, Library};
use super::ssd::{Method, Scenario, SystemSpec, Value};
use super::{config, Error, FmuError};
use fmi_model_description::{BaseType, Causality, Initial, Variability};
use std::collections::HashMap;
use std::path::PathBuf;
use std::sync::Arc;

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
            let instance = Instance::instantiate(libs[i].clone(), &comp.name)?;
            let p = &plan.nodes[i];
            nodes.push(Node {
                instance,
                in_buf: vec![0.0; p.in_vrs.len()],
                in_vrs: p.in_vrs.clone(),
                in_src: p.in_src.clone(),
                out_vrs: p.out_vrs.clone(),
                out_start: p.out_start,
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
            _libraries: unique,
        })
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
            self.get_outputs(i)?;
        }
        self.time = self.start;
        self.initialized = true;
        Ok(())
    }

    /// One communication step of size `h` from the current time.
    #[inline]
    pub fn step(&mut self, h: f64) -> Result<(), FmuError> {
        let t = self.time;
        match self.method {
            Method::GaussSeidel => {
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

// ---------------------------------------------------------------- static checks and order

struct NodePlan {
    in_vrs: Vec<u32>,
    in_src: Vec<usize>,
    out_vrs: Vec<u32>,
    out_start: usize,
}

struct Plan {
    nodes: Vec<NodePlan>,
    order: Vec<usize>,
    n_values: usize,
    signals: HashMap<String, SignalRef>,
    bindings: Vec<Bindings>,
    fmu_step: Option<f64>,
}

/// For each output variable index (0-based), the 0-based indices of the variables it depends
/// on; `None` = depends on all.
fn output_dependencies(p: &FmuPackage) -> Result<HashMap<usize, Option<Vec<usize>>>, Error> {
    let mut map = HashMap::new();
    for u in p.description.model_structure.outputs.iter().flat_map(|o| &o.unknowns) {
        let deps = match u.dependency_indices() {
            None => None,
            Some(Ok(v)) => Some(v.into_iter().map(|i| i as usize - 1).collect()),
            Some(Err(e)) => return config(format!("FMU {}: ModelStructure: {e}", p.path.display())),
        };
        map.insert(u.index as usize - 1, deps);
    }
    Ok(map)
}

fn feeds_through(deps: &HashMap<usize, Option<Vec<usize>>>, output: usize, input: usize) -> bool {
    match deps.get(&output) {
        Some(Some(list)) => list.contains(&input),
        _ => true, // absent dependencies (or an output not listed): depends on everything
    }
}

impl Plan {
    fn check(spec: &SystemSpec) -> Result<(Plan, Vec<Arc<FmuPackage>>), Error> {
        // Unpack each distinct FMU file once.
        let mut by_path: HashMap<PathBuf, Arc<FmuPackage>> = HashMap::new();
        let mut packages = Vec::new();
        for c in &spec.components {
            let p = match by_path.get(&c.fmu) {
                Some(p) => p.clone(),
                None => {
                    let p = Arc::new(FmuPackage::unpack(&c.fmu).map_err(|e| match e {
                        Error::Config(m) => Error::Config(format!("component {}: {m}", c.name)),
                        e => e,
                    })?);
                    by_path.insert(c.fmu.clone(), p.clone());
                    p
                }
            };
            packages.push(p);
        }
        // Connectors against the model descriptions.
        for (c, p) in spec.components.iter().zip(&packages) {
            for k in &c.connectors {
                let Some((_, v)) = p.variable(&k.name) else {
                    return config(format!(
                        "unknown connector {}.{}: FMU {} ({}) has no variable {:?}",
                        c.name, k.name, p.model_identifier, c.source, k.name
                    ));
                };
                if k.kind.parse::<Causality>() != Ok(v.causality()) {
                    return config(format!(
                        "connector {}.{} has kind {:?} but the FMU variable's causality is {:?}",
                        c.name,
                        k.name,
                        k.kind,
                        v.causality().as_str()
                    ));
                }
                if let Some(t) = k.type_name {
                    if t != v.type_name() {
                        return config(format!(
                            "type mismatch: connector {}.{} is declared {t} but FMU {} declares {} as {}",
                            c.name,
                            k.name,
                            p.model_identifier,
                            k.name,
                            v.type_name()
                        ));
                    }
                }
            }
        }
        // Connections.
        let mut in_connections: HashMap<(usize, String), usize> = HashMap::new();
        let mut outputs: Vec<Vec<(String, u32)>> = vec![Vec::new(); spec.components.len()];
        for (n, k) in spec.connections.iter().enumerate() {
            let (sc, sv) = (&spec.components[k.start.0], packages[k.start.0].variable(&k.start.1).unwrap().1);
            let (ec, ev) = (&spec.components[k.end.0], packages[k.end.0].variable(&k.end.1).unwrap().1);
            let text = format!("connection {}.{} -> {}.{}", sc.name, k.start.1, ec.name, k.end.1);
            if sv.causality() != Causality::Output {
                return config(format!(
                    "{text}: the start {}.{} is not an output (causality {})",
                    sc.name,
                    sv.name,
                    sv.causality()
                ));
            }
            if ev.causality() != Causality::Input {
                return config(format!(
                    "{text}: the end {}.{} is not an input (causality {})",
                    ec.name,
                    ev.name,
                    ev.causality()
                ));
            }
            if sv.base_type() != ev.base_type() {
                return config(format!(
                    "type mismatch in {text}: {} is {} but {} is {}",
                    sv.name,
                    sv.type_name(),
                    ev.name,
                    ev.type_name()
                ));
            }
            if sv.base_type() != BaseType::Real {
                return config(format!("{text}: only Real connections are supported, this one is {}", sv.type_name()));
            }
            if let Some(prev) = in_connections.insert(k.end.clone(), n) {
                let p = &spec.connections[prev];
                return config(format!(
                    "{text}: input {}.{} is already connected from {}.{}",
                    ec.name, k.end.1, spec.components[p.start.0].name, p.start.1
                ));
            }
            if !outputs[k.start.0].iter().any(|(name, _)| *name == k.start.1) {
                outputs[k.start.0].push((k.start.1.clone(), sv.value_reference));
            }
        }
        // Parameters.
        let mut bindings: Vec<Bindings> = (0..spec.components.len()).map(|_| Bindings::default()).collect();
        for ps in &spec.parameters {
            let c = &spec.components[ps.component];
            let p = &packages[ps.component];
            let Some((_, v)) = p.variable(&ps.variable) else {
                return config(format!(
                    "{}: unknown parameter {}.{}: FMU {} has no variable {:?}",
                    ps.origin, c.name, ps.variable, p.model_identifier, ps.variable
                ));
            };
            let settable = matches!(v.causality(), Causality::Parameter | Causality::Input)
                && v.variability() != Variability::Constant
                && v.initial != Some(Initial::Calculated);
            if !settable {
                return config(format!(
                    "{}: {}.{} cannot be given a value (causality {}, variability {}): only parameters and inputs can",
                    ps.origin,
                    c.name,
                    ps.variable,
                    v.causality(),
                    v.variability()
                ));
            }
            if ps.value.type_name() != v.type_name() {
                return config(format!(
                    "{}: type mismatch: {}.{} is {} in FMU {} but the parameter value is {}",
                    ps.origin,
                    c.name,
                    ps.variable,
                    v.type_name(),
                    p.model_identifier,
                    ps.value.type_name()
                ));
            }
            let b = &mut bindings[ps.component];
            let vr = v.value_reference;
            // A later binding of the same variable replaces the earlier one.
            fn put<T>(list: &mut (Vec<u32>, Vec<T>), vr: u32, value: T) {
                if let Some(i) = list.0.iter().position(|&r| r == vr) {
                    list.1[i] = value;
                } else {
                    list.0.push(vr);
                    list.1.push(value);
                }
            }
            match &ps.value {
                Value::Real(x) => put(&mut b.real, vr, *x),
                Value::Integer(x) => put(&mut b.integer, vr, *x),
                Value::Boolean(x) => put(&mut b.boolean, vr, *x as i32),
                Value::String(x) => put(&mut b.string, vr, x.clone()),
            }
        }
        // Algebraic loops: a cycle in the graph of connection edges and feedthrough edges.
        let deps: Vec<_> = packages.iter().map(|p| output_dependencies(p)).collect::<Result<_, _>>()?;
        let names: Vec<String> = spec.components.iter().map(|c| c.name.clone()).collect();
        if let Some(cycle) = find_algebraic_loop(spec, &packages, &deps) {
            return config(format!(
                "algebraic loop (a cycle of direct-feedthrough dependencies): {}",
                describe_cycle(&cycle, &names)
            ));
        }
        // Flat arrays and the signal table.
        let mut signals = HashMap::new();
        let mut nodes = Vec::new();
        let mut n_values = 0;
        for (i, outs) in outputs.iter().enumerate() {
            for (k, (name, vr)) in outs.iter().enumerate() {
                signals.insert(
                    format!("{}.{name}", names[i]),
                    SignalRef { node: i, vr: *vr, ty: VarType::Real, slot: Some(n_values + k) },
                );
            }
            nodes.push(NodePlan {
                in_vrs: vec![],
                in_src: vec![],
                out_vrs: outs.iter().map(|o| o.1).collect(),
                out_start: n_values,
            });
            n_values += outs.len();
        }
        for k in &spec.connections {
            let src = signals[&format!("{}.{}", names[k.start.0], k.start.1)].slot.unwrap();
            let vr = packages[k.end.0].variable(&k.end.1).unwrap().1.value_reference;
            nodes[k.end.0].in_vrs.push(vr);
            nodes[k.end.0].in_src.push(src);
        }
        let order = execution_order(spec, &packages, &deps);
        let fmu_step = packages
            .iter()
            .filter_map(|p| p.description.default_experiment.as_ref().and_then(|d| d.step_size))
            .fold(None, |m: Option<f64>, s| Some(m.map_or(s, |m| m.min(s))));
        Ok((Plan { nodes, order, n_values, signals, bindings, fmu_step }, packages))
    }
}

/// Finds a cycle through connections and direct-feedthrough dependencies. Nodes are
/// (component, variable); edges: a connection output -> input, and inside an FMU
/// input -> output where the output depends directly on the input.
fn find_algebraic_loop(
    spec: &SystemSpec,
    packages: &[Arc<FmuPackage>],
    deps: &[HashMap<usize, Option<Vec<usize>>>],
) -> Option<Vec<(usize, String)>> {
    // Connected outputs per component (the only outputs that can continue a cycle).
    let mut node_ids: HashMap<(usize, String), usize> = HashMap::new();
    let mut labels: Vec<(usize, String)> = Vec::new();
    let mut id = |key: (usize, String), labels: &mut Vec<(usize, String)>| -> usize {
        *node_ids.entry(key.clone()).or_insert_with(|| {
            labels.push(key);
            labels.len() - 1
        })
    };
    let mut edges: Vec<(usize, usize)> = Vec::new();
    for k in &spec.connections {
        let a = id(k.start.clone(), &mut labels);
        let b = id(k.end.clone(), &mut labels);
        edges.push((a, b));
    }
    for k in &spec.connections {
        // k.end is an input of component c; link it to each connected output of c it feeds.
        let c = k.end.0;
        let (in_index, _) = packages[c].variable(&k.end.1).unwrap();
        for o in spec.connections.iter().filter(|o| o.start.0 == c) {
            let (out_index, _) = packages[c].variable(&o.start.1).unwrap();
            if feeds_through(&deps[c], out_index, in_index) {
                let a = id(k.end.clone(), &mut labels);
                let b = id(o.start.clone(), &mut labels);
                if !edges.contains(&(a, b)) {
                    edges.push((a, b));
                }
            }
        }
    }
    let n = labels.len();
    let mut adj = vec![Vec::new(); n];
    for (a, b) in edges {
        adj[a].push(b);
    }
    // Iterative DFS with colours; on a back edge, unwind the stack to report the cycle.
    let mut colour = vec![0u8; n];
    for root in 0..n {
        if colour[root] != 0 {
            continue;
        }
        let mut stack: Vec<(usize, usize)> = vec![(root, 0)];
        colour[root] = 1;
        while let Some(&mut (v, ref mut next)) = stack.last_mut() {
            if *next < adj[v].len() {
                let w = adj[v][*next];
                *next += 1;
                if colour[w] == 1 {
                    let start = stack.iter().position(|(x, _)| *x == w).unwrap();
                    let mut cycle: Vec<(usize, String)> =
                        stack[start..].iter().map(|(x, _)| labels[*x].clone()).collect();
                    cycle.push(labels[w].clone());
                    return Some(cycle);
                }
                if colour[w] == 0 {
                    colour[w] = 1;
                    stack.push((w, 0));
                }
            } else {
                colour[v] = 2;
                stack.pop();
            }
        }
    }
    None
}

/// The Gauss-Seidel order. An edge A -> B (a connection from A's output y to B) is "hard" when
/// y depends directly on an input of A (A must run first for B to see a consistent value) and
/// "soft" when y depends on A's state only (the edge can carry the previous step's value; this
/// is where feedback loops are cut). Greedily, the next instance is the one with the fewest
/// unplaced hard predecessors, then the fewest unplaced soft predecessors, then the first in
/// ssd order. For the closed loop this gives Trajectory, PositionController, SpeedD, MotorD,
/// SpeedE, MotorE, Platform: the signal flow, with the feedback (platform pose, motor speed)
/// delayed by one step.
fn execution_order(
    spec: &SystemSpec,
    packages: &[Arc<FmuPackage>],
    deps: &[HashMap<usize, Option<Vec<usize>>>],
) -> Vec<usize> {
    let n = spec.components.len();
    let mut hard = vec![vec![false; n]; n]; // hard[b][a]: a must precede b
    let mut soft = vec![vec![false; n]; n];
    for k in &spec.connections {
        let (a, b) = (k.start.0, k.end.0);
        if a == b {
            continue;
        }
        let (out_index, _) = packages[a].variable(&k.start.1).unwrap();
        let md = &packages[a].description;
        let feeds = md
            .model_variables
            .variables
            .iter()
            .enumerate()
            .any(|(i, v)| v.causality() == Causality::Input && feeds_through(&deps[a], out_index, i));
        if feeds {
            hard[b][a] = true;
        } else {
            soft[b][a] = true;
        }
    }
    let mut placed = vec![false; n];
    let mut order = Vec::with_capacity(n);
    for _ in 0..n {
        let best = (0..n)
            .filter(|&b| !placed[b])
            .min_by_key(|&b| {
                let h = (0..n).filter(|&a| !placed[a] && hard[b][a]).count();
                let s = (0..n).filter(|&a| !placed[a] && soft[b][a]).count();
                (h, s, b)
            })
            .unwrap();
        placed[best] = true;
        order.push(best);
    }
    order
}

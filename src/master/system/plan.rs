//! The system's static checks and execution order: connections resolved into flat arrays,
//! algebraic loops found, and the Gauss-Seidel order chosen.

use super::*;

pub(super) struct NodePlan {
    pub(super) in_vrs: Vec<u32>,
    pub(super) in_src: Vec<usize>,
    pub(super) in_src_node: Vec<usize>,
    pub(super) out_vrs: Vec<u32>,
    pub(super) out_start: usize,
}

pub(super) struct Plan {
    pub(super) nodes: Vec<NodePlan>,
    pub(super) order: Vec<usize>,
    pub(super) n_values: usize,
    pub(super) signals: HashMap<String, SignalRef>,
    pub(super) bindings: Vec<Bindings>,
    pub(super) fmu_step: Option<f64>,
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
    /// Every check of the system before anything is instantiated, in order: each distinct FMU
    /// unpacked once, the connectors against the model descriptions, the connections, the
    /// parameter values, algebraic loops; then the flat arrays of the step loop and the
    /// Gauss-Seidel order.
    pub(super) fn check(spec: &SystemSpec) -> Result<(Plan, Vec<Arc<FmuPackage>>), Error> {
        let packages = unpack_packages(spec)?;
        check_connectors(spec, &packages)?;
        let outputs = check_connections(spec, &packages)?;
        let bindings = bind_parameters(spec, &packages)?;
        let deps: Vec<_> = packages.iter().map(|p| output_dependencies(p)).collect::<Result<_, _>>()?;
        let names: Vec<String> = spec.components.iter().map(|c| c.name.clone()).collect();
        if let Some(cycle) = find_algebraic_loop(spec, &packages, &deps) {
            return config(format!(
                "algebraic loop (a cycle of direct-feedthrough dependencies): {}",
                describe_cycle(&cycle, &names)
            ));
        }
        let (nodes, signals, n_values) = flat_arrays(spec, &packages, &outputs, &names);
        let order = execution_order(spec, &packages, &deps);
        let fmu_step = packages
            .iter()
            .filter_map(|p| p.description.default_experiment.as_ref().and_then(|d| d.step_size))
            .fold(None, |m: Option<f64>, s| Some(m.map_or(s, |m| m.min(s))));
        Ok((Plan { nodes, order, n_values, signals, bindings, fmu_step }, packages))
    }
}

/// Each component's FMU, unpacked once per distinct file (components may share one).
fn unpack_packages(spec: &SystemSpec) -> Result<Vec<Arc<FmuPackage>>, Error> {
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
    Ok(packages)
}

/// Each declared connector names a variable of its FMU, with the causality and type declared.
fn check_connectors(spec: &SystemSpec, packages: &[Arc<FmuPackage>]) -> Result<(), Error> {
    for (c, p) in spec.components.iter().zip(packages) {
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
    Ok(())
}

/// The `end` ("start" or "end") of the connection `text`, `component.variable`, has causality
/// `wanted`.
fn connection_end_is(
    text: &str,
    end: &str,
    component: &str,
    variable: &fmi_model_description::ScalarVariable,
    wanted: Causality,
) -> Result<(), Error> {
    if variable.causality() == wanted {
        return Ok(());
    }
    let what = if wanted == Causality::Output { "an output" } else { "an input" };
    config(format!(
        "{text}: the {end} {component}.{} is not {what} (causality {})",
        variable.name,
        variable.causality()
    ))
}

/// Each connection runs from an output to an input of the same type (Real), each input has at
/// most one. Returns each component's connected outputs (name, value reference), in order.
fn check_connections(spec: &SystemSpec, packages: &[Arc<FmuPackage>]) -> Result<Vec<Vec<(String, u32)>>, Error> {
    let mut in_connections: HashMap<(usize, String), usize> = HashMap::new();
    let mut outputs: Vec<Vec<(String, u32)>> = vec![Vec::new(); spec.components.len()];
    for (n, k) in spec.connections.iter().enumerate() {
        let (sc, sv) = (&spec.components[k.start.0], packages[k.start.0].variable(&k.start.1).unwrap().1);
        let (ec, ev) = (&spec.components[k.end.0], packages[k.end.0].variable(&k.end.1).unwrap().1);
        let text = format!("connection {}.{} -> {}.{}", sc.name, k.start.1, ec.name, k.end.1);
        connection_end_is(&text, "start", &sc.name, sv, Causality::Output)?;
        connection_end_is(&text, "end", &ec.name, ev, Causality::Input)?;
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
    Ok(outputs)
}

/// Each parameter value names a settable variable of its FMU with the value's type; per
/// component, the values by type (a later binding of a variable replaces an earlier one).
fn bind_parameters(spec: &SystemSpec, packages: &[Arc<FmuPackage>]) -> Result<Vec<Bindings>, Error> {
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
    Ok(bindings)
}

/// The step loop's flat arrays: per node its connected inputs (value reference and source
/// slot) and outputs, the signal table of connected outputs, the number of output slots.
fn flat_arrays(
    spec: &SystemSpec,
    packages: &[Arc<FmuPackage>],
    outputs: &[Vec<(String, u32)>],
    names: &[String],
) -> (Vec<NodePlan>, HashMap<String, SignalRef>, usize) {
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
            in_src_node: vec![],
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
        nodes[k.end.0].in_src_node.push(k.start.0);
    }
    (nodes, signals, n_values)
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

//! `modelDescription.xml` and the GUID, derived from a model's variable declarations (the page
//! `documentation/index.html` is made from them too, in `documentation.rs`).

use crate::ffi::model_exchange::state_references;
use crate::{units, Causality, FmuModel, VarType, Variability, VariableDecl, Variables, LOG_CATEGORIES};
use fmi_model_description as md;

/// Version of the generating crate, so a changed build gives a changed GUID.
pub(crate) const GENERATOR: &str = concat!("microrobot fmi-export ", env!("CARGO_PKG_VERSION"));

/// The GUID: an FNV-1a hash over everything the XML declares. The shared library computes the
/// same value from the same declarations, so a description from another build is rejected.
pub fn guid<M: FmuModel>() -> String {
    let mut hash: u128 = 0x6c62272e07bb014262b821756295c58d;
    let mut feed = |bytes: &[u8]| {
        for b in bytes {
            hash ^= *b as u128;
            hash = hash.wrapping_mul(0x0000000001000000000000000000013B);
        }
        hash ^= 0xff;
    };
    feed(GENERATOR.as_bytes());
    feed(M::info().model_identifier.as_bytes());
    if M::MODEL_EXCHANGE {
        feed(b"ModelExchange");
        for s in M::CONTINUOUS_STATES {
            feed(format!("{} {} {:?}", s.state, s.derivative, s.nominal).as_bytes());
        }
        for z in M::EVENT_INDICATORS {
            feed(z.as_bytes());
        }
    }
    let starts = M::Vars::default().start_texts();
    for (d, start) in M::Vars::declarations().iter().zip(&starts) {
        feed(d.name.as_bytes());
        feed(&d.value_reference.to_le_bytes());
        // "TunableParameter" for a tunable parameter, as when tunable was a causality of its own.
        let tunable = if d.variability == Variability::Tunable { "Tunable" } else { "" };
        feed(format!("{tunable}{:?}{:?}", d.causality, d.var_type).as_bytes());
        feed(d.unit.as_bytes());
        feed(d.display_unit.as_bytes());
        feed(start.as_bytes());
        for dep in d.depends_on {
            feed(dep.as_bytes());
        }
    }
    let h = format!("{hash:032x}");
    format!("{{{}-{}-{}-{}-{}}}", &h[0..8], &h[8..12], &h[12..16], &h[16..20], &h[20..32])
}

fn scalar_variable(d: &VariableDecl, start: &str) -> md::ScalarVariable {
    let start = d.has_exact_start().then(|| start.to_string());
    let kind = match d.var_type {
        VarType::Real => md::VariableKind::Real(md::RealType {
            unit: Some(d.unit.to_string()),
            display_unit: (!d.display_unit.is_empty()).then(|| d.display_unit.to_string()),
            start,
            // The declared range (FMI 2.0 section 2.2.7: inclusive bounds of a Real).
            min: d.range.min().map(|v| format!("{v:?}")),
            max: d.range.max().map(|v| format!("{v:?}")),
            ..Default::default()
        }),
        VarType::Integer => md::VariableKind::Integer(md::TypedStart { start }),
        VarType::Boolean => md::VariableKind::Boolean(md::TypedStart { start }),
        VarType::String => md::VariableKind::String(md::TypedStart { start }),
        VarType::Enumeration => unreachable!("no VarValue is an Enumeration"),
    };
    md::ScalarVariable {
        name: d.name.to_string(),
        value_reference: d.value_reference,
        description: Some(d.description.to_string()),
        causality: Some(d.causality),
        variability: Some(d.variability),
        initial: None,
        kind,
    }
}

/// Checks the declarations for what the macro cannot: units known, dependencies on inputs.
pub fn check_declarations<M: FmuModel>() -> Result<(), String> {
    let decls = M::Vars::declarations();
    for d in decls {
        if d.description.trim().is_empty() {
            return Err(format!("{}: no description", d.name));
        }
        if d.var_type == VarType::Real && units::base_unit(d.unit).is_none() {
            return Err(format!("{}: unit {:?} is not in units.rs", d.name, d.unit));
        }
        if !d.display_unit.is_empty() && units::to_display(0.0, d.unit, d.display_unit).is_none() {
            return Err(format!(
                "{}: display unit {:?} is not one of {:?} in units.rs",
                d.name, d.display_unit, d.unit
            ));
        }
        if d.var_type != VarType::Real && !d.unit.is_empty() {
            return Err(format!("{}: only Reals have units", d.name));
        }
        if !d.depends_on.is_empty() && d.causality != Causality::Output {
            return Err(format!("{}: only outputs declare dependencies", d.name));
        }
        for dep in d.depends_on {
            match decls.iter().find(|x| x.name == *dep) {
                Some(x) if x.causality == Causality::Input => {}
                _ => return Err(format!("{}: depends on {dep}, which is not an input", d.name)),
            }
        }
    }
    M::Vars::default().check_ranges().map_err(|e| format!("start values: {e}"))?;
    check_model_exchange::<M>()?;
    check_real_offsets::<M>()
}

/// The continuous states, their derivatives and the event indicators are declared Reals; the
/// derivatives and indicators are locals (the model computes them), each named once.
fn check_model_exchange<M: FmuModel>() -> Result<(), String> {
    let decls = M::Vars::declarations();
    let real = |name: &str, what: &str, local: bool| match decls.iter().find(|d| d.name == name) {
        Some(d) if d.var_type == VarType::Real && (!local || d.causality == Causality::Local) => Ok(()),
        _ => Err(format!("{what} {name} is not a declared Real{}", if local { " local" } else { "" })),
    };
    let mut names = Vec::new();
    for s in M::CONTINUOUS_STATES {
        real(s.state, "continuous state", false)?;
        real(s.derivative, "state derivative", true)?;
        if !(s.nominal > 0.0 && s.nominal.is_finite()) {
            return Err(format!("continuous state {}: nominal {} is not > 0", s.state, s.nominal));
        }
        names.extend([s.state, s.derivative]);
    }
    for z in M::EVENT_INDICATORS {
        real(z, "event indicator", true)?;
        names.push(z);
    }
    names.sort_unstable();
    match names.windows(2).find(|w| w[0] == w[1]) {
        Some(w) => Err(format!("{} is named twice among the states, derivatives and event indicators", w[0])),
        None if !M::MODEL_EXCHANGE && !names.is_empty() => Err("states declared without MODEL_EXCHANGE".into()),
        None => Ok(()),
    }
}

/// The FFI layer reads and writes Reals through `real_offsets`: each must be the field that
/// `get_real`/`set_real` name, and only Reals have one.
fn check_real_offsets<M: FmuModel>() -> Result<(), String> {
    let decls = M::Vars::declarations();
    let offsets = M::Vars::real_offsets();
    let step_inputs = M::Vars::step_input_offsets();
    if offsets.len() != decls.len() || step_inputs.len() != decls.len() {
        return Err(format!(
            "{} real offsets, {} step input offsets for {} variables",
            offsets.len(),
            step_inputs.len(),
            decls.len()
        ));
    }
    for ((d, &offset), &step) in decls.iter().zip(offsets).zip(step_inputs) {
        let step_settable = d.causality == Causality::Input || d.variability == Variability::Tunable;
        let expected = if d.var_type == VarType::Real && step_settable { offset } else { crate::variables::NOT_REAL };
        if step != expected {
            return Err(format!("{}: step input offset {step}, expected {expected}", d.name));
        }
    }
    let mut vars = M::Vars::default();
    for d in decls.iter().filter(|d| d.var_type == VarType::Real) {
        vars.set_real(d.value_reference, 1000.0 + d.value_reference as f64);
    }
    for (d, &offset) in decls.iter().zip(offsets) {
        let real = d.var_type == VarType::Real;
        if real != (offset != crate::variables::NOT_REAL) {
            return Err(format!("{}: real offset {offset} does not match its type {:?}", d.name, d.var_type));
        }
        let in_bounds = offset as usize + std::mem::size_of::<f64>() <= std::mem::size_of::<M::Vars>();
        // SAFETY: only an in-bounds offset the declaration calls a Real is read.
        if real
            && !(in_bounds
                && unsafe { crate::real_fields::read_real(&vars, offset) } == 1000.0 + d.value_reference as f64)
        {
            return Err(format!("{}: real offset {offset} is not its field", d.name));
        }
    }
    Ok(())
}

/// `<UnitDefinitions>`: the Real units the declarations use and `extra` (FMI 3.0 adds the unit
/// of `time`), sorted, each once, with their base and display units.
pub(crate) fn unit_definitions<M: FmuModel>(extra: &[&'static str]) -> md::UnitDefinitions {
    let decls = M::Vars::declarations();
    let mut names: Vec<&str> = decls.iter().filter(|d| d.var_type == VarType::Real).map(|d| d.unit).collect();
    names.extend_from_slice(extra);
    names.sort_unstable();
    names.dedup();
    let unit = |name: &&str| md::Unit {
        name: name.to_string(),
        base_unit: units::base_unit(name),
        display_units: units::display_units(name),
    };
    md::UnitDefinitions { units: names.iter().map(unit).collect() }
}

/// The value references an output depends on: its feedthrough inputs as declared, and for the
/// initial unknowns also every parameter (in Initialization Mode an output may depend on all of
/// them: exact, conservative), sorted.
fn output_dependencies<M: FmuModel>(d: &VariableDecl, initial: bool) -> Vec<u32> {
    let decls = M::Vars::declarations();
    let vr = |name: &str| decls.iter().find(|x| x.name == name).expect("declared").value_reference;
    let mut deps: Vec<u32> = d.depends_on.iter().map(|n| vr(n)).collect();
    if initial {
        deps.extend(decls.iter().filter(|p| p.causality == Causality::Parameter).map(|p| p.value_reference));
        deps.sort_unstable();
    }
    deps
}

/// ModelStructure's outputs, by value reference, each with the value references it depends on
/// (see `output_dependencies`), in declaration order.
pub(crate) fn output_unknowns<M: FmuModel>(initial: bool) -> Vec<(u32, Vec<u32>)> {
    let decls = M::Vars::declarations();
    let outputs = decls.iter().filter(|d| d.causality == Causality::Output);
    outputs.map(|d| (d.value_reference, output_dependencies::<M>(d, initial))).collect()
}

/// ModelStructure's initial unknowns by value reference, in that order, each once: the outputs
/// with their dependencies and (Model Exchange) the states and their derivatives, which are all
/// calculated (`None`: depending on all).
pub(crate) fn initial_unknowns<M: FmuModel>() -> Vec<(u32, Option<Vec<u32>>)> {
    let mut unknowns: Vec<(u32, Option<Vec<u32>>)> =
        output_unknowns::<M>(true).into_iter().map(|(vr, deps)| (vr, Some(deps))).collect();
    for (x, dx) in state_references::<M>() {
        for vr in [x, dx] {
            if !unknowns.iter().any(|&(known, _)| known == vr) {
                unknowns.push((vr, None));
            }
        }
    }
    unknowns.sort_by_key(|&(vr, _)| vr);
    unknowns
}

/// Who made the FMU and how: the same in both versions' descriptions.
pub(crate) fn authorship<M: FmuModel>() -> md::Authorship {
    md::Authorship {
        description: Some(M::info().description.into()),
        author: Some("microrobot developers".into()),
        version: Some(env!("CARGO_PKG_VERSION").into()),
        license: Some("MIT OR Apache-2.0".into()),
        generation_tool: Some(GENERATOR.into()),
        variable_naming_convention: Some("flat".into()),
    }
}

pub(crate) fn log_categories() -> md::LogCategories {
    md::LogCategories {
        categories: LOG_CATEGORIES
            .iter()
            .map(|(n, d)| md::Category { name: n.to_string(), description: Some(d.to_string()) })
            .collect(),
    }
}

pub(crate) fn default_experiment<M: FmuModel>() -> md::DefaultExperiment {
    let e = M::info().default_experiment;
    md::DefaultExperiment {
        start_time: Some(e.start_time),
        stop_time: Some(e.stop_time),
        tolerance: None,
        step_size: Some(e.step_size),
    }
}

/// The model description of `M`.
pub fn model_description<M: FmuModel>() -> md::ModelDescription {
    let info = M::info();
    let decls = M::Vars::declarations();
    let starts = M::Vars::default().start_texts();
    // FMI 2.0's ModelStructure names variables by index: 1 + position = 1 + value reference.
    let unknown = |vr: u32, dependencies: Option<Vec<u32>>| md::Unknown {
        index: vr + 1,
        dependencies: dependencies.map(|deps| md::write_list(deps.into_iter().map(|vr| vr + 1))),
    };
    let outputs: Vec<md::Unknown> =
        output_unknowns::<M>(false).into_iter().map(|(vr, deps)| unknown(vr, Some(deps))).collect();
    let states = state_references::<M>();
    let initial_unknowns: Vec<md::Unknown> =
        initial_unknowns::<M>().into_iter().map(|(vr, deps)| unknown(vr, deps)).collect();
    let derivatives: Vec<md::Unknown> = states.iter().map(|&(_, dx)| unknown(dx, None)).collect();
    let mut variables: Vec<md::ScalarVariable> =
        decls.iter().zip(&starts).map(|(d, s)| scalar_variable(d, s)).collect();
    for &(x, dx) in &states {
        if let md::VariableKind::Real(r) = &mut variables[dx as usize].kind {
            r.derivative = Some(x + 1);
        }
        if let md::VariableKind::Real(r) = &mut variables[x as usize].kind {
            r.reinit = Some(true);
        }
    }

    md::ModelDescription {
        fmi_version: "2.0".into(),
        model_name: info.model_identifier.into(),
        guid: guid::<M>(),
        authorship: authorship::<M>(),
        number_of_event_indicators: Some(M::EVENT_INDICATORS.len() as u32),
        model_exchange: M::MODEL_EXCHANGE.then(|| md::ModelExchange {
            model_identifier: info.model_identifier.into(),
            needs_execution_tool: Some(false),
            completed_integrator_step_not_needed: Some(true),
            can_be_instantiated_only_once_per_process: Some(false),
            can_not_use_memory_management_functions: Some(true),
            can_get_and_set_fmu_state: Some(true),
            can_serialize_fmu_state: Some(true),
            provides_directional_derivative: Some(true),
        }),
        co_simulation: Some(md::CoSimulation {
            model_identifier: info.model_identifier.into(),
            needs_execution_tool: Some(false),
            can_handle_variable_communication_step_size: Some(true),
            can_interpolate_inputs: Some(M::MAX_INPUT_DERIVATIVE_ORDER > 0),
            max_output_derivative_order: Some(M::MAX_OUTPUT_DERIVATIVE_ORDER),
            can_run_asynchronuously: Some(false),
            can_be_instantiated_only_once_per_process: Some(false),
            can_not_use_memory_management_functions: Some(true),
            can_get_and_set_fmu_state: Some(true),
            can_serialize_fmu_state: Some(true),
            provides_directional_derivative: Some(true),
        }),
        unit_definitions: Some(unit_definitions::<M>(&[])),
        log_categories: Some(log_categories()),
        default_experiment: Some(default_experiment::<M>()),
        model_variables: md::ModelVariables { variables },
        model_structure: md::ModelStructure {
            outputs: (!outputs.is_empty()).then_some(md::Unknowns { unknowns: outputs }),
            derivatives: (!derivatives.is_empty()).then_some(md::Unknowns { unknowns: derivatives }),
            initial_unknowns: (!initial_unknowns.is_empty()).then_some(md::Unknowns { unknowns: initial_unknowns }),
        },
    }
}

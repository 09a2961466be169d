//! `modelDescription.xml` for FMI 3.0, from the same declarations as the FMI 2.0 one
//! (`description`): the same variables, units, start values, ranges, dependencies, log
//! categories and default experiment, and an instantiationToken equal to the FMI 2.0 GUID (one
//! build, one token) and the display units. FMI 3.0 adds the independent variable `time`, at the value reference after
//! the declared variables, and names ModelStructure's unknowns by value reference.

use crate::description::{
    authorship, default_experiment, guid, initial_unknowns, log_categories, output_unknowns, unit_definitions,
};
use crate::ffi::model_exchange::{indicator_references, state_references};
use crate::{Causality, FmuModel, VarType, Variability, VariableDecl, Variables};
use fmi_model_description::fmi3 as md;

/// FMI 3.0's independent variable `time`: the value reference after the declared variables.
pub fn time_value_reference<M: FmuModel>() -> u32 {
    M::Vars::declarations().len() as u32
}

fn variable(d: &VariableDecl, start: &str) -> md::Variable {
    let start = d.has_exact_start().then(|| start.to_string());
    let mut attributes = md::Attributes {
        name: d.name.to_string(),
        value_reference: d.value_reference,
        description: Some(d.description.to_string()),
        causality: Some(d.causality.to_string()),
        variability: Some(d.variability),
        ..Default::default()
    };
    match d.var_type {
        VarType::Real => md::Variable::Float64(md::Attributes {
            unit: Some(d.unit.to_string()),
            display_unit: (!d.display_unit.is_empty()).then(|| d.display_unit.to_string()),
            min: d.range.min().map(|v| format!("{v:?}")),
            max: d.range.max().map(|v| format!("{v:?}")),
            start,
            ..attributes
        }),
        VarType::Integer => md::Variable::Int32(md::Attributes { start, ..attributes }),
        VarType::Boolean => md::Variable::Boolean(md::Attributes { start, ..attributes }),
        VarType::String => {
            // A String's start value is a `<Start value=".."/>` child in FMI 3.0.
            attributes.start_values = start.into_iter().map(|value| md::StartValue { value }).collect();
            md::Variable::String(attributes)
        }
        VarType::Enumeration => unreachable!("no VarValue is an Enumeration"),
    }
}

/// The independent variable.
fn time<M: FmuModel>() -> md::Variable {
    md::Variable::Float64(md::Attributes {
        name: "time".into(),
        value_reference: time_value_reference::<M>(),
        description: Some("Simulation time".into()),
        causality: Some(Causality::Independent.to_string()),
        variability: Some(Variability::Continuous),
        unit: Some("s".into()),
        ..Default::default()
    })
}

/// An interface element (`ModelExchange` or `CoSimulation`) with the flags of fmi3InterfaceType,
/// which both kinds declare alike here, and the kind's own.
macro_rules! interface_type {
    ($kind:ident, $model_identifier:expr, { $($own:tt)* }) => {
        md::$kind {
            model_identifier: $model_identifier.into(),
            needs_execution_tool: Some(false),
            can_be_instantiated_only_once_per_process: Some(false),
            can_get_and_set_fmu_state: Some(true),
            can_serialize_fmu_state: Some(true),
            provides_directional_derivatives: Some(true),
            provides_adjoint_derivatives: Some(false),
            provides_per_element_dependencies: Some(false),
            $($own)*
        }
    };
}

/// The FMI 3.0 model description of `M`.
pub fn model_description_3<M: FmuModel>() -> md::ModelDescription {
    let info = M::info();
    let decls = M::Vars::declarations();
    let starts = M::Vars::default().start_texts();
    let mut variables = vec![time::<M>()];
    variables.extend(decls.iter().zip(&starts).map(|(d, s)| variable(d, s)));
    // Model Exchange: each derivative names its state; the states may be reinitialised at events.
    let states = state_references::<M>();
    for &(x, dx) in &states {
        // variables[0] is time: declaration i is variables[i + 1].
        if let md::Variable::Float64(a) = &mut variables[dx as usize + 1] {
            a.derivative = Some(x);
        }
        if let md::Variable::Float64(a) = &mut variables[x as usize + 1] {
            a.reinit = Some(true);
        }
    }
    // ModelStructure names its unknowns by value reference; None: depends on all.
    let unknown = |vr, dependencies: Option<Vec<u32>>| md::Unknown {
        value_reference: vr,
        dependencies: dependencies.map(fmi_model_description::write_list),
    };
    let all = |vr| unknown(vr, None);
    md::ModelDescription {
        fmi_version: "3.0".into(),
        model_name: info.model_identifier.into(),
        instantiation_token: guid::<M>(),
        authorship: authorship::<M>(),
        model_exchange: M::MODEL_EXCHANGE.then(|| {
            interface_type!(ModelExchange, info.model_identifier, {
                needs_completed_integrator_step: Some(false),
                provides_evaluate_discrete_states: Some(false),
            })
        }),
        co_simulation: Some(interface_type!(CoSimulation, info.model_identifier, {
            can_handle_variable_communication_step_size: Some(true),
            max_output_derivative_order: Some(M::MAX_OUTPUT_DERIVATIVE_ORDER),
            provides_intermediate_update: Some(false),
            might_return_early_from_do_step: Some(false),
            has_event_mode: Some(false),
        })),
        unit_definitions: Some(unit_definitions::<M>(&["s"])),
        log_categories: Some(log_categories()),
        default_experiment: Some(default_experiment::<M>()),
        model_variables: md::ModelVariables { variables },
        model_structure: md::ModelStructure {
            outputs: output_unknowns::<M>(false).into_iter().map(|(vr, deps)| unknown(vr, Some(deps))).collect(),
            continuous_state_derivatives: states.iter().map(|&(_, dx)| all(dx)).collect(),
            initial_unknowns: initial_unknowns::<M>().into_iter().map(|(vr, deps)| unknown(vr, deps)).collect(),
            event_indicators: indicator_references::<M>().into_iter().map(all).collect(),
            ..Default::default()
        },
    }
}

//! The FMI 3.0 `modelDescription.xml` (fmi3ModelDescription.xsd), the parts co-simulation FMUs
//! use: one model that the export layer writes and the master reads. Units, log categories, the
//! default experiment and the enums are the shared ones of the crate root (the two schemas spell
//! them the same).
//!
//! The master works with the version-neutral description ([`crate::ModelDescription`]);
//! [`ModelDescription::to_neutral`] converts: `Float64` becomes `Real`, `Int32` `Integer`,
//! `Boolean` and `String` stay, the `instantiationToken` goes where 2.0 keeps the `guid`, and
//! ModelStructure's references by value reference become 1-based variable indices as in 2.0.
//! What the master cannot represent (other numeric types, arrays, clocks, structural
//! parameters) is refused with a message naming the variable.

use crate::{fmi2, Causality};
use serde::{Deserialize, Serialize};
use std::collections::HashMap;

xml_struct! {
    /// `<fmiModelDescription fmiVersion="3.0">`.
    #[serde(rename = "fmiModelDescription")]
    pub struct ModelDescription {
        required "@fmiVersion" fmi_version: String,
        required "@modelName" model_name: String,
        required "@instantiationToken" instantiation_token: String,
        flattened authorship: crate::Authorship,
        include model_elements,
        defaulted "ModelVariables" model_variables: ModelVariables,
        defaulted "ModelStructure" model_structure: ModelStructure,
    }
}

xml_struct! {
    /// `<ModelExchange>`: the capability flags (absent means `false`).
    pub struct ModelExchange {
        include interface_identity,
        include fmi3_capabilities,
        optional "@needsCompletedIntegratorStep" needs_completed_integrator_step: bool,
        optional "@providesEvaluateDiscreteStates" provides_evaluate_discrete_states: bool,
    }
}

xml_struct! {
    /// `<CoSimulation>`: the capability flags (absent means `false`, or 0 for the order).
    pub struct CoSimulation {
        include interface_identity,
        include fmi3_capabilities,
        optional "@canHandleVariableCommunicationStepSize" can_handle_variable_communication_step_size: bool,
        optional "@maxOutputDerivativeOrder" max_output_derivative_order: u32,
        optional "@providesIntermediateUpdate" provides_intermediate_update: bool,
        optional "@mightReturnEarlyFromDoStep" might_return_early_from_do_step: bool,
        optional "@hasEventMode" has_event_mode: bool,
    }
}

xml_struct! {
    pub struct ModelVariables {
        /// The variables in document order (3.0 has one element per type, interleaved).
        defaulted "$value" variables: Vec<Variable>,
    }
}

/// One element of `<ModelVariables>`, named by its type. Our FMUs write `Float64`, `Int32`,
/// `Boolean` and `String`; the others are read so that the master can refuse them by name.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum Variable {
    Float32(Attributes),
    Float64(Attributes),
    Int8(Attributes),
    UInt8(Attributes),
    Int16(Attributes),
    UInt16(Attributes),
    Int32(Attributes),
    UInt32(Attributes),
    Int64(Attributes),
    UInt64(Attributes),
    Boolean(Attributes),
    String(Attributes),
    Binary(Attributes),
    Enumeration(Attributes),
    Clock(Attributes),
}

xml_struct! {
    /// The attributes and children of a variable that we write or the master reads (others are
    /// ignored when reading). `unit`, `displayUnit`, `min` and `max` belong to the numeric types;
    /// the start value is the `start` attribute's text, or `<Start>` children for String and Binary.
    /// The causality is kept as written: a reader checks it with [`Variable::causality`], so that
    /// a 3.0 causality the shared enum lacks (`structuralParameter`) is refused with the variable named.
    pub struct Attributes {
        include variable_header(String),
        include real_unit,
        include real_range,
        optional "@start" start: String,
        include state_derivative,
        /// `<Dimension>` children: present only on arrays.
        list "Dimension" dimensions: Dimension,
        /// `<Start value="..."/>` children (String and Binary start values).
        list "Start" start_values: StartValue,
    }
}

xml_struct! {
    /// `<Dimension>` of an array variable: a fixed size or a structural parameter's reference.
    pub struct Dimension {
        optional "@start" start: u64,
        optional "@valueReference" value_reference: u32,
    }
}

xml_struct! {
    pub struct StartValue {
        defaulted "@value" value: String,
    }
}

xml_struct! {
    /// `<ModelStructure>`: unknowns named by value reference (FMI 2.0 used indices).
    pub struct ModelStructure {
        list "Output" outputs: Unknown,
        list "ContinuousStateDerivative" continuous_state_derivatives: Unknown,
        list "ClockedState" clocked_states: Unknown,
        list "InitialUnknown" initial_unknowns: Unknown,
        list "EventIndicator" event_indicators: Unknown,
    }
}

xml_struct! {
    /// `<Output>`, `<InitialUnknown>`, ...: `dependencies` is a space-separated list of value
    /// references; `Some("")` means "depends on nothing", `None` means "depends on all".
    pub struct Unknown {
        required "@valueReference" value_reference: u32,
        optional "@dependencies" dependencies: String,
    }
}

impl Unknown {
    /// The dependencies as value references; `None` where the attribute is absent (all).
    pub fn dependency_references(&self) -> Option<Result<Vec<u32>, String>> {
        self.dependencies.as_deref().map(crate::parse_list)
    }
}

/// The 3.0 types the master handles and the neutral type each stands for.
pub const SUPPORTED_TYPES: &str = "Float64 (as Real), Int32 (as Integer), Boolean, String";

impl Variable {
    /// The type's element name and the attributes.
    pub fn parts(&self) -> (&'static str, &Attributes) {
        use Variable::*;
        match self {
            Float32(a) => ("Float32", a),
            Float64(a) => ("Float64", a),
            Int8(a) => ("Int8", a),
            UInt8(a) => ("UInt8", a),
            Int16(a) => ("Int16", a),
            UInt16(a) => ("UInt16", a),
            Int32(a) => ("Int32", a),
            UInt32(a) => ("UInt32", a),
            Int64(a) => ("Int64", a),
            UInt64(a) => ("UInt64", a),
            Boolean(a) => ("Boolean", a),
            String(a) => ("String", a),
            Binary(a) => ("Binary", a),
            Enumeration(a) => ("Enumeration", a),
            Clock(a) => ("Clock", a),
        }
    }

    pub fn attributes(&self) -> &Attributes {
        self.parts().1
    }

    /// The element name: `Float64`, `Int32`, `Boolean`, ...
    pub fn type_name(&self) -> &'static str {
        self.parts().0
    }

    pub fn name(&self) -> &str {
        &self.attributes().name
    }

    pub fn value_reference(&self) -> u32 {
        self.attributes().value_reference
    }

    /// The causality, with the standard's default `local` where the attribute is absent; an
    /// error for one the shared enum does not have.
    pub fn causality(&self) -> Result<Causality, String> {
        match self.attributes().causality.as_deref() {
            None => Ok(Causality::default()),
            Some("structuralParameter") => Err("structural parameters are not supported by this master".into()),
            Some(text) => text.parse(),
        }
    }

    /// The start value as text, whatever the type.
    pub fn start(&self) -> Option<&str> {
        let a = self.attributes();
        a.start_values.first().map(|s| s.value.as_str()).or(a.start.as_deref())
    }
}

impl ModelDescription {
    /// Parses an FMI 3.0 `modelDescription.xml` document.
    pub fn from_xml(xml: &str) -> Result<Self, String> {
        let md: ModelDescription = quick_xml::de::from_str(xml).map_err(|e| format!("modelDescription.xml: {e}"))?;
        if !crate::is_fmi3(&md.fmi_version) {
            return Err(format!("modelDescription.xml: fmiVersion {:?} is not 3.0", md.fmi_version));
        }
        Ok(md)
    }

    /// Writes the document with an XML declaration, indented.
    pub fn to_xml(&self) -> Result<String, String> {
        crate::write_xml(self)
    }

    /// The variable with this name.
    pub fn variable(&self, name: &str) -> Option<&Variable> {
        self.model_variables.variables.iter().find(|v| v.name() == name)
    }

    /// The co-simulation model identifier (the shared library's name).
    pub fn model_identifier(&self) -> Option<&str> {
        self.co_simulation.as_ref().map(|c| c.model_identifier.as_str())
    }

    /// The version-neutral description (see the module's notes); an error names the variable
    /// or value reference the master cannot use.
    pub fn to_neutral(&self) -> Result<fmi2::ModelDescription, String> {
        let variables: Vec<fmi2::ScalarVariable> =
            self.model_variables.variables.iter().map(neutral_variable).collect::<Result<_, _>>()?;
        let index_of: HashMap<u32, u32> =
            variables.iter().enumerate().map(|(i, v)| (v.value_reference, i as u32 + 1)).collect();
        let structure = &self.model_structure;
        let model_structure = fmi2::ModelStructure {
            outputs: neutral_unknowns(&structure.outputs, "Output", &index_of)?,
            initial_unknowns: neutral_unknowns(&structure.initial_unknowns, "InitialUnknown", &index_of)?,
            // The master co-simulates: Model Exchange's structure is not carried over.
            derivatives: None,
        };
        let co_simulation = self.co_simulation.as_ref().map(|c| fmi2::CoSimulation {
            model_identifier: c.model_identifier.clone(),
            needs_execution_tool: c.needs_execution_tool,
            can_handle_variable_communication_step_size: c.can_handle_variable_communication_step_size,
            max_output_derivative_order: c.max_output_derivative_order,
            can_be_instantiated_only_once_per_process: c.can_be_instantiated_only_once_per_process,
            can_get_and_set_fmu_state: c.can_get_and_set_fmu_state,
            can_serialize_fmu_state: c.can_serialize_fmu_state,
            provides_directional_derivative: c.provides_directional_derivatives,
            ..Default::default()
        });
        Ok(fmi2::ModelDescription {
            model_exchange: None,
            fmi_version: self.fmi_version.clone(),
            model_name: self.model_name.clone(),
            guid: self.instantiation_token.clone(),
            authorship: self.authorship.clone(),
            number_of_event_indicators: None,
            co_simulation,
            unit_definitions: self.unit_definitions.clone(),
            log_categories: self.log_categories.clone(),
            default_experiment: self.default_experiment.clone(),
            model_variables: fmi2::ModelVariables { variables },
            model_structure,
        })
    }
}

/// ModelStructure's `what` list with value references turned into 1-based indices.
fn neutral_unknowns(
    list: &[Unknown],
    what: &str,
    index_of: &HashMap<u32, u32>,
) -> Result<Option<fmi2::Unknowns>, String> {
    if list.is_empty() {
        return Ok(None);
    }
    let index = |vr: u32| {
        index_of.get(&vr).copied().ok_or_else(|| {
            format!("modelDescription.xml: ModelStructure {what} names valueReference {vr}, which no variable has")
        })
    };
    let unknown = |u: &Unknown| -> Result<fmi2::Unknown, String> {
        let dependencies = match u.dependency_references() {
            None => None,
            Some(refs) => {
                let refs = refs.map_err(|e| format!("modelDescription.xml: {what} {e}"))?;
                let indices = refs.into_iter().map(index).collect::<Result<Vec<_>, _>>()?;
                Some(crate::write_list(indices))
            }
        };
        Ok(fmi2::Unknown { index: index(u.value_reference)?, dependencies })
    };
    let unknowns = list.iter().map(unknown).collect::<Result<_, _>>()?;
    Ok(Some(fmi2::Unknowns { unknowns }))
}

fn neutral_variable(v: &Variable) -> Result<fmi2::ScalarVariable, String> {
    let (type_name, a) = v.parts();
    let refuse = |why: String| format!("modelDescription.xml: variable {:?}: {why}", a.name);
    if !a.dimensions.is_empty() {
        return Err(refuse("array variables (with <Dimension>) are not supported by this master".into()));
    }
    let causality = match a.causality {
        None => None,
        Some(_) => Some(v.causality().map_err(refuse)?),
    };
    let start = || fmi2::TypedStart { start: v.start().map(String::from) };
    let kind = match v {
        Variable::Float64(_) => fmi2::VariableKind::Real(fmi2::RealType {
            unit: a.unit.clone(),
            display_unit: a.display_unit.clone(),
            start: a.start.clone(),
            min: a.min.clone(),
            max: a.max.clone(),
            ..Default::default()
        }),
        Variable::Int32(_) => fmi2::VariableKind::Integer(start()),
        Variable::Boolean(_) => fmi2::VariableKind::Boolean(start()),
        Variable::String(_) => fmi2::VariableKind::String(start()),
        _ => {
            return Err(refuse(format!(
                "type {type_name} is not supported by this master (it handles {SUPPORTED_TYPES})"
            )))
        }
    };
    Ok(fmi2::ScalarVariable {
        name: a.name.clone(),
        value_reference: a.value_reference,
        description: a.description.clone(),
        causality,
        variability: a.variability,
        initial: a.initial,
        kind,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{
        fmi_version, BaseType, BaseUnit, DisplayUnit, Initial, ModelDescription as Neutral, Unit, UnitDefinitions,
        VariableKind,
    };

    fn scalar(name: &str, vr: u32, causality: Causality) -> Attributes {
        Attributes {
            name: name.into(),
            value_reference: vr,
            causality: Some(causality.to_string()),
            ..Default::default()
        }
    }

    #[test]
    fn round_trips_through_xml_with_every_variable_type() {
        let md = ModelDescription {
            fmi_version: "3.0".into(),
            model_name: "Sample".into(),
            instantiation_token: "{0}".into(),
            co_simulation: Some(CoSimulation { model_identifier: "Sample".into(), ..Default::default() }),
            unit_definitions: Some(UnitDefinitions {
                units: vec![Unit {
                    name: "rad".into(),
                    base_unit: Some(BaseUnit { rad: 1, ..Default::default() }),
                    display_units: vec![DisplayUnit {
                        name: "deg".into(),
                        factor: Some(57.29577951308232),
                        offset: None,
                    }],
                }],
            }),
            model_variables: ModelVariables {
                variables: vec![
                    Variable::Float64(scalar("time", 4, Causality::Independent)),
                    Variable::Float64(Attributes {
                        unit: Some("rad".into()),
                        display_unit: Some("deg".into()),
                        start: Some("0.5".into()),
                        ..scalar("x", 0, Causality::Input)
                    }),
                    Variable::Int32(Attributes { start: Some("3".into()), ..scalar("n", 1, Causality::Parameter) }),
                    Variable::Boolean(scalar("on", 2, Causality::Output)),
                    Variable::String(Attributes {
                        start_values: vec![StartValue { value: "a.csv".into() }],
                        ..scalar("file", 3, Causality::Parameter)
                    }),
                ],
            },
            model_structure: ModelStructure {
                outputs: vec![Unknown { value_reference: 2, dependencies: Some("0".into()) }],
                initial_unknowns: vec![Unknown { value_reference: 2, dependencies: Some("0 1".into()) }],
                ..Default::default()
            },
            ..Default::default()
        };
        let xml = md.to_xml().unwrap();
        for part in [
            "<Float64 name=\"x\" valueReference=\"0\" causality=\"input\" unit=\"rad\" displayUnit=\"deg\" start=\"0.5\"/>",
            "<Start value=\"a.csv\"/>",
            "<Output valueReference=\"2\" dependencies=\"0\"/>",
            "<DisplayUnit name=\"deg\" factor=\"57.29577951308232\"/>",
            "instantiationToken=\"{0}\"",
        ] {
            assert!(xml.contains(part), "{part} not in {xml}");
        }
        let back = ModelDescription::from_xml(&xml).unwrap();
        assert_eq!(back, md);
        assert_eq!(back.variable("file").unwrap().start(), Some("a.csv"));
        assert_eq!(back.variable("on").unwrap().type_name(), "Boolean");
    }

    const SAMPLE: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="Sample" instantiationToken="{token}" generationTool="test">
  <CoSimulation modelIdentifier="Sample" canHandleVariableCommunicationStepSize="true" canGetAndSetFMUState="true" canSerializeFMUState="true"/>
  <UnitDefinitions>
    <Unit name="m/s"><BaseUnit m="1" s="-1"/><DisplayUnit name="mm/s" factor="1000"/></Unit>
  </UnitDefinitions>
  <LogCategories><Category name="logStatusError"/></LogCategories>
  <DefaultExperiment startTime="0" stopTime="1" stepSize="1e-5"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="v" valueReference="7" causality="input" unit="m/s" displayUnit="mm/s" start="0.5" min="-1" max="1"/>
    <Int32 name="law" valueReference="3" causality="parameter" variability="fixed" start="1"/>
    <Boolean name="on" valueReference="4" causality="output" variability="discrete"/>
    <String name="table" valueReference="5" causality="parameter" variability="fixed"><Start value="map.csv"/></String>
    <Float64 name="y" valueReference="6" causality="output" initial="calculated"/>
  </ModelVariables>
  <ModelStructure>
    <Output valueReference="4" dependencies=""/>
    <Output valueReference="6" dependencies="7 3"/>
    <InitialUnknown valueReference="6"/>
  </ModelStructure>
</fmiModelDescription>"#;

    #[test]
    fn a_3_0_description_becomes_the_neutral_one_with_indices_for_value_references() {
        assert_eq!(fmi_version(SAMPLE).unwrap(), "3.0");
        let md = Neutral::from_any_xml(SAMPLE).unwrap();
        assert_eq!((md.fmi_version.as_str(), md.guid.as_str()), ("3.0", "{token}"));
        assert_eq!(md.model_identifier(), Some("Sample"));
        let cs = md.co_simulation.as_ref().unwrap();
        assert_eq!((cs.can_get_and_set_fmu_state, cs.can_serialize_fmu_state), (Some(true), Some(true)));
        assert_eq!(md.default_experiment.as_ref().unwrap().step_size, Some(1e-5));
        let units = &md.unit_definitions.as_ref().unwrap().units;
        assert_eq!(units[0].base_unit.as_ref().map(|b| (b.m, b.s)), Some((1, -1)));
        assert_eq!((units[0].display_units[0].name.as_str(), units[0].display_units[0].factor), ("mm/s", Some(1000.0)));
        let VariableKind::Real(v) = &md.variable("v").unwrap().kind else { panic!("v is not Real") };
        assert_eq!(v.display_unit.as_deref(), Some("mm/s"));
        let types: Vec<_> = md.model_variables.variables.iter().map(|v| (v.name.as_str(), v.base_type())).collect();
        assert_eq!(
            types,
            [
                ("time", BaseType::Real),
                ("v", BaseType::Real),
                ("law", BaseType::Integer),
                ("on", BaseType::Boolean),
                ("table", BaseType::String),
                ("y", BaseType::Real)
            ]
        );
        let v = md.variable("v").unwrap();
        assert_eq!((v.value_reference, v.causality(), v.start()), (7, Causality::Input, Some("0.5")));
        assert_eq!(md.variable("table").unwrap().start(), Some("map.csv"));
        assert_eq!(md.variable("y").unwrap().initial, Some(Initial::Calculated));
        let outputs = &md.model_structure.outputs.as_ref().unwrap().unknowns;
        // Output vr 4 is variable 4, vr 6 variable 6; its dependencies vr 7, 3 are variables 2, 3.
        assert_eq!((outputs[0].index, outputs[0].dependency_indices()), (4, Some(Ok(vec![]))));
        assert_eq!((outputs[1].index, outputs[1].dependency_indices()), (6, Some(Ok(vec![2, 3]))));
        assert_eq!(md.model_structure.initial_unknowns.as_ref().unwrap().unknowns[0].dependencies, None);
    }

    #[test]
    fn a_2_0_description_is_read_as_before() {
        let xml2 = r#"<fmiModelDescription fmiVersion="2.0" modelName="M" guid="{g}">
  <CoSimulation modelIdentifier="M"/>
  <ModelVariables><ScalarVariable name="x" valueReference="0" causality="output"><Real/></ScalarVariable></ModelVariables>
  <ModelStructure><Outputs><Unknown index="1"/></Outputs></ModelStructure>
</fmiModelDescription>"#;
        let md = Neutral::from_any_xml(xml2).unwrap();
        assert_eq!((md.fmi_version.as_str(), md.guid.as_str()), ("2.0", "{g}"));
        assert_eq!(md, Neutral::from_xml(xml2).unwrap());
    }

    #[test]
    fn what_the_master_cannot_use_is_refused_with_the_variable_named() {
        let cases = [
            (r#"<Float32 name="f" valueReference="9"/>"#, "\"f\": type Float32 is not supported"),
            (r#"<Float64 name="a" valueReference="9"><Dimension start="3"/></Float64>"#, "\"a\": array variables"),
            (r#"<Int32 name="n" valueReference="9" causality="structuralParameter"/>"#, "\"n\": structural"),
            (r#"<Int32 name="n" valueReference="9" causality="inout"/>"#, "\"n\""),
        ];
        for (element, expected) in cases {
            let xml = SAMPLE.replace("<ModelVariables>", &format!("<ModelVariables>{element}"));
            let err = Neutral::from_any_xml(&xml).unwrap_err();
            assert!(err.contains(expected), "{element}: {err}");
        }
        let dangling = SAMPLE.replace("dependencies=\"7 3\"", "dependencies=\"7 42\"");
        let err = Neutral::from_any_xml(&dangling).unwrap_err();
        assert!(err.contains("valueReference 42"), "{err}");
        let no_token = SAMPLE.replace("instantiationToken=\"{token}\"", "");
        assert!(Neutral::from_any_xml(&no_token).unwrap_err().contains("instantiationToken"));
        assert!(Neutral::from_any_xml("<fmiModelDescription/>").unwrap_err().contains("fmiVersion"));
        let v1 = Neutral::from_any_xml(&SAMPLE.replace("fmiVersion=\"3.0\"", "fmiVersion=\"1.0\"")).unwrap_err();
        assert!(v1.contains("fmiVersion \"1.0\"; only FMI 2.0 and 3.0"), "{v1}");
    }
}

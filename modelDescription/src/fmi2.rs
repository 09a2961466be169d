//! The FMI 2.0 `modelDescription.xml` (fmi2ModelDescription.xsd), the parts co-simulation FMUs
//! use. Being the richer of the two in attributes the master reads, it is also the
//! version-neutral description the master works with: [`crate::fmi3`] converts into it.

use crate::{write_xml, BaseType, Causality, Variability};
use serde::{Deserialize, Serialize};

xml_struct! {
    /// `<fmiModelDescription>`.
    #[serde(rename = "fmiModelDescription")]
    pub struct ModelDescription {
        required "@fmiVersion" fmi_version: String,
        required "@modelName" model_name: String,
        required "@guid" guid: String,
        flattened authorship: crate::Authorship,
        optional "@numberOfEventIndicators" number_of_event_indicators: u32,
        include model_elements,
        required "ModelVariables" model_variables: ModelVariables,
        required "ModelStructure" model_structure: ModelStructure,
    }
}

xml_struct! {
    /// `<ModelExchange>`: the capability flags. Absent flags mean `false` in the standard.
    pub struct ModelExchange {
        include interface_identity,
        optional "@completedIntegratorStepNotNeeded" completed_integrator_step_not_needed: bool,
        include fmi2_capabilities,
    }
}

xml_struct! {
    /// `<CoSimulation>`: the capability flags. Absent flags mean `false` in the standard.
    pub struct CoSimulation {
        include interface_identity,
        optional "@canHandleVariableCommunicationStepSize" can_handle_variable_communication_step_size: bool,
        optional "@canInterpolateInputs" can_interpolate_inputs: bool,
        optional "@maxOutputDerivativeOrder" max_output_derivative_order: u32,
        optional "@canRunAsynchronuously" can_run_asynchronuously: bool,
        include fmi2_capabilities,
    }
}

xml_struct! {
    pub struct ModelVariables {
        defaulted "ScalarVariable" variables: Vec<ScalarVariable>,
    }
}

xml_struct! {
    pub struct ScalarVariable {
        include variable_header(Causality),
        required "$value" kind: VariableKind,
    }
}

impl ScalarVariable {
    /// The causality, with the standard's default `local` where the attribute is absent.
    pub fn causality(&self) -> Causality {
        self.causality.unwrap_or_default()
    }
    /// The variability, with the standard's default `continuous` where the attribute is absent.
    pub fn variability(&self) -> Variability {
        self.variability.unwrap_or_default()
    }
    /// The base type: which element the `<ScalarVariable>` holds.
    pub fn base_type(&self) -> BaseType {
        self.kind.base_type()
    }
    /// The start value as text, whatever the type.
    pub fn start(&self) -> Option<&str> {
        match &self.kind {
            VariableKind::Real(t) => t.start.as_deref(),
            VariableKind::Integer(t) => t.start.as_deref(),
            VariableKind::Boolean(t) => t.start.as_deref(),
            VariableKind::String(t) => t.start.as_deref(),
            VariableKind::Enumeration(t) => t.start.as_deref(),
        }
    }
    /// The type's element name: `Real`, `Integer`, `Boolean`, `String` or `Enumeration`.
    pub fn type_name(&self) -> &'static str {
        self.base_type().as_str()
    }
}

/// The type element inside `<ScalarVariable>`. Start values are kept as the text of the XML
/// attribute: the writer formats them exactly (shortest round-trip form), readers parse them.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub enum VariableKind {
    Real(RealType),
    Integer(TypedStart),
    Boolean(TypedStart),
    String(TypedStart),
    Enumeration(TypedStart),
}

impl VariableKind {
    pub fn base_type(&self) -> BaseType {
        match self {
            VariableKind::Real(_) => BaseType::Real,
            VariableKind::Integer(_) => BaseType::Integer,
            VariableKind::Boolean(_) => BaseType::Boolean,
            VariableKind::String(_) => BaseType::String,
            VariableKind::Enumeration(_) => BaseType::Enumeration,
        }
    }
}

impl Default for VariableKind {
    fn default() -> Self {
        VariableKind::Real(RealType::default())
    }
}

xml_struct! {
    pub struct RealType {
        include real_unit,
        optional "@start" start: String,
        include real_range,
        include state_derivative,
    }
}

xml_struct! {
    pub struct TypedStart {
        optional "@start" start: String,
    }
}

xml_struct! {
    pub struct ModelStructure {
        optional "Outputs" outputs: Unknowns,
        /// Model Exchange: the state derivatives.
        optional "Derivatives" derivatives: Unknowns,
        optional "InitialUnknowns" initial_unknowns: Unknowns,
    }
}

xml_struct! {
    pub struct Unknowns {
        defaulted "Unknown" unknowns: Vec<Unknown>,
    }
}

xml_struct! {
    /// `<Unknown>`: `index` is 1-based into ModelVariables. `dependencies` is a space-separated list
    /// of 1-based indices; `Some("")` means "depends on nothing", `None` means "depends on all".
    pub struct Unknown {
        required "@index" index: u32,
        optional "@dependencies" dependencies: String,
    }
}

impl Unknown {
    /// The dependencies as 1-based indices; `None` where the attribute is absent (all).
    pub fn dependency_indices(&self) -> Option<Result<Vec<u32>, String>> {
        self.dependencies.as_deref().map(crate::parse_list)
    }
}

impl ModelDescription {
    /// Parses a `modelDescription.xml` document.
    pub fn from_xml(xml: &str) -> Result<Self, String> {
        quick_xml::de::from_str(xml).map_err(|e| format!("modelDescription.xml: {e}"))
    }

    /// Writes the document with an XML declaration, indented.
    pub fn to_xml(&self) -> Result<String, String> {
        write_xml(self)
    }

    /// The variable with this name.
    pub fn variable(&self, name: &str) -> Option<&ScalarVariable> {
        self.model_variables.variables.iter().find(|v| v.name == name)
    }

    /// The co-simulation model identifier (the shared library's name).
    pub fn model_identifier(&self) -> Option<&str> {
        self.co_simulation.as_ref().map(|c| c.model_identifier.as_str())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{BaseUnit, DisplayUnit, Initial, Unit, UnitDefinitions};

    fn sample() -> ModelDescription {
        ModelDescription {
            fmi_version: "2.0".into(),
            model_name: "Sample".into(),
            guid: "{0}".into(),
            co_simulation: Some(CoSimulation { model_identifier: "Sample".into(), ..Default::default() }),
            unit_definitions: Some(UnitDefinitions {
                units: vec![Unit {
                    name: "m/s".into(),
                    base_unit: Some(BaseUnit { m: 1, s: -1, ..Default::default() }),
                    display_units: vec![DisplayUnit { name: "mm/s".into(), factor: Some(1e3), offset: None }],
                }],
            }),
            model_variables: ModelVariables {
                variables: vec![
                    ScalarVariable {
                        name: "v".into(),
                        value_reference: 0,
                        causality: Some(Causality::Input),
                        kind: VariableKind::Real(RealType {
                            unit: Some("m/s".into()),
                            display_unit: Some("mm/s".into()),
                            start: Some("0.5".into()),
                            ..Default::default()
                        }),
                        ..Default::default()
                    },
                    ScalarVariable {
                        name: "on".into(),
                        value_reference: 1,
                        causality: Some(Causality::Output),
                        variability: Some(Variability::Discrete),
                        kind: VariableKind::Boolean(TypedStart::default()),
                        ..Default::default()
                    },
                ],
            },
            model_structure: ModelStructure {
                outputs: Some(Unknowns { unknowns: vec![Unknown { index: 2, dependencies: Some(String::new()) }] }),
                initial_unknowns: None,
                derivatives: None,
            },
            ..Default::default()
        }
    }

    #[test]
    fn round_trips_through_xml() {
        let md = sample();
        let xml = md.to_xml().unwrap();
        assert!(xml.contains("<Real unit=\"m/s\" displayUnit=\"mm/s\" start=\"0.5\"/>"), "{xml}");
        assert!(xml.contains("<DisplayUnit name=\"mm/s\" factor=\"1000\"/>"), "{xml}");
        assert!(xml.contains("<BaseUnit m=\"1\" s=\"-1\"/>"), "{xml}");
        assert!(xml.contains("dependencies=\"\""), "{xml}");
        let back = ModelDescription::from_xml(&xml).unwrap();
        assert_eq!(back, md);
        assert_eq!(back.variable("on").unwrap().type_name(), "Boolean");
        assert_eq!(back.model_structure.outputs.unwrap().unknowns[0].dependency_indices(), Some(Ok(vec![])));
    }

    #[test]
    fn every_enum_value_is_read_and_written_as_the_standard_spells_it() {
        use Causality as C;
        use Variability as V;
        let causalities = [C::Parameter, C::CalculatedParameter, C::Input, C::Output, C::Local, C::Independent];
        let variabilities = [V::Constant, V::Fixed, V::Tunable, V::Discrete, V::Continuous];
        let initials = [Initial::Exact, Initial::Approx, Initial::Calculated];
        let mut md = sample();
        let template = md.model_variables.variables[0].clone();
        md.model_variables.variables = (0..causalities.len().max(variabilities.len()))
            .map(|i| ScalarVariable {
                name: format!("v{i}"),
                value_reference: i as u32,
                causality: Some(causalities[i % causalities.len()]),
                variability: Some(variabilities[i % variabilities.len()]),
                initial: Some(initials[i % initials.len()]),
                ..template.clone()
            })
            .collect();
        let xml = md.to_xml().unwrap();
        for text in ["parameter", "calculatedParameter", "input", "output", "local", "independent"] {
            assert!(xml.contains(&format!("causality=\"{text}\"")), "{text}: {xml}");
        }
        for text in ["constant", "fixed", "tunable", "discrete", "continuous"] {
            assert!(xml.contains(&format!("variability=\"{text}\"")), "{text}: {xml}");
        }
        for text in ["exact", "approx", "calculated"] {
            assert!(xml.contains(&format!("initial=\"{text}\"")), "{text}: {xml}");
        }
        let back = ModelDescription::from_xml(&xml).unwrap();
        assert_eq!(back, md);
        for (v, c) in back.model_variables.variables.iter().zip(causalities.iter().cycle()) {
            assert_eq!(v.causality(), *c);
            assert_eq!(format!("causality=\"{}\"", c.as_str()), format!("causality=\"{c}\""));
        }
    }

    #[test]
    fn absent_attributes_take_the_standards_defaults_and_unknown_values_are_errors() {
        let xml = sample().to_xml().unwrap();
        let back = ModelDescription::from_xml(&xml).unwrap();
        let on = back.variable("on").unwrap();
        assert_eq!(
            (on.causality(), on.variability(), on.base_type()),
            (Causality::Output, Variability::Discrete, BaseType::Boolean)
        );
        let v = back.variable("v").unwrap();
        assert_eq!((v.variability(), v.initial, v.base_type()), (Variability::Continuous, None, BaseType::Real));
        assert_eq!("calculatedParameter".parse::<Causality>(), Ok(Causality::CalculatedParameter));
        assert_eq!("Enumeration".parse::<BaseType>(), Ok(BaseType::Enumeration));
        assert!("inout".parse::<Causality>().is_err());
        let bare = ScalarVariable { name: "x".into(), ..Default::default() };
        assert_eq!(bare.causality(), Causality::Local);
        let bad = xml.replace("causality=\"input\"", "causality=\"inputs\"");
        assert!(ModelDescription::from_xml(&bad).is_err());
    }

    #[test]
    fn garbled_xml_is_an_error_not_a_panic() {
        assert!(ModelDescription::from_xml("<fmiModelDescription").is_err());
        assert!(ModelDescription::from_xml("").is_err());
    }
}

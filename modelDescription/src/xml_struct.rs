//! `xml_struct!`: a serde struct for one XML element from a list of its fields, one line each,
//! in the schema's order (quick-xml writes them in that order). `xml_struct! { read_only ... }`
//! writes one that is only read (the master's SSP types). A field is
//!
//! - `required "@name" field: T,`: an attribute (`@`) or child element that must be there;
//! - `optional "@name" field: T,`: an `Option<T>`, left out when `None`;
//! - `defaulted "Name" field: T,`: read as `T::default()` when absent, always written;
//! - `nonzero "@name" field: T,`: read as 0 when absent, left out when 0 (SI exponents);
//! - `list "Name" field: T,`: a `Vec<T>` of repeated elements, left out when empty;
//! - `flattened field: T,`: a struct whose fields stand in this element: only for one of text
//!   attributes (quick-xml reads flattened attributes as text, and refuses numbers and booleans);
//! - `include group,` or `include group(T),`: a group of fields that several elements share,
//!   written once below (the FMI 2.0 and 3.0 schemas share most of the root's and the
//!   variables' attributes; the two interface kinds of one version share their capability flags).
//!
//! A group is plain fields, not a flattened sub-struct, because most groups hold numbers or
//! booleans (see `flattened`).

#[macro_export]
macro_rules! xml_struct {
    (read_only $(#[$meta:meta])* pub struct $name:ident { $($fields:tt)* }) => {
        $crate::xml_struct!(@fields [#[derive(Debug, Default, serde::Deserialize)] $(#[$meta])* pub struct $name] [] $($fields)*);
    };
    ($(#[$meta:meta])* pub struct $name:ident { $($fields:tt)* }) => {
        $crate::xml_struct!(@fields [
            #[derive(Clone, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)] $(#[$meta])* pub struct $name
        ] [] $($fields)*);
    };
    (@fields [$($head:tt)*] [$($done:tt)*]) => {
        $($head)* { $($done)* }
    };
    (@fields $head:tt [$($done:tt)*] $(#[$doc:meta])* required $xml:literal $field:ident: $ty:ty, $($rest:tt)*) => {
        $crate::xml_struct!(@fields $head [$($done)* $(#[$doc])* #[serde(rename = $xml)] pub $field: $ty,] $($rest)*);
    };
    (@fields $head:tt [$($done:tt)*] $(#[$doc:meta])* optional $xml:literal $field:ident: $ty:ty, $($rest:tt)*) => {
        $crate::xml_struct!(@fields $head [$($done)*
            $(#[$doc])* #[serde(rename = $xml, default, skip_serializing_if = "Option::is_none")] pub $field: Option<$ty>,
        ] $($rest)*);
    };
    (@fields $head:tt [$($done:tt)*] $(#[$doc:meta])* defaulted $xml:literal $field:ident: $ty:ty, $($rest:tt)*) => {
        $crate::xml_struct!(@fields $head [$($done)* $(#[$doc])* #[serde(rename = $xml, default)] pub $field: $ty,] $($rest)*);
    };
    (@fields $head:tt [$($done:tt)*] $(#[$doc:meta])* nonzero $xml:literal $field:ident: $ty:ty, $($rest:tt)*) => {
        $crate::xml_struct!(@fields $head [$($done)*
            $(#[$doc])* #[serde(rename = $xml, default, skip_serializing_if = "fmi_model_description::is_zero")] pub $field: $ty,
        ] $($rest)*);
    };
    (@fields $head:tt [$($done:tt)*] $(#[$doc:meta])* flattened $field:ident: $ty:ty, $($rest:tt)*) => {
        $crate::xml_struct!(@fields $head [$($done)* $(#[$doc])* #[serde(flatten)] pub $field: $ty,] $($rest)*);
    };
    (@fields $head:tt [$($done:tt)*] $(#[$doc:meta])* list $xml:literal $field:ident: $ty:ty, $($rest:tt)*) => {
        $crate::xml_struct!(@fields $head [$($done)*
            $(#[$doc])* #[serde(rename = $xml, default, skip_serializing_if = "Vec::is_empty")] pub $field: Vec<$ty>,
        ] $($rest)*);
    };
    // The groups.
    // The root's elements; `ModelExchange`, `CoSimulation`, `ModelVariables` and `ModelStructure`
    // are the version's own types of those names.
    (@fields $head:tt $done:tt include model_elements, $($rest:tt)*) => {
        $crate::xml_struct!(@fields $head $done
            optional "ModelExchange" model_exchange: ModelExchange,
            optional "CoSimulation" co_simulation: CoSimulation,
            optional "UnitDefinitions" unit_definitions: $crate::UnitDefinitions,
            optional "LogCategories" log_categories: $crate::LogCategories,
            optional "DefaultExperiment" default_experiment: $crate::DefaultExperiment,
            $($rest)*);
    };
    // A variable's identity and kind; 3.0 keeps the causality as text (see `fmi3::Attributes`).
    (@fields $head:tt $done:tt include variable_header($causality:ty), $($rest:tt)*) => {
        $crate::xml_struct!(@fields $head $done
            required "@name" name: String,
            required "@valueReference" value_reference: u32,
            optional "@description" description: String,
            optional "@causality" causality: $causality,
            optional "@variability" variability: $crate::Variability,
            optional "@initial" initial: $crate::Initial,
            $($rest)*);
    };
    // Every interface element of both versions starts with these.
    (@fields $head:tt $done:tt include interface_identity, $($rest:tt)*) => {
        $crate::xml_struct!(@fields $head $done
            required "@modelIdentifier" model_identifier: String,
            optional "@needsExecutionTool" needs_execution_tool: bool,
            $($rest)*);
    };
    // The capability flags FMI 2.0's ModelExchange and CoSimulation share, after each one's own.
    (@fields $head:tt $done:tt include fmi2_capabilities, $($rest:tt)*) => {
        $crate::xml_struct!(@fields $head $done
            optional "@canBeInstantiatedOnlyOncePerProcess" can_be_instantiated_only_once_per_process: bool,
            optional "@canNotUseMemoryManagementFunctions" can_not_use_memory_management_functions: bool,
            optional "@canGetAndSetFMUstate" can_get_and_set_fmu_state: bool,
            optional "@canSerializeFMUstate" can_serialize_fmu_state: bool,
            optional "@providesDirectionalDerivative" provides_directional_derivative: bool,
            $($rest)*);
    };
    // fmi3InterfaceType's flags, which FMI 3.0's ModelExchange and CoSimulation share before their own.
    (@fields $head:tt $done:tt include fmi3_capabilities, $($rest:tt)*) => {
        $crate::xml_struct!(@fields $head $done
            optional "@canBeInstantiatedOnlyOncePerProcess" can_be_instantiated_only_once_per_process: bool,
            optional "@canGetAndSetFMUState" can_get_and_set_fmu_state: bool,
            optional "@canSerializeFMUState" can_serialize_fmu_state: bool,
            optional "@providesDirectionalDerivatives" provides_directional_derivatives: bool,
            optional "@providesAdjointDerivatives" provides_adjoint_derivatives: bool,
            optional "@providesPerElementDependencies" provides_per_element_dependencies: bool,
            $($rest)*);
    };
    // A real's unit and the unit a person reads it in (one of the unit's `<DisplayUnit>`s).
    (@fields $head:tt $done:tt include real_unit, $($rest:tt)*) => {
        $crate::xml_struct!(@fields $head $done
            optional "@unit" unit: String,
            optional "@displayUnit" display_unit: String,
            $($rest)*);
    };
    // A real's range, as the attributes' text.
    (@fields $head:tt $done:tt include real_range, $($rest:tt)*) => {
        $crate::xml_struct!(@fields $head $done
            optional "@min" min: String,
            optional "@max" max: String,
            $($rest)*);
    };
    // Model Exchange: a derivative names its state (2.0: its 1-based index, 3.0: its value
    // reference); a continuous state the FMU may change at an event is `reinit`.
    (@fields $head:tt $done:tt include state_derivative, $($rest:tt)*) => {
        $crate::xml_struct!(@fields $head $done
            optional "@derivative" derivative: u32,
            optional "@reinit" reinit: bool,
            $($rest)*);
    };
}

//! The `modelDescription.xml` schemas of FMI 2.0 and FMI 3.0 co-simulation FMUs, as serde types.
//! The FMUs write their descriptions with these types and the co-simulation master reads other
//! FMUs' descriptions with the same types, so both sides agree on one schema per version.
//!
//! - This file: what both versions share, spelled the same in both schemas: the causality,
//!   variability and initial enums, the root's authorship attributes, `<UnitDefinitions>` (base and display units),
//!   `<LogCategories>`, `<DefaultExperiment>`, the writer, and telling the versions apart.
//! - [`fmi2`]: the 2.0 document. It is also the version-neutral description the master works
//!   with (re-exported here as [`ModelDescription`]); [`fmi3::ModelDescription::to_neutral`]
//!   converts a 3.0 document into it.
//! - [`fmi3`]: the 3.0 document, one model for writing and reading.
//! - `xml_struct.rs`: the macro both versions' structs are written with, and the groups of
//!   fields the two schemas (or one schema's two interface kinds) share, each written once.
//!
//! Element order follows the schemas (`fmi2ModelDescription.xsd`, `fmi3ModelDescription.xsd`:
//! sequences, so order matters).

// `xml_struct!` names `is_zero` by this path, from this crate and from others.
extern crate self as fmi_model_description;

use serde::{Deserialize, Serialize};

#[macro_use]
mod xml_struct;
pub mod fmi2;
pub mod fmi3;

pub use fmi2::*;

/// `causality` of a variable (FMI 2.0 section 2.2.7, FMI 3.0 section 2.4.7; 3.0's
/// `structuralParameter` is not one: [`fmi3`] refuses it by name).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    /// The standard's default where the attribute is absent.
    #[default]
    Local,
    Independent,
}

/// `variability` of a variable.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    /// The standard's default where the attribute is absent.
    #[default]
    Continuous,
}

/// `initial` of a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "camelCase")]
pub enum Initial {
    Exact,
    Approx,
    Calculated,
}

/// The base type of a variable in the version-neutral description: the element inside a
/// 2.0 `<ScalarVariable>` (a 3.0 `Float64` is a `Real`, an `Int32` an `Integer`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum BaseType {
    Real,
    Integer,
    Boolean,
    String,
    Enumeration,
}

/// The text of each enum's values in the XML.
macro_rules! xml_names {
    ($($ty:ident { $($variant:ident => $text:literal),* })*) => {$(
        impl $ty {
            /// The value as the XML writes it.
            pub const fn as_str(self) -> &'static str {
                match self { $( $ty::$variant => $text ),* }
            }
        }
        impl std::str::FromStr for $ty {
            type Err = String;
            /// The value from its XML text; anything else is the error.
            fn from_str(text: &str) -> Result<Self, String> {
                match text {
                    $( $text => Ok($ty::$variant), )*
                    _ => Err(format!("{text:?} is not a {}", stringify!($ty))),
                }
            }
        }
        impl std::fmt::Display for $ty {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(self.as_str())
            }
        }
    )*};
}

xml_names! {
    Causality { Parameter => "parameter", CalculatedParameter => "calculatedParameter", Input => "input",
                Output => "output", Local => "local", Independent => "independent" }
    Variability { Constant => "constant", Fixed => "fixed", Tunable => "tunable", Discrete => "discrete",
                  Continuous => "continuous" }
    Initial { Exact => "exact", Approx => "approx", Calculated => "calculated" }
    BaseType { Real => "Real", Integer => "Integer", Boolean => "Boolean", String => "String",
               Enumeration => "Enumeration" }
}

xml_struct! {
    /// The root's attributes after the version's identifier (2.0 `guid`, 3.0
    /// `instantiationToken`) that both versions spell the same: who made the FMU and how.
    pub struct Authorship {
        optional "@description" description: String,
        optional "@author" author: String,
        optional "@version" version: String,
        optional "@license" license: String,
        optional "@generationTool" generation_tool: String,
        optional "@variableNamingConvention" variable_naming_convention: String,
    }
}

xml_struct! {
    pub struct UnitDefinitions {
        defaulted "Unit" units: Vec<Unit>,
    }
}

xml_struct! {
    pub struct Unit {
        required "@name" name: String,
        optional "BaseUnit" base_unit: BaseUnit,
        list "DisplayUnit" display_units: DisplayUnit,
    }
}

xml_struct! {
    /// `<DisplayUnit>` of a unit: display value = factor * value + offset (fmi2Unit.xsd).
    pub struct DisplayUnit {
        required "@name" name: String,
        optional "@factor" factor: f64,
        optional "@offset" offset: f64,
    }
}

xml_struct! {
    /// Exponents of the SI base units (absent = 0).
    pub struct BaseUnit {
        nonzero "@kg" kg: i32,
        nonzero "@m" m: i32,
        nonzero "@s" s: i32,
        nonzero "@A" a: i32,
        nonzero "@K" k: i32,
        nonzero "@mol" mol: i32,
        nonzero "@cd" cd: i32,
        nonzero "@rad" rad: i32,
    }
}

/// `xml_struct!`'s `nonzero` fields: left out when 0.
#[doc(hidden)]
pub fn is_zero(v: &i32) -> bool {
    *v == 0
}

xml_struct! {
    pub struct LogCategories {
        defaulted "Category" categories: Vec<Category>,
    }
}

xml_struct! {
    pub struct Category {
        required "@name" name: String,
        optional "@description" description: String,
    }
}

xml_struct! {
    pub struct DefaultExperiment {
        optional "@startTime" start_time: f64,
        optional "@stopTime" stop_time: f64,
        optional "@tolerance" tolerance: f64,
        optional "@stepSize" step_size: f64,
    }
}

/// A model description (either version) as an indented document with an XML declaration.
pub(crate) fn write_xml(document: &impl Serialize) -> Result<String, String> {
    let mut body = String::new();
    // The root's name given here: a struct with a flattened field is written as a map, which
    // quick-xml cannot name by itself.
    let mut ser = quick_xml::se::Serializer::with_root(&mut body, Some("fmiModelDescription"))
        .map_err(|e| format!("writing modelDescription.xml: {e}"))?;
    ser.indent(' ', 2);
    document.serialize(ser).map_err(|e| format!("writing modelDescription.xml: {e}"))?;
    Ok(format!("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n{body}\n"))
}

/// Just the root's `fmiVersion`, to tell 2.0 from 3.0 before parsing the rest.
#[derive(Deserialize)]
struct VersionOnly {
    #[serde(rename = "@fmiVersion")]
    fmi_version: String,
}

/// The `fmiVersion` attribute of a modelDescription.xml document.
pub fn fmi_version(xml: &str) -> Result<String, String> {
    quick_xml::de::from_str::<VersionOnly>(xml)
        .map(|v| v.fmi_version)
        .map_err(|e| format!("modelDescription.xml: no fmiVersion: {e}"))
}

/// Whether an `fmiVersion` is FMI 3.0 (`3.0`, or a `3.0.x` maintenance release).
pub fn is_fmi3(version: &str) -> bool {
    version == "3.0" || version.starts_with("3.0.")
}

impl ModelDescription {
    /// Parses a 2.0 or 3.0 `modelDescription.xml`, as told by its `fmiVersion`; a 3.0 document
    /// becomes the version-neutral (2.0-shaped) description, see [`fmi3::ModelDescription::to_neutral`].
    pub fn from_any_xml(xml: &str) -> Result<Self, String> {
        match fmi_version(xml)? {
            v if is_fmi3(&v) => fmi3::ModelDescription::from_xml(xml)?.to_neutral(),
            v if v == "2.0" => ModelDescription::from_xml(xml),
            v => Err(format!("modelDescription.xml: fmiVersion {v:?}; only FMI 2.0 and 3.0 are supported")),
        }
    }
}

/// A ModelStructure `dependencies` list: space-separated numbers (indices in 2.0, value
/// references in 3.0).
pub(crate) fn parse_list(text: &str) -> Result<Vec<u32>, String> {
    text.split_whitespace().map(|t| t.parse::<u32>().map_err(|e| format!("dependency {t:?}: {e}"))).collect()
}

/// A space-separated list (ModelStructure's dependencies).
pub fn write_list(items: impl IntoIterator<Item = u32>) -> String {
    items.into_iter().map(|i| i.to_string()).collect::<Vec<_>>().join(" ")
}

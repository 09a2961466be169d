//! SSP 1.0 `SystemStructure.ssd`: serde (quick-xml) types for the parts the master uses, and
//! their resolution into a [`SystemSpec`].
//!
//! quick-xml's deserializer matches elements by local name, so any namespace prefix works.
//! Supported: one flat `ssd:System` of FMU `ssd:Component`s (no nested systems, no system
//! connectors), `ssd:Connectors` with optional `ssc:Real|Integer|Boolean|String` types,
//! `ssd:Connections` between components, `ssd:ParameterBindings` on the system (hierarchical
//! names `Component.variable`) or on a component (names relative to it), with the
//! `ssv:ParameterSet` inline (`ssd:ParameterValues`) or in a `.ssv` file (`source`), and
//! `ssd:DefaultExperiment` with the master's own annotation:
//!
//! ```xml
//! <ssd:DefaultExperiment startTime="0" stopTime="0.9">
//!   <ssd:Annotations>
//!     <ssc:Annotation type="org.microrobot.master">
//!       <mr:Master xmlns:mr="urn:microrobot:master" stepSize="1e-5" outputInterval="1e-4"
//!                  method="gauss-seidel" plot="Platform.x PositionController.e_x"/>
//!     </ssc:Annotation>
//!   </ssd:Annotations>
//! </ssd:DefaultExperiment>
//! ```
//!
//! The step size may instead (or as well, if equal) come from the Open Simulation Platform's
//! annotation, the form libcosim reads:
//! `<ssc:Annotation type="com.opensimulationplatform"><osp:Algorithm><osp:FixedStepAlgorithm
//! baseStepSize="1e-5"/></osp:Algorithm></ssc:Annotation>`.
//!
//! Parameter bindings may also give values to inputs (the XSD says bindings set "the FMU's
//! parameters and start values of other variables" eligible before initialization): an input
//! with a bound value and no connection is a constant input for the whole run.
//! Unlike the SSP text ("ignored if no matching variable is found"), a binding naming a
//! variable the FMU does not have is an error: it is nearly always a typo.

mod resolve;

use super::{config, io_err, Error};
use fmi_model_description::xml_struct;
use resolve::resolve;
use serde::Deserialize;
use std::path::{Path, PathBuf};

// ---------------------------------------------------------------- serde types (reading)

xml_struct! {
    read_only
    pub struct SsdDocument {
        required "@version" version: String,
        required "@name" name: String,
        required "System" system: SsdSystem,
        optional "DefaultExperiment" default_experiment: SsdDefaultExperiment,
    }
}

xml_struct! {
    read_only
    pub struct SsdSystem {
        required "@name" name: String,
        optional "Connectors" connectors: SsdConnectors,
        optional "ParameterBindings" parameter_bindings: SsdParameterBindings,
        optional "Elements" elements: SsdElements,
        optional "Connections" connections: SsdConnections,
    }
}

xml_struct! {
    read_only
    pub struct SsdElements {
        defaulted "Component" components: Vec<SsdComponent>,
        defaulted "System" systems: Vec<serde::de::IgnoredAny>,
        defaulted "SignalDictionaryReference" dictionary_references: Vec<serde::de::IgnoredAny>,
    }
}

xml_struct! {
    read_only
    pub struct SsdComponent {
        required "@name" name: String,
        required "@source" source: String,
        optional "@type" mime_type: String,
        optional "Connectors" connectors: SsdConnectors,
        optional "ParameterBindings" parameter_bindings: SsdParameterBindings,
    }
}

xml_struct! {
    read_only
    pub struct SsdConnectors {
        defaulted "Connector" connectors: Vec<SsdConnector>,
    }
}

xml_struct! {
    read_only
    /// A type element (`ssc:Real` etc.); only its presence matters here.
    pub struct SsdType {
        optional "@unit" unit: String,
    }
}

xml_struct! {
    read_only
    pub struct SsdConnector {
        required "@name" name: String,
        required "@kind" kind: String,
        optional "Real" real: SsdType,
        optional "Integer" integer: SsdType,
        optional "Boolean" boolean: SsdType,
        optional "String" string: SsdType,
        optional "Enumeration" enumeration: SsdType,
        optional "Binary" binary: SsdType,
    }
}

impl SsdConnector {
    pub fn type_name(&self) -> Option<&'static str> {
        [
            (self.real.is_some(), "Real"),
            (self.integer.is_some(), "Integer"),
            (self.boolean.is_some(), "Boolean"),
            (self.string.is_some(), "String"),
            (self.enumeration.is_some(), "Enumeration"),
            (self.binary.is_some(), "Binary"),
        ]
        .into_iter()
        .find(|(present, _)| *present)
        .map(|(_, n)| n)
    }
}

xml_struct! {
    read_only
    pub struct SsdConnections {
        defaulted "Connection" connections: Vec<SsdConnection>,
    }
}

xml_struct! {
    read_only
    pub struct SsdConnection {
        optional "@startElement" start_element: String,
        required "@startConnector" start_connector: String,
        optional "@endElement" end_element: String,
        required "@endConnector" end_connector: String,
    }
}

xml_struct! {
    read_only
    pub struct SsdParameterBindings {
        defaulted "ParameterBinding" bindings: Vec<SsdParameterBinding>,
    }
}

xml_struct! {
    read_only
    pub struct SsdParameterBinding {
        optional "@source" source: String,
        optional "@prefix" prefix: String,
        optional "@type" mime_type: String,
        optional "ParameterValues" values: SsdParameterValues,
        optional "ParameterMapping" mapping: serde::de::IgnoredAny,
    }
}

xml_struct! {
    read_only
    pub struct SsdParameterValues {
        required "ParameterSet" set: SsvParameterSet,
    }
}

xml_struct! {
    read_only
    /// `ssv:ParameterSet`, inline or the root of a `.ssv` file.
    pub struct SsvParameterSet {
        optional "@name" name: String,
        optional "Parameters" parameters: SsvParameters,
    }
}

xml_struct! {
    read_only
    pub struct SsvParameters {
        defaulted "Parameter" parameters: Vec<SsvParameter>,
    }
}

xml_struct! {
    read_only
    pub struct SsvValue {
        required "@value" value: String,
    }
}

xml_struct! {
    read_only
    pub struct SsvParameter {
        required "@name" name: String,
        optional "Real" real: SsvValue,
        optional "Integer" integer: SsvValue,
        optional "Boolean" boolean: SsvValue,
        optional "String" string: SsvValue,
    }
}

xml_struct! {
    read_only
    pub struct SsdDefaultExperiment {
        optional "@startTime" start_time: f64,
        optional "@stopTime" stop_time: f64,
        optional "Annotations" annotations: SsdAnnotations,
    }
}

xml_struct! {
    read_only
    pub struct SsdAnnotations {
        defaulted "Annotation" annotations: Vec<SsdAnnotation>,
    }
}

xml_struct! {
    read_only
    pub struct SsdAnnotation {
        required "@type" kind: String,
        optional "Master" master: MasterAnnotation,
        optional "Algorithm" algorithm: OspAlgorithm,
    }
}

/// The annotation type the master reads its settings from.
pub const MASTER_ANNOTATION: &str = "org.microrobot.master";

/// The highest input interpolation order (derivative order passed from outputs to inputs) the
/// master passes; FMI 2 allows any, our FMUs give 2. Checked here for the annotation and by
/// the system for `--interpolation`.
pub const MAX_INTERPOLATION: u32 = 2;

/// The Open Simulation Platform's annotation type (libcosim reads its algorithm from it).
pub const OSP_ANNOTATION: &str = "com.opensimulationplatform";

xml_struct! {
    read_only
    /// `<osp:Algorithm>` of the OSP annotation; only the fixed-step algorithm means anything here.
    pub struct OspAlgorithm {
        optional "FixedStepAlgorithm" fixed_step: OspFixedStepAlgorithm,
    }
}

xml_struct! {
    read_only
    /// `<osp:FixedStepAlgorithm baseStepSize="..."/>`: the communication step in s.
    pub struct OspFixedStepAlgorithm {
        required "@baseStepSize" base_step_size: f64,
    }
}

xml_struct! {
    read_only
    /// `<mr:Master>` inside the `org.microrobot.master` annotation of the DefaultExperiment.
    pub struct MasterAnnotation {
        optional "@stepSize" step_size: f64,
        optional "@outputInterval" output_interval: f64,
        optional "@method" method: String,
        /// Space-separated signal names (`Component.variable`) to plot.
        optional "@plot" plot: String,
        /// The derivative order passed from outputs to inputs (0 = zero-order hold, 1, 2).
        optional "@interpolation" interpolation: u32,
    }
}

// ---------------------------------------------------------------- resolved description

/// The co-simulation algorithm.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Method {
    /// FMUs one after the other in dependency order, each seeing the outputs its predecessors
    /// just computed.
    GaussSeidel,
    /// Every FMU gets the outputs of t_n, then all step.
    Jacobi,
    /// No communication step: the instances' continuous states integrated together by one
    /// variable-step solver with located events (src/master/model_exchange/).
    ModelExchange,
}

impl std::str::FromStr for Method {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "gauss-seidel" | "gauss_seidel" | "GaussSeidel" => Ok(Method::GaussSeidel),
            "jacobi" | "Jacobi" => Ok(Method::Jacobi),
            "model-exchange" | "model_exchange" | "ModelExchange" => Ok(Method::ModelExchange),
            _ => Err(format!("unknown method {s:?}: expected gauss-seidel, jacobi or model-exchange")),
        }
    }
}

/// A typed value from a parameter set.
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(String),
}

impl Value {
    pub fn type_name(&self) -> &'static str {
        match self {
            Value::Real(_) => "Real",
            Value::Integer(_) => "Integer",
            Value::Boolean(_) => "Boolean",
            Value::String(_) => "String",
        }
    }
}

#[derive(Clone, Debug)]
pub struct ConnectorSpec {
    pub name: String,
    pub kind: String,
    /// The declared type, if the connector has a type element.
    pub type_name: Option<&'static str>,
}

#[derive(Clone, Debug)]
pub struct ComponentSpec {
    pub name: String,
    /// `source` as written in the ssd (e.g. `resources/VibrationMotor.fmu`).
    pub source: String,
    /// The FMU file it resolved to.
    pub fmu: PathBuf,
    pub connectors: Vec<ConnectorSpec>,
}

/// A connection from an output connector to an input connector (component indices).
#[derive(Clone, Debug)]
pub struct ConnectionSpec {
    pub start: (usize, String),
    pub end: (usize, String),
}

#[derive(Clone, Debug)]
pub struct ParameterSpec {
    pub component: usize,
    pub variable: String,
    pub value: Value,
    /// Where it came from, for error messages.
    pub origin: String,
}

#[derive(Clone, Debug, Default)]
pub struct ExperimentSpec {
    pub start: f64,
    pub stop: Option<f64>,
    /// The master's step: the master annotation's stepSize, else the OSP baseStepSize.
    pub step: Option<f64>,
    /// The OSP annotation's baseStepSize: the step of engines that hold inputs (libcosim), and
    /// the master's step when interpolation is turned off (`interpolation` 0).
    pub hold_step: Option<f64>,
    /// The master annotation's input interpolation order.
    pub interpolation: Option<u32>,
    pub output_interval: Option<f64>,
    pub method: Option<Method>,
    pub plot: Vec<String>,
}

#[derive(Clone, Debug)]
pub struct SystemSpec {
    pub name: String,
    pub components: Vec<ComponentSpec>,
    pub connections: Vec<ConnectionSpec>,
    /// In application order: later entries override earlier ones.
    pub parameters: Vec<ParameterSpec>,
    pub experiment: ExperimentSpec,
}

impl SystemSpec {
    pub fn component_index(&self, name: &str) -> Option<usize> {
        self.components.iter().position(|c| c.name == name)
    }
}

/// A system description ready to load: the resolved spec, and the unpacked `.ssp` it came
/// from (removed when this is dropped).
pub struct Scenario {
    pub spec: SystemSpec,
    /// The `SystemStructure.ssd` read.
    pub ssd_path: PathBuf,
    _unpacked: Option<tempfile::TempDir>,
}

pub const SSD_NAME: &str = "SystemStructure.ssd";

impl Scenario {
    /// Opens a `.ssp` archive, or a scenario folder holding `SystemStructure.ssd` whose FMU
    /// sources are looked up beside the ssd first, then by file name in `fmu_dir`.
    pub fn open(path: &Path, fmu_dir: Option<&Path>) -> Result<Scenario, Error> {
        if path.is_dir() {
            let ssd = path.join(SSD_NAME);
            let spec = read_spec(&ssd, path, fmu_dir)?;
            Ok(Scenario { spec, ssd_path: ssd, _unpacked: None })
        } else if path.is_file() {
            let dir = tempfile::Builder::new().prefix("microrobot-ssp-").tempdir().map_err(io_err("temp dir"))?;
            super::archive::extract(path, dir.path(), |_| true, &Default::default())
                .map_err(|e| Error::Config(format!("{}: {e}", path.display())))?;
            let ssd = dir.path().join(SSD_NAME);
            let spec = read_spec(&ssd, dir.path(), fmu_dir)?;
            Ok(Scenario { spec, ssd_path: ssd, _unpacked: Some(dir) })
        } else {
            config(format!("{}: no such .ssp file or scenario folder", path.display()))
        }
    }
}

fn parse_xml<'de, T: Deserialize<'de>>(text: &'de str, what: &Path) -> Result<T, Error> {
    quick_xml::de::from_str(text).map_err(|e| Error::Config(format!("{}: cannot parse the XML: {e}", what.display())))
}

/// Parses the ssd at `ssd` and resolves it against `base` (the folder of the ssd) and
/// `fmu_dir`.
pub fn read_spec(ssd: &Path, base: &Path, fmu_dir: Option<&Path>) -> Result<SystemSpec, Error> {
    let text = super::archive::read_xml_file(ssd)
        .map_err(|e| Error::Config(format!("cannot read the system description: {e}")))?;
    spec_from_text(&text, ssd, base, fmu_dir)
}

/// [`read_spec`] on the text of the ssd (`ssd` names it in errors).
pub fn spec_from_text(text: &str, ssd: &Path, base: &Path, fmu_dir: Option<&Path>) -> Result<SystemSpec, Error> {
    super::archive::check_xml(text, &ssd.display().to_string()).map_err(Error::Config)?;
    let doc: SsdDocument = parse_xml(text, ssd)?;
    resolve(doc, ssd, base, fmu_dir)
}

#[cfg(test)]
mod tests;

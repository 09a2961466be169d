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
use resolve::resolve;
use serde::Deserialize;
use std::path::{Path, PathBuf};

// ---------------------------------------------------------------- serde types (reading)

#[derive(Debug, Deserialize)]
pub struct SsdDocument {
    #[serde(rename = "@version")]
    pub version: String,
    #[serde(rename = "@name")]
    pub name: String,
    #[serde(rename = "System")]
    pub system: SsdSystem,
    #[serde(rename = "DefaultExperiment", default)]
    pub default_experiment: Option<SsdDefaultExperiment>,
}

#[derive(Debug, Deserialize)]
pub struct SsdSystem {
    #[serde(rename = "@name")]
    pub name: String,
    #[serde(rename = "Connectors", default)]
    pub connectors: Option<SsdConnectors>,
    #[serde(rename = "ParameterBindings", default)]
    pub parameter_bindings: Option<SsdParameterBindings>,
    #[serde(rename = "Elements", default)]
    pub elements: Option<SsdElements>,
    #[serde(rename = "Connections", default)]
    pub connections: Option<SsdConnections>,
}

#[derive(Debug, Default, Deserialize)]
pub struct SsdElements {
    #[serde(rename = "Component", default)]
    pub components: Vec<SsdComponent>,
    #[serde(rename = "System", default)]
    pub systems: Vec<serde::de::IgnoredAny>,
    #[serde(rename = "SignalDictionaryReference", default)]
    pub dictionary_references: Vec<serde::de::IgnoredAny>,
}

#[derive(Debug, Deserialize)]
pub struct SsdComponent {
    #[serde(rename = "@name")]
    pub name: String,
    #[serde(rename = "@source")]
    pub source: String,
    #[serde(rename = "@type", default)]
    pub mime_type: Option<String>,
    #[serde(rename = "Connectors", default)]
    pub connectors: Option<SsdConnectors>,
    #[serde(rename = "ParameterBindings", default)]
    pub parameter_bindings: Option<SsdParameterBindings>,
}

#[derive(Debug, Default, Deserialize)]
pub struct SsdConnectors {
    #[serde(rename = "Connector", default)]
    pub connectors: Vec<SsdConnector>,
}

/// A type element (`ssc:Real` etc.); only its presence matters here.
#[derive(Debug, Default, Deserialize)]
pub struct SsdType {
    #[serde(rename = "@unit", default)]
    pub unit: Option<String>,
}

#[derive(Debug, Deserialize)]
pub struct SsdConnector {
    #[serde(rename = "@name")]
    pub name: String,
    #[serde(rename = "@kind")]
    pub kind: String,
    #[serde(rename = "Real", default)]
    pub real: Option<SsdType>,
    #[serde(rename = "Integer", default)]
    pub integer: Option<SsdType>,
    #[serde(rename = "Boolean", default)]
    pub boolean: Option<SsdType>,
    #[serde(rename = "String", default)]
    pub string: Option<SsdType>,
    #[serde(rename = "Enumeration", default)]
    pub enumeration: Option<SsdType>,
    #[serde(rename = "Binary", default)]
    pub binary: Option<SsdType>,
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

#[derive(Debug, Default, Deserialize)]
pub struct SsdConnections {
    #[serde(rename = "Connection", default)]
    pub connections: Vec<SsdConnection>,
}

#[derive(Debug, Deserialize)]
pub struct SsdConnection {
    #[serde(rename = "@startElement", default)]
    pub start_element: Option<String>,
    #[serde(rename = "@startConnector")]
    pub start_connector: String,
    #[serde(rename = "@endElement", default)]
    pub end_element: Option<String>,
    #[serde(rename = "@endConnector")]
    pub end_connector: String,
}

#[derive(Debug, Default, Deserialize)]
pub struct SsdParameterBindings {
    #[serde(rename = "ParameterBinding", default)]
    pub bindings: Vec<SsdParameterBinding>,
}

#[derive(Debug, Deserialize)]
pub struct SsdParameterBinding {
    #[serde(rename = "@source", default)]
    pub source: Option<String>,
    #[serde(rename = "@prefix", default)]
    pub prefix: Option<String>,
    #[serde(rename = "@type", default)]
    pub mime_type: Option<String>,
    #[serde(rename = "ParameterValues", default)]
    pub values: Option<SsdParameterValues>,
    #[serde(rename = "ParameterMapping", default)]
    pub mapping: Option<serde::de::IgnoredAny>,
}

#[derive(Debug, Deserialize)]
pub struct SsdParameterValues {
    #[serde(rename = "ParameterSet")]
    pub set: SsvParameterSet,
}

/// `ssv:ParameterSet`, inline or the root of a `.ssv` file.
#[derive(Debug, Deserialize)]
pub struct SsvParameterSet {
    #[serde(rename = "@name", default)]
    pub name: Option<String>,
    #[serde(rename = "Parameters", default)]
    pub parameters: Option<SsvParameters>,
}

#[derive(Debug, Default, Deserialize)]
pub struct SsvParameters {
    #[serde(rename = "Parameter", default)]
    pub parameters: Vec<SsvParameter>,
}

#[derive(Debug, Deserialize)]
pub struct SsvValue {
    #[serde(rename = "@value")]
    pub value: String,
}

#[derive(Debug, Deserialize)]
pub struct SsvParameter {
    #[serde(rename = "@name")]
    pub name: String,
    #[serde(rename = "Real", default)]
    pub real: Option<SsvValue>,
    #[serde(rename = "Integer", default)]
    pub integer: Option<SsvValue>,
    #[serde(rename = "Boolean", default)]
    pub boolean: Option<SsvValue>,
    #[serde(rename = "String", default)]
    pub string: Option<SsvValue>,
}

#[derive(Debug, Deserialize)]
pub struct SsdDefaultExperiment {
    #[serde(rename = "@startTime", default)]
    pub start_time: Option<f64>,
    #[serde(rename = "@stopTime", default)]
    pub stop_time: Option<f64>,
    #[serde(rename = "Annotations", default)]
    pub annotations: Option<SsdAnnotations>,
}

#[derive(Debug, Default, Deserialize)]
pub struct SsdAnnotations {
    #[serde(rename = "Annotation", default)]
    pub annotations: Vec<SsdAnnotation>,
}

#[derive(Debug, Deserialize)]
pub struct SsdAnnotation {
    #[serde(rename = "@type")]
    pub kind: String,
    #[serde(rename = "Master", default)]
    pub master: Option<MasterAnnotation>,
    #[serde(rename = "Algorithm", default)]
    pub algorithm: Option<OspAlgorithm>,
}

/// The annotation type the master reads its settings from.
pub const MASTER_ANNOTATION: &str = "org.microrobot.master";

/// The highest input interpolation order (derivative order passed from outputs to inputs) the
/// master passes; FMI 2 allows any, our FMUs give 2. Checked here for the annotation and by
/// the system for `--interpolation`.
pub const MAX_INTERPOLATION: u32 = 2;

/// The Open Simulation Platform's annotation type (libcosim reads its algorithm from it).
pub const OSP_ANNOTATION: &str = "com.opensimulationplatform";

/// `<osp:Algorithm>` of the OSP annotation; only the fixed-step algorithm means anything here.
#[derive(Debug, Default, Deserialize)]
pub struct OspAlgorithm {
    #[serde(rename = "FixedStepAlgorithm", default)]
    pub fixed_step: Option<OspFixedStepAlgorithm>,
}

/// `<osp:FixedStepAlgorithm baseStepSize="..."/>`: the communication step in s.
#[derive(Debug, Deserialize)]
pub struct OspFixedStepAlgorithm {
    #[serde(rename = "@baseStepSize")]
    pub base_step_size: f64,
}

/// `<mr:Master>` inside the `org.microrobot.master` annotation of the DefaultExperiment.
#[derive(Debug, Default, Deserialize)]
pub struct MasterAnnotation {
    #[serde(rename = "@stepSize", default)]
    pub step_size: Option<f64>,
    #[serde(rename = "@outputInterval", default)]
    pub output_interval: Option<f64>,
    #[serde(rename = "@method", default)]
    pub method: Option<String>,
    /// Space-separated signal names (`Component.variable`) to plot.
    #[serde(rename = "@plot", default)]
    pub plot: Option<String>,
    /// The derivative order passed from outputs to inputs (0 = zero-order hold, 1, 2).
    #[serde(rename = "@interpolation", default)]
    pub interpolation: Option<u32>,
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
}

impl std::str::FromStr for Method {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "gauss-seidel" | "gauss_seidel" | "GaussSeidel" => Ok(Method::GaussSeidel),
            "jacobi" | "Jacobi" => Ok(Method::Jacobi),
            _ => Err(format!("unknown method {s:?}: expected gauss-seidel or jacobi")),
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

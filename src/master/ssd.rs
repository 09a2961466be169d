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

use super::{config, io_err, Error};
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
            unzip(path, dir.path()).map_err(|e| Error::Config(format!("{}: {e}", path.display())))?;
            let ssd = dir.path().join(SSD_NAME);
            let spec = read_spec(&ssd, dir.path(), fmu_dir)?;
            Ok(Scenario { spec, ssd_path: ssd, _unpacked: Some(dir) })
        } else {
            config(format!("{}: no such .ssp file or scenario folder", path.display()))
        }
    }
}

/// Extracts a zip archive (an `.ssp` or `.fmu`) into `dir`, refusing entries that would land
/// outside it.
pub fn unzip(archive: &Path, dir: &Path) -> Result<(), String> {
    unzip_filtered(archive, dir, |_| true)
}

/// Like [`unzip`], extracting only the entries whose name passes `keep`, within the limits of
/// [`super::archive`] (no entry outside `dir`, no links, no zip bomb).
pub fn unzip_filtered(archive: &Path, dir: &Path, keep: impl Fn(&str) -> bool) -> Result<(), String> {
    super::archive::extract(archive, dir, keep, &super::archive::Limits::default())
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

fn parse_value(p: &SsvParameter, origin: &str) -> Result<Value, Error> {
    let bad = |ty: &str, v: &str| Error::Config(format!("{origin}: parameter {}: {v:?} is not a valid {ty}", p.name));
    if let Some(v) = &p.real {
        return v.value.trim().parse::<f64>().map(Value::Real).map_err(|_| bad("Real", &v.value));
    }
    if let Some(v) = &p.integer {
        return v.value.trim().parse::<i32>().map(Value::Integer).map_err(|_| bad("Integer", &v.value));
    }
    if let Some(v) = &p.boolean {
        return match v.value.trim() {
            "true" | "1" => Ok(Value::Boolean(true)),
            "false" | "0" => Ok(Value::Boolean(false)),
            other => Err(bad("Boolean", other)),
        };
    }
    if let Some(v) = &p.string {
        return Ok(Value::String(v.value.clone()));
    }
    config(format!("{origin}: parameter {} has no Real, Integer, Boolean or String value", p.name))
}

/// The parameter sets of a binding list, as (name, value, origin).
fn binding_values(
    bindings: &Option<SsdParameterBindings>,
    owner: &str,
    ssd: &Path,
    base: &Path,
) -> Result<Vec<(String, Value, String)>, Error> {
    let mut out = Vec::new();
    let Some(bindings) = bindings else { return Ok(out) };
    for (i, b) in bindings.bindings.iter().enumerate() {
        let origin = format!("{}: {owner}: ParameterBinding {}", ssd.display(), i + 1);
        if b.mapping.is_some() {
            return config(format!("{origin}: ParameterMapping is not supported"));
        }
        if b.prefix.as_deref().is_some_and(|p| !p.is_empty()) {
            return config(format!("{origin}: the prefix attribute is not supported"));
        }
        if let Some(t) = &b.mime_type {
            if t != "application/x-ssp-parameter-set" {
                return config(format!("{origin}: parameter source type {t:?} is not supported"));
            }
        }
        let external;
        let set = match (&b.source, &b.values) {
            (Some(_), Some(_)) => return config(format!("{origin}: has both a source and inline ParameterValues")),
            (Some(src), None) => {
                super::archive::check_relative_source(src).map_err(|e| Error::Config(format!("{origin}: {e}")))?;
                let path = base.join(src);
                let text = super::archive::read_xml_file(&path)
                    .map_err(|e| Error::Config(format!("{origin}: parameter file {e}")))?;
                external = parse_xml::<SsvParameterSet>(&text, &path)?;
                &external
            }
            (None, Some(v)) => &v.set,
            (None, None) => continue,
        };
        for p in set.parameters.iter().flat_map(|ps| &ps.parameters) {
            out.push((p.name.clone(), parse_value(p, &origin)?, origin.clone()));
        }
    }
    Ok(out)
}

fn resolve(doc: SsdDocument, ssd: &Path, base: &Path, fmu_dir: Option<&Path>) -> Result<SystemSpec, Error> {
    let where_ = ssd.display().to_string();
    if !doc.version.starts_with("1.0") {
        log::warn!("{where_}: SSP version {:?}; this master implements SSP 1.0", doc.version);
    }
    let system = doc.system;
    if system.connectors.as_ref().is_some_and(|c| !c.connectors.is_empty()) {
        return config(format!("{where_}: system {}: system-level connectors are not supported", system.name));
    }
    let elements = system.elements.unwrap_or_default();
    if !elements.systems.is_empty() {
        return config(format!("{where_}: system {}: nested systems are not supported", system.name));
    }
    if !elements.dictionary_references.is_empty() {
        return config(format!("{where_}: system {}: signal dictionaries are not supported", system.name));
    }
    if elements.components.is_empty() {
        return config(format!("{where_}: system {} has no components", system.name));
    }
    let mut components = Vec::new();
    let mut parameters = Vec::new();
    for c in &elements.components {
        if c.name.is_empty() || c.name.contains('.') {
            return config(format!("{where_}: component name {:?} must be non-empty and contain no '.'", c.name));
        }
        if components.iter().any(|o: &ComponentSpec| o.name == c.name) {
            return config(format!("{where_}: two components are named {}", c.name));
        }
        if let Some(t) = &c.mime_type {
            if t != "application/x-fmu-sharedlibrary" {
                return config(format!("{where_}: component {}: type {t:?} is not supported (only FMUs)", c.name));
            }
        }
        super::archive::check_relative_source(&c.source)
            .map_err(|e| Error::Config(format!("{where_}: component {}: {e}", c.name)))?;
        let beside = base.join(&c.source);
        // In the FMU folder: the source's path below resources/ (resources/fmi3/X.fmu ->
        // <fmu_dir>/fmi3/X.fmu), else its file name.
        let below = Path::new(&c.source).strip_prefix("resources").unwrap_or(Path::new(&c.source));
        let file_name = Path::new(&c.source).file_name().map(PathBuf::from).unwrap_or_default();
        let in_dir = |d: &Path| [d.join(below), d.join(&file_name)].into_iter().find(|p| p.is_file());
        let fmu = if beside.is_file() {
            beside
        } else if let Some(found) = fmu_dir.and_then(in_dir) {
            found
        } else {
            let also = fmu_dir.map(|d| format!(" or {}", d.join(below).display())).unwrap_or_default();
            return config(format!(
                "{where_}: component {}: FMU {} not found (looked for {}{also})",
                c.name,
                c.source,
                beside.display()
            ));
        };
        let mut connectors = Vec::new();
        for k in c.connectors.iter().flat_map(|cs| &cs.connectors) {
            if !matches!(k.kind.as_str(), "input" | "output" | "parameter" | "calculatedParameter") {
                return config(format!(
                    "{where_}: connector {}.{}: kind {:?} is not supported",
                    c.name, k.name, k.kind
                ));
            }
            if connectors.iter().any(|o: &ConnectorSpec| o.name == k.name) {
                return config(format!("{where_}: connector {}.{} is declared twice", c.name, k.name));
            }
            connectors.push(ConnectorSpec { name: k.name.clone(), kind: k.kind.clone(), type_name: k.type_name() });
        }
        components.push(ComponentSpec { name: c.name.clone(), source: c.source.clone(), fmu, connectors });
    }
    // Bindings: component level first, then system level (the higher level takes precedence).
    for (i, c) in elements.components.iter().enumerate() {
        for (name, value, origin) in binding_values(&c.parameter_bindings, &format!("component {}", c.name), ssd, base)?
        {
            parameters.push(ParameterSpec { component: i, variable: name, value, origin });
        }
    }
    for (name, value, origin) in
        binding_values(&system.parameter_bindings, &format!("system {}", system.name), ssd, base)?
    {
        let Some((comp, var)) = name.split_once('.') else {
            return config(format!("{origin}: parameter {name:?} must be named Component.variable at system level"));
        };
        let Some(i) = components.iter().position(|c| c.name == comp) else {
            return config(format!("{origin}: parameter {name:?}: there is no component {comp:?}"));
        };
        parameters.push(ParameterSpec { component: i, variable: var.to_string(), value, origin });
    }
    let mut connections = Vec::new();
    for (n, k) in system.connections.iter().flat_map(|cs| &cs.connections).enumerate() {
        let text = format!(
            "{}.{} -> {}.{}",
            k.start_element.as_deref().unwrap_or("<system>"),
            k.start_connector,
            k.end_element.as_deref().unwrap_or("<system>"),
            k.end_connector
        );
        let origin = format!("{where_}: connection {} ({text})", n + 1);
        let end_of = |element: &Option<String>, connector: &str| -> Result<(usize, String), Error> {
            let Some(element) = element else {
                return config(format!("{origin}: connections to system connectors are not supported"));
            };
            let Some(i) = components.iter().position(|c| &c.name == element) else {
                return config(format!("{origin}: unknown element {element:?}"));
            };
            if !components[i].connectors.iter().any(|c| c.name == connector) {
                return config(format!("{origin}: unknown connector {element}.{connector}: it is not declared in the component's Connectors"));
            }
            Ok((i, connector.to_string()))
        };
        let start = end_of(&k.start_element, &k.start_connector)?;
        let end = end_of(&k.end_element, &k.end_connector)?;
        connections.push(ConnectionSpec { start, end });
    }
    let mut experiment = ExperimentSpec::default();
    if let Some(de) = doc.default_experiment {
        experiment.start = de.start_time.unwrap_or(0.0);
        experiment.stop = de.stop_time;
        let mut osp_step = None;
        for a in de.annotations.iter().flat_map(|a| &a.annotations) {
            if a.kind == OSP_ANNOTATION {
                match a.algorithm.as_ref().map(|alg| alg.fixed_step.as_ref()) {
                    Some(Some(f)) if f.base_step_size.is_finite() && f.base_step_size > 0.0 => {
                        osp_step = Some(f.base_step_size)
                    }
                    Some(Some(f)) => {
                        return config(format!(
                            "{where_}: annotation {OSP_ANNOTATION}: baseStepSize {} is not a positive step",
                            f.base_step_size
                        ))
                    }
                    Some(None) => log::warn!("{where_}: annotation {OSP_ANNOTATION}: no FixedStepAlgorithm, ignored"),
                    None => {}
                }
                continue;
            }
            if a.kind != MASTER_ANNOTATION {
                continue;
            }
            let Some(m) = &a.master else {
                return config(format!("{where_}: annotation {MASTER_ANNOTATION} has no Master element"));
            };
            experiment.step = m.step_size;
            experiment.output_interval = m.output_interval;
            if let Some(method) = &m.method {
                experiment.method = Some(method.parse().map_err(|e| Error::Config(format!("{where_}: {e}")))?);
            }
            experiment.plot = m.plot.as_deref().unwrap_or("").split_whitespace().map(String::from).collect();
            if let Some(k) = m.interpolation {
                if k > super::system::MAX_INTERPOLATION {
                    return config(format!(
                        "{where_}: annotation {MASTER_ANNOTATION}: interpolation {k}: expected 0 to {}",
                        super::system::MAX_INTERPOLATION
                    ));
                }
                experiment.interpolation = Some(k);
            }
        }
        experiment.hold_step = osp_step;
        // One step for every engine: the OSP annotation's baseStepSize (libcosim's) unless the
        // master's own annotation gives one. Both given and different is a contradiction,
        // except with interpolation: engines that hold inputs need the (shorter) OSP step.
        let interpolates = experiment.interpolation.is_some_and(|k| k > 0);
        match (experiment.step, osp_step) {
            (Some(own), Some(osp)) if own != osp && !interpolates => {
                return config(format!(
                "{where_}: the {MASTER_ANNOTATION} stepSize {own} differs from the {OSP_ANNOTATION} baseStepSize {osp} (allowed only with interpolation > 0)"
            ))
            }
            (None, Some(osp)) => experiment.step = Some(osp),
            _ => {}
        }
    }
    Ok(SystemSpec { name: doc.name, components, connections, parameters, experiment })
}

#[cfg(test)]
mod tests;

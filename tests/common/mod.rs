//! Shared harness of the C-ABI and conformance suites: unpacks every FMU the registry lists
//! from `out/fmus/<Id>.fmu` (FMI 2.0) and `out/fmus/fmi3/<Id>.fmu` (FMI 3.0, `fmi3.rs`), loads
//! its shared library through `fmi-sys`, reads the variables from the packaged
//! `modelDescription.xml`, and wraps instances with a logger that records every message per
//! instance.
//!
//! The suites are written once against version-neutral traits: `Api` (a loaded FMU), `Sim` (an
//! instance: initialise, step, values, FMU states), `Version` (`version.rs`: the states, the
//! rules in which the versions differ, the one list of functions per version in
//! `functions.rs`); a suite's own trait adds what only it needs (`Matrix`, `Walk`,
//! `TypedCalls`), and `for_each_version!` instantiates its generic tests per version.
//!
//! Model Exchange has its own side of the harness (`model_exchange.rs`, FMI 3.0's half in
//! `fmi3_me.rs`): an ME instance of either version, its calls, every function of the version's
//! list by name, and the standard's ME state rules; `conformance_model_exchange.rs` runs the
//! matrix, random and bad-value suites on it for every FMU whose modelDescription.xml offers
//! `<ModelExchange>`.
#![allow(dead_code)]

/// The schema's types (`Ty`: a variable's base type).
pub use fmi_model_description::{BaseType as Ty, Causality, Variability};
use fmi_model_description::{ModelDescription, VariableKind};
use fmi_sys::fmi2 as f;
use std::collections::HashSet;
use std::ffi::{c_char, c_void, CStr, CString};
use std::io::Write;
use std::path::PathBuf;
use std::process::{Command, Output};
use std::sync::Mutex;

use microrobot::master::importer::{fmu_logger, LogReceiver};

/// The FMU-state calls of a [`Sim`] impl, the same in both versions but for the functions' names.
macro_rules! fmu_state_calls {
    ($get:ident, $set:ident, $free:ident, $size:ident, $serialize:ident, $deserialize:ident) => {
        fn get_fmu_state(&self, state: &mut *mut c_void) -> u32 {
            unsafe { self.fmu.lib.$get(self.c, state) }
        }
        fn set_fmu_state(&self, state: *mut c_void) -> u32 {
            unsafe { self.fmu.lib.$set(self.c, state) }
        }
        fn free_fmu_state(&self, state: &mut *mut c_void) -> u32 {
            unsafe { self.fmu.lib.$free(self.c, state) }
        }
        fn serialized_size(&self, state: *mut c_void) -> (u32, usize) {
            let mut size = 0usize;
            let s = unsafe { self.fmu.lib.$size(self.c, state, &mut size) };
            (s, size)
        }
        fn serialize_into(&self, state: *mut c_void, buf: &mut [u8]) -> u32 {
            unsafe { self.fmu.lib.$serialize(self.c, state, buf.as_mut_ptr() as *mut _, buf.len()) }
        }
        fn deserialize(&self, bytes: &[u8], state: &mut *mut c_void) -> u32 {
            unsafe { self.fmu.lib.$deserialize(self.c, bytes.as_ptr() as *const _, bytes.len(), state) }
        }
    };
}

pub mod fmi3;
mod fmi3_me;
pub mod functions;
pub mod model_exchange;
pub mod random;
pub mod version;

#[allow(unused_imports)]
pub use version::Version;

#[allow(unused_imports)]
pub use f::{fmi2Component, fmi2FMUstate, fmi2Status, fmi2StatusKind, fmi2String};

pub const OK: fmi2Status = f::fmi2Status_fmi2OK;
pub const WARNING: fmi2Status = f::fmi2Status_fmi2Warning;
pub const DISCARD: fmi2Status = f::fmi2Status_fmi2Discard;
pub const ERROR: fmi2Status = f::fmi2Status_fmi2Error;
pub const FATAL: fmi2Status = f::fmi2Status_fmi2Fatal;
pub const PENDING: fmi2Status = f::fmi2Status_fmi2Pending;

pub const CO_SIMULATION: f::fmi2Type = f::fmi2Type_fmi2CoSimulation;
pub const MODEL_EXCHANGE: f::fmi2Type = f::fmi2Type_fmi2ModelExchange;

pub const DO_STEP_STATUS: fmi2StatusKind = f::fmi2StatusKind_fmi2DoStepStatus;
pub const PENDING_STATUS: fmi2StatusKind = f::fmi2StatusKind_fmi2PendingStatus;
pub const LAST_SUCCESSFUL_TIME: fmi2StatusKind = f::fmi2StatusKind_fmi2LastSuccessfulTime;
pub const TERMINATED: fmi2StatusKind = f::fmi2StatusKind_fmi2Terminated;

/// Parameter values no model of the project can use, by name where an FMU has it: refused at
/// ExitInitializationMode with a message naming the parameter.
pub const OUT_OF_RANGE: &[(&str, f64)] = &[
    ("solver_step", 0.0),
    ("solver_step", -1e-5),
    ("J", 0.0),
    ("R", -1.0),
    ("k_T", 0.0),
    ("M", 0.0),
    ("M", -1.0),
    ("m", -1e-3),
    ("c", -1.0),
    ("b", -1.0),
    ("mu_s", -0.1),
    ("mu_k", -0.1),
    ("k", -1.0),
    ("g", -9.81),
    ("t_f", 0.0),
    ("t_f", -1.0),
    ("V_max", -1.0),
    ("omega_max", -1.0),
];

/// Whether `message` names `name` as a word.
pub fn names_word(message: &str, name: &str) -> bool {
    message.split(|c: char| !(c.is_alphanumeric() || c == '_')).any(|w| w == name)
}

/// The log categories every FMU of the project declares.
pub const CATEGORIES: [&str; 5] = ["logEvents", "logStatusWarning", "logStatusError", "logStatusFatal", "logAll"];

pub fn status_name(s: fmi2Status) -> &'static str {
    match s {
        OK => "fmi2OK",
        WARNING => "fmi2Warning",
        DISCARD => "fmi2Discard",
        ERROR => "fmi2Error",
        FATAL => "fmi2Fatal",
        PENDING => "fmi2Pending",
        _ => "<not a status>",
    }
}

/// `OK` or `Warning`: the call did what it was asked.
pub fn succeeded(s: fmi2Status) -> bool {
    s == OK || s == WARNING
}

pub fn workspace_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `out/fmus`, or `$MICROROBOT_FMU_DIR` (scripts/asan.sh: FMUs built with AddressSanitizer).
pub fn fmu_dir() -> PathBuf {
    std::env::var_os("MICROROBOT_FMU_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace_root().join("out").join("fmus"))
}

/// Every model identifier of the registry: the suites iterate over this, never over a list.
pub fn model_ids() -> Vec<&'static str> {
    let ids: Vec<&'static str> = microrobot::registry::FMUS.iter().map(|e| (e.model_identifier)()).collect();
    assert!(!ids.is_empty(), "the registry lists no FMU");
    ids
}

#[derive(Clone, Debug)]
pub struct Var {
    pub name: String,
    pub vr: u32,
    pub causality: Causality,
    pub variability: Variability,
    pub ty: Ty,
    /// The type's element name in the XML: `Real` (FMI 2.0), `Float64` (FMI 3.0), ...
    pub type_name: String,
    pub start: Option<String>,
    pub unit: String,
}

impl Var {
    pub fn start_real(&self) -> Option<f64> {
        self.start.as_deref().map(|s| s.parse::<f64>().unwrap_or_else(|e| panic!("{}: start {s:?}: {e}", self.name)))
    }
    pub fn is_parameter(&self) -> bool {
        self.causality == Causality::Parameter
    }
    pub fn is_fixed_parameter(&self) -> bool {
        self.is_parameter() && self.variability != Variability::Tunable
    }
    pub fn is_tunable_parameter(&self) -> bool {
        self.is_parameter() && self.variability == Variability::Tunable
    }
    pub fn is_input(&self) -> bool {
        self.causality == Causality::Input
    }
}

/// One unpacked and loaded FMU.
pub struct Fmu {
    pub id: String,
    pub md: ModelDescription,
    pub guid: CString,
    pub vars: Vec<Var>,
    /// Value references of the inputs some output depends on directly (ModelStructure/Outputs).
    pub feedthrough_inputs: HashSet<u32>,
    pub resource_uri: CString,
    pub lib: f::Fmi2Binding,
    pub so_path: PathBuf,
    /// Where the FMU is unpacked.
    pub root: PathBuf,
    // Last: the folder goes after the library is unloaded.
    _tmp: Option<tempfile::TempDir>,
}

pub fn missing(path: &std::path::Path, why: &str) -> ! {
    panic!("{}: {why}: run `cargo fmus` first", path.display())
}

/// Where an FMU gets unpacked: a fresh temporary folder, or `at` (emptied first).
pub fn unpack_folder(id: &str, at: Option<&std::path::Path>) -> (PathBuf, Option<tempfile::TempDir>) {
    match at {
        None => {
            let dir = tempfile::Builder::new().prefix(&format!("fmu-{id}-")).tempdir().expect("temp dir");
            (dir.path().to_path_buf(), Some(dir))
        }
        Some(root) => {
            let _ = std::fs::remove_dir_all(root);
            std::fs::create_dir_all(root).unwrap();
            (root.to_path_buf(), None)
        }
    }
}

/// Unpacks the FMU file `path` into `dir`; returns its modelDescription.xml.
pub fn unpack(path: &std::path::Path, dir: &std::path::Path) -> String {
    if !path.is_file() {
        missing(path, "missing");
    }
    let file = std::fs::File::open(path).unwrap_or_else(|e| missing(path, &e.to_string()));
    let mut archive = zip::ZipArchive::new(file).unwrap_or_else(|e| missing(path, &format!("not a zip: {e}")));
    archive.extract(dir).unwrap_or_else(|e| missing(path, &format!("cannot unpack: {e}")));
    std::fs::read_to_string(dir.join("modelDescription.xml"))
        .unwrap_or_else(|e| missing(path, &format!("modelDescription.xml: {e}")))
}

impl Fmu {
    pub fn load_into(id: &str, root: PathBuf, tmp: Option<tempfile::TempDir>) -> Fmu {
        let path = fmu_dir().join(format!("{id}.fmu"));
        let dir = &root;
        let xml = unpack(&path, dir);
        let md = ModelDescription::from_xml(&xml)
            .unwrap_or_else(|e| panic!("{}: modelDescription.xml: {e}", path.display()));
        let cs = md.co_simulation.as_ref().unwrap_or_else(|| panic!("{id}: no <CoSimulation> element"));
        assert_eq!(cs.model_identifier, id, "{}: modelIdentifier", path.display());
        let entry = microrobot::registry::find(id).unwrap_or_else(|| panic!("{id} is not in the registry"));
        let registry_guid = (entry.description)().guid;
        if registry_guid != md.guid {
            missing(&path, &format!("stale: its GUID {} is not this build's {registry_guid}", md.guid));
        }
        // This platform's library: linux64/<id>.so, or win64/<id>.dll when the suites are
        // cross-built for Windows and run under wine (scripts/test-windows.sh).
        let platform = if cfg!(windows) { "win64" } else { "linux64" };
        let so_path = dir.join("binaries").join(platform).join(format!("{id}.{}", std::env::consts::DLL_EXTENSION));
        if !so_path.is_file() {
            missing(&path, &format!("has no binaries/{platform} library"));
        }
        let lib =
            unsafe { f::Fmi2Binding::new(&so_path) }.unwrap_or_else(|e| panic!("{}: dlopen: {e}", so_path.display()));
        let vars: Vec<Var> = md
            .model_variables
            .variables
            .iter()
            .map(|v| {
                let unit = match &v.kind {
                    VariableKind::Real(t) => t.unit.clone().unwrap_or_default(),
                    _ => String::new(),
                };
                Var {
                    name: v.name.clone(),
                    vr: v.value_reference,
                    causality: v.causality(),
                    variability: v.variability(),
                    ty: v.base_type(),
                    type_name: v.type_name().to_string(),
                    start: v.start().map(str::to_string),
                    unit,
                }
            })
            .collect();
        let mut feedthrough_inputs = HashSet::new();
        if let Some(outputs) = &md.model_structure.outputs {
            for u in &outputs.unknowns {
                let deps: Vec<u32> = match u.dependency_indices() {
                    Some(d) => d.expect("dependency indices"),
                    // Absent: depends on all inputs.
                    None => (1..=vars.len() as u32).collect(),
                };
                for i in deps {
                    let v = &vars[i as usize - 1];
                    if v.causality == Causality::Input {
                        feedthrough_inputs.insert(v.vr);
                    }
                }
            }
        }
        let resource_uri = CString::new(format!("file://{}/resources", dir.display())).unwrap();
        let guid = CString::new(md.guid.clone()).unwrap();
        Fmu { id: id.to_string(), md, guid, vars, feedthrough_inputs, resource_uri, lib, so_path, root, _tmp: tmp }
    }

    pub fn cap(&self, which: fn(&fmi_model_description::CoSimulation) -> Option<bool>) -> bool {
        self.md.co_simulation.as_ref().and_then(which).unwrap_or(false)
    }
}

/// The variables of a loaded FMU, whatever its FMI version: what the suites ask of them.
pub trait Variables {
    fn id(&self) -> &str;
    fn vars(&self) -> &[Var];
    /// `DefaultExperiment/@stepSize`, or 1e-4 where absent.
    fn step_size(&self) -> f64;
    /// Value references of the inputs some output depends on directly.
    fn feedthrough_inputs(&self) -> &HashSet<u32>;

    fn vars_of(&self, c: Causality) -> Vec<&Var> {
        self.vars().iter().filter(|v| v.causality == c).collect()
    }
    fn reals(&self) -> Vec<&Var> {
        self.vars().iter().filter(|v| v.ty == Ty::Real).collect()
    }
    fn real_vrs(&self) -> Vec<u32> {
        self.reals().iter().map(|v| v.vr).collect()
    }
    fn inputs(&self) -> Vec<&Var> {
        self.vars_of(Causality::Input)
    }
    fn outputs(&self) -> Vec<&Var> {
        self.vars_of(Causality::Output)
    }
    fn output_vrs(&self) -> Vec<u32> {
        self.outputs().iter().filter(|v| v.ty == Ty::Real).map(|v| v.vr).collect()
    }
    fn parameters(&self) -> Vec<&Var> {
        self.vars().iter().filter(|v| v.is_parameter()).collect()
    }
    fn var(&self, name: &str) -> &Var {
        self.vars().iter().find(|v| v.name == name).unwrap_or_else(|| panic!("{}: no variable {name}", self.id()))
    }
    fn by_vr(&self, vr: u32, ty: Ty) -> Option<&Var> {
        self.vars().iter().find(|v| v.vr == vr && v.ty == ty)
    }
    /// A value reference no variable of any type has.
    fn unknown_vr(&self) -> u32 {
        self.vars().iter().map(|v| v.vr).max().unwrap_or(0) + 1000
    }
    /// A plausible input value: its start plus `u` (in [-1, 1]) times a magnitude typical of
    /// its unit for this micro-robot (a 0.1 N.m moment is not a value a gram-sized platform meets).
    fn sane_input(&self, v: &Var, u: f64) -> f64 {
        let s = v.start_real().unwrap_or(0.0);
        let scale = match v.unit.as_str() {
            "V" => 1.0,
            "N" => 2e-3,
            "N.m" => 5e-6,
            "rad/s" => 300.0,
            "rad" => 1.0,
            "m" => 0.01,
            "m/s" => 0.02,
            _ => s.abs().max(1.0) * 0.5,
        };
        s + u * scale
    }
}

impl Variables for Fmu {
    fn id(&self) -> &str {
        &self.id
    }
    fn vars(&self) -> &[Var] {
        &self.vars
    }
    fn step_size(&self) -> f64 {
        self.md.default_experiment.as_ref().and_then(|d| d.step_size).unwrap_or(1e-4)
    }
    fn feedthrough_inputs(&self) -> &HashSet<u32> {
        &self.feedthrough_inputs
    }
}

/// One message the FMU sent to the logger.
#[derive(Clone, Debug)]
pub struct LogEntry {
    pub instance: String,
    pub status: fmi2Status,
    pub category: String,
    pub message: String,
    /// The format was "%s" (our FMUs pass the message as its one argument).
    pub format_is_percent_s: bool,
}

/// An instance's log, its environment in both versions: first the receiver the master's logger
/// shim (src/master/logger.c) hands each expanded FMI 2.0 message to, then the instance's name
/// (FMI 3.0's logger is not passed it) and the entries.
#[repr(C)]
pub struct LogSink {
    receive: LogReceiver,
    pub name: String,
    pub entries: Mutex<Vec<LogEntry>>,
}

impl LogSink {
    pub fn new(name: &str) -> LogSink {
        LogSink { receive: record_log, name: name.to_string(), entries: Mutex::new(Vec::new()) }
    }
    pub fn push(&self, entry: LogEntry) {
        self.entries.lock().unwrap().push(entry);
    }
}

impl Default for LogSink {
    fn default() -> Self {
        LogSink::new("")
    }
}

pub(crate) unsafe fn text(p: *const c_char) -> String {
    if p.is_null() {
        "<NULL>".into()
    } else {
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }
}

/// Receives each message the shim expanded, with the format the FMU passed (every FMU of the
/// project passes "%s" and the message as its one argument).
unsafe extern "C" fn record_log(
    env: *mut c_void,
    name: fmi2String,
    status: fmi2Status,
    category: fmi2String,
    format: fmi2String,
    message: fmi2String,
) {
    let _ = std::panic::catch_unwind(|| {
        let entry = LogEntry {
            instance: unsafe { text(name) },
            status,
            category: unsafe { text(category) },
            message: unsafe { text(message) },
            format_is_percent_s: unsafe { text(format) } == "%s",
        };
        // SAFETY: record_log is only ever the receiver of a LogSink (see LogSink::new).
        let sink = unsafe { &*(env as *const LogSink) };
        sink.push(entry);
    });
}

/// The master's logger (src/master/logger.c). With a NULL componentEnvironment the messages go
/// to the master's own log.
pub fn logger() -> f::fmi2CallbackLogger {
    fmu_logger()
}

pub fn callbacks(env: *const LogSink) -> Box<f::fmi2CallbackFunctions> {
    Box::new(f::fmi2CallbackFunctions {
        logger: logger(),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: env as *mut c_void,
    })
}

/// An instance with its own log; freed on drop.
pub struct Instance<'a> {
    pub fmu: &'a Fmu,
    pub c: fmi2Component,
    pub sink: Box<LogSink>,
    pub callbacks: Box<f::fmi2CallbackFunctions>,
    /// The communication point the next doStep starts from.
    pub t: f64,
}

unsafe impl Send for Instance<'_> {}

impl<'a> Instance<'a> {
    pub fn new(fmu: &'a Fmu, name: &str) -> Instance<'a> {
        Self::with_logging(fmu, name, false)
    }

    pub fn with_logging(fmu: &'a Fmu, name: &str, logging_on: bool) -> Instance<'a> {
        let sink = Box::new(LogSink::new(name));
        let callbacks = callbacks(&*sink);
        let cname = CString::new(name).unwrap();
        let c = unsafe {
            fmu.lib.fmi2Instantiate(
                cname.as_ptr(),
                CO_SIMULATION,
                fmu.guid.as_ptr(),
                fmu.resource_uri.as_ptr(),
                &*callbacks,
                0,
                logging_on as i32,
            )
        };
        let log = sink.entries.lock().unwrap().clone();
        assert!(!c.is_null(), "{}: fmi2Instantiate returned NULL; log: {log:?}", fmu.id);
        Instance { fmu, c, sink, callbacks, t: 0.0 }
    }

    /// fmi2GetDirectionalDerivative of `unknowns` by `knowns` with `seed`: the status and
    /// the sensitivities (NaN where the FMU wrote nothing).
    pub fn directional(&self, unknowns: &[u32], knowns: &[u32], seed: &[f64]) -> (fmi2Status, Vec<f64>) {
        let (z, v, l, c) = (unknowns, knowns, &self.fmu.lib, self.c);
        let mut dz = vec![f64::NAN; z.len()];
        let s = unsafe {
            l.fmi2GetDirectionalDerivative(c, z.as_ptr(), z.len(), v.as_ptr(), v.len(), seed.as_ptr(), dz.as_mut_ptr())
        };
        (s, dz)
    }

    pub fn setup(&mut self, start: f64, stop: Option<f64>) -> fmi2Status {
        let s = unsafe {
            self.fmu.lib.fmi2SetupExperiment(self.c, 0, 0.0, start, stop.is_some() as i32, stop.unwrap_or(0.0))
        };
        if s == OK {
            self.t = start;
        }
        s
    }
    pub fn enter_init(&self) -> fmi2Status {
        unsafe { self.fmu.lib.fmi2EnterInitializationMode(self.c) }
    }
    pub fn exit_init(&self) -> fmi2Status {
        unsafe { self.fmu.lib.fmi2ExitInitializationMode(self.c) }
    }
    pub fn terminate(&self) -> fmi2Status {
        unsafe { self.fmu.lib.fmi2Terminate(self.c) }
    }
    pub fn reset(&mut self) -> fmi2Status {
        let s = unsafe { self.fmu.lib.fmi2Reset(self.c) };
        if s == OK {
            self.t = 0.0;
        }
        s
    }
    /// SetupExperiment(0), Enter, Exit: all must succeed.
    pub fn init(&mut self) {
        self.init_with(&[]);
    }
    pub fn init_with(&mut self, values: &[(u32, f64)]) {
        let id = &self.fmu.id;
        assert_eq!(self.setup(0.0, None), OK, "{id}: fmi2SetupExperiment: {}", self.messages());
        assert_eq!(self.enter_init(), OK, "{id}: fmi2EnterInitializationMode: {}", self.messages());
        for &(vr, v) in values {
            assert_eq!(self.set_real(&[vr], &[v]), OK, "{id}: fmi2SetReal({vr}, {v}): {}", self.messages());
        }
        assert!(succeeded(self.exit_init()), "{id}: fmi2ExitInitializationMode: {}", self.messages());
    }
    pub fn do_step(&mut self, t: f64, h: f64) -> fmi2Status {
        let s = unsafe { self.fmu.lib.fmi2DoStep(self.c, t, h, 1) };
        if succeeded(s) {
            self.t = t + h;
        }
        s
    }
    /// A doStep from the current communication point that must succeed.
    pub fn step(&mut self, h: f64) {
        let t = self.t;
        let s = self.do_step(t, h);
        assert!(succeeded(s), "{}: fmi2DoStep({t}, {h}) = {}: {}", self.fmu.id, status_name(s), self.messages());
    }
    pub fn get_real(&self, vrs: &[u32]) -> (fmi2Status, Vec<f64>) {
        let mut v = vec![f64::from_bits(0x7ff4_dead_beef_0000); vrs.len()];
        let s = unsafe { self.fmu.lib.fmi2GetReal(self.c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr()) };
        (s, v)
    }
    /// GetReal that must succeed.
    pub fn reals(&self, vrs: &[u32]) -> Vec<f64> {
        let (s, v) = self.get_real(vrs);
        assert_eq!(s, OK, "{}: fmi2GetReal: {}", self.fmu.id, self.messages());
        v
    }
    pub fn set_real(&self, vrs: &[u32], values: &[f64]) -> fmi2Status {
        assert_eq!(vrs.len(), values.len());
        unsafe { self.fmu.lib.fmi2SetReal(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }
    pub fn real_status(&self, kind: fmi2StatusKind) -> (fmi2Status, f64) {
        let mut v = f64::NAN;
        let s = unsafe { self.fmu.lib.fmi2GetRealStatus(self.c, kind, &mut v) };
        (s, v)
    }
    pub fn boolean_status(&self, kind: fmi2StatusKind) -> (fmi2Status, i32) {
        let mut v = -7;
        let s = unsafe { self.fmu.lib.fmi2GetBooleanStatus(self.c, kind, &mut v) };
        (s, v)
    }
    /// Sets every parameter and input to its XML start value.
    pub fn set_starts(&self) {
        for v in
            self.fmu.vars.iter().filter(|v| v.ty == Ty::Real && (v.is_parameter() || v.causality == Causality::Input))
        {
            let x = v.start_real().unwrap_or_else(|| panic!("{}: {} has no start", self.fmu.id, v.name));
            assert_eq!(self.set_real(&[v.vr], &[x]), OK, "{}: set {} = {x}: {}", self.fmu.id, v.name, self.messages());
        }
    }
    pub fn free(mut self) {
        unsafe { self.fmu.lib.fmi2FreeInstance(self.c) };
        self.c = std::ptr::null_mut();
    }
}

impl Drop for Instance<'_> {
    fn drop(&mut self) {
        if !self.c.is_null() {
            unsafe { self.fmu.lib.fmi2FreeInstance(self.c) };
        }
    }
}

pub fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

/// Re-runs this test binary for one test, with `env` set: for checks that need a process of
/// their own (stdout/stderr capture, locale, valgrind).
pub fn child_command(test: &str, env: &[(&str, &str)]) -> Command {
    let exe = std::env::current_exe().expect("current_exe");
    let mut cmd = Command::new(exe);
    cmd.args([test, "--exact", "--nocapture", "--test-threads=1"]);
    for (k, v) in env {
        cmd.env(k, v);
    }
    cmd
}

pub fn run_child(test: &str, env: &[(&str, &str)]) -> Output {
    child_command(test, env).output().expect("spawning the test binary")
}

/// Runs a child as `run_child`, killed if it takes longer than `limit`: its stdout and the
/// seconds it took, or why it failed.
pub fn run_child_within(test: &str, env: &[(&str, &str)], limit: std::time::Duration) -> Result<(String, f64), String> {
    let mut child = child_command(test, env)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .expect("spawning the test binary");
    let start = std::time::Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break Some(s);
        }
        if start.elapsed() > limit {
            child.kill().unwrap();
            child.wait().unwrap();
            break None;
        }
        std::thread::sleep(std::time::Duration::from_millis(50));
    };
    let out = child.wait_with_output().unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout).to_string();
    match status {
        None => Err(format!("still running after {limit:?}")),
        Some(s) if !s.success() => Err(format!("child died: {s}: {stdout}")),
        Some(_) => Ok((stdout, start.elapsed().as_secs_f64())),
    }
}

/// Writes straight to file descriptor 1 or 2, past the test harness's capture.
pub fn raw_write(fd: i32, text: &str) {
    if fd == 1 {
        let mut o = std::io::stdout().lock();
        o.write_all(text.as_bytes()).unwrap();
        o.flush().unwrap();
    } else {
        let mut o = std::io::stderr().lock();
        o.write_all(text.as_bytes()).unwrap();
        o.flush().unwrap();
    }
}

/// The text between `begin` and `end` markers in `out`.
pub fn between<'t>(out: &'t str, begin: &str, end: &str) -> Option<&'t str> {
    let a = out.find(begin)? + begin.len();
    let b = a + out[a..].find(end)?;
    Some(&out[a..b])
}

/// Elapsed-time printer for the suites' summaries.
pub struct Timer(std::time::Instant, String);
impl Timer {
    pub fn start(what: &str) -> Timer {
        Timer(std::time::Instant::now(), what.to_string())
    }
}
impl Drop for Timer {
    fn drop(&mut self) {
        println!("[time] {}: {:.2} s", self.1, self.0.elapsed().as_secs_f64());
    }
}

pub fn env_usize(name: &str, default: usize) -> usize {
    std::env::var(name).ok().map(|v| v.parse().unwrap_or_else(|e| panic!("{name}={v:?}: {e}"))).unwrap_or(default)
}

/// The FMI 2.0 co-simulation states (section 4.2.4) an instance can be in: the FFI layer's own.
pub use fmi_export::ffi::Machine as State;

/// The states the FFI layer can be driven into from outside. StepFailed is never entered (a
/// failing doStep returns fmi2Error and leads to Error, never fmi2Discard) and Fatal only by a
/// panic inside the FFI layer, which no argument can provoke.
pub const REACHABLE: [State; 5] =
    [State::Instantiated, State::InitializationMode, State::StepComplete, State::Terminated, State::Error];

/// Drives a freshly instantiated instance into `state`.
pub fn drive(inst: &mut Instance, state: State) {
    let id = inst.fmu.id.clone();
    match state {
        State::Instantiated => {}
        State::InitializationMode => {
            assert_eq!(inst.setup(0.0, None), OK, "{id}: setup: {}", inst.messages());
            assert_eq!(inst.enter_init(), OK, "{id}: enter: {}", inst.messages());
        }
        State::StepComplete => {
            inst.init();
            let h = inst.fmu.step_size();
            inst.step(h);
        }
        State::Terminated => {
            drive(inst, State::StepComplete);
            assert_eq!(inst.terminate(), OK, "{id}: terminate: {}", inst.messages());
        }
        State::Error => {
            let input = inst.fmu.inputs().into_iter().find(|v| v.ty == Ty::Real).map(|v| v.vr);
            if let Some(vr) = input {
                drive(inst, State::StepComplete);
                assert_eq!(inst.set_real(&[vr], &[f64::NAN]), OK, "{id}: set NaN input: {}", inst.messages());
                let t = inst.t;
                assert_eq!(inst.do_step(t, 1e-4), ERROR, "{id}: doStep with a NaN input must fail");
            } else {
                let p =
                    inst.fmu.parameters().into_iter().find(|v| v.ty == Ty::Real).expect("an input or a parameter").vr;
                drive(inst, State::InitializationMode);
                assert_eq!(inst.set_real(&[p], &[f64::NAN]), OK, "{id}: set NaN parameter: {}", inst.messages());
                assert_eq!(inst.exit_init(), ERROR, "{id}: exit with a NaN parameter must fail");
            }
            inst.clear_log();
        }
        State::StepFailed | State::Fatal => panic!("{state:?} cannot be reached from outside"),
        State::EventMode | State::ContinuousTimeMode => panic!("{state:?} is a Model Exchange state"),
    }
    inst.clear_log();
}

/// Which state the instance is in, from three queries without effect on the FMU's results:
/// fmi2GetString(n = 0) (readable states), fmi2GetRealStatus (stepComplete, terminated) and
/// fmi2SetString(n = 0) (settable states).
pub fn probe(inst: &Instance) -> Option<State> {
    let lib = &inst.fmu.lib;
    let readable = unsafe { lib.fmi2GetString(inst.c, std::ptr::null(), 0, std::ptr::null_mut()) } == OK;
    let mut t = 0.0;
    let status = unsafe { lib.fmi2GetRealStatus(inst.c, LAST_SUCCESSFUL_TIME, &mut t) } == OK;
    let settable = unsafe { lib.fmi2SetString(inst.c, std::ptr::null(), 0, std::ptr::null()) } == OK;
    inst.clear_log();
    match (readable, status, settable) {
        (false, false, true) => Some(State::Instantiated),
        (true, false, true) => Some(State::InitializationMode),
        (true, true, true) => Some(State::StepComplete),
        (true, true, false) => Some(State::Terminated),
        (true, false, false) => Some(State::Error),
        _ => None,
    }
}

/// From `state`, the legal way on to a successful doStep: proves the instance still works.
pub fn continue_works(inst: &mut Instance, state: State) {
    let id = inst.fmu.id.clone();
    let h = inst.fmu.step_size();
    match state {
        State::Instantiated => {
            inst.init();
        }
        State::InitializationMode => {
            assert!(succeeded(inst.exit_init()), "{id}: exit: {}", inst.messages());
        }
        State::StepComplete => {}
        _ => {
            assert_eq!(inst.reset(), OK, "{id}: reset: {}", inst.messages());
            inst.init();
        }
    }
    inst.step(h);
    let (s, out) = inst.get_real(&inst.fmu.output_vrs());
    assert_eq!(s, OK, "{id}: outputs after continuing: {}", inst.messages());
    assert!(out.iter().all(|x| x.is_finite()), "{id}: outputs {out:?}");
}

/// A deterministic workload: before step k every Real input gets `sane_input(sin(...))`; returns
/// the bits of every output after every step.
pub fn run_steps<I: Sim>(inst: &mut I, k0: usize, n: usize, h: f64, salt: f64) -> Vec<u64> {
    let inputs: Vec<Var> = inst.fmu().inputs().into_iter().filter(|v| v.ty == Ty::Real).cloned().collect();
    let outs = inst.fmu().output_vrs();
    let mut record = Vec::with_capacity(n * outs.len());
    for k in k0..k0 + n {
        for (j, var) in inputs.iter().enumerate() {
            let u = (0.37 * k as f64 + 1.3 * j as f64 + salt).sin();
            let x = inst.fmu().sane_input(var, u);
            let s = inst.set_real(&[var.vr], &[x]);
            assert_eq!(s, OK, "{}: {}", inst.fmu().id(), inst.messages());
        }
        inst.step(h);
        record.extend(bits(&inst.reals(&outs)));
    }
    record
}

/// An FMU loaded through either FMI version's C API, for the suites that run on both
/// (threads, locale, memory). The status codes are the same numbers in FMI 2.0 and 3.0
/// (OK 0, Warning 1, Discard 2, Error 3, Fatal 4), so `OK`/`ERROR` serve both.
pub trait Api: Variables + Sized + Sync {
    type Inst<'a>: Sim<Fmu = Self> + Send
    where
        Self: 'a;
    /// "FMI 2.0" or "FMI 3.0", for messages.
    const VERSION: &'static str;
    /// Unpacks the FMU `id` into `root` (`tmp`: the folder to delete after) and loads it.
    fn load_into(id: &str, root: PathBuf, tmp: Option<tempfile::TempDir>) -> Self;
    /// Unpacks the FMU to a fresh temporary folder and loads its library.
    fn load(id: &str) -> Self {
        let (root, tmp) = unpack_folder(id, None);
        Self::load_into(id, root, tmp)
    }
    /// Unpacks into a fixed folder (emptied first): for runs that must compare equal across
    /// processes down to the paths involved.
    fn load_at(id: &str, root: &std::path::Path) -> Self {
        let (root, tmp) = unpack_folder(id, Some(root));
        Self::load_into(id, root, tmp)
    }
    /// A co-simulation instance that must be created.
    fn instance(&self, name: &str) -> Self::Inst<'_>;
    /// An instantiation with a bad argument, which must return NULL (and allocate nothing).
    fn refused_instantiation_is_null(&self) -> bool;
    fn all() -> Vec<Self> {
        model_ids().into_iter().map(Self::load).collect()
    }
}

/// An instance of an [`Api`]: initialise, step, values and FMU states.
pub trait Sim {
    type Fmu: Variables;
    fn fmu(&self) -> &Self::Fmu;
    fn sink(&self) -> &LogSink;
    /// The log entries so far.
    fn log(&self) -> Vec<LogEntry> {
        self.sink().entries.lock().unwrap().clone()
    }
    /// The log entries since the last take.
    fn take_log(&self) -> Vec<LogEntry> {
        std::mem::take(&mut *self.sink().entries.lock().unwrap())
    }
    fn clear_log(&self) {
        self.take_log();
    }
    /// The messages logged since the last take, joined.
    fn messages(&self) -> String {
        self.take_log().iter().map(|e| e.message.clone()).collect::<Vec<_>>().join(" | ")
    }
    /// The communication point the next step starts from.
    fn time(&self) -> f64;
    fn exit_init(&mut self) -> u32;
    fn reset(&mut self) -> u32;
    /// One doStep from `t` over `h`: its status, and what else it returned that is wrong for a
    /// successful step of our FMUs (FMI 3.0's flags and lastSuccessfulTime).
    fn do_step_at(&mut self, t: f64, h: f64) -> (u32, Result<(), String>);
    fn get_real(&self, vrs: &[u32]) -> (u32, Vec<f64>);
    fn serialized_size(&self, state: *mut c_void) -> (u32, usize);
    /// Frees the instance now (the handle is NULL afterwards).
    fn free_now(&mut self);
    /// Frees the instance, then calls GetReal/Float64, doStep, Terminate and FreeInstance on the
    /// freed handle: their statuses (FreeInstance's as OK, it returns nothing).
    fn calls_after_free(&mut self) -> Vec<u32>;
    /// From instantiated to the first communication point at t = 0; must succeed.
    fn init(&mut self);
    /// A step from the current communication point that must succeed.
    fn step(&mut self, h: f64);
    fn terminate(&mut self) -> u32;
    fn set_real(&self, vrs: &[u32], values: &[f64]) -> u32;
    /// Values that must be readable.
    fn reals(&self, vrs: &[u32]) -> Vec<f64>;
    /// fmiXSetDebugLogging with the categories as C strings.
    fn set_debug_logging_raw(&self, on: bool, categories: &[*const c_char]) -> u32;
    fn set_debug_logging(&self, on: bool, categories: &[&str]) -> u32 {
        let owned: Vec<CString> = categories.iter().map(|c| CString::new(*c).unwrap()).collect();
        let ptrs: Vec<*const c_char> = owned.iter().map(|c| c.as_ptr()).collect();
        self.set_debug_logging_raw(on, &ptrs)
    }
    fn get_fmu_state(&self, state: &mut *mut c_void) -> u32;
    fn set_fmu_state(&self, state: *mut c_void) -> u32;
    fn free_fmu_state(&self, state: &mut *mut c_void) -> u32;
    /// Serializes `state` into `buf` (of any size).
    fn serialize_into(&self, state: *mut c_void, buf: &mut [u8]) -> u32;
    fn serialize(&self, state: *mut c_void) -> Result<Vec<u8>, u32> {
        let (s, size) = self.serialized_size(state);
        if s != OK {
            return Err(s);
        }
        let mut bytes = vec![0u8; size];
        match self.serialize_into(state, &mut bytes) {
            OK => Ok(bytes),
            s => Err(s),
        }
    }
    fn deserialize(&self, bytes: &[u8], state: &mut *mut c_void) -> u32;
    /// The serialized bytes of the instance's current FMU state (a fingerprint of everything).
    fn snapshot_bytes(&self) -> Vec<u8> {
        let id = self.fmu().id().to_string();
        let mut state = std::ptr::null_mut();
        assert_eq!(self.get_fmu_state(&mut state), OK, "{id}: GetFMUstate: {}", self.messages());
        let bytes = self.serialize(state).unwrap_or_else(|s| panic!("{id}: serialize: status {s}"));
        assert_eq!(self.free_fmu_state(&mut state), OK);
        bytes
    }
}

impl Api for Fmu {
    type Inst<'a> = Instance<'a>;
    const VERSION: &'static str = "FMI 2.0";
    fn load_into(id: &str, root: PathBuf, tmp: Option<tempfile::TempDir>) -> Self {
        Fmu::load_into(id, root, tmp)
    }
    fn instance(&self, name: &str) -> Instance<'_> {
        Instance::new(self, name)
    }
    fn refused_instantiation_is_null(&self) -> bool {
        let cb = callbacks(std::ptr::null());
        let c = unsafe {
            // A wrong GUID (not the interface kind: some FMUs offer Model Exchange too).
            self.lib.fmi2Instantiate(
                c"x".as_ptr(),
                CO_SIMULATION,
                c"{not the GUID}".as_ptr(),
                std::ptr::null(),
                &*cb,
                0,
                0,
            )
        };
        c.is_null()
    }
}

impl<'a> Sim for Instance<'a> {
    type Fmu = Fmu;
    fn fmu(&self) -> &Fmu {
        self.fmu
    }
    fn sink(&self) -> &LogSink {
        &self.sink
    }
    fn init(&mut self) {
        Instance::init(self)
    }
    fn step(&mut self, h: f64) {
        Instance::step(self, h)
    }
    fn terminate(&mut self) -> u32 {
        Instance::terminate(self)
    }
    fn time(&self) -> f64 {
        self.t
    }
    fn exit_init(&mut self) -> u32 {
        Instance::exit_init(self)
    }
    fn reset(&mut self) -> u32 {
        Instance::reset(self)
    }
    fn do_step_at(&mut self, t: f64, h: f64) -> (u32, Result<(), String>) {
        (self.do_step(t, h), Ok(()))
    }
    fn get_real(&self, vrs: &[u32]) -> (u32, Vec<f64>) {
        Instance::get_real(self, vrs)
    }
    fn set_real(&self, vrs: &[u32], values: &[f64]) -> u32 {
        Instance::set_real(self, vrs, values)
    }
    fn reals(&self, vrs: &[u32]) -> Vec<f64> {
        Instance::reals(self, vrs)
    }
    fn set_debug_logging_raw(&self, on: bool, categories: &[*const c_char]) -> u32 {
        let p = if categories.is_empty() { std::ptr::null() } else { categories.as_ptr() };
        unsafe { self.fmu.lib.fmi2SetDebugLogging(self.c, on as i32, categories.len(), p) }
    }
    fmu_state_calls!(
        fmi2GetFMUstate,
        fmi2SetFMUstate,
        fmi2FreeFMUstate,
        fmi2SerializedFMUstateSize,
        fmi2SerializeFMUstate,
        fmi2DeSerializeFMUstate
    );
    fn free_now(&mut self) {
        unsafe { self.fmu.lib.fmi2FreeInstance(self.c) };
        self.c = std::ptr::null_mut();
    }
    fn calls_after_free(&mut self) -> Vec<u32> {
        let (lib, c) = (&self.fmu.lib, self.c);
        self.free_now();
        let mut v = 0.0;
        unsafe {
            let statuses = vec![
                lib.fmi2GetReal(c, [0].as_ptr(), 1, &mut v),
                lib.fmi2DoStep(c, 0.0, 1e-5, 1),
                lib.fmi2Terminate(c),
            ];
            lib.fmi2FreeInstance(c);
            statuses
        }
    }
}

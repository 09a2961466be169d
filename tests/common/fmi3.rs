//! The FMI 3.0 side of the harness: unpacks `out/fmus/fmi3/<Id>.fmu`, reads its
//! modelDescription.xml 3.0 (its own small reader: the schema crate is FMI 2.0's), loads
//! `binaries/x86_64-linux/<id>.so` through fmi-sys's FMI 3 bindings and wraps co-simulation
//! instances with a logger that records every message per instance.

use super::{missing, text, unpack, Api, Causality, LogEntry, LogSink, Sim, Ty, Var, Variability, Variables};
use fmi_sys::fmi3 as f3;
use quick_xml::events::{BytesStart, Event};
use std::collections::{HashMap, HashSet};
use std::ffi::{c_char, c_void, CString};
use std::path::PathBuf;
use std::ptr::{null, null_mut};

pub use super::functions::fmi3::*;
#[allow(unused_imports)]
pub use f3::{fmi3FMUState, fmi3Instance, fmi3Status};

// The status numbers are those of FMI 2.0, so the suites' OK/ERROR/... serve both versions.
const _: () = assert!(
    f3::fmi3Status_fmi3OK == super::OK
        && f3::fmi3Status_fmi3Warning == super::WARNING
        && f3::fmi3Status_fmi3Discard == super::DISCARD
        && f3::fmi3Status_fmi3Error == super::ERROR
        && f3::fmi3Status_fmi3Fatal == super::FATAL
);

pub fn status_name3(s: fmi3Status) -> &'static str {
    match s {
        f3::fmi3Status_fmi3OK => "fmi3OK",
        f3::fmi3Status_fmi3Warning => "fmi3Warning",
        f3::fmi3Status_fmi3Discard => "fmi3Discard",
        f3::fmi3Status_fmi3Error => "fmi3Error",
        f3::fmi3Status_fmi3Fatal => "fmi3Fatal",
        _ => "<not a status>",
    }
}

/// `out/fmus/fmi3` (or `$MICROROBOT_FMU_DIR/fmi3`).
pub fn fmu3_dir() -> PathBuf {
    super::fmu_dir().join("fmi3")
}

/// What the suites read of a modelDescription.xml 3.0.
#[derive(Clone, Debug, Default)]
pub struct Md3 {
    pub fmi_version: String,
    pub instantiation_token: String,
    /// The attributes of `<CoSimulation>` (capability flags, modelIdentifier).
    pub co_simulation: HashMap<String, String>,
    pub has_model_exchange: bool,
    pub has_scheduled_execution: bool,
    pub vars: Vec<Var>,
    /// `<ModelStructure><Output>`: value reference and `dependencies` (None: absent).
    pub outputs: Vec<(u32, Option<Vec<u32>>)>,
    pub initial_unknowns: Vec<u32>,
    pub step_size: Option<f64>,
    pub log_categories: Vec<String>,
    /// `<ModelStructure><ContinuousStateDerivative>` and `<EventIndicator>`: how many.
    pub continuous_states: usize,
    pub event_indicators: usize,
}

fn attributes(e: &BytesStart) -> HashMap<String, String> {
    e.attributes()
        .map(|a| {
            let a = a.expect("attribute");
            let key = String::from_utf8_lossy(a.key.as_ref()).into_owned();
            (key, a.unescape_value().expect("attribute value").into_owned())
        })
        .collect()
}

fn parse_vrs(text: &str) -> Vec<u32> {
    text.split_whitespace().map(|t| t.parse().unwrap_or_else(|e| panic!("value reference {t:?}: {e}"))).collect()
}

/// The FMI 3.0 variable elements and the FMI 2.0 base type the suites group them under.
fn base_type(element: &str) -> Option<Ty> {
    Some(match element {
        "Float32" | "Float64" => Ty::Real,
        "Int8" | "UInt8" | "Int16" | "UInt16" | "Int32" | "UInt32" | "Int64" | "UInt64" => Ty::Integer,
        "Boolean" => Ty::Boolean,
        "String" => Ty::String,
        "Enumeration" => Ty::Enumeration,
        _ => return None,
    })
}

impl Md3 {
    pub fn from_xml(xml: &str) -> Result<Md3, String> {
        let mut md = Md3::default();
        let mut reader = quick_xml::Reader::from_str(xml);
        let mut path: Vec<String> = Vec::new();
        loop {
            let event = reader.read_event().map_err(|e| format!("at byte {}: {e}", reader.buffer_position()))?;
            let (e, empty) = match &event {
                Event::Start(e) => (e, false),
                Event::Empty(e) => (e, true),
                Event::End(_) => {
                    path.pop();
                    continue;
                }
                Event::Eof => break,
                _ => continue,
            };
            let name = String::from_utf8_lossy(e.name().as_ref()).into_owned();
            let a = attributes(e);
            let parent = path.last().map(String::as_str).unwrap_or("");
            match (parent, name.as_str()) {
                ("", "fmiModelDescription") => {
                    md.fmi_version = a.get("fmiVersion").cloned().unwrap_or_default();
                    md.instantiation_token = a.get("instantiationToken").cloned().ok_or("no instantiationToken")?;
                }
                ("fmiModelDescription", "CoSimulation") => md.co_simulation = a,
                ("fmiModelDescription", "ModelExchange") => md.has_model_exchange = true,
                ("fmiModelDescription", "ScheduledExecution") => md.has_scheduled_execution = true,
                ("fmiModelDescription", "DefaultExperiment") => {
                    md.step_size =
                        a.get("stepSize").map(|s| s.parse().map_err(|e| format!("stepSize: {e}"))).transpose()?
                }
                ("LogCategories", "Category") => md.log_categories.push(a["name"].clone()),
                ("ModelVariables", element) => {
                    let ty = base_type(element).ok_or_else(|| format!("the harness reads no {element} variables"))?;
                    let causality: Causality = a.get("causality").map_or(Ok(Causality::Local), |c| c.parse())?;
                    let default_variability =
                        if ty == Ty::Real { Variability::Continuous } else { Variability::Discrete };
                    let variability = a.get("variability").map_or(Ok(default_variability), |c| c.parse())?;
                    md.vars.push(Var {
                        name: a.get("name").cloned().ok_or("a variable without a name")?,
                        vr: a.get("valueReference").ok_or("no valueReference")?.parse().map_err(|e| format!("{e}"))?,
                        causality,
                        variability,
                        ty,
                        type_name: element.to_string(),
                        start: a.get("start").cloned(),
                        unit: a.get("unit").cloned().unwrap_or_default(),
                    });
                }
                // String and Binary start values are child elements.
                ("String" | "Binary", "Start") => {
                    md.vars.last_mut().ok_or("Start outside a variable")?.start = a.get("value").cloned()
                }
                (_, "Dimension") if path.iter().any(|p| p == "ModelVariables") => {
                    return Err("array variables: the harness reads scalars only".into())
                }
                ("ModelStructure", "Output") => {
                    let vr = parse_vrs(&a["valueReference"])[0];
                    md.outputs.push((vr, a.get("dependencies").map(|d| parse_vrs(d))));
                }
                ("ModelStructure", "InitialUnknown") => md.initial_unknowns.push(parse_vrs(&a["valueReference"])[0]),
                ("ModelStructure", "ContinuousStateDerivative") => md.continuous_states += 1,
                ("ModelStructure", "EventIndicator") => md.event_indicators += 1,
                _ => {}
            }
            if !empty {
                path.push(name);
            }
        }
        if md.fmi_version.is_empty() {
            return Err("no <fmiModelDescription fmiVersion=...>".into());
        }
        Ok(md)
    }
}

/// One unpacked and loaded FMI 3.0 FMU.
pub struct Fmu3 {
    pub id: String,
    pub md: Md3,
    pub token: CString,
    pub vars: Vec<Var>,
    /// Value references of the inputs some output depends on directly (ModelStructure/Output).
    pub feedthrough_inputs: HashSet<u32>,
    /// `resourcePath`: the unpacked resources folder, with the trailing separator FMI 3.0 asks for.
    pub resource_path: CString,
    pub lib: f3::Fmi3Binding,
    pub so_path: PathBuf,
    pub root: PathBuf,
    // Last: the folder goes after the library is unloaded.
    _tmp: Option<tempfile::TempDir>,
}

impl Fmu3 {
    pub fn load_into(id: &str, root: PathBuf, tmp: Option<tempfile::TempDir>) -> Fmu3 {
        let path = fmu3_dir().join(format!("{id}.fmu"));
        let xml = unpack(&path, &root);
        let md = Md3::from_xml(&xml).unwrap_or_else(|e| panic!("{}: modelDescription.xml: {e}", path.display()));
        assert_eq!(md.fmi_version, "3.0", "{}: fmiVersion", path.display());
        let cs_id = md.co_simulation.get("modelIdentifier").map(String::as_str);
        assert_eq!(cs_id, Some(id), "{}: <CoSimulation modelIdentifier>", path.display());
        // The token is the FMI 2 GUID of the same build (one declaration, one identity).
        let entry = microrobot::registry::find(id).unwrap_or_else(|| panic!("{id} is not in the registry"));
        let guid = (entry.description)().guid;
        if md.instantiation_token != guid {
            missing(
                &path,
                &format!("stale: its instantiationToken {} is not this build's {guid}", md.instantiation_token),
            );
        }
        let platform = if cfg!(windows) { "x86_64-windows" } else { "x86_64-linux" };
        let so_path = root.join("binaries").join(platform).join(format!("{id}.{}", std::env::consts::DLL_EXTENSION));
        if !so_path.is_file() {
            missing(&path, &format!("has no binaries/{platform} library"));
        }
        let lib =
            unsafe { f3::Fmi3Binding::new(&so_path) }.unwrap_or_else(|e| panic!("{}: dlopen: {e}", so_path.display()));
        let vars = md.vars.clone();
        let inputs: Vec<u32> = vars.iter().filter(|v| v.causality == Causality::Input).map(|v| v.vr).collect();
        let mut feedthrough_inputs = HashSet::new();
        for (_, deps) in &md.outputs {
            // Absent: depends on all knowns.
            let deps = deps.clone().unwrap_or_else(|| inputs.clone());
            feedthrough_inputs.extend(deps.into_iter().filter(|vr| inputs.contains(vr)));
        }
        let sep = std::path::MAIN_SEPARATOR;
        let resource_path = CString::new(format!("{}{sep}resources{sep}", root.display())).unwrap();
        let token = CString::new(md.instantiation_token.clone()).unwrap();
        Fmu3 { id: id.to_string(), md, token, vars, feedthrough_inputs, resource_path, lib, so_path, root, _tmp: tmp }
    }

    /// A `<CoSimulation>` capability flag (absent: false).
    /// Whether modelDescription.xml has a `<ModelExchange>` element.
    pub fn offers_model_exchange(&self) -> bool {
        std::fs::read_to_string(self.root.join("modelDescription.xml")).is_ok_and(|x| x.contains("<ModelExchange"))
    }

    pub fn cap(&self, flag: &str) -> bool {
        self.md.co_simulation.get(flag).is_some_and(|v| v == "true")
    }

    pub fn max_output_derivative_order(&self) -> u32 {
        self.md.co_simulation.get("maxOutputDerivativeOrder").map_or(0, |v| v.parse().expect("an order"))
    }

    /// The FMI 3.0 type (element name) of the variable `vr`.
    pub fn type_of(&self, vr: u32) -> Option<&str> {
        self.vars.iter().find(|v| v.vr == vr).map(|v| v.type_name.as_str())
    }
}

impl Variables for Fmu3 {
    fn id(&self) -> &str {
        &self.id
    }
    fn vars(&self) -> &[Var] {
        &self.vars
    }
    fn step_size(&self) -> f64 {
        self.md.step_size.unwrap_or(1e-4)
    }
    fn feedthrough_inputs(&self) -> &HashSet<u32> {
        &self.feedthrough_inputs
    }
}

/// fmi3LogMessageCallback: records the message in the instance's sink. FMI 3.0 passes the
/// message as text (no format), so every entry counts as "%s".
unsafe extern "C" fn record_log3(
    env: *mut c_void,
    status: fmi3Status,
    category: *const c_char,
    message: *const c_char,
) {
    let _ = std::panic::catch_unwind(|| {
        // SAFETY: the harness passes a LogSink as every instance's environment.
        let sink = unsafe { &*(env as *const LogSink) };
        let entry = LogEntry {
            instance: sink.name.clone(),
            status,
            category: unsafe { text(category) },
            message: unsafe { text(message) },
            format_is_percent_s: true,
        };
        sink.push(entry);
    });
}

pub fn logger3() -> f3::fmi3LogMessageCallback {
    Some(record_log3)
}

/// The arguments of fmi3InstantiateCoSimulation the suites vary.
#[derive(Clone, Copy, Debug, Default)]
pub struct Options3 {
    pub logging_on: bool,
    pub event_mode_used: bool,
    pub early_return_allowed: bool,
}

/// What fmi3DoStep returned.
#[derive(Clone, Copy, Debug)]
pub struct StepOut {
    pub status: fmi3Status,
    pub event_handling_needed: bool,
    pub terminate_simulation: bool,
    pub early_return: bool,
    pub last_successful_time: f64,
}

/// A co-simulation instance with its own log; freed on drop.
pub struct Instance3<'a> {
    pub fmu: &'a Fmu3,
    pub c: fmi3Instance,
    pub sink: Box<LogSink>,
    pub options: Options3,
    /// The communication point the next doStep starts from.
    pub t: f64,
}

unsafe impl Send for Instance3<'_> {}

impl<'a> Instance3<'a> {
    pub fn new(fmu: &'a Fmu3, name: &str) -> Instance3<'a> {
        Self::with(fmu, name, Options3::default())
    }

    pub fn with(fmu: &'a Fmu3, name: &str, options: Options3) -> Instance3<'a> {
        Self::try_with(fmu, name, options)
            .unwrap_or_else(|log| panic!("{}: fmi3InstantiateCoSimulation returned NULL; log: {log:?}", fmu.id))
    }

    /// The instance, or the messages of a refused instantiation.
    pub fn try_with(fmu: &'a Fmu3, name: &str, options: Options3) -> Result<Instance3<'a>, Vec<LogEntry>> {
        let sink = Box::new(LogSink::new(name));
        let cname = CString::new(name).unwrap();
        let c = unsafe {
            fmu.lib.fmi3InstantiateCoSimulation(
                cname.as_ptr(),
                fmu.token.as_ptr(),
                fmu.resource_path.as_ptr(),
                false,
                options.logging_on,
                options.event_mode_used,
                options.early_return_allowed,
                null(),
                0,
                &*sink as *const LogSink as *mut c_void,
                logger3(),
                None,
            )
        };
        if c.is_null() {
            return Err(std::mem::take(&mut *sink.entries.lock().unwrap()));
        }
        Ok(Instance3 { fmu, c, sink, options, t: 0.0 })
    }

    pub fn lib(&self) -> &'a f3::Fmi3Binding {
        &self.fmu.lib
    }

    pub fn enter_init(&mut self, start: f64, stop: Option<f64>) -> fmi3Status {
        let s = unsafe {
            self.lib().fmi3EnterInitializationMode(self.c, false, 0.0, start, stop.is_some(), stop.unwrap_or(0.0))
        };
        if s == super::OK {
            self.t = start;
        }
        s
    }
    pub fn exit_init(&self) -> fmi3Status {
        unsafe { self.lib().fmi3ExitInitializationMode(self.c) }
    }
    pub fn enter_event_mode(&self) -> fmi3Status {
        unsafe { self.lib().fmi3EnterEventMode(self.c) }
    }
    pub fn enter_step_mode(&self) -> fmi3Status {
        unsafe { self.lib().fmi3EnterStepMode(self.c) }
    }
    pub fn terminate(&self) -> fmi3Status {
        unsafe { self.lib().fmi3Terminate(self.c) }
    }
    pub fn reset(&mut self) -> fmi3Status {
        let s = unsafe { self.lib().fmi3Reset(self.c) };
        if s == super::OK {
            self.t = 0.0;
        }
        s
    }
    /// EnterInitializationMode(0), the values, ExitInitializationMode (and EnterStepMode when
    /// the instance uses Event Mode): all must succeed.
    pub fn init_with(&mut self, values: &[(u32, f64)]) {
        let id = &self.fmu.id;
        assert_eq!(self.enter_init(0.0, None), super::OK, "{id}: fmi3EnterInitializationMode: {}", self.messages());
        for &(vr, v) in values {
            assert_eq!(self.set_f64(&[vr], &[v]), super::OK, "{id}: fmi3SetFloat64({vr}, {v}): {}", self.messages());
        }
        assert!(super::succeeded(self.exit_init()), "{id}: fmi3ExitInitializationMode: {}", self.messages());
        if self.options.event_mode_used {
            assert!(super::succeeded(self.enter_step_mode()), "{id}: fmi3EnterStepMode: {}", self.messages());
        }
    }
    pub fn do_step(&mut self, t: f64, h: f64) -> StepOut {
        let mut out = StepOut {
            status: super::FATAL,
            event_handling_needed: true,
            terminate_simulation: true,
            early_return: true,
            last_successful_time: f64::NAN,
        };
        out.status = unsafe {
            self.lib().fmi3DoStep(
                self.c,
                t,
                h,
                true,
                &mut out.event_handling_needed,
                &mut out.terminate_simulation,
                &mut out.early_return,
                &mut out.last_successful_time,
            )
        };
        if super::succeeded(out.status) {
            self.t = out.last_successful_time;
        }
        out
    }
    pub fn get_f64(&self, vrs: &[u32]) -> (fmi3Status, Vec<f64>) {
        let mut v = vec![f64::from_bits(0x7ff4_dead_beef_0000); vrs.len()];
        let s = unsafe { self.lib().fmi3GetFloat64(self.c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr(), v.len()) };
        (s, v)
    }
    pub fn set_f64(&self, vrs: &[u32], values: &[f64]) -> fmi3Status {
        assert_eq!(vrs.len(), values.len());
        unsafe { self.lib().fmi3SetFloat64(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr(), values.len()) }
    }
    /// GetFloat64 that must succeed.
    pub fn f64s(&self, vrs: &[u32]) -> Vec<f64> {
        let (s, v) = self.get_f64(vrs);
        assert_eq!(s, super::OK, "{}: fmi3GetFloat64: {}", self.fmu.id, self.messages());
        v
    }
    pub fn free(mut self) {
        unsafe { self.lib().fmi3FreeInstance(self.c) };
        self.c = null_mut();
    }
}

impl Drop for Instance3<'_> {
    fn drop(&mut self) {
        if !self.c.is_null() {
            unsafe { self.fmu.lib.fmi3FreeInstance(self.c) };
        }
    }
}

impl Api for Fmu3 {
    type Inst<'a> = Instance3<'a>;
    const VERSION: &'static str = "FMI 3.0";
    fn load_into(id: &str, root: PathBuf, tmp: Option<tempfile::TempDir>) -> Self {
        Fmu3::load_into(id, root, tmp)
    }
    fn instance(&self, name: &str) -> Instance3<'_> {
        Instance3::new(self, name)
    }
    fn refused_instantiation_is_null(&self) -> bool {
        let c = unsafe {
            self.lib.fmi3InstantiateCoSimulation(
                c"x".as_ptr(),
                c"{not the token}".as_ptr(),
                null(),
                false,
                false,
                false,
                false,
                null(),
                0,
                null_mut(),
                None,
                None,
            )
        };
        c.is_null()
    }
}

impl<'a> Sim for Instance3<'a> {
    type Fmu = Fmu3;
    fn fmu(&self) -> &Fmu3 {
        self.fmu
    }
    fn sink(&self) -> &LogSink {
        &self.sink
    }
    fn init(&mut self) {
        self.init_with(&[])
    }
    fn step(&mut self, h: f64) {
        let t = self.t;
        let out = self.do_step(t, h);
        let id = &self.fmu.id;
        assert!(
            super::succeeded(out.status),
            "{id}: fmi3DoStep({t}, {h}) = {}: {}",
            status_name3(out.status),
            self.messages()
        );
        assert!(!out.early_return && !out.event_handling_needed && !out.terminate_simulation, "{id}: {out:?}");
        assert_eq!(out.last_successful_time, t + h, "{id}: lastSuccessfulTime");
    }
    fn terminate(&mut self) -> u32 {
        Instance3::terminate(self)
    }
    fn time(&self) -> f64 {
        self.t
    }
    fn exit_init(&mut self) -> u32 {
        Instance3::exit_init(self)
    }
    fn reset(&mut self) -> u32 {
        Instance3::reset(self)
    }
    fn do_step_at(&mut self, t: f64, h: f64) -> (u32, Result<(), String>) {
        let out = self.do_step(t, h);
        let flags = (out.early_return, out.event_handling_needed, out.terminate_simulation);
        let wrong =
            super::succeeded(out.status) && (out.last_successful_time != t + h || flags != (false, false, false));
        (out.status, if wrong { Err(format!("fmi3DoStep({t}, {h}) returned {out:?}")) } else { Ok(()) })
    }
    fn get_real(&self, vrs: &[u32]) -> (u32, Vec<f64>) {
        self.get_f64(vrs)
    }
    fn set_real(&self, vrs: &[u32], values: &[f64]) -> u32 {
        self.set_f64(vrs, values)
    }
    fn reals(&self, vrs: &[u32]) -> Vec<f64> {
        self.f64s(vrs)
    }
    fn set_debug_logging_raw(&self, on: bool, categories: &[*const c_char]) -> u32 {
        let p = if categories.is_empty() { null() } else { categories.as_ptr() };
        unsafe { self.fmu.lib.fmi3SetDebugLogging(self.c, on, categories.len(), p) }
    }
    fmu_state_calls!(
        fmi3GetFMUState,
        fmi3SetFMUState,
        fmi3FreeFMUState,
        fmi3SerializedFMUStateSize,
        fmi3SerializeFMUState,
        fmi3DeserializeFMUState
    );
    fn free_now(&mut self) {
        unsafe { self.fmu.lib.fmi3FreeInstance(self.c) };
        self.c = null_mut();
    }
    fn calls_after_free(&mut self) -> Vec<u32> {
        let (lib, c) = (&self.fmu.lib, self.c);
        self.free_now();
        let mut v = 0.0;
        let (mut event, mut terminate, mut early, mut last) = (false, false, false, 0.0);
        unsafe {
            let statuses = vec![
                lib.fmi3GetFloat64(c, [0].as_ptr(), 1, &mut v, 1),
                lib.fmi3DoStep(c, 0.0, 1e-5, true, &mut event, &mut terminate, &mut early, &mut last),
                lib.fmi3Terminate(c),
            ];
            lib.fmi3FreeInstance(c);
            statuses
        }
    }
}

/// The FMI 3.0 co-simulation states (FMI 3.0.2 sections 3.3 "State Machine and Semantics" and
/// 4.2 "State Machine for Co-Simulation") an instance of our FMUs can be in. Configuration and
/// Reconfiguration Mode need structural parameters and Intermediate Update Mode the FMU's
/// callback: our FMUs have neither, so no call reaches them. There is no error state: "If any
/// function called in super state FMU State Settable returns fmi3Error, the FMU enters state
/// Terminated."
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum State3 {
    Instantiated,
    InitializationMode,
    EventMode,
    StepMode,
    Terminated,
}

/// The states the suites drive instances into; Event Mode only where the FMU declares
/// `hasEventMode` (its instances are then made with eventModeUsed).
pub fn reachable3(fmu: &Fmu3) -> Vec<State3> {
    use State3::*;
    let mut states = vec![Instantiated, InitializationMode, StepMode, Terminated];
    if fmu.cap("hasEventMode") {
        states.insert(2, EventMode);
    }
    states
}

/// How an instance was driven into its state: Terminated by fmi3Terminate or by an fmi3Error.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Way {
    Legal,
    ByError,
}

impl Instance3<'_> {
    /// Drives a freshly instantiated instance into `state`.
    pub fn drive(&mut self, state: State3, way: Way) {
        use State3::*;
        let id = self.fmu.id.clone();
        match (state, way) {
            (Instantiated, _) => {}
            (InitializationMode, _) => {
                assert_eq!(self.enter_init(0.0, None), super::OK, "{id}: enter: {}", self.messages());
            }
            (EventMode, _) => {
                assert!(self.options.event_mode_used, "{id}: Event Mode needs an instance with eventModeUsed");
                self.drive(InitializationMode, way);
                assert_eq!(self.exit_init(), super::OK, "{id}: exit into Event Mode: {}", self.messages());
            }
            (StepMode, _) => {
                self.init_with(&[]);
                let h = self.fmu.step_size();
                Sim::step(self, h);
            }
            (Terminated, Way::Legal) => {
                self.drive(StepMode, way);
                assert_eq!(self.terminate(), super::OK, "{id}: terminate: {}", self.messages());
            }
            (Terminated, Way::ByError) => {
                self.drive(StepMode, Way::Legal);
                let t = self.t;
                assert_eq!(self.do_step(t, -1.0).status, super::ERROR, "{id}: doStep with h < 0 must fail");
            }
        }
        self.clear_log();
    }

    /// Whether the instance behaves as in `state`, by calls legal there and nowhere else among
    /// the reachable states. It changes the state: the last thing a case does.
    pub fn verify_state(&mut self, state: State3) -> Result<(), String> {
        use State3::*;
        let lib = self.lib();
        let c = self.c;
        let (what, s) = match state {
            Instantiated => ("fmi3EnterInitializationMode", self.enter_init(0.0, None)),
            InitializationMode => {
                // Writable (not Terminated), no fmi3Terminate (not Step Mode), no
                // fmi3EnterInitializationMode (not Instantiated), each probe from the same FMU
                // state; fmi3ExitInitializationMode may fail on the values set.
                let mut saved = null_mut();
                assert_eq!(self.get_fmu_state(&mut saved), super::OK, "{}: {}", self.fmu.id, self.messages());
                let set = unsafe { lib.fmi3SetFloat64(c, null(), 0, null(), 0) };
                let terminate = self.terminate();
                assert_eq!(self.set_fmu_state(saved), super::OK);
                let enter = self.enter_init(0.0, None);
                assert_eq!(self.free_fmu_state(&mut saved), super::OK);
                let log = self.messages();
                return if (set, terminate, enter) == (super::OK, super::ERROR, super::ERROR) {
                    Ok(())
                } else {
                    let [s, t, e] = [set, terminate, enter].map(status_name3);
                    Err(format!("fmi3SetFloat64(n = 0) {s}, fmi3Terminate {t}, fmi3EnterInitializationMode {e}: {log}"))
                };
            }
            EventMode => ("fmi3EnterStepMode", self.enter_step_mode()),
            StepMode => {
                // fmi3Terminate is also legal in Event Mode: rule that out first.
                let in_event_mode = self.options.event_mode_used && self.enter_step_mode() == super::OK;
                if in_event_mode {
                    return Err("in Event Mode (fmi3EnterStepMode succeeded)".into());
                }
                ("fmi3Terminate", self.terminate())
            }
            Terminated => {
                let get = unsafe { lib.fmi3GetFloat64(c, null(), 0, null_mut(), 0) };
                if get != super::OK {
                    self.clear_log();
                    return Err(format!("fmi3GetFloat64(n = 0) returned {}", status_name3(get)));
                }
                let set = unsafe { lib.fmi3SetFloat64(c, null(), 0, null(), 0) };
                let log = self.messages();
                return if set == super::ERROR {
                    Ok(())
                } else {
                    Err(format!("fmi3SetFloat64(n = 0) returned {}, not fmi3Error: {log}", status_name3(set)))
                };
            }
        };
        let log = self.messages();
        if super::succeeded(s) {
            Ok(())
        } else {
            Err(format!("{what}, legal in {state:?}, returned {}: {log}", status_name3(s)))
        }
    }
}

/// The export layer's state table (`fmi_export::ffi3::ALLOWED_STATES_FMI3`): the row of `f` as
/// the names of its machine states (`StepComplete` is FMI 3.0's Step Mode, `Error` the state a
/// failed call leaves an instance in), None where `f` has no row.
pub fn layer_row(f: &str) -> Option<Vec<String>> {
    let (_, states) = fmi_export::ffi3::ALLOWED_STATES_FMI3.iter().find(|(n, _)| *n == f)?;
    Some(states.iter().map(|m| format!("{m:?}")).collect())
}

/// The layer's machine state (by name) that an instance driven to `state` (by `way`) is in.
pub fn layer_machine(state: State3, way: Way) -> &'static str {
    match (state, way) {
        (State3::Instantiated, _) => "Instantiated",
        (State3::InitializationMode, _) => "InitializationMode",
        (State3::EventMode, _) => "EventMode",
        (State3::StepMode, _) => "StepComplete",
        (State3::Terminated, Way::Legal) => "Terminated",
        (State3::Terminated, Way::ByError) => "Error",
    }
}

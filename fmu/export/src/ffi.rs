//! The FMI 2.0 co-simulation C API over a safe `FmuModel`. All of the FMUs' `unsafe` code lives
//! here (the models only carry the `unsafe impl Variables` that `fmu_variables!` writes). Every export checks its pointers before use, runs under `catch_unwind` (a panic becomes
//! fmi2Fatal plus a log line), and enforces the FMI 2.0 CS state machine.
//!
//! Error policy: a call that is rejected (illegal call sequence, null or invalid argument,
//! unknown value reference, variable not settable now, unsupported function) returns fmi2Error
//! and changes nothing. A failure of the model itself (parameters refused when leaving
//! Initialization Mode, a NaN input at doStep, a non-finite output) returns fmi2Error and moves
//! the instance to the Error state, from which fmi2Reset, fmi2SetFMUstate or fmi2FreeInstance
//! lead on, as the standard says.
//!
//! # Safety
//! The `pub unsafe fn`s are the bodies of the exported fmi2 functions; each has the contract the
//! FMI 2.0 standard gives that function (pointers valid for the sizes passed), which is all a C
//! caller can promise. Everything that can be checked (null pointers, foreign or freed
//! instances, states this instance did not make) is checked.
#![allow(clippy::missing_safety_doc)]

use crate::{description, Causality, FmuModel, InstanceContext, Messages, VarType, Variables};
use fmi_sys::fmi2 as f;
use serde::{Deserialize, Serialize};
use std::any::TypeId;
use std::cell::RefCell;
use std::collections::HashSet;
use std::ffi::{c_char, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::PathBuf;

pub use f::{
    fmi2Boolean, fmi2Byte, fmi2CallbackFunctions, fmi2Component, fmi2FMUstate, fmi2Integer, fmi2Real, fmi2Status,
    fmi2StatusKind, fmi2String, fmi2Type, fmi2ValueReference,
};

const OK: fmi2Status = f::fmi2Status_fmi2OK;
const WARNING: fmi2Status = f::fmi2Status_fmi2Warning;
const DISCARD: fmi2Status = f::fmi2Status_fmi2Discard;
const ERROR: fmi2Status = f::fmi2Status_fmi2Error;
const FATAL: fmi2Status = f::fmi2Status_fmi2Fatal;

/// Marks memory that is one of our live instances (cleared on free).
const COOKIE: u64 = 0x6d69_6372_6f62_6f74; // "microbot"
// Version 2: the PositionController state no longer holds its resources folder.
// Version 3: the VibrationMotor's model holds its start values (theta_start, omega_start).
const STATE_MAGIC: &[u8; 8] = b"MRFMUst\x03";

/// The FMI 2.0 co-simulation states this implementation can be in. doStep is synchronous, so
/// stepInProgress and stepCanceled never occur.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[repr(u8)]
pub enum Machine {
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    Terminated,
    Error,
    Fatal,
}
use Machine::*;

/// A set of machine states, one bit each: the hot calls test membership with one AND.
#[derive(Clone, Copy)]
struct States(u8);

impl States {
    const fn of(list: &[Machine]) -> States {
        let mut bits = 0u8;
        let mut i = 0;
        while i < list.len() {
            bits |= 1 << list[i] as u8;
            i += 1;
        }
        States(bits)
    }
    #[inline(always)]
    fn contains(self, m: Machine) -> bool {
        self.0 & (1 << m as u8) != 0
    }
}

/// Log categories, in `LOG_CATEGORIES` order.
#[derive(Clone, Copy)]
enum Cat {
    Events = 0,
    Warning = 1,
    Error = 2,
    Fatal = 3,
    All = 4,
}

/// Everything that makes up an instance's FMU state besides the host's callbacks.
#[derive(Clone, Serialize, Deserialize)]
struct Snapshot<M> {
    model: M,
    machine: Machine,
    time: f64,
    stop_time: Option<f64>,
    outputs_stale: bool,
}

#[repr(C)]
pub struct Instance<M: FmuModel> {
    cookie: u64,
    /// Which model made this instance: a handle of another FMU's model is refused. `TypeId` is
    /// one value per type in every build profile (a function's address is not, across codegen units).
    model_type: TypeId,
    name: CString,
    logger: f::fmi2CallbackLogger,
    environment: f::fmi2ComponentEnvironment,
    /// Enabled flags per category; errors and fatal messages are always passed on.
    log_enabled: [bool; 5],
    context: InstanceContext,
    live: Snapshot<M>,
    /// Strings handed out by the last fmi2GetString, valid until the next call.
    strings: Vec<CString>,
    /// FMU states this instance allocated and has not freed.
    states: HashSet<usize>,
    /// Real inputs some output depends on directly (ModelStructure), by value reference.
    feedthrough_inputs: Vec<u32>,
}

/// The Real inputs that at least one output lists in its dependencies.
fn feedthrough_inputs<M: FmuModel>() -> Vec<u32> {
    let decls = M::Vars::declarations();
    decls
        .iter()
        .filter(|d| d.causality == Causality::Input && d.var_type == VarType::Real)
        .filter(|d| decls.iter().any(|o| o.depends_on.contains(&d.name)))
        .map(|d| d.value_reference)
        .collect()
}

thread_local! {
    static LAST_PANIC: RefCell<Option<String>> = const { RefCell::new(None) };
}

/// Installs (once per shared library) a panic hook that records the message instead of printing
/// it: an FMU never writes to stdout or stderr. This library has its own copy of std, so the
/// host's panic hook is untouched.
fn install_panic_hook() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        std::panic::set_hook(Box::new(|info| {
            let text = info.to_string();
            let _ = LAST_PANIC.try_with(|p| *p.borrow_mut() = Some(text));
        }))
    });
}

impl<M: FmuModel> Instance<M> {
    fn log(&self, status: fmi2Status, category: Cat, message: &str) {
        let always = matches!(category, Cat::Error | Cat::Fatal);
        if !(always || self.log_enabled[category as usize] || self.log_enabled[Cat::All as usize]) {
            return;
        }
        let Some(logger) = self.logger else { return };
        let category = crate::LOG_CATEGORIES[category as usize].0;
        let category = CString::new(category).unwrap_or_default();
        let message = CString::new(message.replace('\0', " ")).unwrap_or_default();
        // The message goes in as the argument of "%s": importers need not expand varargs of ours.
        unsafe {
            logger(self.environment, self.name.as_ptr(), status, category.as_ptr(), c"%s".as_ptr(), message.as_ptr())
        };
    }

    fn error(&self, message: &str) -> fmi2Status {
        self.log(ERROR, Cat::Error, message);
        ERROR
    }

    // Error paths of the hot calls, kept out of line so the calls themselves stay small.
    #[cold]
    #[inline(never)]
    fn null_arrays(&self, call: &str, n: usize) -> fmi2Status {
        self.error(&format!("{call}: vr or value is NULL with nvr = {n}"))
    }

    #[cold]
    #[inline(never)]
    fn bad_reference(&self, call: &str, vr: u32, ty: VarType) -> fmi2Status {
        self.error(&format!("{call}: {}", not_declared::<M>(vr, ty)))
    }

    /// Why fmi2SetReal refused `vr`: not a Real, or not settable in this state.
    #[cold]
    #[inline(never)]
    fn set_refused(&self, call: &str, vr: u32) -> fmi2Status {
        match M::Vars::declaration(vr) {
            Some(d) if d.var_type == VarType::Real => self.not_settable_now(call, vr),
            _ => self.bad_reference(call, vr, VarType::Real),
        }
    }

    #[cold]
    #[inline(never)]
    fn not_settable_now(&self, call: &str, vr: u32) -> fmi2Status {
        let d = &M::Vars::declarations()[vr as usize];
        self.error(&format!("{call}: {}", not_settable(d, self.live.machine)))
    }

    #[cold]
    #[inline(never)]
    fn step_refused(&self, t: f64, h: f64) -> fmi2Status {
        let time = self.live.time;
        if !(h > 0.0 && h.is_finite()) {
            return self.error(&format!("fmi2DoStep: communicationStepSize {h} must be a finite number > 0"));
        }
        let on_time = (t - time).abs() <= step_tolerance(time, h); // false for NaN
        if !on_time {
            return self.error(&format!("fmi2DoStep: currentCommunicationPoint {t} does not match the FMU's time {time}"));
        }
        let stop = self.live.stop_time.unwrap_or(f64::NAN);
        self.error(&format!("fmi2DoStep: step to {} goes past stopTime {stop}", t + h))
    }

    #[cold]
    #[inline(never)]
    fn step_not_allowed(&self, why: String) -> fmi2Status {
        self.error(&format!("fmi2DoStep: {why}"))
    }

    #[cold]
    #[inline(never)]
    fn step_failed(&mut self, t: f64, why: Result<&str, String>) -> fmi2Status {
        match why {
            Ok(input) => self.fail(&format!("fmi2DoStep: input {input} is NaN or infinite at t = {t}")),
            Err(e) => self.fail(&format!("fmi2DoStep at t = {t}: {e}")),
        }
    }

    /// The model failed: log, enter the Error state.
    fn fail(&mut self, message: &str) -> fmi2Status {
        self.live.machine = Error;
        self.error(message)
    }

    #[inline(always)]
    fn trace(&self, call: &str) {
        if self.log_enabled[Cat::All as usize] {
            self.trace_call(call);
        }
    }

    #[cold]
    #[inline(never)]
    fn trace_call(&self, call: &str) {
        self.log(OK, Cat::All, &format!("{call} in state {:?}", self.live.machine));
    }

    #[inline(always)]
    fn require(&self, call: &str, allowed: States) -> Result<(), fmi2Status> {
        self.trace(call);
        if allowed.contains(self.live.machine) {
            Ok(())
        } else {
            Err(self.illegal(call))
        }
    }

    #[cold]
    #[inline(never)]
    fn illegal(&self, call: &str) -> fmi2Status {
        self.error(&format!("{call}: illegal call sequence: not allowed in state {:?}", self.live.machine))
    }

    #[inline(always)]
    fn pass_on(&self, messages: Messages) -> fmi2Status {
        if messages.is_empty() {
            return OK;
        }
        self.pass_on_messages(messages)
    }

    #[cold]
    #[inline(never)]
    fn pass_on_messages(&self, messages: Messages) -> fmi2Status {
        for e in &messages.events {
            self.log(OK, Cat::Events, e);
        }
        for w in &messages.warnings {
            self.log(WARNING, Cat::Warning, w);
        }
        if messages.warnings.is_empty() {
            OK
        } else {
            WARNING
        }
    }

    /// The first parameter, or input that an output depends on directly, that is NaN or
    /// infinite, by its FMI name. Inputs without feedthrough are checked at doStep.
    fn non_finite_known(&self) -> Option<(&'static str, &'static str)> {
        let vars = self.live.model.vars();
        let parameter = [Causality::Parameter, Causality::TunableParameter]
            .into_iter()
            .find_map(|c| vars.first_non_finite(c))
            .map(|name| ("parameter", name));
        parameter.or_else(|| {
            self.feedthrough_inputs
                .iter()
                .find(|&&vr| !vars.get_real(vr).is_none_or(f64::is_finite))
                .and_then(|&vr| M::Vars::declaration(vr))
                .map(|d| ("input", d.name))
        })
    }

    /// Brings outputs up to date with the inputs and parameters before they are read. A NaN
    /// or infinite input refuses the read (its outputs cannot be computed); the state is kept.
    #[inline(always)]
    fn refresh_outputs(&mut self, call: &str) -> Result<(), fmi2Status> {
        if !self.live.outputs_stale || !matches!(self.live.machine, InitializationMode | StepComplete) {
            return Ok(());
        }
        self.recompute_outputs(call)
    }

    #[inline(never)]
    fn recompute_outputs(&mut self, call: &str) -> Result<(), fmi2Status> {
        if let Some((kind, name)) = self.non_finite_known() {
            return Err(self.error(&format!(
                "{call}: {kind} {name} is NaN or infinite, so the outputs cannot be computed"
            )));
        }
        if self.live.machine == InitializationMode {
            let mut messages = Messages::default();
            if let Err(e) = self.live.model.initialize_checked(self.live.time, &mut messages) {
                return Err(self.error(&format!("{call}: outputs cannot be computed: {e}")));
            }
        }
        self.live.model.calculate_outputs();
        self.live.outputs_stale = false;
        self.check_outputs_finite(call)
    }

    #[inline(always)]
    fn check_outputs_finite(&mut self, call: &str) -> Result<(), fmi2Status> {
        match self.live.model.vars().first_non_finite(Causality::Output) {
            None => Ok(()),
            Some(name) => Err(self.output_not_finite(call, name)),
        }
    }

    #[cold]
    #[inline(never)]
    fn output_not_finite(&mut self, call: &str, name: &str) -> fmi2Status {
        self.fail(&format!("{call}: output {name} is not finite at t = {}; the model cannot continue", self.live.time))
    }
}

/// The instance behind `c`, if `c` is one of ours for this model.
#[inline(always)]
unsafe fn instance<'a, M: FmuModel>(c: fmi2Component) -> Option<&'a mut Instance<M>> {
    let p = c as *mut Instance<M>;
    if p.is_null() || !(p as usize).is_multiple_of(std::mem::align_of::<Instance<M>>()) {
        return None;
    }
    let inst = unsafe { &mut *p };
    (inst.cookie == COOKIE && inst.model_type == TypeId::of::<M>()).then_some(inst)
}

fn panic_message(payload: Box<dyn std::any::Any + Send>) -> String {
    LAST_PANIC.with(|p| p.borrow_mut().take()).unwrap_or_else(|| {
        payload
            .downcast_ref::<&str>()
            .map(|s| s.to_string())
            .or_else(|| payload.downcast_ref::<String>().cloned())
            .unwrap_or_else(|| "unknown panic".into())
    })
}

/// Runs `body` on the instance behind `c` under catch_unwind.
#[inline(always)]
fn with_instance<M: FmuModel>(
    c: fmi2Component,
    call: &str,
    body: impl FnOnce(&mut Instance<M>) -> fmi2Status,
) -> fmi2Status {
    let Some(inst) = (unsafe { instance::<M>(c) }) else { return ERROR };
    let raw: *mut Instance<M> = inst;
    match catch_unwind(AssertUnwindSafe(|| body(unsafe { &mut *raw }))) {
        Ok(status) => status,
        Err(payload) => unsafe { panicked(&mut *raw, call, payload) },
    }
}

#[cold]
#[inline(never)]
fn panicked<M: FmuModel>(inst: &mut Instance<M>, call: &str, payload: Box<dyn std::any::Any + Send>) -> fmi2Status {
    inst.live.machine = Fatal;
    let message = panic_message(payload);
    inst.log(FATAL, Cat::Fatal, &format!("{call}: internal error, instance unusable: {message}"));
    FATAL
}

unsafe fn c_str<'a>(p: *const c_char) -> Option<&'a str> {
    if p.is_null() {
        None
    } else {
        unsafe { CStr::from_ptr(p) }.to_str().ok()
    }
}

/// A slice from a C array; `n == 0` needs no pointer, otherwise a null pointer is refused.
#[inline(always)]
unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() {
        None
    } else {
        Some(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

#[inline(always)]
unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if p.is_null() {
        None
    } else {
        Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}

/// `fmuResourceLocation` as a folder: a `file:` URI (any form the `url` crate reads, with
/// percent-encoding) or, leniently, a plain absolute path.
pub fn resource_dir(location: &str) -> Result<PathBuf, String> {
    match url::Url::parse(location) {
        Ok(u) if u.scheme() == "file" => {
            u.to_file_path().map_err(|_| format!("fmuResourceLocation {location:?} is not a local file URI"))
        }
        Ok(u) => Err(format!("fmuResourceLocation {location:?} has scheme {:?}, expected file", u.scheme())),
        Err(_) if location.starts_with('/') => Ok(PathBuf::from(location)),
        Err(e) => Err(format!("fmuResourceLocation {location:?} is not a URI: {e}")),
    }
}

pub fn get_types_platform() -> fmi2String {
    c"default".as_ptr()
}

pub fn get_version() -> fmi2String {
    c"2.0".as_ptr()
}

/// fmi2Instantiate: NULL, with a log line where a logger was given, on any bad argument.
pub unsafe fn instantiate<M: FmuModel>(
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    guid: fmi2String,
    resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    install_panic_hook();
    let result = catch_unwind(AssertUnwindSafe(|| {
        if functions.is_null() {
            return std::ptr::null_mut();
        }
        let functions = unsafe { &*functions };
        let Some(logger) = functions.logger else { return std::ptr::null_mut() };
        let name = unsafe { c_str(instance_name) }.unwrap_or("");
        let say = |message: &str| {
            let name = CString::new(name).unwrap_or_default();
            let message = CString::new(message).unwrap_or_default();
            unsafe {
                logger(
                    functions.componentEnvironment,
                    name.as_ptr(),
                    ERROR,
                    c"logStatusError".as_ptr(),
                    c"%s".as_ptr(),
                    message.as_ptr(),
                )
            };
            std::ptr::null_mut()
        };
        let id = M::info().model_identifier;
        if name.is_empty() {
            return say(&format!("fmi2Instantiate: {id}: the instance name is missing or empty"));
        }
        if fmu_type != f::fmi2Type_fmi2CoSimulation {
            return say(&format!("fmi2Instantiate: {id} is a co-simulation FMU; model exchange is not supported"));
        }
        let expected = description::guid::<M>();
        match unsafe { c_str(guid) } {
            Some(g) if g == expected => {}
            g => {
                return say(&format!(
                    "fmi2Instantiate: GUID {g:?} does not match this {id} binary's {expected}: \
                     the modelDescription.xml belongs to another build"
                ))
            }
        }
        let mut warnings = Vec::new();
        let resource_dir = match unsafe { c_str(resource_location) } {
            None if resource_location.is_null() => None,
            None => {
                warnings.push("fmuResourceLocation is not valid UTF-8; resources are unavailable".to_string());
                None
            }
            Some(loc) => match resource_dir(loc) {
                Ok(p) => Some(p),
                Err(e) => {
                    warnings.push(format!("{e}; resources are unavailable"));
                    None
                }
            },
        };
        let context = InstanceContext { instance_name: name.to_string(), resource_dir };
        let model = M::new(&context);
        let on = logging_on != 0;
        let inst = Box::new(Instance::<M> {
            cookie: COOKIE,
            model_type: TypeId::of::<M>(),
            name: CString::new(name).unwrap_or_default(),
            logger: functions.logger,
            environment: functions.componentEnvironment,
            log_enabled: [on, true, true, true, on],
            context,
            live: Snapshot { model, machine: Instantiated, time: 0.0, stop_time: None, outputs_stale: true },
            strings: Vec::new(),
            states: HashSet::new(),
            feedthrough_inputs: feedthrough_inputs::<M>(),
        });
        for w in &warnings {
            inst.log(WARNING, Cat::Warning, w);
        }
        Box::into_raw(inst) as fmi2Component
    }));
    result.unwrap_or(std::ptr::null_mut())
}

pub unsafe fn free_instance<M: FmuModel>(c: fmi2Component) {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        let Some(inst) = (unsafe { instance::<M>(c) }) else { return };
        inst.trace("fmi2FreeInstance");
        inst.cookie = 0;
        for state in inst.states.drain() {
            drop(unsafe { Box::from_raw(state as *mut Snapshot<M>) });
        }
        drop(unsafe { Box::from_raw(inst as *mut Instance<M>) });
    }));
}

pub unsafe fn set_debug_logging<M: FmuModel>(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    n: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    with_instance::<M>(c, "fmi2SetDebugLogging", |inst| {
        if let Err(s) = inst.require("fmi2SetDebugLogging", STATEFUL) {
            return s;
        }
        let Some(names) = (unsafe { slice(categories, n) }) else {
            return inst.error("fmi2SetDebugLogging: categories is NULL but nCategories > 0");
        };
        let known: Vec<&str> = crate::LOG_CATEGORIES.iter().map(|c| c.0).collect();
        let mut chosen = Vec::with_capacity(n);
        for &p in names {
            match unsafe { c_str(p) }.and_then(|s| known.iter().position(|k| *k == s)) {
                Some(i) => chosen.push(i),
                None => {
                    let shown = unsafe { c_str(p) }.unwrap_or("<NULL or not UTF-8>");
                    return inst.error(&format!(
                        "fmi2SetDebugLogging: unknown log category {shown:?}; known: {}",
                        known.join(", ")
                    ));
                }
            }
        }
        let on = logging_on != 0;
        if chosen.is_empty() {
            inst.log_enabled = [on; 5];
        } else {
            for i in chosen {
                inst.log_enabled[i] = on;
            }
        }
        OK
    })
}

pub unsafe fn setup_experiment<M: FmuModel>(
    c: fmi2Component,
    _tolerance_defined: fmi2Boolean,
    _tolerance: fmi2Real,
    start_time: fmi2Real,
    stop_time_defined: fmi2Boolean,
    stop_time: fmi2Real,
) -> fmi2Status {
    with_instance::<M>(c, "fmi2SetupExperiment", |inst| {
        if let Err(s) = inst.require("fmi2SetupExperiment", const { States::of(&[Instantiated]) }) {
            return s;
        }
        if !start_time.is_finite() {
            return inst.error(&format!("fmi2SetupExperiment: startTime {start_time} is not finite"));
        }
        let stop = (stop_time_defined != 0).then_some(stop_time);
        if let Some(stop) = stop {
            if stop.is_nan() || stop < start_time {
                return inst.error(&format!("fmi2SetupExperiment: stopTime {stop} is before startTime {start_time}"));
            }
        }
        inst.live.time = start_time;
        inst.live.stop_time = stop;
        OK
    })
}

pub unsafe fn enter_initialization_mode<M: FmuModel>(c: fmi2Component) -> fmi2Status {
    with_instance::<M>(c, "fmi2EnterInitializationMode", |inst| {
        if let Err(s) = inst.require("fmi2EnterInitializationMode", const { States::of(&[Instantiated]) }) {
            return s;
        }
        inst.live.machine = InitializationMode;
        inst.live.outputs_stale = true;
        OK
    })
}

pub unsafe fn exit_initialization_mode<M: FmuModel>(c: fmi2Component) -> fmi2Status {
    with_instance::<M>(c, "fmi2ExitInitializationMode", |inst| {
        if let Err(s) = inst.require("fmi2ExitInitializationMode", const { States::of(&[InitializationMode]) }) {
            return s;
        }
        if let Some((kind, name)) = inst.non_finite_known() {
            return inst.fail(&format!("fmi2ExitInitializationMode: {kind} {name} is NaN or infinite"));
        }
        let mut messages = Messages::default();
        if let Err(e) = inst.live.model.initialize_checked(inst.live.time, &mut messages) {
            inst.pass_on(messages);
            return inst.fail(&format!("fmi2ExitInitializationMode: {e}"));
        }
        inst.live.model.calculate_outputs();
        inst.live.outputs_stale = false;
        if let Err(s) = inst.check_outputs_finite("fmi2ExitInitializationMode") {
            return s;
        }
        inst.live.machine = StepComplete;
        inst.pass_on(messages)
    })
}

pub unsafe fn terminate<M: FmuModel>(c: fmi2Component) -> fmi2Status {
    with_instance::<M>(c, "fmi2Terminate", |inst| {
        if let Err(s) = inst.require("fmi2Terminate", const { States::of(&[StepComplete, StepFailed]) }) {
            return s;
        }
        inst.live.machine = Terminated;
        OK
    })
}

pub unsafe fn reset<M: FmuModel>(c: fmi2Component) -> fmi2Status {
    with_instance::<M>(c, "fmi2Reset", |inst| {
        if let Err(s) = inst.require("fmi2Reset", STATEFUL) {
            return s;
        }
        inst.live = Snapshot {
            model: M::new(&inst.context),
            machine: Instantiated,
            time: 0.0,
            stop_time: None,
            outputs_stale: true,
        };
        OK
    })
}

const READABLE: States = States::of(&[InitializationMode, StepComplete, StepFailed, Terminated, Error]);

/// The declaration behind `vr`, if it exists and has type `ty`.
#[inline(always)]
fn declared<M: FmuModel>(vr: u32, ty: VarType) -> Option<&'static crate::VariableDecl> {
    M::Vars::declaration(vr).filter(|d| d.var_type == ty)
}

/// Why `vr` is not a variable of type `ty`.
#[cold]
#[inline(never)]
fn not_declared<M: FmuModel>(vr: u32, ty: VarType) -> String {
    match M::Vars::declaration(vr) {
        Some(d) => format!("value reference {vr} ({}) is a {:?}, not a {ty:?}", d.name, d.var_type),
        None => format!("unknown value reference {vr}"),
    }
}

/// Reads `n` values of type `ty` through `read` after refreshing outputs.
unsafe fn get_values<M: FmuModel, T>(
    c: fmi2Component,
    call: &'static str,
    ty: VarType,
    vr: *const fmi2ValueReference,
    n: usize,
    values: *mut T,
    read: impl Fn(&mut Instance<M>, u32, &mut T),
) -> fmi2Status {
    with_instance::<M>(c, call, |inst| {
        if let Err(s) = inst.require(call, READABLE) {
            return s;
        }
        let (Some(vrs), Some(out)) = (unsafe { slice(vr, n) }, unsafe { slice_mut(values, n) }) else {
            return inst.error(&format!("{call}: vr or value is NULL with nvr = {n}"));
        };
        if let Some(&r) = vrs.iter().find(|&&r| declared::<M>(r, ty).is_none()) {
            return inst.error(&format!("{call}: {}", not_declared::<M>(r, ty)));
        }
        if let Err(s) = inst.refresh_outputs(call) {
            return s;
        }
        for (&r, slot) in vrs.iter().zip(out.iter_mut()) {
            read(inst, r, slot);
        }
        OK
    })
}

/// Whether the variable may be set in the instance's current state (FMI 2.0 table 4.2.4).
#[inline(always)]
fn may_set(d: &crate::VariableDecl, machine: Machine) -> bool {
    match d.causality {
        Causality::Parameter => matches!(machine, Instantiated | InitializationMode),
        Causality::TunableParameter | Causality::Input => matches!(machine, Instantiated | InitializationMode | StepComplete),
        Causality::Output | Causality::Local => false,
    }
}

/// Why the variable may not be set in the instance's current state.
#[cold]
#[inline(never)]
fn not_settable(d: &crate::VariableDecl, machine: Machine) -> String {
    match (machine, d.causality) {
        (StepComplete, Causality::Parameter) => {
            format!("{} is a fixed parameter: set it before fmi2ExitInitializationMode", d.name)
        }
        (_, Causality::Output | Causality::Local) => format!("{} is an {:?} and cannot be set", d.name, d.causality),
        (m, _) => format!("{} cannot be set in state {m:?}", d.name),
    }
}

/// Checks every value first, then writes them all: a refused call changes nothing.
#[allow(clippy::too_many_arguments)] // the C signature's four plus what differs per type
unsafe fn set_values<M: FmuModel, T: Copy>(
    c: fmi2Component,
    call: &'static str,
    ty: VarType,
    vr: *const fmi2ValueReference,
    n: usize,
    values: *const T,
    check: impl Fn(T) -> Result<(), String>,
    write: impl Fn(&mut M::Vars, u32, T) -> bool,
) -> fmi2Status {
    with_instance::<M>(c, call, |inst| {
        if let Err(s) = inst.require(call, const { States::of(&[Instantiated, InitializationMode, StepComplete]) }) {
            return s;
        }
        let (Some(vrs), Some(vals)) = (unsafe { slice(vr, n) }, unsafe { slice(values, n) }) else {
            return inst.error(&format!("{call}: vr or value is NULL with nvr = {n}"));
        };
        let machine = inst.live.machine;
        for (&r, &v) in vrs.iter().zip(vals) {
            let problem = match declared::<M>(r, ty) {
                None => Some(not_declared::<M>(r, ty)),
                Some(d) if !may_set(d, machine) => Some(not_settable(d, machine)),
                Some(_) => check(v).err(),
            };
            if let Some(e) = problem {
                return inst.error(&format!("{call}: {e}"));
            }
        }
        let vars = inst.live.model.vars_mut();
        for (&r, &v) in vrs.iter().zip(vals) {
            write(vars, r, v);
        }
        inst.live.outputs_stale = true;
        OK
    })
}

/// The Real at byte `offset` of `vars`.
///
/// # Safety
/// `offset` is an entry of `V::real_offsets()` other than `NOT_REAL` (by the `Variables`
/// contract, the offset of an f64 field of V). Unaligned access: a model struct could be packed.
#[inline(always)]
pub(crate) unsafe fn read_real<V: Variables>(vars: &V, offset: u32) -> f64 {
    unsafe { (vars as *const V as *const u8).add(offset as usize).cast::<f64>().read_unaligned() }
}

/// # Safety
/// As for `read_real`.
#[inline(always)]
unsafe fn write_real<V: Variables>(vars: &mut V, offset: u32, value: f64) {
    unsafe { (vars as *mut V as *mut u8).add(offset as usize).cast::<f64>().write_unaligned(value) }
}

/// The Real offset of `vr`, if `vr` is a Real.
#[inline(always)]
fn real_offset<M: FmuModel>(vr: u32) -> Option<u32> {
    M::Vars::real_offsets().get(vr as usize).copied().filter(|&o| o != crate::variables::NOT_REAL)
}

// The hot path of a co-simulation (every connection, every step): Reals go through the field
// offsets, without a per-variable dispatch, and every error path is out of line.
pub unsafe fn get_real<M: FmuModel>(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2Real) -> fmi2Status {
    const CALL: &str = "fmi2GetReal";
    with_instance::<M>(c, CALL, |inst| {
        if let Err(s) = inst.require(CALL, READABLE) {
            return s;
        }
        let (Some(vrs), Some(out)) = (unsafe { slice(vr, n) }, unsafe { slice_mut(v, n) }) else {
            return inst.null_arrays(CALL, n);
        };
        if inst.live.outputs_stale {
            // Refreshing may fail or initialize: only for a call that is valid.
            if let Some(&r) = vrs.iter().find(|&&r| real_offset::<M>(r).is_none()) {
                return inst.bad_reference(CALL, r, VarType::Real);
            }
            if let Err(s) = inst.refresh_outputs(CALL) {
                return s;
            }
        }
        // One pass: on a bad reference the values are unspecified, as the standard allows.
        let vars = inst.live.model.vars();
        for (&r, slot) in vrs.iter().zip(out.iter_mut()) {
            match real_offset::<M>(r) {
                // SAFETY: `real_offset` returns only Real offsets.
                Some(o) => *slot = unsafe { read_real(vars, o) },
                None => return inst.bad_reference(CALL, r, VarType::Real),
            }
        }
        OK
    })
}

pub unsafe fn get_integer<M: FmuModel>(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2Integer) -> fmi2Status {
    unsafe {
        get_values::<M, fmi2Integer>(c, "fmi2GetInteger", VarType::Integer, vr, n, v, |i, r, slot| {
            *slot = i.live.model.vars().get_integer(r).unwrap_or(0)
        })
    }
}

pub unsafe fn get_boolean<M: FmuModel>(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2Boolean) -> fmi2Status {
    unsafe {
        get_values::<M, fmi2Boolean>(c, "fmi2GetBoolean", VarType::Boolean, vr, n, v, |i, r, slot| {
            *slot = i.live.model.vars().get_boolean(r).unwrap_or(false) as fmi2Boolean
        })
    }
}

pub unsafe fn get_string<M: FmuModel>(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2String) -> fmi2Status {
    const CALL: &str = "fmi2GetString";
    with_instance::<M>(c, CALL, |inst| {
        if let Err(s) = inst.require(CALL, READABLE) {
            return s;
        }
        let (Some(vrs), Some(out)) = (unsafe { slice(vr, n) }, unsafe { slice_mut(v, n) }) else {
            return inst.error(&format!("{CALL}: vr or value is NULL with nvr = {n}"));
        };
        if let Some(&r) = vrs.iter().find(|&&r| declared::<M>(r, VarType::String).is_none()) {
            return inst.error(&format!("{CALL}: {}", not_declared::<M>(r, VarType::String)));
        }
        // Pointers stay valid until the next fmi2GetString on this instance.
        let vars = inst.live.model.vars();
        inst.strings = vrs
            .iter()
            .map(|&r| CString::new(vars.get_string(r).unwrap_or("").replace('\0', " ")).unwrap_or_default())
            .collect();
        for (slot, s) in out.iter_mut().zip(&inst.strings) {
            *slot = s.as_ptr();
        }
        OK
    })
}

pub unsafe fn set_real<M: FmuModel>(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2Real) -> fmi2Status {
    // NaN is accepted here and refused at the next doStep, where its effect would begin.
    const CALL: &str = "fmi2SetReal";
    with_instance::<M>(c, CALL, |inst| {
        if let Err(s) = inst.require(CALL, const { States::of(&[Instantiated, InitializationMode, StepComplete]) }) {
            return s;
        }
        let (Some(vrs), Some(vals)) = (unsafe { slice(vr, n) }, unsafe { slice(v, n) }) else {
            return inst.null_arrays(CALL, n);
        };
        // Everything is checked before anything is written: a refused call changes nothing.
        let machine = inst.live.machine;
        if machine == StepComplete {
            // The co-simulation hot path: one table says both "is a Real" and "settable now".
            let step_inputs = M::Vars::step_input_offsets();
            let settable = |r: u32| step_inputs.get(r as usize).is_some_and(|&o| o != crate::variables::NOT_REAL);
            if let Some(&r) = vrs.iter().find(|&&r| !settable(r)) {
                return inst.set_refused(CALL, r);
            }
            let vars = inst.live.model.vars_mut();
            for (&r, &x) in vrs.iter().zip(vals) {
                // SAFETY: every r was checked above to have a Real offset in this table.
                unsafe { write_real(vars, step_inputs[r as usize], x) };
            }
            inst.live.outputs_stale = true;
            return OK;
        }
        let decls = M::Vars::declarations();
        for &r in vrs {
            if real_offset::<M>(r).is_none() {
                return inst.bad_reference(CALL, r, VarType::Real);
            }
            if !may_set(&decls[r as usize], machine) {
                return inst.not_settable_now(CALL, r);
            }
        }
        let (vars, offsets) = (inst.live.model.vars_mut(), M::Vars::real_offsets());
        for (&r, &x) in vrs.iter().zip(vals) {
            // SAFETY: every r was checked above to be a Real.
            unsafe { write_real(vars, offsets[r as usize], x) };
        }
        inst.live.outputs_stale = true;
        OK
    })
}

pub unsafe fn set_integer<M: FmuModel>(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2Integer) -> fmi2Status {
    unsafe {
        set_values::<M, fmi2Integer>(c, "fmi2SetInteger", VarType::Integer, vr, n, v, |_| Ok(()), |vars, r, x| {
            vars.set_integer(r, x)
        })
    }
}

pub unsafe fn set_boolean<M: FmuModel>(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2Boolean) -> fmi2Status {
    unsafe {
        set_values::<M, fmi2Boolean>(c, "fmi2SetBoolean", VarType::Boolean, vr, n, v, |_| Ok(()), |vars, r, x| {
            vars.set_boolean(r, x != 0)
        })
    }
}

pub unsafe fn set_string<M: FmuModel>(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2String) -> fmi2Status {
    unsafe {
        set_values::<M, fmi2String>(
            c,
            "fmi2SetString",
            VarType::String,
            vr,
            n,
            v,
            |p| c_str(p).map(|_| ()).ok_or_else(|| "a value is NULL or not UTF-8".to_string()),
            |vars, r, p| vars.set_string(r, c_str(p).unwrap_or("")),
        )
    }
}

/// Every state but Fatal.
const STATEFUL: States = States::of(&[Instantiated, InitializationMode, StepComplete, StepFailed, Terminated, Error]);

/// A state pointer this instance allocated and still owns.
fn owned_state<'a, M: FmuModel>(inst: &Instance<M>, state: fmi2FMUstate, call: &str) -> Result<&'a mut Snapshot<M>, fmi2Status> {
    if state.is_null() {
        return Err(inst.error(&format!("{call}: FMUstate is NULL")));
    }
    if !inst.states.contains(&(state as usize)) {
        return Err(inst.error(&format!("{call}: FMUstate {state:p} was not made by this instance or was freed")));
    }
    Ok(unsafe { &mut *(state as *mut Snapshot<M>) })
}

/// Stores `snapshot` into `*slot`, reusing the state already there if it is one of ours.
fn store_state<M: FmuModel>(inst: &mut Instance<M>, slot: *mut fmi2FMUstate, snapshot: Snapshot<M>, call: &str) -> fmi2Status {
    if slot.is_null() {
        return inst.error(&format!("{call}: FMUstate pointer is NULL"));
    }
    let existing = unsafe { *slot };
    if existing.is_null() {
        let p = Box::into_raw(Box::new(snapshot)) as fmi2FMUstate;
        inst.states.insert(p as usize);
        unsafe { *slot = p };
    } else {
        match owned_state(inst, existing, call) {
            Ok(s) => *s = snapshot,
            Err(status) => return status,
        }
    }
    OK
}

pub unsafe fn get_fmu_state<M: FmuModel>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    with_instance::<M>(c, "fmi2GetFMUstate", |inst| {
        if let Err(s) = inst.require("fmi2GetFMUstate", STATEFUL) {
            return s;
        }
        let snapshot = inst.live.clone();
        store_state(inst, state, snapshot, "fmi2GetFMUstate")
    })
}

pub unsafe fn set_fmu_state<M: FmuModel>(c: fmi2Component, state: fmi2FMUstate) -> fmi2Status {
    with_instance::<M>(c, "fmi2SetFMUstate", |inst| {
        if let Err(s) = inst.require("fmi2SetFMUstate", STATEFUL) {
            return s;
        }
        match owned_state(inst, state, "fmi2SetFMUstate") {
            Ok(s) => {
                inst.live = s.clone();
                inst.live.model.adopt_context(&inst.context);
                OK
            }
            Err(status) => status,
        }
    })
}

pub unsafe fn free_fmu_state<M: FmuModel>(c: fmi2Component, state: *mut fmi2FMUstate) -> fmi2Status {
    with_instance::<M>(c, "fmi2FreeFMUstate", |inst| {
        if let Err(s) = inst.require("fmi2FreeFMUstate", STATEFUL) {
            return s;
        }
        if state.is_null() {
            return inst.error("fmi2FreeFMUstate: FMUstate pointer is NULL");
        }
        let p = unsafe { *state };
        if p.is_null() {
            return OK;
        }
        if let Err(s) = owned_state(inst, p, "fmi2FreeFMUstate") {
            return s;
        }
        inst.states.remove(&(p as usize));
        drop(unsafe { Box::from_raw(p as *mut Snapshot<M>) });
        unsafe { *state = std::ptr::null_mut() };
        OK
    })
}

/// The versioned encoding: magic, GUID, then the snapshot in postcard.
fn encode<M: FmuModel>(snapshot: &Snapshot<M>) -> Result<Vec<u8>, String> {
    let guid = description::guid::<M>();
    let mut bytes = STATE_MAGIC.to_vec();
    bytes.extend_from_slice(&(guid.len() as u32).to_le_bytes());
    bytes.extend_from_slice(guid.as_bytes());
    postcard::to_extend(snapshot, bytes).map_err(|e| format!("encoding the FMU state: {e}"))
}

fn decode<M: FmuModel>(bytes: &[u8]) -> Result<Snapshot<M>, String> {
    let guid = description::guid::<M>();
    let rest = bytes
        .strip_prefix(STATE_MAGIC.as_slice())
        .ok_or("the bytes are not a serialized FMU state of this project's format version")?;
    let (len, rest) = rest.split_at_checked(4).ok_or("truncated FMU state")?;
    let len = u32::from_le_bytes(len.try_into().unwrap_or_default()) as usize;
    let (their_guid, payload) = rest.split_at_checked(len).ok_or("truncated FMU state")?;
    if their_guid != guid.as_bytes() {
        return Err(format!(
            "the FMU state belongs to another FMU or version (GUID {:?}, this is {guid})",
            String::from_utf8_lossy(their_guid)
        ));
    }
    let (snapshot, tail) = postcard::take_from_bytes::<Snapshot<M>>(payload).map_err(|e| format!("corrupt FMU state: {e}"))?;
    if !tail.is_empty() {
        return Err(format!("corrupt FMU state: {} trailing bytes", tail.len()));
    }
    Ok(snapshot)
}

pub unsafe fn serialized_fmu_state_size<M: FmuModel>(c: fmi2Component, state: fmi2FMUstate, size: *mut usize) -> fmi2Status {
    with_instance::<M>(c, "fmi2SerializedFMUstateSize", |inst| {
        if let Err(s) = inst.require("fmi2SerializedFMUstateSize", STATEFUL) {
            return s;
        }
        if size.is_null() {
            return inst.error("fmi2SerializedFMUstateSize: size is NULL");
        }
        let snapshot = match owned_state(inst, state, "fmi2SerializedFMUstateSize") {
            Ok(s) => s,
            Err(status) => return status,
        };
        match encode(snapshot) {
            Ok(bytes) => {
                unsafe { *size = bytes.len() };
                OK
            }
            Err(e) => inst.error(&e),
        }
    })
}

pub unsafe fn serialize_fmu_state<M: FmuModel>(c: fmi2Component, state: fmi2FMUstate, out: *mut fmi2Byte, size: usize) -> fmi2Status {
    with_instance::<M>(c, "fmi2SerializeFMUstate", |inst| {
        if let Err(s) = inst.require("fmi2SerializeFMUstate", STATEFUL) {
            return s;
        }
        let snapshot = match owned_state(inst, state, "fmi2SerializeFMUstate") {
            Ok(s) => s,
            Err(status) => return status,
        };
        let bytes = match encode(snapshot) {
            Ok(b) => b,
            Err(e) => return inst.error(&e),
        };
        if bytes.len() > size {
            return inst.error(&format!(
                "fmi2SerializeFMUstate: buffer of {size} bytes is too small, {} needed",
                bytes.len()
            ));
        }
        let Some(buffer) = (unsafe { slice_mut(out as *mut u8, bytes.len()) }) else {
            return inst.error("fmi2SerializeFMUstate: serializedState is NULL");
        };
        buffer.copy_from_slice(&bytes);
        OK
    })
}

pub unsafe fn deserialize_fmu_state<M: FmuModel>(
    c: fmi2Component,
    bytes: *const fmi2Byte,
    size: usize,
    state: *mut fmi2FMUstate,
) -> fmi2Status {
    with_instance::<M>(c, "fmi2DeSerializeFMUstate", |inst| {
        if let Err(s) = inst.require("fmi2DeSerializeFMUstate", STATEFUL) {
            return s;
        }
        let Some(input) = (unsafe { slice(bytes as *const u8, size) }) else {
            return inst.error("fmi2DeSerializeFMUstate: serializedState is NULL");
        };
        match decode::<M>(input) {
            Ok(snapshot) => store_state(inst, state, snapshot, "fmi2DeSerializeFMUstate"),
            Err(e) => inst.error(&format!("fmi2DeSerializeFMUstate: {e}")),
        }
    })
}

/// For the functions this FMU does not provide: the standard's answer is fmi2Error, said why.
pub unsafe fn unsupported<M: FmuModel>(c: fmi2Component, call: &'static str, why: &'static str) -> fmi2Status {
    with_instance::<M>(c, call, |inst| {
        inst.trace(call);
        inst.error(&format!("{call} is not supported: {why}"))
    })
}

/// How far currentCommunicationPoint may be from the FMU's time (rounding of the host's sums).
#[inline(always)]
fn step_tolerance(time: f64, h: f64) -> f64 {
    (1e-9 * time.abs().max(1.0)).min(1e-3 * h)
}

pub unsafe fn do_step<M: FmuModel>(c: fmi2Component, t: fmi2Real, h: fmi2Real, _no_set_prior: fmi2Boolean) -> fmi2Status {
    with_instance::<M>(c, "fmi2DoStep", |inst| {
        if let Err(s) = inst.require("fmi2DoStep", const { States::of(&[StepComplete]) }) {
            return s;
        }
        let time = inst.live.time;
        let tolerance = step_tolerance(time, h);
        let stop = inst.live.stop_time.unwrap_or(f64::INFINITY);
        // All in one test (NaN fails every comparison); the out-of-line path says which failed.
        if !(h > 0.0 && h <= f64::MAX && (t - time).abs() <= tolerance && t + h <= stop + tolerance) {
            return inst.step_refused(t, h);
        }
        if let Err(e) = inst.live.model.check_step(h) {
            return inst.step_not_allowed(e);
        }
        if let Some(name) = inst.live.model.vars().first_non_finite(Causality::Input) {
            return inst.step_failed(t, Ok(name));
        }
        // Empty Messages allocate nothing; `pass_on` returns at once when nothing was said.
        let mut messages = Messages::default();
        let result = inst.live.model.do_step(t, h, &mut messages);
        let status = inst.pass_on(messages);
        if let Err(e) = result {
            return inst.step_failed(t, Err(e));
        }
        inst.live.time = t + h;
        inst.live.outputs_stale = false;
        if let Err(s) = inst.check_outputs_finite("fmi2DoStep") {
            return s;
        }
        status
    })
}

pub unsafe fn cancel_step<M: FmuModel>(c: fmi2Component) -> fmi2Status {
    unsafe { unsupported::<M>(c, "fmi2CancelStep", "doStep is synchronous (canRunAsynchronuously=false)") }
}

const STATUS_STATES: States = States::of(&[StepComplete, StepFailed, Terminated]);

unsafe fn status_query<M: FmuModel, T>(
    c: fmi2Component,
    call: &'static str,
    value: *mut T,
    answer: impl FnOnce(&Instance<M>) -> Option<T>,
) -> fmi2Status {
    with_instance::<M>(c, call, |inst| {
        if let Err(s) = inst.require(call, STATUS_STATES) {
            return s;
        }
        if value.is_null() {
            return inst.error(&format!("{call}: value is NULL"));
        }
        match answer(inst) {
            Some(v) => {
                unsafe { *value = v };
                OK
            }
            // The standard's answer when a status kind is not available.
            None => DISCARD,
        }
    })
}

pub unsafe fn get_status<M: FmuModel>(c: fmi2Component, _kind: fmi2StatusKind, value: *mut fmi2Status) -> fmi2Status {
    unsafe { status_query::<M, fmi2Status>(c, "fmi2GetStatus", value, |_| None) }
}

pub unsafe fn get_real_status<M: FmuModel>(c: fmi2Component, kind: fmi2StatusKind, value: *mut fmi2Real) -> fmi2Status {
    unsafe {
        status_query::<M, fmi2Real>(c, "fmi2GetRealStatus", value, |inst| {
            (kind == f::fmi2StatusKind_fmi2LastSuccessfulTime).then_some(inst.live.time)
        })
    }
}

pub unsafe fn get_integer_status<M: FmuModel>(c: fmi2Component, _kind: fmi2StatusKind, value: *mut fmi2Integer) -> fmi2Status {
    unsafe { status_query::<M, fmi2Integer>(c, "fmi2GetIntegerStatus", value, |_| None) }
}

pub unsafe fn get_boolean_status<M: FmuModel>(c: fmi2Component, kind: fmi2StatusKind, value: *mut fmi2Boolean) -> fmi2Status {
    unsafe {
        status_query::<M, fmi2Boolean>(c, "fmi2GetBooleanStatus", value, |_| {
            // The slave never asks to end the simulation early.
            (kind == f::fmi2StatusKind_fmi2Terminated).then_some(0)
        })
    }
}

pub unsafe fn get_string_status<M: FmuModel>(c: fmi2Component, _kind: fmi2StatusKind, value: *mut fmi2String) -> fmi2Status {
    unsafe { status_query::<M, fmi2String>(c, "fmi2GetStringStatus", value, |_| None) }
}

/// Exports the complete FMI 2.0 co-simulation C API for one model type. Use once, in the
/// model's cdylib crate: `fmi_export::export_fmu!(path::to::Model);`
#[macro_export]
macro_rules! export_fmu {
    ($model:ty) => {
        mod __fmi2_exports {
            #![allow(non_snake_case, clippy::missing_safety_doc)]
            use super::*;
            use $crate::ffi::{self, *};
            use std::ffi::c_void;
            type M = $model;

            #[no_mangle] pub extern "C" fn fmi2GetTypesPlatform() -> fmi2String { ffi::get_types_platform() }
            #[no_mangle] pub extern "C" fn fmi2GetVersion() -> fmi2String { ffi::get_version() }
            #[no_mangle] pub unsafe extern "C" fn fmi2SetDebugLogging(c: fmi2Component, on: fmi2Boolean, n: usize, cats: *const fmi2String) -> fmi2Status { unsafe { ffi::set_debug_logging::<M>(c, on, n, cats) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2Instantiate(name: fmi2String, ty: fmi2Type, guid: fmi2String, res: fmi2String, functions: *const fmi2CallbackFunctions, visible: fmi2Boolean, logging: fmi2Boolean) -> fmi2Component { unsafe { ffi::instantiate::<M>(name, ty, guid, res, functions, visible, logging) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) { unsafe { ffi::free_instance::<M>(c) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2SetupExperiment(c: fmi2Component, tol_def: fmi2Boolean, tol: fmi2Real, start: fmi2Real, stop_def: fmi2Boolean, stop: fmi2Real) -> fmi2Status { unsafe { ffi::setup_experiment::<M>(c, tol_def, tol, start, stop_def, stop) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status { unsafe { ffi::enter_initialization_mode::<M>(c) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status { unsafe { ffi::exit_initialization_mode::<M>(c) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status { unsafe { ffi::terminate::<M>(c) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status { unsafe { ffi::reset::<M>(c) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2GetReal(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2Real) -> fmi2Status { unsafe { ffi::get_real::<M>(c, vr, n, v) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2GetInteger(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2Integer) -> fmi2Status { unsafe { ffi::get_integer::<M>(c, vr, n, v) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2GetBoolean(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2Boolean) -> fmi2Status { unsafe { ffi::get_boolean::<M>(c, vr, n, v) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2GetString(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2String) -> fmi2Status { unsafe { ffi::get_string::<M>(c, vr, n, v) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2SetReal(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2Real) -> fmi2Status { unsafe { ffi::set_real::<M>(c, vr, n, v) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2SetInteger(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2Integer) -> fmi2Status { unsafe { ffi::set_integer::<M>(c, vr, n, v) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2SetBoolean(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2Boolean) -> fmi2Status { unsafe { ffi::set_boolean::<M>(c, vr, n, v) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2SetString(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2String) -> fmi2Status { unsafe { ffi::set_string::<M>(c, vr, n, v) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2GetFMUstate(c: fmi2Component, s: *mut fmi2FMUstate) -> fmi2Status { unsafe { ffi::get_fmu_state::<M>(c, s) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, s: fmi2FMUstate) -> fmi2Status { unsafe { ffi::set_fmu_state::<M>(c, s) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2FreeFMUstate(c: fmi2Component, s: *mut fmi2FMUstate) -> fmi2Status { unsafe { ffi::free_fmu_state::<M>(c, s) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2SerializedFMUstateSize(c: fmi2Component, s: fmi2FMUstate, size: *mut usize) -> fmi2Status { unsafe { ffi::serialized_fmu_state_size::<M>(c, s, size) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2SerializeFMUstate(c: fmi2Component, s: fmi2FMUstate, bytes: *mut fmi2Byte, size: usize) -> fmi2Status { unsafe { ffi::serialize_fmu_state::<M>(c, s, bytes, size) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2DeSerializeFMUstate(c: fmi2Component, bytes: *const fmi2Byte, size: usize, s: *mut fmi2FMUstate) -> fmi2Status { unsafe { ffi::deserialize_fmu_state::<M>(c, bytes, size, s) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2GetDirectionalDerivative(c: fmi2Component, _u: *const fmi2ValueReference, _nu: usize, _z: *const fmi2ValueReference, _nz: usize, _dv: *const fmi2Real, _dz: *mut fmi2Real) -> fmi2Status { unsafe { ffi::unsupported::<M>(c, "fmi2GetDirectionalDerivative", "providesDirectionalDerivative=false") } }
            #[no_mangle] pub unsafe extern "C" fn fmi2SetRealInputDerivatives(c: fmi2Component, _vr: *const fmi2ValueReference, _n: usize, _order: *const fmi2Integer, _v: *const fmi2Real) -> fmi2Status { unsafe { ffi::unsupported::<M>(c, "fmi2SetRealInputDerivatives", "canInterpolateInputs=false") } }
            #[no_mangle] pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(c: fmi2Component, _vr: *const fmi2ValueReference, _n: usize, _order: *const fmi2Integer, _v: *mut fmi2Real) -> fmi2Status { unsafe { ffi::unsupported::<M>(c, "fmi2GetRealOutputDerivatives", "maxOutputDerivativeOrder=0") } }
            #[no_mangle] pub unsafe extern "C" fn fmi2DoStep(c: fmi2Component, t: fmi2Real, h: fmi2Real, no_prior: fmi2Boolean) -> fmi2Status { unsafe { ffi::do_step::<M>(c, t, h, no_prior) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status { unsafe { ffi::cancel_step::<M>(c) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2GetStatus(c: fmi2Component, k: fmi2StatusKind, v: *mut fmi2Status) -> fmi2Status { unsafe { ffi::get_status::<M>(c, k, v) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2GetRealStatus(c: fmi2Component, k: fmi2StatusKind, v: *mut fmi2Real) -> fmi2Status { unsafe { ffi::get_real_status::<M>(c, k, v) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2GetIntegerStatus(c: fmi2Component, k: fmi2StatusKind, v: *mut fmi2Integer) -> fmi2Status { unsafe { ffi::get_integer_status::<M>(c, k, v) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2GetBooleanStatus(c: fmi2Component, k: fmi2StatusKind, v: *mut fmi2Boolean) -> fmi2Status { unsafe { ffi::get_boolean_status::<M>(c, k, v) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2GetStringStatus(c: fmi2Component, k: fmi2StatusKind, v: *mut fmi2String) -> fmi2Status { unsafe { ffi::get_string_status::<M>(c, k, v) } }

            #[allow(dead_code)]
            fn _unused(_: *mut c_void) {}
        }
    };
}

#[cfg(test)]
mod tests {
    use super::resource_dir;
    use std::path::Path;

    #[test]
    fn resource_locations_in_every_common_form() {
        assert_eq!(resource_dir("file:///tmp/fmu/resources").unwrap(), Path::new("/tmp/fmu/resources"));
        assert_eq!(resource_dir("file:/tmp/fmu/resources").unwrap(), Path::new("/tmp/fmu/resources"));
        assert_eq!(resource_dir("file:///tmp/my%20fmu/resources").unwrap(), Path::new("/tmp/my fmu/resources"));
        assert_eq!(resource_dir("file:///tmp/my fmu/resources").unwrap(), Path::new("/tmp/my fmu/resources"));
        assert_eq!(resource_dir("file://localhost/tmp/r").unwrap(), Path::new("/tmp/r"));
        assert_eq!(resource_dir("/tmp/plain path").unwrap(), Path::new("/tmp/plain path"));
    }

    #[test]
    fn other_schemes_and_garbage_are_refused_with_a_reason() {
        assert!(resource_dir("http://example.org/r").unwrap_err().contains("scheme"));
        assert!(resource_dir("not a uri").unwrap_err().contains("not a URI"));
    }
}

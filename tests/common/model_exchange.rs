//! The Model Exchange side of the harness, for both versions: an ME instance (fmi2Instantiate
//! with fmi2ModelExchange, fmi3InstantiateModelExchange) on the FMUs whose modelDescription.xml
//! has `<ModelExchange>`, its calls as one enum ([`MeCall`]) that each version maps to its C
//! functions, every function of the version's one list callable by name with valid arguments,
//! and the ME state rules of the standard (FMI 2.0 section 3.2.3, FMI 3.0 chapter 3), written
//! from its text and not from the export layer's table.

use super::fmi3::{logger3, Fmu3};
use super::{callbacks, Api, Fmu, LogSink, Version};
use fmi_sys::fmi2 as f;
use std::ffi::{c_void, CString};
use std::ptr::{null, null_mut};

/// The ME states both versions have (FMI 3.0's Configuration Mode is not reachable: our FMUs
/// have no structural parameters). `Error` is FMI 2.0's; FMI 3.0 enters Terminated instead.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MeState {
    Instantiated,
    InitializationMode,
    EventMode,
    ContinuousTimeMode,
    Terminated,
    Error,
}

pub const ME_STATES: [MeState; 6] = [
    MeState::Instantiated,
    MeState::InitializationMode,
    MeState::EventMode,
    MeState::ContinuousTimeMode,
    MeState::Terminated,
    MeState::Error,
];

/// What the standard says of a function in a state.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Rule {
    Allowed,
    Refused,
    /// The standard's text leaves it open, or it depends on a capability (either answer).
    Either,
}

/// The flags of an event update (fmi2EventInfo, fmi3UpdateDiscreteStates' out-arguments).
#[derive(Clone, Copy, Debug, Default)]
pub struct Update {
    pub new_discrete_states_needed: bool,
    pub terminate: bool,
    pub nominals_changed: bool,
    pub values_changed: bool,
    pub next_event_time: Option<f64>,
}

/// One ME call with raw arrays (so NULL and wrong lengths can be passed).
pub enum MeCall<'a> {
    /// fmi2SetupExperiment + fmi2EnterInitializationMode / fmi3EnterInitializationMode.
    EnterInit(f64),
    ExitInit,
    EnterEvent,
    /// The event update; `None`: NULL out-arguments.
    Update(Option<&'a mut Update>),
    EnterCont,
    /// CompletedIntegratorStep; `None`: NULL out-arguments. Writes (enterEventMode, terminate).
    Completed(Option<&'a mut (bool, bool)>),
    SetTime(f64),
    SetX(*const f64, usize),
    GetX(*mut f64, usize),
    GetDx(*mut f64, usize),
    GetZ(*mut f64, usize),
    GetNominals(*mut f64, usize),
    GetReal(&'a [u32], &'a mut [f64]),
    SetReal(&'a [u32], &'a [f64]),
    Terminate,
    Reset,
    GetState(&'a mut *mut c_void),
    SetState(*mut c_void),
    FreeState(&'a mut *mut c_void),
    SerializedSize(*mut c_void, &'a mut usize),
    Serialize(*mut c_void, &'a mut [u8]),
    Deserialize(&'a [u8], &'a mut *mut c_void),
}

/// What the ME suites ask of one FMI version.
pub trait ModelExchange: Version + Api {
    /// Whether the modelDescription.xml offers Model Exchange.
    fn offers_model_exchange(&self) -> bool;
    /// The number of continuous states and of event indicators, from the modelDescription.xml
    /// (FMI 2.0 `<Derivatives>` and numberOfEventIndicators; FMI 3.0 the `derivative=`
    /// variables and the `<EventIndicator>` elements).
    fn declared_counts(&self) -> (usize, usize);
    /// An ME instance logging into `sink`; NULL if refused. The box keeps the callbacks alive.
    fn instantiate_me(&self, name: &str, sink: &LogSink) -> (*mut c_void, Option<Box<f::fmi2CallbackFunctions>>);
    fn me_call(&self, c: *mut c_void, call: MeCall<'_>) -> u32;
    fn free_me(&self, c: *mut c_void);
    /// Calls `func` (a name of `Version::functions()`) with valid arguments: empty value-reference
    /// lists, arrays of the model's sizes, a state this instance made. Panics on a name it does not know.
    fn call_by_name(&self, inst: &mut MeInstance<'_, Self>, func: &str) -> u32;
    /// The standard's rule for `func` in `state`.
    fn me_rule(func: &str, state: MeState) -> Rule;
    /// Where a refused call leaves an instance in `state` (FMI 2.0: there; FMI 3.0: Terminated).
    fn me_after_refusal(state: MeState) -> MeState;
    /// Where a failure of the model (a NaN input at the event update) leaves an instance.
    const ME_AFTER_FAILURE: MeState;
    /// The FMUs of the registry that offer Model Exchange in this version.
    fn all_me() -> Vec<Self> {
        Self::all().into_iter().filter(|f| f.offers_model_exchange()).collect()
    }
}

/// An ME instance with its own log; freed on drop.
pub struct MeInstance<'a, V: ModelExchange> {
    pub fmu: &'a V,
    pub c: *mut c_void,
    pub sink: Box<LogSink>,
    _callbacks: Option<Box<f::fmi2CallbackFunctions>>,
    pub nx: usize,
    pub nz: usize,
}

impl<'a, V: ModelExchange> MeInstance<'a, V> {
    pub fn new(fmu: &'a V, name: &str) -> MeInstance<'a, V> {
        let sink = Box::new(LogSink::new(name));
        let (c, callbacks) = fmu.instantiate_me(name, &sink);
        assert!(!c.is_null(), "{} {}: no ME instance: {:?}", V::VERSION, fmu.id(), sink.entries.lock().unwrap());
        let (nx, nz) = fmu.declared_counts();
        MeInstance { fmu, c, sink, _callbacks: callbacks, nx, nz }
    }

    pub fn call(&self, call: MeCall<'_>) -> u32 {
        self.fmu.me_call(self.c, call)
    }

    /// The messages logged since the last take, joined.
    pub fn messages(&self) -> String {
        let entries = std::mem::take(&mut *self.sink.entries.lock().unwrap());
        entries.iter().map(|e| e.message.clone()).collect::<Vec<_>>().join(" | ")
    }

    pub fn update(&self) -> (u32, Update) {
        let mut u = Update::default();
        (self.call(MeCall::Update(Some(&mut u))), u)
    }

    pub fn completed(&self) -> u32 {
        self.call(MeCall::Completed(Some(&mut (false, false))))
    }

    /// One of x, dx, z, nominals with the right length; NaN-filled first.
    pub fn vector(&self, which: fn(*mut f64, usize) -> MeCall<'static>, n: usize) -> (u32, Vec<f64>) {
        let mut v = vec![f64::NAN; n];
        let s = self.call(which(v.as_mut_ptr(), n));
        (s, v)
    }

    pub fn x(&self) -> (u32, Vec<f64>) {
        self.vector(MeCall::GetX, self.nx)
    }

    pub fn dx(&self) -> (u32, Vec<f64>) {
        self.vector(MeCall::GetDx, self.nx)
    }

    pub fn z(&self) -> (u32, Vec<f64>) {
        self.vector(MeCall::GetZ, self.nz)
    }

    /// Drives a fresh instance into `state` by legal calls (Error: a NaN input at the event
    /// update, for an FMU with a Real input; false if it has none).
    pub fn drive(&mut self, state: MeState) -> bool {
        use MeState::*;
        let id = self.fmu.id().to_string();
        let expect = |s: u32, what: &str| assert_eq!(s, super::OK, "{id}: {what}: {}", self.messages());
        if state == Instantiated {
            return true;
        }
        expect(self.call(MeCall::EnterInit(0.0)), "EnterInitializationMode");
        if state == InitializationMode {
            return true;
        }
        expect(self.call(MeCall::ExitInit), "ExitInitializationMode");
        if state == EventMode {
            return true;
        }
        if state == Error {
            let Some(input) = self.fmu.inputs().first().map(|v| v.vr) else { return false };
            expect(self.call(MeCall::SetReal(&[input], &[f64::NAN])), "SetReal(NaN)");
            let (s, _) = self.update();
            assert_eq!(s, super::ERROR, "{id}: the event update at a NaN input: {}", self.messages());
            return true;
        }
        expect(self.update().0, "the event update");
        expect(self.call(MeCall::EnterCont), "EnterContinuousTimeMode");
        if state == Terminated {
            expect(self.call(MeCall::Terminate), "Terminate");
        }
        true
    }

    /// Whether the instance behaves as in `state` (the last check of a case: it may change the
    /// state). Probes with the call only that state allows (Terminated and Error: a get is
    /// answered, a set and the mode changes are refused).
    pub fn verify(&mut self, state: MeState) -> Result<(), String> {
        use MeState::*;
        let ok = |s: u32, what: &str| if s == super::OK { Ok(()) } else { Err(format!("{what} returned {s}")) };
        match state {
            Instantiated => ok(self.call(MeCall::EnterInit(0.0)), "EnterInitializationMode"),
            InitializationMode => ok(self.call(MeCall::ExitInit), "ExitInitializationMode"),
            EventMode => ok(self.update().0, "the event update"),
            ContinuousTimeMode => ok(self.completed(), "CompletedIntegratorStep"),
            Terminated | Error => {
                ok(self.call(MeCall::GetReal(&[], &mut [])), "a get of no variable")?;
                match self.call(MeCall::EnterCont) {
                    super::ERROR => Ok(()),
                    s => Err(format!("EnterContinuousTimeMode returned {s}")),
                }
            }
        }
    }
}

impl<V: ModelExchange> Drop for MeInstance<'_, V> {
    fn drop(&mut self) {
        if !self.c.is_null() {
            self.fmu.free_me(self.c);
        }
    }
}

/// The rules both versions state alike, by the function's name without its prefix; `None`:
/// the version's own rule.
pub fn common_rule(name: &str, state: MeState) -> Option<Rule> {
    use MeState::*;
    use Rule::*;
    let only = |states: &[MeState]| if states.contains(&state) { Allowed } else { Refused };
    Some(match name {
        "SetDebugLogging" | "Reset" | "FreeInstance" | "GetVersion" | "GetTypesPlatform" => Allowed,
        "EnterInitializationMode" | "SetupExperiment" => only(&[Instantiated]),
        "ExitInitializationMode" => only(&[InitializationMode]),
        "NewDiscreteStates" | "UpdateDiscreteStates" | "EnterContinuousTimeMode" => only(&[EventMode]),
        "CompletedIntegratorStep" => only(&[ContinuousTimeMode]),
        "SetTime" => only(&[EventMode, ContinuousTimeMode]),
        // From Continuous-Time Mode; whether it may be repeated in Event Mode the text leaves open.
        "EnterEventMode" if state == EventMode => Either,
        "EnterEventMode" => only(&[ContinuousTimeMode]),
        "SetContinuousStates" if state == EventMode => Either,
        "SetContinuousStates" => only(&[ContinuousTimeMode]),
        // The model's equations are evaluated from Initialization Mode on; in Initialization
        // Mode and after Terminate the text allows reading them, without requiring it.
        "GetDerivatives" | "GetContinuousStateDerivatives" | "GetEventIndicators" | "GetContinuousStates" => {
            match state {
                EventMode | ContinuousTimeMode => Allowed,
                Instantiated if name == "GetContinuousStates" => Either,
                Instantiated => Refused,
                _ => Either,
            }
        }
        "GetNominalsOfContinuousStates" => match state {
            Instantiated | EventMode | ContinuousTimeMode => Allowed,
            _ => Either,
        },
        "Terminate" => match state {
            EventMode | ContinuousTimeMode => Allowed,
            Instantiated | InitializationMode => Refused,
            _ => Either,
        },
        "GetDirectionalDerivative" => match state {
            EventMode | ContinuousTimeMode => Allowed,
            Instantiated => Refused,
            _ => Either,
        },
        "GetFMUstate"
        | "SetFMUstate"
        | "FreeFMUstate"
        | "SerializedFMUstateSize"
        | "SerializeFMUstate"
        | "DeSerializeFMUstate"
        | "GetFMUState"
        | "SetFMUState"
        | "FreeFMUState"
        | "SerializedFMUStateSize"
        | "SerializeFMUState"
        | "DeserializeFMUState" => Allowed,
        // Get of no variable: answered wherever values exist; in Instantiated the text leaves
        // it open. Set of no variable: before Terminate.
        n if n.starts_with("Get") && VALUE_TYPES.iter().any(|t| n[3..] == **t) => {
            if state == Instantiated {
                Either
            } else {
                Allowed
            }
        }
        n if n.starts_with("Set") && VALUE_TYPES.iter().any(|t| n[3..] == **t) => {
            only(&[Instantiated, InitializationMode, EventMode, ContinuousTimeMode])
        }
        _ => return None,
    })
}

/// The value types of both versions' Get/Set functions.
const VALUE_TYPES: [&str; 15] = [
    "Real", "Integer", "Boolean", "String", "Float32", "Float64", "Int8", "UInt8", "Int16", "UInt16", "Int32",
    "UInt32", "Int64", "UInt64", "Binary",
];

/// Whether `s` for `func` in `state` satisfies `rule`: Allowed, a status below Error (or Error
/// for "not supported"); Refused, Error saying "illegal call sequence" or "not supported"; Either,
/// anything but Fatal, an Error with a message.
pub fn satisfies(rule: Rule, s: u32, messages: &str) -> Result<(), String> {
    let not_supported = messages.contains("not supported");
    let illegal = messages.contains("illegal call sequence");
    match rule {
        Rule::Allowed if s < super::ERROR || (s == super::ERROR && not_supported && !illegal) => Ok(()),
        Rule::Refused if s == super::ERROR && (illegal || not_supported) => Ok(()),
        Rule::Either if s < super::ERROR || (s == super::ERROR && !messages.is_empty()) => Ok(()),
        _ => Err(format!("{rule:?} by the standard, returned {s}: {messages:?}")),
    }
}

impl ModelExchange for Fmu {
    fn offers_model_exchange(&self) -> bool {
        self.md.model_exchange.is_some()
    }
    fn declared_counts(&self) -> (usize, usize) {
        let nx = self.md.model_structure.derivatives.as_ref().map_or(0, |d| d.unknowns.len());
        (nx, self.md.number_of_event_indicators.unwrap_or(0) as usize)
    }
    fn instantiate_me(&self, name: &str, sink: &LogSink) -> (*mut c_void, Option<Box<f::fmi2CallbackFunctions>>) {
        let cb = callbacks(sink);
        let name = CString::new(name).unwrap();
        let c = unsafe {
            self.lib.fmi2Instantiate(
                name.as_ptr(),
                f::fmi2Type_fmi2ModelExchange,
                self.guid.as_ptr(),
                self.resource_uri.as_ptr(),
                &*cb,
                0,
                0,
            )
        };
        (c, Some(cb))
    }
    fn free_me(&self, c: *mut c_void) {
        unsafe { self.lib.fmi2FreeInstance(c) }
    }
    fn me_call(&self, c: *mut c_void, call: MeCall<'_>) -> u32 {
        let l = &self.lib;
        unsafe {
            match call {
                MeCall::EnterInit(t) => match l.fmi2SetupExperiment(c, 0, 0.0, t, 0, 0.0) {
                    super::OK => l.fmi2EnterInitializationMode(c),
                    s => s,
                },
                MeCall::ExitInit => l.fmi2ExitInitializationMode(c),
                MeCall::EnterEvent => l.fmi2EnterEventMode(c),
                MeCall::Update(None) => l.fmi2NewDiscreteStates(c, null_mut()),
                MeCall::Update(Some(u)) => {
                    // SAFETY: plain integers and a double; all zero is a valid value.
                    let mut info: f::fmi2EventInfo = std::mem::zeroed();
                    let s = l.fmi2NewDiscreteStates(c, &mut info);
                    *u = Update {
                        new_discrete_states_needed: info.newDiscreteStatesNeeded != 0,
                        terminate: info.terminateSimulation != 0,
                        nominals_changed: info.nominalsOfContinuousStatesChanged != 0,
                        values_changed: info.valuesOfContinuousStatesChanged != 0,
                        next_event_time: (info.nextEventTimeDefined != 0).then_some(info.nextEventTime),
                    };
                    s
                }
                MeCall::EnterCont => l.fmi2EnterContinuousTimeMode(c),
                MeCall::Completed(None) => l.fmi2CompletedIntegratorStep(c, 1, null_mut(), null_mut()),
                MeCall::Completed(Some(out)) => {
                    let (mut e, mut t) = (0, 0);
                    let s = l.fmi2CompletedIntegratorStep(c, 1, &mut e, &mut t);
                    *out = (e != 0, t != 0);
                    s
                }
                MeCall::SetTime(t) => l.fmi2SetTime(c, t),
                MeCall::SetX(x, n) => l.fmi2SetContinuousStates(c, x, n),
                MeCall::GetX(x, n) => l.fmi2GetContinuousStates(c, x, n),
                MeCall::GetDx(x, n) => l.fmi2GetDerivatives(c, x, n),
                MeCall::GetZ(x, n) => l.fmi2GetEventIndicators(c, x, n),
                MeCall::GetNominals(x, n) => l.fmi2GetNominalsOfContinuousStates(c, x, n),
                MeCall::GetReal(vrs, v) => l.fmi2GetReal(c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr()),
                MeCall::SetReal(vrs, v) => l.fmi2SetReal(c, vrs.as_ptr(), vrs.len(), v.as_ptr()),
                MeCall::Terminate => l.fmi2Terminate(c),
                MeCall::Reset => l.fmi2Reset(c),
                MeCall::GetState(s) => l.fmi2GetFMUstate(c, s),
                MeCall::SetState(s) => l.fmi2SetFMUstate(c, s),
                MeCall::FreeState(s) => l.fmi2FreeFMUstate(c, s),
                MeCall::SerializedSize(s, n) => l.fmi2SerializedFMUstateSize(c, s, n),
                MeCall::Serialize(s, b) => l.fmi2SerializeFMUstate(c, s, b.as_mut_ptr() as *mut _, b.len()),
                MeCall::Deserialize(b, s) => l.fmi2DeSerializeFMUstate(c, b.as_ptr() as *const _, b.len(), s),
            }
        }
    }
    fn call_by_name(&self, inst: &mut MeInstance<'_, Self>, func: &str) -> u32 {
        let (l, c) = (&self.lib, inst.c);
        let (vr, mut real, mut int, mut s) = ([0u32; 1], [0.0f64; 1], [0i32; 1], [null::<i8>(); 1]);
        unsafe {
            match func {
                "fmi2GetTypesPlatform" => answered(l.fmi2GetTypesPlatform()),
                "fmi2GetVersion" => answered(l.fmi2GetVersion()),
                "fmi2SetDebugLogging" => l.fmi2SetDebugLogging(c, 0, 0, null()),
                "fmi2FreeInstance" => {
                    l.fmi2FreeInstance(c);
                    inst.c = null_mut();
                    super::OK
                }
                "fmi2SetupExperiment" => l.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0),
                "fmi2EnterInitializationMode" => l.fmi2EnterInitializationMode(c),
                "fmi2ExitInitializationMode" => l.fmi2ExitInitializationMode(c),
                "fmi2Terminate" => l.fmi2Terminate(c),
                "fmi2Reset" => l.fmi2Reset(c),
                "fmi2GetReal" => l.fmi2GetReal(c, vr.as_ptr(), 0, real.as_mut_ptr()),
                "fmi2GetInteger" => l.fmi2GetInteger(c, vr.as_ptr(), 0, int.as_mut_ptr()),
                "fmi2GetBoolean" => l.fmi2GetBoolean(c, vr.as_ptr(), 0, int.as_mut_ptr()),
                "fmi2GetString" => l.fmi2GetString(c, vr.as_ptr(), 0, s.as_mut_ptr()),
                "fmi2SetReal" => l.fmi2SetReal(c, vr.as_ptr(), 0, real.as_ptr()),
                "fmi2SetInteger" => l.fmi2SetInteger(c, vr.as_ptr(), 0, int.as_ptr()),
                "fmi2SetBoolean" => l.fmi2SetBoolean(c, vr.as_ptr(), 0, int.as_ptr()),
                "fmi2SetString" => l.fmi2SetString(c, vr.as_ptr(), 0, s.as_ptr()),
                "fmi2GetDirectionalDerivative" => {
                    l.fmi2GetDirectionalDerivative(c, vr.as_ptr(), 0, vr.as_ptr(), 0, real.as_ptr(), real.as_mut_ptr())
                }
                "fmi2SetRealInputDerivatives" => {
                    l.fmi2SetRealInputDerivatives(c, vr.as_ptr(), 0, int.as_ptr(), real.as_ptr())
                }
                "fmi2GetRealOutputDerivatives" => {
                    l.fmi2GetRealOutputDerivatives(c, vr.as_ptr(), 0, int.as_ptr(), real.as_mut_ptr())
                }
                "fmi2DoStep" => l.fmi2DoStep(c, 0.0, 1e-5, 1),
                "fmi2CancelStep" => l.fmi2CancelStep(c),
                "fmi2GetStatus" => l.fmi2GetStatus(c, f::fmi2StatusKind_fmi2DoStepStatus, &mut 0),
                "fmi2GetRealStatus" => l.fmi2GetRealStatus(c, f::fmi2StatusKind_fmi2LastSuccessfulTime, &mut 0.0),
                "fmi2GetIntegerStatus" => l.fmi2GetIntegerStatus(c, f::fmi2StatusKind_fmi2DoStepStatus, &mut 0),
                "fmi2GetBooleanStatus" => l.fmi2GetBooleanStatus(c, f::fmi2StatusKind_fmi2Terminated, &mut 0),
                "fmi2GetStringStatus" => l.fmi2GetStringStatus(c, f::fmi2StatusKind_fmi2PendingStatus, &mut null()),
                "fmi2EnterEventMode" => l.fmi2EnterEventMode(c),
                "fmi2NewDiscreteStates" => inst.update().0,
                name => {
                    let name = name.strip_prefix("fmi2").unwrap_or(name);
                    let call = continuous_by_name(inst, name).or_else(|| fmu_state_by_name(inst, name));
                    call.unwrap_or_else(|| panic!("no ME case for {func}"))
                }
            }
        }
    }
    fn me_rule(func: &str, state: MeState) -> Rule {
        let name = func.strip_prefix("fmi2").unwrap_or(func);
        common_rule(name, state).unwrap_or_else(|| match name {
            // Co-Simulation's functions (section 4.2): not in Model Exchange.
            "DoStep"
            | "CancelStep"
            | "SetRealInputDerivatives"
            | "GetRealOutputDerivatives"
            | "GetStatus"
            | "GetRealStatus"
            | "GetIntegerStatus"
            | "GetBooleanStatus"
            | "GetStringStatus" => Rule::Refused,
            _ => panic!("no FMI 2.0 ME rule for {func}"),
        })
    }
    fn me_after_refusal(state: MeState) -> MeState {
        state
    }
    const ME_AFTER_FAILURE: MeState = MeState::Error;
}

/// The continuous-time functions by their name without prefix (FMI 3.0 names the
/// derivatives GetContinuousStateDerivatives), with arrays of the declared sizes; states
/// set are the instance's own, NaN read back as 0.
pub fn continuous_by_name<V: ModelExchange>(inst: &MeInstance<'_, V>, name: &str) -> Option<u32> {
    let (nx, nz) = (inst.nx, inst.nz);
    let mut buffer = vec![0.0; nx.max(nz).max(1)];
    let p = buffer.as_mut_ptr();
    Some(match name {
        "EnterContinuousTimeMode" => inst.call(MeCall::EnterCont),
        "CompletedIntegratorStep" => inst.completed(),
        "SetTime" => inst.call(MeCall::SetTime(0.0)),
        "SetContinuousStates" => {
            let x0: Vec<f64> = inst.x().1.iter().map(|v| if v.is_finite() { *v } else { 0.0 }).collect();
            inst.call(MeCall::SetX(x0.as_ptr(), nx))
        }
        "GetContinuousStates" => inst.call(MeCall::GetX(p, nx)),
        "GetDerivatives" | "GetContinuousStateDerivatives" => inst.call(MeCall::GetDx(p, nx)),
        "GetEventIndicators" => inst.call(MeCall::GetZ(p, nz)),
        "GetNominalsOfContinuousStates" => inst.call(MeCall::GetNominals(p, nx)),
        _ => return None,
    })
}

/// The six FMU-state functions by their name without prefix (both versions spell them alike
/// but for "state"/"State" and "DeSerialize"): a state this instance made, then the call.
pub fn fmu_state_by_name<V: ModelExchange>(inst: &mut MeInstance<'_, V>, name: &str) -> Option<u32> {
    let lower = name.to_ascii_lowercase();
    let known = [
        "getfmustate",
        "setfmustate",
        "freefmustate",
        "serializedfmustatesize",
        "serializefmustate",
        "deserializefmustate",
    ];
    if !known.contains(&lower.as_str()) {
        return None;
    }
    let mut state = null_mut();
    if lower == "getfmustate" {
        let s = inst.call(MeCall::GetState(&mut state));
        inst.call(MeCall::FreeState(&mut state));
        return Some(s);
    }
    if lower == "deserializefmustate" {
        let bytes = serialized_twin(inst.fmu);
        let s = inst.call(MeCall::Deserialize(&bytes, &mut state));
        inst.call(MeCall::FreeState(&mut state));
        return Some(s);
    }
    // The state is this instance's own (the layer refuses another's); getting it is allowed
    // in every state, so it does not decide the case.
    assert_eq!(
        inst.call(MeCall::GetState(&mut state)),
        super::OK,
        "{}: GetFMUstate: {}",
        inst.fmu.id(),
        inst.messages()
    );
    let s = match lower.as_str() {
        "setfmustate" => inst.call(MeCall::SetState(state)),
        "freefmustate" => inst.call(MeCall::FreeState(&mut state)),
        "serializedfmustatesize" => inst.call(MeCall::SerializedSize(state, &mut 0)),
        _ => {
            let mut size = 0;
            inst.call(MeCall::SerializedSize(state, &mut size));
            inst.call(MeCall::Serialize(state, &mut vec![0u8; size]))
        }
    };
    if !state.is_null() {
        inst.call(MeCall::FreeState(&mut state));
    }
    Some(s)
}

/// A function that returns a string instead of a status: OK if it returned one.
pub fn answered(p: *const std::ffi::c_char) -> u32 {
    if p.is_null() {
        super::ERROR
    } else {
        super::OK
    }
}

/// The serialized state of another ME instance of the FMU, in Event Mode.
pub fn serialized_twin<V: ModelExchange>(fmu: &V) -> Vec<u8> {
    let mut twin = MeInstance::new(fmu, "twin");
    twin.drive(MeState::EventMode);
    let mut state = null_mut();
    assert_eq!(twin.call(MeCall::GetState(&mut state)), super::OK);
    let mut size = 0;
    assert_eq!(twin.call(MeCall::SerializedSize(state, &mut size)), super::OK);
    let mut bytes = vec![0u8; size];
    assert_eq!(twin.call(MeCall::Serialize(state, &mut bytes)), super::OK);
    twin.call(MeCall::FreeState(&mut state));
    bytes
}

impl ModelExchange for Fmu3 {
    fn offers_model_exchange(&self) -> bool {
        self.md.has_model_exchange
    }
    fn declared_counts(&self) -> (usize, usize) {
        (self.md.continuous_states, self.md.event_indicators)
    }
    fn instantiate_me(&self, name: &str, sink: &LogSink) -> (*mut c_void, Option<Box<f::fmi2CallbackFunctions>>) {
        let name = CString::new(name).unwrap();
        let c = unsafe {
            self.lib.fmi3InstantiateModelExchange(
                name.as_ptr(),
                self.token.as_ptr(),
                self.resource_path.as_ptr(),
                false,
                false,
                sink as *const LogSink as *mut c_void,
                logger3(),
            )
        };
        (c, None)
    }
    fn free_me(&self, c: *mut c_void) {
        unsafe { self.lib.fmi3FreeInstance(c) }
    }
    fn me_call(&self, c: *mut c_void, call: MeCall<'_>) -> u32 {
        super::fmi3_me::me_call(self, c, call)
    }
    fn call_by_name(&self, inst: &mut MeInstance<'_, Self>, func: &str) -> u32 {
        super::fmi3_me::call_by_name(inst, func)
    }
    fn me_rule(func: &str, state: MeState) -> Rule {
        super::fmi3_me::rule(func, state)
    }
    fn me_after_refusal(_: MeState) -> MeState {
        MeState::Terminated
    }
    const ME_AFTER_FAILURE: MeState = MeState::Terminated;
}

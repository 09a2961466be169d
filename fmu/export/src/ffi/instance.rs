//! An instance and the checks every call makes before it touches one: the handle is one of
//! ours for this model, the call is allowed in the instance's state (the table in `states`),
//! pointers from C are turned into slices and strings, and the body runs under `catch_unwind`.
//!
//! A handle is taken on its cookie and model type (no registry of live instances: a host may
//! call an instance through another copy of the library, see `instance`).

use super::logging::{Cat, Logger};
use super::states::{Api, Call, Interface, Machine, States};
use super::types::{fmi2Component, fmi2Status, ERROR, OK, WARNING};
use crate::{FmuModel, InstanceContext, Messages};
use serde::{Deserialize, Serialize};
use std::any::TypeId;
use std::collections::HashSet;
use std::ffi::{c_char, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};

/// Marks memory that is one of our live instances (cleared on free).
pub(crate) const COOKIE: u64 = 0x6d69_6372_6f62_6f74; // "microbot"

/// Everything that makes up an instance's FMU state besides the host's callbacks.
#[derive(Clone, Serialize, Deserialize)]
pub(crate) struct Snapshot<M> {
    pub(crate) model: M,
    pub(crate) machine: Machine,
    pub(crate) time: f64,
    pub(crate) stop_time: Option<f64>,
    pub(crate) outputs_stale: bool,
}

impl<M: FmuModel> Snapshot<M> {
    /// A fresh instance's state: the start values, in Instantiated.
    pub(crate) fn start(model: M) -> Snapshot<M> {
        Snapshot { model, machine: Machine::Instantiated, time: 0.0, stop_time: None, outputs_stale: true }
    }
}

#[repr(C)]
pub struct Instance<M: FmuModel> {
    pub(crate) cookie: u64,
    /// Which model made this instance: a handle of another FMU's model is refused. `TypeId` is
    /// one value per type in every build profile (a function's address is not, across codegen units).
    pub(crate) model_type: TypeId,
    /// The C API that made this instance: only its functions accept the handle.
    pub(crate) api: Api,
    /// Co-Simulation or Model Exchange: the column set of the state table this instance uses.
    pub(crate) interface: Interface,
    pub(crate) logger: Logger,
    pub(crate) context: InstanceContext,
    pub(crate) live: Snapshot<M>,
    /// Strings handed out by the last fmi2GetString, valid until the next call.
    pub(crate) strings: Vec<CString>,
    /// FMU states this instance allocated and has not freed.
    pub(crate) states: HashSet<usize>,
    /// Real inputs some output depends on directly (ModelStructure), by value reference.
    pub(crate) feedthrough_inputs: Vec<u32>,
    /// Model Exchange: the value references of each continuous state and its derivative.
    pub(crate) state_refs: Vec<(u32, u32)>,
}

impl<M: FmuModel> Instance<M> {
    pub(crate) fn log(&self, status: fmi2Status, category: Cat, message: &str) {
        self.logger.log(status, category, message)
    }

    pub(crate) fn error(&self, message: &str) -> fmi2Status {
        self.log(ERROR, Cat::Error, message);
        ERROR
    }

    /// The model failed: log, enter the Error state.
    pub(crate) fn fail(&mut self, message: &str) -> fmi2Status {
        self.live.machine = Machine::Error;
        self.error(message)
    }

    #[inline(always)]
    pub(crate) fn trace(&self, call: &str) {
        if self.logger.tracing() {
            self.trace_call(call);
        }
    }

    #[cold]
    #[inline(never)]
    fn trace_call(&self, call: &str) {
        self.log(OK, Cat::All, &format!("{call} in state {}", self.state_name()));
    }

    /// Traces the call and checks the instance's state against the call's row of the table.
    #[inline(always)]
    pub(crate) fn require(&self, call: &str, allowed: States) -> Result<(), fmi2Status> {
        self.trace(call);
        if allowed.contains_in(self.interface, self.live.machine) {
            Ok(())
        } else {
            Err(self.illegal(call, allowed))
        }
    }

    #[cold]
    #[inline(never)]
    fn illegal(&self, call: &str, allowed: States) -> fmi2Status {
        if !allowed.any_in(self.interface) {
            let other = match self.interface {
                Interface::CoSimulation => Interface::ModelExchange,
                Interface::ModelExchange => Interface::CoSimulation,
            };
            return self.error(&format!(
                "{call}: illegal call sequence: a {} function, and this instance was made for {}",
                other.name(),
                self.interface.name()
            ));
        }
        self.error(&format!("{call}: illegal call sequence: not allowed in state {}", self.state_name()))
    }

    /// The current state as the instance's version of the standard names it.
    pub(crate) fn state_name(&self) -> &'static str {
        self.api.state_name(self.live.machine)
    }

    /// What the model said during a call, to the logger; fmi2Warning if it warned.
    #[inline(always)]
    pub(crate) fn pass_on(&self, messages: Messages) -> fmi2Status {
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
}

/// The instance behind `c`, if `c` is one of ours for this model: its cookie and model type.
#[inline(always)]
pub(crate) unsafe fn instance<'a, M: FmuModel>(c: fmi2Component) -> Option<&'a mut Instance<M>> {
    let p = c as *mut Instance<M>;
    if p.is_null() {
        return None;
    }
    // Not the registry: ecos loads one copy of the library per instance and calls each instance
    // through another copy's functions, so a live handle may be unknown to this copy's registry.
    // The handle is taken on its cookie (cleared on free); that this read may touch freed memory
    // is the case docs/hostile-input.md leaves open.
    // SAFETY: `cookie` and `model_type` lead every `Instance<M>` (repr(C)), whatever M.
    let inst = unsafe { &mut *p };
    (inst.cookie == COOKIE && inst.model_type == TypeId::of::<M>()).then_some(inst)
}

/// Runs `body` on the instance behind `c` under catch_unwind, if `c` was made through the API
/// `call` belongs to.
#[inline(always)]
pub(crate) fn with_instance<M: FmuModel>(
    c: fmi2Component,
    call: &str,
    body: impl FnOnce(&mut Instance<M>) -> fmi2Status,
) -> fmi2Status {
    let Some(inst) = (unsafe { instance::<M>(c) }) else { return ERROR };
    if inst.api != Api::of(call) {
        return wrong_api(inst, call);
    }
    let raw: *mut Instance<M> = inst;
    match catch_unwind(AssertUnwindSafe(|| body(unsafe { &mut *raw }))) {
        Ok(status) => {
            // FMI 3.0.2 section 3.3: "If any function called in super state FMU State Settable
            // returns fmi3Error, the FMU enters state Terminated": the error state, which
            // allows the calls of Terminated. FMI 2.0's rejected calls change nothing.
            let inst = unsafe { &mut *raw };
            if status == ERROR && inst.api == Api::Fmi3 && inst.live.machine != Machine::Fatal {
                inst.live.machine = Machine::Error;
            }
            status
        }
        Err(payload) => unsafe { panicked(&mut *raw, call, payload) },
    }
}

/// [`with_instance`] for a call with a row in the state table: `body` runs only where the
/// instance's state allows the call (else the refusal `require` logged).
#[inline(always)]
pub(crate) fn with_allowed<M: FmuModel>(
    c: fmi2Component,
    call: Call,
    body: impl FnOnce(&mut Instance<M>) -> fmi2Status,
) -> fmi2Status {
    with_instance::<M>(c, call.name, |inst| match inst.require(call.name, call.allowed) {
        Ok(()) => body(inst),
        Err(s) => s,
    })
}

#[cold]
#[inline(never)]
pub(crate) fn wrong_api<M: FmuModel>(inst: &Instance<M>, call: &str) -> fmi2Status {
    inst.error(&format!("{call}: this instance was made by the other FMI version's instantiate function"))
}

#[cold]
#[inline(never)]
fn panicked<M: FmuModel>(inst: &mut Instance<M>, call: &str, payload: Box<dyn std::any::Any + Send>) -> fmi2Status {
    inst.live.machine = Machine::Fatal;
    inst.logger.panicked(call, payload)
}

pub(crate) unsafe fn c_str<'a>(p: *const c_char) -> Option<&'a str> {
    if p.is_null() {
        None
    } else {
        unsafe { CStr::from_ptr(p) }.to_str().ok()
    }
}

/// A slice from a C array; `n == 0` needs no pointer, otherwise a null pointer is refused.
#[inline(always)]
pub(crate) unsafe fn slice<'a, T>(p: *const T, n: usize) -> Option<&'a [T]> {
    if n == 0 {
        Some(&[])
    } else if p.is_null() {
        None
    } else {
        Some(unsafe { std::slice::from_raw_parts(p, n) })
    }
}

#[inline(always)]
pub(crate) unsafe fn slice_mut<'a, T>(p: *mut T, n: usize) -> Option<&'a mut [T]> {
    if n == 0 {
        Some(&mut [])
    } else if p.is_null() {
        None
    } else {
        Some(unsafe { std::slice::from_raw_parts_mut(p, n) })
    }
}

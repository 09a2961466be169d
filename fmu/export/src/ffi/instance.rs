//! An instance and the checks every call makes before it touches one: the handle is one of
//! ours for this model, the call is allowed in the instance's state (the table in `states`),
//! pointers from C are turned into slices and strings, and the body runs under `catch_unwind`.
//!
//! The host holds a [`Handle`], not the instance: a small block that outlives the instance it
//! points to, so a call on a freed handle reads live memory and is refused (see `Handle`).

use super::logging::{Cat, Logger};
use super::states::{Api, Call, Interface, Machine, States};
use super::types::{fmi2Component, fmi2Status, ERROR, OK, WARNING};
use crate::{FmuModel, InstanceContext, Messages};
use serde::{Deserialize, Serialize};
use std::any::TypeId;
use std::collections::HashSet;
use std::ffi::{c_char, CStr, CString};
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::ptr::NonNull;
use std::sync::atomic::{AtomicPtr, Ordering};
use std::sync::Mutex;

/// Marks memory that is one of our handles, for its whole life.
const COOKIE: u64 = 0x6d69_6372_6f62_6f74; // "microbot"

/// How many freed handles wait before one is reused: a freed handle is refused until this many
/// more instances were freed through the same copy of the library.
const QUARANTINE: usize = 1024;

/// What the host holds as fmi2Component / fmi3Instance. A handle is never freed while the
/// library is loaded: fmi2FreeInstance frees the instance, empties the handle and queues it for
/// reuse, so a later call on it reads this live block, finds no instance and is refused. The
/// check needs no table of live instances, so it holds when the host calls an instance through
/// another copy of the library (ecos loads one per instance): every copy reads the same block.
/// Its cookie and model type never change (a handle is reused only for its model).
#[repr(C)]
pub(crate) struct Handle {
    cookie: u64,
    /// Which model made this handle: a handle of another FMU's model is refused. `TypeId` is
    /// one value per type in every build profile and in every copy of the library (a
    /// function's address is neither).
    model_type: TypeId,
    /// The instance; null once freed.
    instance: AtomicPtr<()>,
}

/// This copy's freed handles, oldest first.
struct Pool(std::collections::VecDeque<NonNull<Handle>>);

// SAFETY: the pool owns the handles it holds; they are plain memory.
unsafe impl Send for Pool {}

static POOL: Mutex<Pool> = Mutex::new(Pool(std::collections::VecDeque::new()));

/// Frees the pool when the library is unloaded (dlclose or exit), so that valgrind sees no
/// handle lost. Elsewhere than ELF the pool (at most QUARANTINE handles of 32 bytes per model)
/// stays allocated after an unload.
#[cfg(target_os = "linux")]
#[used]
#[link_section = ".fini_array"]
static FREE_POOL_AT_UNLOAD: extern "C" fn() = free_pool;

#[cfg(target_os = "linux")]
extern "C" fn free_pool() {
    let Ok(mut pool) = POOL.lock() else { return };
    // Taken, not drained: the deque's buffer is freed too.
    for h in std::mem::take(&mut pool.0) {
        // SAFETY: a pooled handle came from Box::into_raw and no instance refers to it.
        drop(unsafe { Box::from_raw(h.as_ptr()) });
    }
}

/// Gives `inst` a handle: a quarantined one of this model if the pool holds more than
/// QUARANTINE, else a new one.
pub(crate) fn register<M: FmuModel>(inst: Box<Instance<M>>) -> fmi2Component {
    let model_type = TypeId::of::<M>();
    let instance = Box::into_raw(inst) as *mut ();
    let reused = POOL.lock().ok().and_then(|mut pool| {
        let old = pool.0.len().checked_sub(QUARANTINE)?;
        // SAFETY: pooled handles are live blocks.
        let at = pool.0.iter().take(old).position(|h| unsafe { h.as_ref() }.model_type == model_type)?;
        pool.0.remove(at)
    });
    let handle = match reused {
        Some(h) => h.as_ptr(),
        None => Box::into_raw(Box::new(Handle { cookie: COOKIE, model_type, instance: AtomicPtr::default() })),
    };
    // SAFETY: `handle` is a live block that no instance uses.
    unsafe { &*handle }.instance.store(instance, Ordering::Release);
    handle as fmi2Component
}

/// Empties the handle `c` (one of ours, checked by `instance`) and queues it for reuse; the
/// caller frees the instance it returns (None: another thread emptied it first).
pub(crate) unsafe fn unregister<M: FmuModel>(c: fmi2Component) -> Option<Box<Instance<M>>> {
    // SAFETY: the caller found an instance behind `c`, so `c` is a handle from Box::into_raw.
    let handle = unsafe { NonNull::new_unchecked(c as *mut Handle) };
    let instance = unsafe { handle.as_ref() }.instance.swap(std::ptr::null_mut(), Ordering::AcqRel);
    if instance.is_null() {
        return None;
    }
    if let Ok(mut pool) = POOL.lock() {
        pool.0.push_back(handle);
    }
    // SAFETY: `instance` came from Box::into_raw in `register`, for this model.
    Some(unsafe { Box::from_raw(instance as *mut Instance<M>) })
}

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

pub struct Instance<M: FmuModel> {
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

/// The instance behind `c`, if `c` is a handle of ours for this model whose instance was not
/// freed. Reads only the handle, which stays valid memory after the instance is freed.
#[inline(always)]
pub(crate) unsafe fn instance<'a, M: FmuModel>(c: fmi2Component) -> Option<&'a mut Instance<M>> {
    let h = c as *const Handle;
    if h.is_null() || !h.is_aligned() {
        return None;
    }
    // SAFETY: a non-null, aligned pointer from the host; the standard lets it pass only handles
    // we returned, and ours are never freed while the library is loaded.
    let handle = unsafe { &*h };
    if handle.cookie != COOKIE || handle.model_type != TypeId::of::<M>() {
        return None;
    }
    let p = handle.instance.load(Ordering::Acquire) as *mut Instance<M>;
    // SAFETY: a non-null instance pointer in a handle is a live instance of this model.
    (!p.is_null()).then(|| unsafe { &mut *p })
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

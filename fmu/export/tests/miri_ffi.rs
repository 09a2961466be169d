//! The exported C functions called directly, in this process, on a small test model: the
//! tests Miri runs over the export layer's unsafe code (issue 16, item 2):
//! `cargo +nightly miri test -p fmi-export --test miri_ffi`. They run under plain
//! `cargo test` too. Only the crate's public surface is used: the `export_fmu!` macro and the
//! functions it exports.
//!
//! Under Miri the logger is a real C-variadic Rust function (nightly `c_variadic`); natively it
//! is the non-variadic function the other C-ABI tests use (same registers on x86-64 SysV),
//! since stable Rust cannot define a variadic function.
#![cfg_attr(miri, feature(c_variadic))]

use fmi_export::ffi::{fmi2CallbackFunctions, fmi2Component, fmi2FMUstate, fmi2Status, fmi2String};
use fmi_export::{fmu_variables, DefaultExperiment, FmuModel, InstanceContext, Messages, ModelInfo};
use serde::{Deserialize, Serialize};
use std::ffi::{c_char, c_void, CStr};
use std::sync::Mutex;

fmu_variables! {
    /// The test model's variables: one of each type and causality the tests use.
    pub struct TestVars {
        parameter gain: f64 = 2.0, "1", "Gain k";
        input u: f64 = 0.0, "1", "Input u";
        output y: f64 = 0.0, "1", "Output y = x + k u", depends(u);
        parameter count: i32 = 3, "", "A count";
        parameter on: bool = true, "", "A switch";
        parameter label: String = "start", "", "A label";
        local x: f64 = 0.0, "1", "Integrator state x' = u";
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct TestModel {
    vars: TestVars,
    history: Vec<f64>,
}

impl FmuModel for TestModel {
    fn info() -> ModelInfo {
        ModelInfo {
            model_identifier: "MiriTest",
            description: "Integrator test model for the export layer's tests",
            default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 1.0, step_size: 0.1 },
            documentation_html: "<p>test</p>",
        }
    }
    fn new(_context: &InstanceContext) -> Self {
        TestModel { vars: TestVars::default(), history: Vec::new() }
    }
    fmi_export::vars_in_field!(vars: TestVars);
    fn initialize(&mut self, _start_time: f64, _messages: &mut Messages) -> Result<(), String> {
        if self.vars.count < 0 {
            return Err("count must be >= 0".into());
        }
        Ok(())
    }
    fn calculate_outputs(&mut self) {
        self.vars.y = self.vars.x + self.vars.gain * self.vars.u;
    }
    fn do_step(&mut self, _time: f64, h: f64, _messages: &mut Messages) -> Result<(), String> {
        self.vars.x += h * self.vars.u;
        self.history.push(self.vars.x);
        self.calculate_outputs();
        Ok(())
    }
}

fmi_export::export_fmu!(TestModel);
use __fmi2_exports::*;

// ------------------------------------------------------------------ the host side

static LOG: Mutex<Vec<(u32, String)>> = Mutex::new(Vec::new());

unsafe fn text(p: *const c_char) -> String {
    if p.is_null() {
        String::new()
    } else {
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }
}

#[cfg(miri)]
unsafe extern "C" fn logger(
    _env: *mut c_void,
    _name: fmi2String,
    status: fmi2Status,
    _category: fmi2String,
    format: fmi2String,
    mut args: ...
) {
    let format = unsafe { text(format) };
    let message = if format == "%s" { unsafe { text(args.next_arg::<*const c_char>()) } } else { format };
    // bindgen's fmi2Status is u32 here and i32 on a Windows target.
    #[allow(clippy::unnecessary_cast)]
    LOG.lock().unwrap().push((status as u32, message));
}

/// The host's callbacks: only a logger, which records what it is given in `LOG`.
fn callbacks() -> fmi2CallbackFunctions {
    fmi2CallbackFunctions {
        logger: Some(host_logger()),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::null_mut(),
    }
}

type Logger = unsafe extern "C" fn(*mut c_void, fmi2String, fmi2Status, fmi2String, fmi2String, ...);

#[cfg(miri)]
fn host_logger() -> Logger {
    logger
}

#[cfg(not(miri))]
unsafe extern "C" fn logger6(
    _env: *mut c_void,
    _name: fmi2String,
    status: fmi2Status,
    _category: fmi2String,
    format: fmi2String,
    arg: *const c_char,
) {
    let format = unsafe { text(format) };
    let message = if format == "%s" { unsafe { text(arg) } } else { format };
    // bindgen's fmi2Status is u32 here and i32 on a Windows target.
    #[allow(clippy::unnecessary_cast)]
    LOG.lock().unwrap().push((status as u32, message));
}

#[cfg(not(miri))]
fn host_logger() -> Logger {
    type Six = unsafe extern "C" fn(*mut c_void, fmi2String, fmi2Status, fmi2String, fmi2String, *const c_char);
    // SAFETY: see the module comment: our FMUs pass exactly one vararg, read as the sixth argument.
    unsafe { std::mem::transmute::<Six, Logger>(logger6) }
}

const OK: fmi2Status = 0;
const ERROR: fmi2Status = 3;

fn logged_containing(part: &str) -> bool {
    LOG.lock().unwrap().iter().any(|(_, m)| m.contains(part))
}

/// A co-simulation instance through fmi2Instantiate, initialized when `init`.
fn instantiate(cb: &fmi2CallbackFunctions, init: bool) -> fmi2Component {
    let guid = std::ffi::CString::new(fmi_export::guid::<TestModel>()).unwrap();
    let c = unsafe { fmi2Instantiate(c"inst".as_ptr(), 1, guid.as_ptr(), c"file:///tmp/res/".as_ptr(), cb, 0, 0) };
    assert!(!c.is_null(), "fmi2Instantiate returned NULL");
    if init {
        unsafe {
            assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), OK);
            assert_eq!(fmi2EnterInitializationMode(c), OK);
            assert_eq!(fmi2ExitInitializationMode(c), OK);
        }
    }
    c
}

fn get_real(c: fmi2Component, vr: u32) -> f64 {
    let mut v = f64::NAN;
    assert_eq!(unsafe { fmi2GetReal(c, &vr, 1, &mut v) }, OK);
    v
}

#[test]
fn every_type_is_set_and_read_back_and_steps_integrate() {
    let cb = callbacks();
    let c = instantiate(&cb, false);
    unsafe {
        let vrs = [TestVars::count];
        assert_eq!(fmi2SetInteger(c, vrs.as_ptr(), 1, [7].as_ptr()), OK);
        assert_eq!(fmi2SetBoolean(c, [TestVars::on].as_ptr(), 1, [0].as_ptr()), OK);
        assert_eq!(fmi2SetString(c, [TestVars::label].as_ptr(), 1, [c"hello".as_ptr()].as_ptr()), OK);
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), OK);
        assert_eq!(fmi2EnterInitializationMode(c), OK);
        assert_eq!(fmi2ExitInitializationMode(c), OK);
        assert_eq!(fmi2SetReal(c, [TestVars::u].as_ptr(), 1, [1.5].as_ptr()), OK);
        for k in 0..4 {
            assert_eq!(fmi2DoStep(c, k as f64 * 0.25, 0.25, 1), OK);
        }
        // x = 4 * 0.25 * 1.5 = 1.5; y = x + 2 u = 4.5
        let mut ys = [0.0; 2];
        assert_eq!(fmi2GetReal(c, [TestVars::x, TestVars::y].as_ptr(), 2, ys.as_mut_ptr()), OK);
        assert_eq!(ys, [1.5, 4.5]);
        let mut n = 0;
        assert_eq!(fmi2GetInteger(c, [TestVars::count].as_ptr(), 1, &mut n), OK);
        assert_eq!(n, 7);
        let mut b = 1;
        assert_eq!(fmi2GetBoolean(c, [TestVars::on].as_ptr(), 1, &mut b), OK);
        assert_eq!(b, 0);
        let mut s: fmi2String = std::ptr::null();
        assert_eq!(fmi2GetString(c, [TestVars::label].as_ptr(), 1, &mut s), OK);
        assert_eq!(CStr::from_ptr(s).to_str().unwrap(), "hello");
        // A value reference out of range is an error, not a read out of bounds.
        let mut v = 0.0;
        assert_eq!(fmi2GetReal(c, [99].as_ptr(), 1, &mut v), ERROR);
        assert_eq!(fmi2Terminate(c), OK);
        fmi2FreeInstance(c);
    }
}

#[test]
fn serialized_states_round_trip_through_unaligned_buffers() {
    let cb = callbacks();
    let c = instantiate(&cb, true);
    unsafe {
        assert_eq!(fmi2SetReal(c, [TestVars::u].as_ptr(), 1, [2.0].as_ptr()), OK);
        assert_eq!(fmi2DoStep(c, 0.0, 0.5, 1), OK);
        let mut state: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(fmi2GetFMUstate(c, &mut state), OK);
        let mut size = 0usize;
        assert_eq!(fmi2SerializedFMUstateSize(c, state, &mut size), OK);
        assert!(size > 0);
        // Serialize into, and deserialize from, a buffer at an odd address.
        let mut buffer = vec![0u8; size + 1];
        let unaligned = buffer.as_mut_ptr().add(1);
        assert_eq!(fmi2SerializeFMUstate(c, state, unaligned as *mut c_char, size), OK);
        // Too small a buffer is refused without writing past it.
        assert_eq!(fmi2SerializeFMUstate(c, state, unaligned as *mut c_char, size - 1), ERROR);
        assert_eq!(fmi2DoStep(c, 0.5, 0.5, 1), OK);
        assert_eq!(get_real(c, TestVars::x), 2.0);
        let other = instantiate(&cb, true);
        let mut restored: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(fmi2DeSerializeFMUstate(other, unaligned as *const c_char, size, &mut restored), OK);
        assert_eq!(fmi2SetFMUstate(other, restored), OK);
        assert_eq!(get_real(other, TestVars::x), 1.0);
        assert_eq!(fmi2SetFMUstate(c, state), OK);
        assert_eq!(get_real(c, TestVars::x), 1.0);
        // Truncated and corrupted bytes are refused with a message.
        let mut junk: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(fmi2DeSerializeFMUstate(other, unaligned as *const c_char, size / 2, &mut junk), ERROR);
        assert!(junk.is_null());
        let garbage = [0xffu8; 64];
        assert_eq!(fmi2DeSerializeFMUstate(other, garbage.as_ptr() as *const c_char, garbage.len(), &mut junk), ERROR);
        assert!(logged_containing("fmi2DeSerializeFMUstate"));
        assert_eq!(fmi2FreeFMUstate(c, &mut state), OK);
        assert!(state.is_null());
        assert_eq!(fmi2FreeFMUstate(other, &mut restored), OK);
        fmi2FreeInstance(other);
        fmi2FreeInstance(c);
    }
}

#[test]
fn states_left_allocated_are_freed_with_the_instance() {
    let cb = callbacks();
    let c = instantiate(&cb, true);
    unsafe {
        let mut states = [std::ptr::null_mut(); 3];
        for s in &mut states {
            assert_eq!(fmi2GetFMUstate(c, s), OK);
        }
        // One freed by the host, two left for fmi2FreeInstance (Miri reports a leak otherwise).
        assert_eq!(fmi2FreeFMUstate(c, &mut states[0]), OK);
        fmi2FreeInstance(c);
    }
}

#[test]
fn null_and_foreign_pointers_are_refused() {
    let cb = callbacks();
    unsafe {
        let mut v = 0.0;
        assert_eq!(fmi2GetReal(std::ptr::null_mut(), [0].as_ptr(), 1, &mut v), ERROR);
        // A pointer to memory that is not an instance (aligned, readable, no cookie).
        let mut not_an_instance = vec![0u64; 8192]; // larger than an instance
        let p = not_an_instance.as_mut_ptr() as fmi2Component;
        assert_eq!(fmi2GetReal(p, [0].as_ptr(), 1, &mut v), ERROR);
        assert_eq!(fmi2DoStep(p, 0.0, 0.1, 1), ERROR);
        fmi2FreeInstance(p);
        fmi2FreeInstance(std::ptr::null_mut());
        let c = instantiate(&cb, true);
        assert_eq!(fmi2GetReal(c, std::ptr::null(), 1, &mut v), ERROR);
        assert_eq!(fmi2GetReal(c, [0].as_ptr(), 1, std::ptr::null_mut()), ERROR);
        assert_eq!(fmi2SetString(c, [TestVars::label].as_ptr(), 1, [std::ptr::null()].as_ptr()), ERROR);
        let mut state: fmi2FMUstate = std::ptr::null_mut();
        assert_eq!(fmi2DeSerializeFMUstate(c, std::ptr::null(), 10, &mut state), ERROR);
        fmi2FreeInstance(c);
    }
}

#[test]
fn a_failing_initialization_is_an_error_and_the_instance_is_still_freed() {
    // A negative count makes initialize fail (an error, not a panic); the instance stays usable
    // for fmi2FreeInstance.
    let cb = callbacks();
    let c = instantiate(&cb, false);
    unsafe {
        assert_eq!(fmi2SetInteger(c, [TestVars::count].as_ptr(), 1, [-1].as_ptr()), OK);
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), OK);
        assert_eq!(fmi2EnterInitializationMode(c), OK);
        assert!(fmi2ExitInitializationMode(c) >= ERROR);
        assert!(logged_containing("count must be >= 0"));
        fmi2FreeInstance(c);
    }
}

/// A freed handle stays valid memory and is refused (Miri reports a read of freed memory); a
/// second free does nothing; handles are reused only after the quarantine, so the handles of a
/// long run of instantiate/free stay bounded.
#[test]
fn a_freed_handle_is_refused_and_handles_are_reused_after_a_quarantine() {
    let cb = callbacks();
    let c = instantiate(&cb, true);
    unsafe {
        fmi2FreeInstance(c);
        let mut v = 0.0;
        assert_eq!(fmi2GetReal(c, [TestVars::y].as_ptr(), 1, &mut v), ERROR);
        assert_eq!(fmi2DoStep(c, 0.0, 0.1, 1), ERROR);
        assert_eq!(fmi2Terminate(c), ERROR);
        fmi2FreeInstance(c);
    }
    // The quarantine (1024 handles per model) is too long for Miri's interpreter.
    if cfg!(miri) {
        return;
    }
    let mut seen = std::collections::HashSet::new();
    for k in 0..3000 {
        let d = instantiate(&cb, false);
        // Not reused before 1024 more frees (the other tests free a few into the same pool).
        assert!(k >= 1000 || d != c, "the freed handle came back after {k} instances");
        seen.insert(d as usize);
        unsafe { fmi2FreeInstance(d) };
    }
    // At most the quarantine, a new one, and what other tests put in the pool meanwhile.
    assert!(seen.len() <= 1100, "{} distinct handles for 3000 instances", seen.len());
    assert!(seen.contains(&(c as usize)), "the freed handle was never reused");
}

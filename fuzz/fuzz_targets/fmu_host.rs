//! What the FMU targets share as the host: a silent fmi2 logger and its callbacks, and the
//! rule that a panic the export layer catches (it becomes fmi2Fatal with a message) is a
//! finding too, not only one that escapes: a hook after the FMUs' own notes every panic.

use fmi_export::ffi::{fmi2CallbackFunctions, fmi2Status, fmi2String};
use std::ffi::c_void;
use std::sync::atomic::{AtomicBool, Ordering};

unsafe extern "C" fn logger(_: *mut c_void, _: fmi2String, _: fmi2Status, _: fmi2String, _: fmi2String, _args: ...) {}

pub const CALLBACKS: fmi2CallbackFunctions = fmi2CallbackFunctions {
    logger: Some(logger),
    allocateMemory: None,
    freeMemory: None,
    stepFinished: None,
    componentEnvironment: std::ptr::null_mut(),
};
pub const OK: fmi2Status = 0;

static PANICKED: AtomicBool = AtomicBool::new(false);

/// Call after the first instantiation (which installs the FMUs' hook).
pub fn note_panics() {
    let fmu_hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        PANICKED.store(true, Ordering::Relaxed);
        eprintln!("panic inside the FMU: {info}");
        fmu_hook(info)
    }));
}

/// Fails the input if a panic happened during it.
pub fn assert_none() {
    assert!(!PANICKED.load(Ordering::Relaxed), "the model panicked (caught by the export layer)");
}

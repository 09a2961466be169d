//! The fmuResourceLocation parser of the FMUs (`fmi_export::ffi::resource_dir`).
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let _ = fmi_export::ffi::resource_dir(text);
});

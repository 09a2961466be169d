//! The .ssp archive: the input is the archive, opened as `microrobot run x.ssp` opens it
//! (extraction with the archive checks into a temp folder, then the system description).
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::PathBuf;
use std::sync::OnceLock;

fn file() -> &'static PathBuf {
    static F: OnceLock<PathBuf> = OnceLock::new();
    F.get_or_init(|| std::env::temp_dir().join(format!("microrobot-fuzz-{}.ssp", std::process::id())))
}

fuzz_target!(|data: &[u8]| {
    std::fs::write(file(), data).unwrap();
    let _ = microrobot::master::Scenario::open(file(), None);
});

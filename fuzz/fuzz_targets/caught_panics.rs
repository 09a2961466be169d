//! A panic the export layer catches (it becomes fmi2Fatal with a message) is a finding of the
//! FMU targets too, not only one that escapes: a hook after the FMUs' own notes every panic.

use std::sync::atomic::{AtomicBool, Ordering};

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

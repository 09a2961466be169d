//! The modelDescription.xml reader the master uses (size and depth checks, the deserializer,
//! the variable checks), then what the master reads from a parsed description.
#![no_main]
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    if let Ok(md) = microrobot::master::archive::parse_model_description(text) {
        let _ = md.model_identifier();
        for v in &md.model_variables.variables {
            let _ = (v.causality(), v.variability(), v.start(), v.type_name());
        }
    }
});

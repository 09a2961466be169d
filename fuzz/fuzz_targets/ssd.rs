//! The SSP system description reader: an ssd text resolved as the master does (size and depth
//! checks, the deserializer, components, connectors, bindings, connections, experiment), in a
//! folder where every FMU the scenarios name exists (as an empty file: only resolution runs).
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

fn base() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("microrobot-fuzz-ssd-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("resources")).unwrap();
        for id in
            ["VibrationMotor", "OneDof", "Platform", "PositionController", "SpeedController", "TrajectoryGenerator"]
        {
            std::fs::write(dir.join(format!("resources/{id}.fmu")), b"").unwrap();
        }
        std::fs::write(dir.join("x.ssv"), SSV).unwrap();
        dir
    })
}

const SSV: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<ssv:ParameterSet version="1.0" name="p" xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues">
  <ssv:Parameters><ssv:Parameter name="V_s"><ssv:Real value="1"/></ssv:Parameter></ssv:Parameters>
</ssv:ParameterSet>
"#;

fuzz_target!(|data: &[u8]| {
    let Ok(text) = std::str::from_utf8(data) else { return };
    let base = base();
    let _ = microrobot::master::ssd::spec_from_text(text, &base.join("SystemStructure.ssd"), base, None);
});

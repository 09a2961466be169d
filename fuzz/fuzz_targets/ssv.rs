//! The SSP parameter-set (.ssv) reader: the input is the x.ssv a fixed system description binds
//! to its component (the file is read and resolved as the master does).
#![no_main]
use libfuzzer_sys::fuzz_target;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

const SSD: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription version="1.0" name="fuzz"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon">
  <ssd:System name="S">
    <ssd:Elements>
      <ssd:Component name="Motor" source="resources/VibrationMotor.fmu">
        <ssd:Connectors><ssd:Connector name="omega" kind="output"><ssc:Real/></ssd:Connector></ssd:Connectors>
        <ssd:ParameterBindings><ssd:ParameterBinding source="x.ssv"/></ssd:ParameterBindings>
      </ssd:Component>
    </ssd:Elements>
  </ssd:System>
</ssd:SystemStructureDescription>
"#;

fn base() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let dir = std::env::temp_dir().join(format!("microrobot-fuzz-ssv-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("resources")).unwrap();
        std::fs::write(dir.join("resources/VibrationMotor.fmu"), b"").unwrap();
        dir
    })
}

fuzz_target!(|data: &[u8]| {
    let base = base();
    std::fs::write(base.join("x.ssv"), data).unwrap();
    let _ = microrobot::master::ssd::spec_from_text(SSD, &base.join("SystemStructure.ssd"), base, None);
});

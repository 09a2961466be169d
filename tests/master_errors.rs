//! Bad system descriptions: each gets a clear error before any FMU is instantiated, and no
//! output is written.

#[path = "common/master.rs"]
mod common;
use common::*;
use microrobot::master::{self, Error, RunOptions};

/// Runs the ssd and returns the configuration error; checks nothing was written.
fn config_error(ssd: &str) -> String {
    let fmus = fmu_dir(&["VibrationMotor"]);
    let dir = scenario(ssd);
    let out = tempfile::tempdir().unwrap();
    let target = out.path().join("res");
    let opts = RunOptions { fmu_dir: Some(fmus.clone()), out_dir: target.clone(), ..Default::default() };
    let e = match master::run_scenario(dir.path(), &opts) {
        Err(Error::Config(m)) => m,
        Err(e) => panic!("expected a configuration error, got {e}"),
        Ok(_) => panic!("expected a configuration error, the run succeeded"),
    };
    assert!(!target.exists(), "{} was created", target.display());
    // Packaging refuses it too, and leaves no .ssp behind.
    let ssp = out.path().join("x.ssp");
    assert!(master::package_ssp(dir.path(), &fmus, &ssp).is_err());
    assert!(!ssp.exists());
    assert_eq!(std::fs::read_dir(out.path()).unwrap().count(), 0, "stray files in the output folder");
    e
}

/// The two-motor system with the first `from` (in MotorD, or the one place it stands) rewritten
/// to `to` is refused with an error naming every one of `parts`.
fn refused_when_edited(from: &str, to: &str, parts: &[&str]) {
    let ssd = two_motors("1", "1", 0.01);
    assert!(ssd.contains(from), "{from:?} is not in the description");
    let e = config_error(&ssd.replacen(from, to, 1));
    for part in parts {
        assert!(e.contains(part), "{part:?} not named in: {e}");
    }
}

#[test]
fn unknown_connector() {
    refused_when_edited(
        "<ssd:Connector name=\"omega\"",
        "<ssd:Connector name=\"omgea\"",
        &["unknown connector MotorD.omgea"],
    );
}

#[test]
fn connection_to_an_undeclared_connector() {
    let ssd = two_motors("1", "1", 0.01)
        .replace("  </ssd:System>", &format!("{}  </ssd:System>", connections(&[("MotorD.current", "MotorE.V_in")])));
    let e = config_error(&ssd);
    assert!(e.contains("unknown connector MotorE.V_in"), "{e}");
}

#[test]
fn unknown_parameter() {
    refused_when_edited("MotorD.phi", "MotorD.psi", &["unknown parameter MotorD.psi"]);
}

#[test]
fn missing_fmu() {
    let ssd = two_motors("1", "1", 0.01).replacen("resources/VibrationMotor.fmu", "resources/NoSuchMotor.fmu", 1);
    let e = config_error(&ssd);
    assert!(e.contains("MotorD") && e.contains("NoSuchMotor.fmu") && e.contains("not found"), "{e}");
}

#[test]
fn connector_type_mismatch() {
    refused_when_edited(
        "<ssd:Connector name=\"omega\" kind=\"output\"><ssc:Real/>",
        "<ssd:Connector name=\"omega\" kind=\"output\"><ssc:Boolean/>",
        &["type mismatch", "MotorD.omega", "Boolean", "Real"],
    );
}

#[test]
fn parameter_type_mismatch() {
    refused_when_edited(
        "<ssv:Parameter name=\"MotorD.phi\"><ssv:Real value=\"1.5707963267948966\"/>",
        "<ssv:Parameter name=\"MotorD.phi\"><ssv:Integer value=\"1\"/>",
        &["type mismatch", "MotorD.phi", "Integer"],
    );
}

#[test]
fn connector_kind_mismatch() {
    refused_when_edited(
        "<ssd:Connector name=\"omega\" kind=\"output\"",
        "<ssd:Connector name=\"omega\" kind=\"input\"",
        &["MotorD.omega", "causality"],
    );
}

/// The armature current depends directly on V_s, so feeding each motor's current into the
/// other's voltage is a cycle of direct-feedthrough dependencies.
#[test]
fn algebraic_loop() {
    let ssd = two_motors("1", "1", 0.01).replace(
        "  </ssd:System>",
        &format!(
            "{}  </ssd:System>",
            connections(&[("MotorD.current", "MotorE.V_s"), ("MotorE.current", "MotorD.V_s")])
        ),
    );
    let ssd = ssd.replace(
        "<ssd:Connector name=\"theta\" kind=\"output\"><ssc:Real/></ssd:Connector>",
        "<ssd:Connector name=\"V_s\" kind=\"input\"><ssc:Real/></ssd:Connector><ssd:Connector name=\"theta\" kind=\"output\"><ssc:Real/></ssd:Connector>",
    );
    let e = config_error(&ssd);
    assert!(e.contains("algebraic loop"), "{e}");
    for part in ["MotorD.current", "MotorE.V_s", "MotorE.current", "MotorD.V_s"] {
        assert!(e.contains(part), "{part} not named in: {e}");
    }
}

#[test]
fn unparsable_xml() {
    refused_when_edited("</ssd:Elements>", "</ssd:Elemnts>", &["cannot parse the XML"]);
}

#[test]
fn missing_fmi2_functions_are_reported_not_panicked() {
    // An FMU whose binary is a library without any fmi2 function (libm).
    let fmus = fmu_dir(&["VibrationMotor"]);
    let libm = ["/lib/x86_64-linux-gnu/libm.so.6", "/usr/lib/x86_64-linux-gnu/libm.so.6", "/lib64/libm.so.6"]
        .into_iter()
        .find(|p| std::path::Path::new(p).is_file())
        .expect("libm.so.6 for a library without fmi2 symbols");
    let work = tempfile::tempdir().unwrap();
    let mut src = zip::ZipArchive::new(std::fs::File::open(fmus.join("VibrationMotor.fmu")).unwrap()).unwrap();
    let md = std::io::read_to_string(src.by_name("modelDescription.xml").unwrap()).unwrap();
    let fmu_path = work.path().join("resources/VibrationMotor.fmu");
    std::fs::create_dir_all(fmu_path.parent().unwrap()).unwrap();
    let mut z = zip::ZipWriter::new(std::fs::File::create(&fmu_path).unwrap());
    let o = zip::write::SimpleFileOptions::default();
    use std::io::Write;
    z.start_file("modelDescription.xml", o).unwrap();
    z.write_all(md.as_bytes()).unwrap();
    z.start_file("binaries/linux64/VibrationMotor.so", o).unwrap();
    z.write_all(&std::fs::read(libm).unwrap()).unwrap();
    z.finish().unwrap();
    std::fs::write(work.path().join("SystemStructure.ssd"), two_motors("1", "1", 0.01)).unwrap();
    let out = work.path().join("res");
    let opts = RunOptions { out_dir: out.clone(), ..Default::default() };
    let Err(Error::Config(e)) = master::run_scenario(work.path(), &opts) else {
        panic!("expected a configuration error")
    };
    assert!(
        e.contains("does not export the required function(s)")
            && e.contains("fmi2DoStep")
            && e.contains("fmi2Instantiate"),
        "{e}"
    );
    assert!(!out.exists());
}

//! Shared helpers of the master's integration tests (`#[path = "common/master.rs"] mod common;`).
#![allow(dead_code)]

use std::path::{Path, PathBuf};

pub fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The built FMUs; fails (never skips) when one is missing.
pub fn fmu_dir(ids: &[&str]) -> PathBuf {
    built_fmus("out/fmus", ids)
}

/// The FMI 3.0 FMUs `cargo fmus` writes to out/fmus/fmi3; fails (never skips) when one is missing.
pub fn fmi3_dir(ids: &[&str]) -> PathBuf {
    built_fmus("out/fmus/fmi3", ids)
}

fn built_fmus(folder: &str, ids: &[&str]) -> PathBuf {
    let dir = root().join(folder);
    for id in ids {
        let f = dir.join(format!("{id}.fmu"));
        assert!(f.is_file(), "{} is missing: run `cargo fmus` first to build the FMUs", f.display());
    }
    dir
}

pub const HEAD: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription version="1.0" name="test"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues">
  <ssd:System name="Test">
"#;

/// A system-level ParameterBinding from (name, value) pairs (Real values).
pub fn params(list: &[(&str, &str)]) -> String {
    let mut s = String::from(
        "    <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>\n      <ssv:ParameterSet version=\"1.0\" name=\"p\"><ssv:Parameters>\n",
    );
    for (n, v) in list {
        s += &format!("        <ssv:Parameter name=\"{n}\"><ssv:Real value=\"{v}\"/></ssv:Parameter>\n");
    }
    s += "      </ssv:Parameters></ssv:ParameterSet>\n    </ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>\n";
    s
}

/// A component with Real connectors (name, kind).
pub fn component(name: &str, id: &str, connectors: &[(&str, &str)]) -> String {
    let mut s = format!("      <ssd:Component name=\"{name}\" source=\"resources/{id}.fmu\"><ssd:Connectors>\n");
    for (c, k) in connectors {
        s += &format!("        <ssd:Connector name=\"{c}\" kind=\"{k}\"><ssc:Real/></ssd:Connector>\n");
    }
    s += "      </ssd:Connectors></ssd:Component>\n";
    s
}

pub fn connections(list: &[(&str, &str)]) -> String {
    let mut s = String::from("    <ssd:Connections>\n");
    for (a, b) in list {
        let (ae, ac) = a.split_once('.').unwrap();
        let (be, bc) = b.split_once('.').unwrap();
        s += &format!(
            "      <ssd:Connection startElement=\"{ae}\" startConnector=\"{ac}\" endElement=\"{be}\" endConnector=\"{bc}\"/>\n"
        );
    }
    s += "    </ssd:Connections>\n";
    s
}

pub fn tail(stop: f64, step: f64, interval: f64) -> String {
    format!(
        r#"  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="{stop}">
    <ssd:Annotations><ssc:Annotation type="org.microrobot.master">
      <mr:Master xmlns:mr="urn:microrobot:master" stepSize="{step}" outputInterval="{interval}"/>
    </ssc:Annotation></ssd:Annotations>
  </ssd:DefaultExperiment>
</ssd:SystemStructureDescription>
"#
    )
}

/// Writes `ssd` as `<dir>/SystemStructure.ssd` in a new temp folder.
pub fn scenario(ssd: &str) -> tempfile::TempDir {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("SystemStructure.ssd"), ssd).unwrap();
    dir
}

pub const MOTOR_OUT: &[(&str, &str)] = &[
    ("theta", "output"),
    ("omega", "output"),
    ("f_x", "output"),
    ("f_z", "output"),
    ("n_y", "output"),
    ("current", "output"),
];

/// Two VibrationMotor instances side by side (D at phi = +pi/2, E at -pi/2), constant voltages.
pub fn two_motors(v_d: &str, v_e: &str, stop: f64) -> String {
    format!(
        "{HEAD}{}    <ssd:Elements>\n{}{}    </ssd:Elements>\n{}",
        params(&[
            ("MotorD.V_s", v_d),
            ("MotorD.phi", "1.5707963267948966"),
            ("MotorE.V_s", v_e),
            ("MotorE.phi", "-1.5707963267948966"),
        ]),
        component("MotorD", "VibrationMotor", MOTOR_OUT),
        component("MotorE", "VibrationMotor", MOTOR_OUT),
        tail(stop, 1e-5, 1e-3)
    )
}

/// Reads a results CSV back: header and rows of numbers.
pub fn read_csv(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut r = csv::Reader::from_path(path).unwrap();
    let header: Vec<String> = r.headers().unwrap().iter().map(String::from).collect();
    let rows = r
        .records()
        .map(|rec| {
            rec.unwrap().iter().map(|f| f.parse::<f64>().unwrap_or_else(|_| panic!("{f:?} is not a number"))).collect()
        })
        .collect();
    (header, rows)
}

/// Two motors at 1.2 V for 0.05 s, run by `method` (the default where `None`), where
/// `--set-at` puts NaN on MotorE.V_s at t = 0.01 s: the report and the folder holding its CSV.
pub fn run_with_nan_into_motor_e(
    method: Option<microrobot::master::Method>,
) -> (microrobot::master::RunReport, tempfile::TempDir) {
    let fmus = fmu_dir(&["VibrationMotor"]);
    let dir = scenario(&two_motors("1.2", "1.2", 0.05));
    let out = tempfile::tempdir().unwrap();
    let opts = microrobot::master::RunOptions {
        fmu_dir: Some(fmus),
        out_dir: out.path().join("res"),
        method,
        output_interval: Some(1e-3),
        perturbations: vec![microrobot::master::Perturbation {
            time: 0.01,
            signal: "MotorE.V_s".into(),
            value: f64::NAN,
        }],
        ..Default::default()
    };
    (microrobot::master::run_scenario(dir.path(), &opts).unwrap(), out)
}

//! FMI 3.0 FMUs under our master (issue 15): the closed loop, scenario (c), with every FMU in
//! its FMI 3.0 form and with a mix of versions gives the same result CSV as the FMI 2.0 FMUs,
//! byte for byte (same models, same arithmetic; the CSV holds every value in shortest
//! round-trip form, so equal text is equal bits). FMU failures name the fmi3 call.

#[path = "common/master.rs"]
mod common;
use common::*;
use microrobot::master::importer::{FmiVersion, FmuPackage};
use microrobot::master::{self, Perturbation, RunOptions, Scenario};
use std::path::{Path, PathBuf};

const IDS: [&str; 5] = ["TrajectoryGenerator", "PositionController", "SpeedController", "VibrationMotor", "Platform"];

fn closed_loop() -> PathBuf {
    root().join("scenarios/fig10_closed_loop")
}

/// Runs `scenario` (folder or .ssp) with FMUs from `fmus`; returns the results.csv text.
fn run_csv(scenario: &Path, fmus: &Path, stop: Option<f64>) -> String {
    let out = tempfile::tempdir().unwrap();
    let opts = RunOptions {
        fmu_dir: Some(fmus.to_path_buf()),
        out_dir: out.path().join("res"),
        stop,
        no_plot: true,
        // Held inputs: FMI 3.0 co-simulation has no input derivatives, so the scenario's
        // interpolation reaches only FMI 2.0 targets (scenarios/README.md).
        interpolation: Some(0),
        ..Default::default()
    };
    let report = master::run_scenario(scenario, &opts).unwrap().into_result().unwrap();
    std::fs::read_to_string(report.csv).unwrap()
}

/// The FMI version of each component of a scenario, as the master resolves its FMU file.
fn versions(scenario: &Path, fmus: &Path) -> Vec<(String, FmiVersion)> {
    let sc = Scenario::open(scenario, Some(fmus)).unwrap();
    sc.spec.components.iter().map(|c| (c.name.clone(), FmuPackage::unpack(&c.fmu).unwrap().version)).collect()
}

/// Asserts two result CSVs are the same text, naming the first differing row.
fn assert_same_csv(fmi3: &str, fmi2: &str, what: &str) {
    assert!(fmi2.lines().count() > 9000, "{what}: the FMI 2 run recorded {} lines", fmi2.lines().count());
    if fmi3 != fmi2 {
        let (i, (a, b)) = fmi3.lines().zip(fmi2.lines()).enumerate().find(|(_, (a, b))| a != b).unwrap_or_default();
        panic!("{what}: results differ from the FMI 2.0 run first at line {}:\n  fmi3: {a}\n  fmi2: {b}", i + 1);
    }
}

#[test]
fn closed_loop_of_fmi3_fmus_equals_the_fmi2_run_bit_for_bit() {
    let (fmi2, fmi3) = (fmu_dir(&IDS), fmi3_dir(&IDS));
    let all3 = versions(&closed_loop(), &fmi3);
    assert_eq!(all3.len(), 7);
    assert!(all3.iter().all(|(_, v)| *v == FmiVersion::V3), "{all3:?}");
    assert!(versions(&closed_loop(), &fmi2).iter().all(|(_, v)| *v == FmiVersion::V2));
    assert_same_csv(&run_csv(&closed_loop(), &fmi3, None), &run_csv(&closed_loop(), &fmi2, None), "all FMI 3.0");
}

/// scenario (c) with the platform and the motors in FMI 3.0 (sources resources/fmi3/...), the
/// trajectory and the controllers in FMI 2.0, packed as an .ssp.
#[test]
fn closed_loop_mixing_fmi3_plant_and_fmi2_controllers_equals_the_fmi2_run_bit_for_bit() {
    let (fmi2, _) = (fmu_dir(&IDS), fmi3_dir(&IDS));
    let mixed = mixed_ssd();
    assert_eq!(mixed.matches("resources/fmi3/").count(), 3, "Platform, MotorD and MotorE");
    let dir = scenario(&mixed);
    let got = versions(dir.path(), &fmi2);
    let v3: Vec<&str> = got.iter().filter(|(_, v)| *v == FmiVersion::V3).map(|(n, _)| n.as_str()).collect();
    assert_eq!(v3, ["MotorD", "MotorE", "Platform"], "{got:?}");
    let ssp = dir.path().join("mixed.ssp");
    master::package_ssp(dir.path(), &fmi2, &ssp).unwrap();
    let from_ssp = run_csv(&ssp, Path::new("/nonexistent"), None);
    assert_same_csv(&from_ssp, &run_csv(&closed_loop(), &fmi2, None), "mixed versions");
}

/// The ssd of scenario (c) with the platform and the motors in FMI 3.0 (sources resources/fmi3/...).
fn mixed_ssd() -> String {
    let mut mixed = std::fs::read_to_string(closed_loop().join("SystemStructure.ssd")).unwrap();
    for id in ["Platform", "VibrationMotor"] {
        mixed =
            mixed.replace(&format!("source=\"resources/{id}.fmu\""), &format!("source=\"resources/fmi3/{id}.fmu\""));
    }
    mixed
}

/// The order each connection passed in 1 ms of `scenario` with interpolation 2 asked for, as
/// (order, connections, why).
fn interpolation_use(scenario: &Path, fmus: &Path) -> Vec<(u32, usize, Option<String>)> {
    let out = tempfile::tempdir().unwrap();
    let opts = RunOptions {
        fmu_dir: Some(fmus.to_path_buf()),
        out_dir: out.path().join("res"),
        stop: Some(1e-3),
        no_plot: true,
        interpolation: Some(2),
        ..Default::default()
    };
    let report = master::run_scenario(scenario, &opts).unwrap().into_result().unwrap();
    report.run.interpolation_use.into_iter().map(|u| (u.order, u.connections, u.why)).collect()
}

/// With interpolation 2 asked for, the run reports the order each connection really passed:
/// 0 into an FMI 3.0 FMU (no input derivatives), 0 out of one (the master reads none), 2
/// between FMI 2.0 FMUs; and the summary line says so.
#[test]
fn the_run_names_the_interpolation_order_each_connection_used() {
    use master::system::OrderUse;
    let fmi2 = fmu_dir(&IDS);
    let dir = scenario(&mixed_ssd());
    let mixed = interpolation_use(dir.path(), &fmi2);
    assert_eq!(mixed.iter().map(|u| u.1).sum::<usize>(), 20, "{mixed:?}");
    let groups: Vec<(u32, Option<&str>)> = mixed.iter().map(|u| (u.0, u.2.as_deref())).collect();
    let (no_input, no_output) =
        ("FMI 3.0 has no input derivatives", "the master reads no output derivatives from FMI 3.0");
    assert_eq!(groups, [(0, Some(no_input)), (0, Some(no_output)), (2, None)]);
    let uses: Vec<OrderUse> =
        mixed.into_iter().map(|(order, connections, why)| OrderUse { order, connections, why }).collect();
    let text = OrderUse::describe(&uses);
    let expected = format!(
        "input interpolation: 0 on {} connections ({no_input}), 0 on {} ({no_output}), 2 on {}",
        uses[0].connections, uses[1].connections, uses[2].connections
    );
    assert_eq!(text, expected);
    assert_eq!(interpolation_use(&closed_loop(), &fmi2), [(2, 20, None)], "all FMI 2.0");
    assert_eq!(OrderUse::describe(&[OrderUse { order: 0, connections: 20, why: None }]), "inputs held");
}

#[test]
fn the_documented_command_runs_the_fmi3_set() {
    let fmi3 = fmi3_dir(&IDS);
    let out = tempfile::tempdir().unwrap();
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_microrobot"))
        .current_dir(root())
        .args(["run", "scenarios/fig10_closed_loop", "--stop", "0.01", "--fmus"])
        .arg(&fmi3)
        .arg("--out")
        .arg(out.path())
        .status()
        .unwrap();
    assert!(status.success());
    let (header, rows) = read_csv(&out.path().join("results.csv"));
    assert_eq!(header[0], "time");
    assert!((rows.last().unwrap()[0] - 0.01).abs() < 1e-12);
}

#[test]
fn an_fmi3_failure_mid_run_names_the_fmi3_call_and_status() {
    let fmi3 = fmi3_dir(&["VibrationMotor"]);
    let ssd =
        two_motors("1.2", "1.2", 0.05).replace("resources/VibrationMotor.fmu", "resources/fmi3/VibrationMotor.fmu");
    let dir = scenario(&ssd);
    let out = tempfile::tempdir().unwrap();
    let opts = RunOptions {
        fmu_dir: Some(fmi3.parent().unwrap().to_path_buf()),
        out_dir: out.path().join("res"),
        no_plot: true,
        perturbations: vec![Perturbation { time: 0.01, signal: "MotorE.V_s".into(), value: f64::NAN }],
        ..Default::default()
    };
    let report = master::run_scenario(dir.path(), &opts).unwrap();
    let f = report.run.failure.clone().expect("the NaN input must fail the run");
    assert_eq!((f.instance.as_str(), f.call, f.status), ("MotorE", "fmi3DoStep", Some(3)));
    let text = f.to_string();
    assert!(text.contains("fmi3DoStep returned fmi3Error") && text.contains("V_s"), "{text}");
    // Past the stop time given to fmi3EnterInitializationMode the FMU refuses to step.
    let sc = Scenario::open(dir.path(), Some(fmi3.parent().unwrap())).unwrap();
    let mut sys = master::System::load(&sc).unwrap();
    sys.initialize().unwrap();
    let e = sys.run_with_step(0.06, 1e-3).unwrap_err().to_string();
    assert!(e.contains("fmi3DoStep") && e.contains("stop"), "{e}");
}

//! The co-simulation master end to end: several instances of one FMU, the step loop, the CSV,
//! failure handling, Gauss-Seidel versus Jacobi, the repository's scenarios.

#[path = "common/master.rs"]
mod common;
use common::*;
use microrobot::master::{self, Error, Method, RunOptions, Scenario, System};

#[test]
fn vibration_motor_twice_side_by_side() {
    let fmus = fmu_dir(&["VibrationMotor"]);
    let dir = scenario(&two_motors("1.2", "0.8", 0.05));
    let sc = Scenario::open(dir.path(), Some(&fmus)).unwrap();
    let mut sys = System::load(&sc).unwrap();
    assert_eq!(sys.stop, Some(0.05)); // the ssd's DefaultExperiment
    sys.stop = Some(0.06); // the FMUs are told this stop time and refuse steps past it
    sys.initialize().unwrap();
    sys.run(0.05).unwrap();
    assert_eq!(sys.steps(), 5000);
    assert!((sys.time() - 0.05).abs() < 1e-12);
    let (wd, we) = (sys.value("MotorD.omega").unwrap(), sys.value("MotorE.omega").unwrap());
    // Independent instances: different voltages give different speeds, both spinning up
    // towards their no-load speeds (1265 rad/s at 1.2 V, about 780 rad/s at 0.8 V).
    assert!(wd > 800.0 && wd < 1265.0, "omega_D = {wd}");
    assert!(we > 400.0 && we < 800.0, "omega_E = {we}");
    // Stepping further moves both on.
    sys.run(0.06).unwrap();
    assert!(sys.value("MotorD.omega").unwrap() > wd);
    assert!(sys.value("MotorE.omega").unwrap() > we);
    // Past the stop time given to fmi2SetupExperiment the FMUs refuse to step, cleanly.
    let e = sys.run(0.07).unwrap_err().to_string();
    assert!(e.contains("fmi2DoStep") && e.contains("stopTime"), "{e}");
}

#[test]
fn fmu_error_mid_run_stops_with_the_fmus_message_and_keeps_the_rows() {
    let (report, _out) = run_with_nan_into_motor_e(None);
    let f = report.run.failure.clone().expect("the NaN input must fail the run");
    assert_eq!(f.instance, "MotorE");
    assert_eq!(f.call, "fmi2DoStep");
    assert!((f.time - 0.01).abs() < 1e-9, "{}", f.time);
    assert_eq!(f.status, Some(3));
    let text = f.to_string();
    assert!(text.contains("V_s") && text.contains("NaN"), "{text}");
    // Rows at t = 0, 0.001, ..., 0.01 are kept, flushed, and parse back.
    let (header, rows) = read_csv(&report.csv);
    assert_eq!(header[0], "time");
    assert_eq!(rows.len(), 11);
    assert!((rows[10][0] - 0.01).abs() < 1e-12);
    assert!(matches!(report.into_result(), Err(Error::Fmu(_))));
}

#[test]
fn parameter_refused_at_initialization_names_the_parameter_and_writes_nothing() {
    let fmus = fmu_dir(&["VibrationMotor"]);
    let ssd = two_motors("1.2", "1.2", 0.01).replace(
        "<ssv:Parameter name=\"MotorD.V_s\">",
        "<ssv:Parameter name=\"MotorD.J\"><ssv:Real value=\"NaN\"/></ssv:Parameter><ssv:Parameter name=\"MotorD.V_s\">",
    );
    let dir = scenario(&ssd);
    let out = tempfile::tempdir().unwrap();
    let opts = RunOptions { fmu_dir: Some(fmus), out_dir: out.path().join("res"), ..Default::default() };
    let Err(Error::Fmu(f)) = master::run_scenario(dir.path(), &opts) else { panic!("expected an FMU error") };
    assert_eq!(f.instance, "MotorD");
    assert!(f.call == "fmi2ExitInitializationMode" || f.call == "fmi2GetReal", "{f}");
    assert!(f.to_string().contains('J'), "{f}");
    assert!(!out.path().join("res").exists());
}

/// SpeedController + VibrationMotor loop at a constant reference, 0.1 s at h = 10 us.
fn speed_loop(method: Method) -> (Vec<String>, Vec<Vec<f64>>) {
    let fmus = fmu_dir(&["VibrationMotor", "SpeedController"]);
    let ssd = format!(
        "{HEAD}{}    <ssd:Elements>\n{}{}    </ssd:Elements>\n{}{}",
        params(&[("Speed.omega_ref", "1000")]),
        component("Speed", "SpeedController", &[("omega", "input"), ("theta", "input"), ("V_s", "output")]),
        component("Motor", "VibrationMotor", &[("V_s", "input"), ("theta", "output"), ("omega", "output")]),
        connections(&[("Motor.omega", "Speed.omega"), ("Motor.theta", "Speed.theta"), ("Speed.V_s", "Motor.V_s")]),
        tail(0.1, 1e-5, 1e-4)
    );
    let dir = scenario(&ssd);
    let out = tempfile::tempdir().unwrap();
    let opts = RunOptions {
        fmu_dir: Some(fmus),
        out_dir: out.path().to_path_buf(),
        method: Some(method),
        no_plot: true,
        ..Default::default()
    };
    let r = master::run_scenario(dir.path(), &opts).unwrap().into_result().unwrap();
    assert_eq!(r.run.order, vec!["Speed", "Motor"]);
    read_csv(&r.csv)
}

/// Jacobi hands the motor the voltage of t_n where Gauss-Seidel hands it that of t_n+1, a
/// delay of one step h = 1e-5 s in a loop whose time constant is about 15 ms (docs/paper-reading.md
/// section 4). The difference in omega is then of order h * |d omega/dt|: at most about
/// 1e-5 s * 1e5 rad/s^2 = 1 rad/s during the spin-up (the motor accelerates at well under
/// 1e5 rad/s^2), and it decays with the loop. Tolerances: 2 rad/s anywhere (0.2 % of the
/// reference), 0.05 rad/s at the end, once the loop has settled (7 time constants).
#[test]
fn gauss_seidel_and_jacobi_agree_on_the_speed_loop() {
    let (h1, gs) = speed_loop(Method::GaussSeidel);
    let (h2, ja) = speed_loop(Method::Jacobi);
    assert_eq!(h1, h2);
    assert_eq!(gs.len(), ja.len());
    let col = h1.iter().position(|c| c == "Motor.omega").unwrap();
    let max = gs.iter().zip(&ja).map(|(a, b)| (a[col] - b[col]).abs()).fold(0.0, f64::max);
    let end = (gs.last().unwrap()[col] - ja.last().unwrap()[col]).abs();
    let w = gs.last().unwrap()[col];
    assert!((w - 1000.0).abs() < 5.0, "the loop tracks its reference: omega(0.1 s) = {w}");
    assert!(max < 2.0, "max |omega_GS - omega_J| = {max} rad/s");
    assert!(end < 0.05, "|omega_GS - omega_J| at 0.1 s = {end} rad/s");
    eprintln!("GS vs Jacobi: max |d omega| = {max:.3e} rad/s, at 0.1 s {end:.3e} rad/s");
    assert!(max > 0.0, "the two methods must differ at all (else the test proves nothing)");
}

#[test]
fn closed_loop_scenario_runs_from_a_packaged_ssp_and_its_csv_parses_back() {
    let fmus = fmu_dir(&["TrajectoryGenerator", "PositionController", "SpeedController", "VibrationMotor", "Platform"]);
    let tmp = tempfile::tempdir().unwrap();
    let ssp = tmp.path().join("fig10.ssp");
    master::package_ssp(&root().join("scenarios/fig10_closed_loop"), &fmus, &ssp).unwrap();
    let opts = RunOptions { out_dir: tmp.path().join("out"), stop: Some(0.01), ..Default::default() };
    let r = master::run_scenario(&ssp, &opts).unwrap().into_result().unwrap();
    assert_eq!(
        r.run.order,
        vec!["Trajectory", "PositionController", "SpeedD", "MotorD", "SpeedE", "MotorE", "Platform"]
    );
    let (header, rows) = read_csv(&r.csv);
    assert_eq!(header[0], "time");
    for s in ["Platform.x", "Platform.theta", "PositionController.e_x", "Platform.hopping"] {
        assert!(header.iter().any(|h| h == s), "{s} not in {header:?}");
    }
    assert_eq!(rows.len(), 101); // 0.01 s at the scenario's 1e-4 s output interval
    assert!(rows.windows(2).all(|w| w[1][0] > w[0][0]));
    assert!(rows.iter().all(|r| r.len() == header.len()));
    assert!(r.png.as_ref().is_some_and(|p| std::fs::read(p).unwrap().starts_with(b"\x89PNG")));
}

#[test]
fn every_repository_scenario_runs_briefly() {
    let fmus = fmu_dir(&[
        "TrajectoryGenerator",
        "PositionController",
        "SpeedController",
        "VibrationMotor",
        "Platform",
        "OneDof",
    ]);
    let mut names: Vec<String> = std::fs::read_dir(root().join("scenarios"))
        .unwrap()
        .flatten()
        .filter(|e| e.path().join("SystemStructure.ssd").is_file())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    assert!(names.len() >= 4, "scenarios found: {names:?}");
    for name in &names {
        let out = tempfile::tempdir().unwrap();
        let opts = RunOptions {
            fmu_dir: Some(fmus.clone()),
            out_dir: out.path().to_path_buf(),
            stop: Some(0.002),
            ..Default::default()
        };
        let r = master::run_scenario(&root().join("scenarios").join(name), &opts)
            .unwrap_or_else(|e| panic!("{name}: {e}"))
            .into_result()
            .unwrap_or_else(|e| panic!("{name}: {e}"));
        assert!(r.run.recording.rows() >= 3, "{name}");
        assert!(r.csv.is_file() && r.png.is_some(), "{name}");
    }
}

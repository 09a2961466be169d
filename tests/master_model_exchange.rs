//! The model-exchange method on real FMUs (feature `model-exchange`): a system with a
//! component that does not offer Model Exchange is refused by name before anything runs.

#[path = "common/master.rs"]
mod common;
use common::*;
use microrobot::master::accuracy::{self, Case};
use microrobot::master::{self, Method, Perturbation, RunOptions};
use std::io::{Read, Write};
use std::path::Path;

/// A copy of `fmu` at `to` whose modelDescription.xml has no `<ModelExchange>` element.
fn without_model_exchange(fmu: &Path, to: &Path) {
    let mut archive = zip::ZipArchive::new(std::fs::File::open(fmu).unwrap()).unwrap();
    let mut out = zip::ZipWriter::new(std::fs::File::create(to).unwrap());
    for i in 0..archive.len() {
        let mut entry = archive.by_index(i).unwrap();
        let name = entry.name().to_string();
        let mut bytes = Vec::new();
        entry.read_to_end(&mut bytes).unwrap();
        if name == "modelDescription.xml" {
            let mut xml = String::from_utf8(bytes).unwrap();
            if let Some(start) = xml.find("<ModelExchange") {
                let rest = &xml[start..];
                let end = match (rest.find("/>"), rest.find("</ModelExchange>")) {
                    (Some(a), Some(b)) if b < a => b + "</ModelExchange>".len(),
                    (Some(a), _) => a + 2,
                    (None, Some(b)) => b + "</ModelExchange>".len(),
                    (None, None) => panic!("an unterminated <ModelExchange>"),
                };
                xml.replace_range(start..start + end, "");
            }
            bytes = xml.into_bytes();
        }
        out.start_file(name, zip::write::SimpleFileOptions::default()).unwrap();
        out.write_all(&bytes).unwrap();
    }
    out.finish().unwrap();
}

#[test]
fn a_component_without_model_exchange_is_refused_by_name() {
    let fmus = fmu_dir(&["VibrationMotor"]);
    let cs_only = tempfile::tempdir().unwrap();
    without_model_exchange(&fmus.join("VibrationMotor.fmu"), &cs_only.path().join("VibrationMotor.fmu"));
    let dir = scenario(&two_motors("1.2", "0.8", 0.01));
    let out = tempfile::tempdir().unwrap();
    let opts = RunOptions {
        fmu_dir: Some(cs_only.path().to_path_buf()),
        out_dir: out.path().join("res"),
        method: Some(Method::ModelExchange),
        ..Default::default()
    };
    let err = master::run_scenario(dir.path(), &opts).err().expect("a Co-Simulation-only component is refused");
    let text = err.to_string();
    assert!(text.contains("component MotorD") && text.contains("does not offer Model Exchange"), "{text}");
    assert!(!out.path().join("res/results.csv").exists(), "refused before anything runs");
    // The same system co-simulates.
    let opts = RunOptions { method: Some(Method::GaussSeidel), ..opts };
    master::run_scenario(dir.path(), &opts).unwrap().into_result().unwrap();
}

/// The last row's value of `column` in a results CSV.
fn last(csv: &Path, column: &str) -> f64 {
    let (header, rows) = read_csv(csv);
    let k = header.iter().position(|h| h == column).unwrap_or_else(|| panic!("no column {column}"));
    rows.last().unwrap()[k]
}

#[test]
fn two_motors_integrated_together_agree_with_a_fine_co_simulation() {
    let fmus = fmu_dir(&["VibrationMotor"]);
    let dir = scenario(&two_motors("1.2", "0.8", 0.05));
    let out = tempfile::tempdir().unwrap();
    let run = |method, step, name: &str| {
        let opts = RunOptions {
            fmu_dir: Some(fmus.clone()),
            out_dir: out.path().join(name),
            method: Some(method),
            step,
            output_interval: Some(1e-3),
            rtol: Some(1e-8),
            atol: Some(1e-10),
            ..Default::default()
        };
        master::run_scenario(dir.path(), &opts).unwrap().into_result().unwrap()
    };
    let me = run(Method::ModelExchange, None, "me");
    let cs = run(Method::GaussSeidel, Some(1e-6), "cs");
    let (_, rows) = read_csv(&me.csv);
    assert_eq!(rows.len(), 51, "t = 0, 0.001, ..., 0.05");
    for signal in ["MotorD.omega", "MotorE.omega", "MotorD.theta", "MotorE.theta"] {
        let (a, b) = (last(&me.csv, signal), last(&cs.csv, signal));
        assert!((a - b).abs() <= 1e-4 * b.abs(), "{signal}: model exchange {a}, co-simulation {b}");
    }
    let solver = me.run.solver.clone().expect("the solver's counts are reported");
    assert!(solver.starts_with("CVODE (BDF): "), "{solver}");
}

#[test]
fn a_refusal_during_the_integration_names_instance_call_and_time_and_keeps_the_rows() {
    // A --set-at value is a time event of the solver: the NaN reaches MotorE at t = 0.01 s.
    let (report, _out) = run_with_nan_into_motor_e(Some(Method::ModelExchange));
    let f = report.run.failure.clone().expect("the NaN input must fail the run");
    assert_eq!((f.instance.as_str(), f.status), ("MotorE", Some(3)), "{f}");
    assert!(f.call.starts_with("fmi2"), "{f}");
    assert!((f.time - 0.01).abs() < 1e-12, "refused at the perturbation's time, not at {}", f.time);
    let text = f.to_string();
    assert!(text.contains("V_s") && text.contains("NaN"), "{text}");
    // Rows at t = 0, 0.001, ..., 0.01 are kept (the time event lands on the output point).
    let (_, rows) = read_csv(&report.csv);
    assert_eq!(rows.len(), 11, "{rows:?}");
    assert!((rows[10][0] - 0.01).abs() < 1e-12);
}

#[test]
fn a_set_at_value_takes_effect_at_its_time() {
    let fmus = fmu_dir(&["VibrationMotor"]);
    let dir = scenario(&two_motors("1.2", "1.2", 0.02));
    let out = tempfile::tempdir().unwrap();
    let run = |perturbations, name: &str| {
        let opts = RunOptions {
            fmu_dir: Some(fmus.clone()),
            out_dir: out.path().join(name),
            method: Some(Method::ModelExchange),
            output_interval: Some(1e-3),
            perturbations,
            ..Default::default()
        };
        let report = master::run_scenario(dir.path(), &opts).unwrap().into_result().unwrap();
        read_csv(&report.csv)
    };
    let (header, held) = run(vec![], "held");
    let (_, changed) = run(vec![Perturbation { time: 0.01, signal: "MotorE.V_s".into(), value: 0.0 }], "changed");
    let e = header.iter().position(|h| h == "MotorE.omega").unwrap();
    let d = header.iter().position(|h| h == "MotorD.omega").unwrap();
    // One solver for both motors: the time event changes its steps, so equal within its tolerance.
    let close = |a: f64, b: f64| (a - b).abs() <= 1e-5 * b.abs();
    for k in 0..=10 {
        assert!(close(changed[k][e], held[k][e]), "MotorE unchanged up to 0.01 s (row {k})");
    }
    assert!(changed[20][e] < held[20][e] - 1.0, "MotorE slows once its voltage is cut");
    assert!(close(changed[20][d], held[20][d]), "MotorD does not see MotorE's voltage");
}

/// Issue 25's accuracy rule on scenario (b): x, y and theta at 0.4 s of the Model Exchange run
/// (the method's default tolerances) within 0.5 % of the converged Co-Simulation reference,
/// produced here: h = 1e-6 s held with the Platform's internal step = h (within 1e-5 relative
/// of h = 5e-7 s, docs/performance.md, "The converged reference"). Without the solver's largest
/// step (the communication step, 1e-5 s here) x was 25 % off: CVODE stepped over stick-slip events.
#[test]
fn scenario_b_agrees_with_the_converged_co_simulation_reference() {
    let fmus = fmu_dir(&["SpeedController", "VibrationMotor", "Platform"]);
    let case = Case::OpenLoop;
    let scenario = accuracy::open(&root(), case, &fmus).unwrap();
    let reference = case.reference(&scenario, Method::GaussSeidel, 1e-6).unwrap();
    let defaults = microrobot::master::model_exchange::SolverOptions::default();
    let me = case.model_exchange(&scenario, defaults.rtol, defaults.atol).unwrap();
    let d = accuracy::distance(&me, &reference);
    let bound = case.bound_with(accuracy::MODEL_EXCHANGE_BOUND, &reference);
    assert!(
        accuracy::within(&d, &bound),
        "model exchange {me:?}, reference {reference:?}: distance {d:?} beyond {bound:?}"
    );
}

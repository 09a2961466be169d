//! `microrobot crosscheck --out DIR`: the FMI Cross-Check files of every FMU, from the FMUs
//! themselves (modelica/fmi-cross-check, FMI-CROSS-CHECK-RULES.md, section 9.1.4):
//!
//! - `<Id>/<Id>_ref.opt`: `StartTime`, `StopTime`, `StepSize`, `RelTol` (and
//!   `OutputIntervalLength`), one `Name, value` per line;
//! - `<Id>/<Id>_in.csv` where the FMU has inputs: one column per input, linear interpolation
//!   between rows; a step is two rows at the same time, a communication point, from which on
//!   the value after the step applies (as FMPy's simulate_fmu applies inputs, `after_event`);
//! - `<Id>/<Id>_ref.csv`: a reference run by our master's importer (FMU defaults, the inputs
//!   of `_in.csv` interpolated at each communication point and set before the step), at most 10
//!   outputs (the first ones of the modelDescription), Booleans as 0/1;
//! - `<Id>/<Id>_ref.png`: its first [`PLOTTED`] outputs plotted (not a cross-check file: the
//!   packager puts all four into the FMU's `documentation/` as its reference result).
//!
//! CSV as the rules ask: comma separated, header names quoted and exactly the FMU's variable
//! names, numbers as C floating-point literals. The run: start 0, the FMU's DefaultExperiment
//! step, stop at the DefaultExperiment stopTime but at most [`MAX_STOP`], output every
//! [`OUTPUT_INTERVAL`] (or every step if that is longer). The input profiles are chosen here per
//! model identifier ([`profile`]); an FMU with an input no profile covers is refused, so a new
//! FMU cannot go without one silently.

use fmi_model_description::Causality;
use microrobot::master::importer::FmuPackage;
use microrobot::master::output::{plot, Recording};
use microrobot::master::ssd::{ComponentSpec, ExperimentSpec, ParameterSpec, SystemSpec, Value};
use microrobot::master::System;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Longest reference run, s.
pub const MAX_STOP: f64 = 0.1;
/// Output interval of the reference, s.
pub const OUTPUT_INTERVAL: f64 = 1e-4;
/// At most this many variables in `_ref.csv` (the rules' recommendation).
pub const MAX_VARIABLES: usize = 10;
/// Outputs drawn in `_ref.png`.
pub const PLOTTED: usize = 4;

/// One input's signal: (time, value) rows, linearly interpolated; equal times are a step.
type Rows = Vec<(f64, f64)>;

/// A step from `a` to `b` at `t` (two rows at the same time), held to `stop`.
fn step(a: f64, b: f64, t: f64, stop: f64) -> Rows {
    vec![(0.0, a), (t, a), (t, b), (stop, b)]
}

fn ramp(a: f64, b: f64, stop: f64) -> Rows {
    vec![(0.0, a), (stop, b)]
}

/// A harmonic force sampled every 1e-4 s: the form of eq (2)'s centrifugal force of an
/// eccentric spinning at `omega` (m r omega^2 along the rotating arm), `phase` shifting sin to
/// cos. A test signal of that form, not a motor's output.
fn harmonic(amplitude: f64, omega: f64, phase: f64, stop: f64) -> Rows {
    let n = (stop / 1e-4).round() as usize;
    (0..=n)
        .map(|i| {
            let t = i as f64 * 1e-4;
            (t, amplitude * (omega * t + phase).sin())
        })
        .collect()
}

/// The input profile of `input` of the FMU `id` over [0, stop] with step `h` (steps are put on
/// communication points k h, computed as the runs compute them).
fn profile(id: &str, input: &str, stop: f64, h: f64) -> Option<Rows> {
    let mid = |t: f64| (t / h).round() * h;
    let half_pi = std::f64::consts::FRAC_PI_2;
    // eq (2) force amplitudes m_e r omega^2 of the VibrationMotor defaults at the paper's
    // (1200, -1050) rad/s example are ~0.5 N; moments n_y = f_z times the ~1 cm lever
    let rows = match (id, input) {
        // eq (6): the motor spins up at 2 V, then the supply drops to 1.2 V
        ("VibrationMotor", "V_s") => step(2.0, 1.2, mid(0.06), stop),
        // eq (10): reference step, measured speed ramping towards it, angle of a 1000 rad/s spin
        ("SpeedController", "omega_ref") => step(1000.0, 1200.0, mid(0.05), stop),
        ("SpeedController", "omega") => ramp(900.0, 1150.0, stop),
        ("SpeedController", "theta") => ramp(0.0, 1000.0 * stop, stop),
        // eq (11): the robot lagging a moving set-point, a small rotation, then a set-point step
        ("PositionController", "x") => ramp(0.0, 8e-6, stop),
        ("PositionController", "y") => ramp(0.0, 1e-6, stop),
        ("PositionController", "theta") => ramp(0.0, 2e-4, stop),
        ("PositionController", "x_des") => ramp(0.0, 1.0e-5, stop),
        ("PositionController", "v_des") => step(1.0e-4, 0.0, mid(0.07), stop),
        ("PositionController", "theta_des") => step(0.0, 1e-4, mid(0.03), stop),
        // the eccentrics' angles (read by the phase-locked law only; eq 11 ignores them)
        ("PositionController", "theta_d") => ramp(0.0, -1100.0 * stop, stop),
        ("PositionController", "theta_e") => ramp(0.0, 900.0 * stop, stop),
        // eqs (3)-(5): motor D at +1200 rad/s and motor E at -1050 rad/s on the platform; the
        // vertical force and moment at half the ~0.5 N above: at full amplitude leg 3 lifts off
        // at t = 5.05 ms, outside the quasi-static contact model, and the FMU warns
        // (docs/assumptions.md, "Reference experiments"); at half every N_i stays above 0.1 N.
        // The horizontal force stays full, so the legs mostly slide (near the stick limit the
        // run is so sensitive that importers' rounding moves the pose by percent).
        ("Platform", "f_x_d") => harmonic(0.5, 1200.0, 0.0, stop),
        ("Platform", "f_z_d") => harmonic(0.25, 1200.0, half_pi, stop),
        ("Platform", "n_y_d") => harmonic(0.0025, 1200.0, half_pi, stop),
        ("Platform", "f_x_e") => harmonic(0.4, -1050.0, 0.0, stop),
        ("Platform", "f_z_e") => harmonic(0.2, -1050.0, half_pi, stop),
        ("Platform", "n_y_e") => harmonic(-0.002, -1050.0, half_pi, stop),
        // eq (1): one eccentric at 1000 rad/s on the 1-dof body
        ("OneDof", "f_x") => harmonic(0.3, 1000.0, 0.0, stop),
        ("OneDof", "f_z") => harmonic(0.3, 1000.0, half_pi, stop),
        _ => return None,
    };
    Some(rows)
}

/// The value of `rows` at `t` by linear interpolation (after a step at exactly `t`, its later
/// row), constant beyond the ends.
pub fn interpolate(rows: &[(f64, f64)], t: f64) -> f64 {
    let i = rows.partition_point(|&(ti, _)| ti <= t);
    if i == 0 {
        return rows[0].1;
    }
    if i == rows.len() {
        return rows[i - 1].1;
    }
    let (t0, v0) = rows[i - 1];
    let (t1, v1) = rows[i];
    v0 + (v1 - v0) * (t - t0) / (t1 - t0)
}

/// A number as a C floating-point literal that parses back to the same double.
fn num(v: f64) -> String {
    format!("{v:e}")
}

fn csv_header(names: &[String]) -> String {
    let mut s = String::from("\"time\"");
    for n in names {
        let _ = write!(s, ",\"{n}\"");
    }
    s.push('\n');
    s
}

/// The cross-check run of one FMU: its default experiment, cut at `MAX_STOP`.
struct Experiment {
    start: f64,
    stop: f64,
    h: f64,
    /// Steps between two output rows.
    every: u64,
    /// Steps in all.
    n: u64,
}

/// Writes the files of one FMU into `dir/<Id>/`; returns that folder.
pub fn write_fmu(fmu: &Path, dir: &Path) -> Result<PathBuf, String> {
    let err = |e: microrobot::master::Error| format!("{}: {e}", fmu.display());
    let package = FmuPackage::unpack(fmu).map_err(err)?;
    let id = package.model_identifier.clone();
    let md = &package.description;
    let de = md.default_experiment.clone().unwrap_or_default();
    let start = de.start_time.unwrap_or(0.0);
    if start != 0.0 {
        return Err(format!("{}: DefaultExperiment startTime {start}: the cross-check runs start at 0", fmu.display()));
    }
    let h = de.step_size.ok_or_else(|| format!("{}: no DefaultExperiment stepSize", fmu.display()))?;
    let stop = de.stop_time.unwrap_or(MAX_STOP).min(MAX_STOP);
    let every = ((OUTPUT_INTERVAL / h).round() as u64).max(1);
    let run = Experiment { start, stop, h, every, n: (stop / h).round() as u64 };
    let vars = &md.model_variables.variables;
    let inputs: Vec<&str> =
        vars.iter().filter(|v| v.causality() == Causality::Input).map(|v| v.name.as_str()).collect();
    let outputs: Vec<String> = vars
        .iter()
        .filter(|v| v.causality() == Causality::Output && matches!(v.type_name(), "Real" | "Boolean"))
        .take(MAX_VARIABLES)
        .map(|v| v.name.clone())
        .collect();
    let mut profiles = Vec::new();
    for &i in &inputs {
        let rows = profile(&id, i, stop, h).ok_or_else(|| {
            format!("{}: no cross-check input profile for {id}.{i}: add one to src/crosscheck.rs", fmu.display())
        })?;
        profiles.push(rows);
    }
    let out = dir.join(&id);
    std::fs::create_dir_all(&out).map_err(|e| format!("{}: {e}", out.display()))?;
    let write = |name: String, text: String| -> Result<(), String> {
        let p = out.join(name);
        microrobot::atomic::write(&p, text.as_bytes()).map(|_| ()).map_err(|e| format!("{}: {e}", p.display()))
    };
    let tolerance = de.tolerance.unwrap_or(1e-4);
    write(
        format!("{id}_ref.opt"),
        format!(
            "StartTime, {}\nStopTime, {}\nStepSize, {}\nRelTol, {}\nOutputIntervalLength, {}\n",
            num(start),
            num(stop),
            num(h),
            num(tolerance),
            num(every as f64 * h)
        ),
    )?;
    if !inputs.is_empty() {
        write(format!("{id}_in.csv"), input_csv(&inputs, &profiles))?;
    }
    let (text, rec, plotted) = reference_run(fmu, &id, &run, &inputs, &profiles, &outputs)?;
    write(format!("{id}_ref.csv"), text)?;
    let span = if de.stop_time.is_some_and(|t| t > stop) { "the first " } else { "" };
    let title = format!("{id}: reference result, {span}{stop} s of the default experiment");
    plot(&rec, &plotted, &out.join(format!("{id}_ref.png")), &title).map_err(err)?;
    Ok(out)
}

/// `_in.csv`: the union of the profiles' times, each profile interpolated there (a step row
/// of one input repeats the others' values).
fn input_csv(inputs: &[&str], profiles: &[Vec<(f64, f64)>]) -> String {
    let mut times: Vec<f64> = Vec::new();
    for rows in profiles {
        times.extend(rows.iter().map(|r| r.0));
    }
    times.sort_by(f64::total_cmp);
    let mut text = csv_header(&inputs.iter().map(|s| s.to_string()).collect::<Vec<_>>());
    let mut k = 0;
    while k < times.len() {
        let t = times[k];
        let repeats = times[k..].iter().take_while(|&&u| u == t).count();
        // at a step: one row with the values before it, one with those after
        let is_step = profiles.iter().any(|rows| rows.windows(2).any(|w| w[0].0 == t && w[1].0 == t));
        let before: Vec<f64> = profiles
            .iter()
            .map(|rows| rows.iter().find(|r| r.0 == t).map(|r| r.1).unwrap_or_else(|| interpolate(rows, t)))
            .collect();
        let after: Vec<f64> = profiles.iter().map(|rows| interpolate(rows, t)).collect();
        for vals in if is_step { vec![before, after] } else { vec![after] } {
            text += &num(t);
            for v in vals {
                text += ",";
                text += &num(v);
            }
            text.push('\n');
        }
        k += repeats;
    }
    text
}

/// The reference run (`_ref.csv`'s text), the inputs at t = 0 bound before initialization,
/// then set from their profiles at each communication point; with the recording of the
/// plotted outputs and their names.
fn reference_run(
    fmu: &Path,
    id: &str,
    run: &Experiment,
    inputs: &[&str],
    profiles: &[Vec<(f64, f64)>],
    outputs: &[String],
) -> Result<(String, Recording, Vec<String>), String> {
    let err = |e: microrobot::master::Error| format!("{}: {e}", fmu.display());
    let Experiment { start, stop, h, every, n } = *run;
    let name = id.to_string();
    let spec = SystemSpec {
        name: format!("crosscheck {id}"),
        components: vec![ComponentSpec {
            name: name.clone(),
            source: fmu.display().to_string(),
            fmu: fmu.to_path_buf(),
            connectors: vec![],
        }],
        connections: vec![],
        parameters: inputs
            .iter()
            .zip(profiles)
            .map(|(i, rows)| ParameterSpec {
                component: 0,
                variable: i.to_string(),
                value: Value::Real(interpolate(rows, 0.0)),
                origin: "crosscheck input at t = 0".into(),
            })
            .collect(),
        experiment: ExperimentSpec { start, stop: Some(stop), step: Some(h), ..Default::default() },
    };
    let mut system = System::load_spec(&spec).map_err(err)?;
    system.initialize().map_err(err)?;
    let signals: Vec<_> =
        outputs.iter().map(|o| system.signal(&format!("{name}.{o}"))).collect::<Result<_, _>>().map_err(err)?;
    let inputs_full: Vec<String> = inputs.iter().map(|i| format!("{name}.{i}")).collect();
    let plotted: Vec<String> = outputs.iter().take(PLOTTED).map(|o| format!("{name}.{o}")).collect();
    let mut rec = Recording::new(&system, &plotted).map_err(err)?;
    let mut text = csv_header(outputs);
    let mut sample = |system: &mut System, t: f64, text: &mut String| -> Result<(), String> {
        rec.sample(system).map_err(|e| format!("{}: {e}", fmu.display()))?;
        *text += &num(t);
        for s in &signals {
            let v = system.get(*s).map_err(err)?;
            *text += ",";
            *text += &num(v);
        }
        text.push('\n');
        Ok(())
    };
    sample(&mut system, 0.0, &mut text)?;
    for k in 0..n {
        // communication points k h, as the master's runs (no accumulated drift)
        let t = system.time();
        for (i, rows) in inputs_full.iter().zip(profiles) {
            system.set_real(i, interpolate(rows, t)).map_err(err)?;
        }
        let next = (k + 1) as f64 * h;
        system.step(next - t).map_err(|e| format!("{}: {e}", fmu.display()))?;
        if (k + 1) % every == 0 || k + 1 == n {
            sample(&mut system, next, &mut text)?;
        }
    }
    // A reference experiment runs with status OK throughout: a warning means the model left its
    // validity, and simulators that stop at the first status above OK (Reference-FMUs' C fmusim
    // up to v0.0.39) would not finish it.
    if let Some((_, n, first)) = system.warnings().into_iter().next() {
        return Err(format!(
            "{}: the reference experiment returned {n} warning(s) ({}): choose an input inside the model's validity in src/crosscheck.rs",
            fmu.display(),
            first.join(" | ")
        ));
    }
    Ok((text, rec, plotted))
}

/// Every `*.fmu` in `fmu_dir`, in name order.
pub fn write_all(fmu_dir: &Path, out: &Path) -> Result<Vec<PathBuf>, String> {
    let mut fmus: Vec<PathBuf> = std::fs::read_dir(fmu_dir)
        .map_err(|e| format!("{}: {e}", fmu_dir.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.extension().is_some_and(|x| x == "fmu"))
        .collect();
    fmus.sort();
    if fmus.is_empty() {
        return Err(format!("no .fmu files in {}: run cargo fmus first", fmu_dir.display()));
    }
    fmus.iter().map(|f| write_fmu(f, out)).collect()
}

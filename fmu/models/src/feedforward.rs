//! The position controller's feed-forward maps, measured on the open-loop plant: the creep
//! speed with both motors held at prescribed speeds, over a grid of speeds, made monotone and
//! written as the CSV `FeedforwardTable::parse` reads. `data/feedforward.csv` (eq (11)'s map)
//! and `data/feedforward_phase.csv` (the phase law's, beyond the paper) are these functions'
//! output for scenario (c)'s robot and the default controller parameters, so change them together.

use crate::characterise::{run_prescribed, PrescribedDrive, CHARACTERISE_STEP};
use crate::platform::{Platform, PlatformParams};
use crate::position_controller::{PositionControllerParams, FEEDFORWARD_HEADER};
use std::f64::consts::TAU;

/// CM offset of the default scenario (c), m: the paper's asynchronous example uses (2, 2) mm;
/// its closed-loop example does not say.
pub const SCENARIO_C_CM: (f64, f64) = (2e-3, 2e-3);

/// The scenario (c) platform: docs/paper-reading.md defaults with the CM at `SCENARIO_C_CM`.
pub fn scenario_c_platform() -> PlatformParams {
    PlatformParams { cm_x: SCENARIO_C_CM.0, cm_y: SCENARIO_C_CM.1, ..PlatformParams::default() }
}

// ---------------------------------------------------------------------------------------------
// Eq (11)'s map.

/// Beats averaged per map point and run; start-up revolutions discarded; runs per point (each
/// with another common phase of the eccentrics, still in translation phase).
const FF_AVG_BEATS: usize = 3;
const FF_SKIP_REVS: usize = 4;
const FF_PHASES: usize = 4;

/// Mean creep speed along the commanded direction (m/s, positive = the direction the spin
/// signs command, i.e. -x for s_d = +1, s_e = -1 and +x for s_d = -1, s_e = +1) with the motors
/// held at prescribed speeds |w_d| = w + offset/2, |w_e| = w - offset/2 (spin signs from
/// `position`; magnitudes below 0 clamped to 0).
///
/// Each of `FF_PHASES` runs starts in the translation phase (theta_e = -theta_d) with the common
/// phase theta_d(0) = k 2 pi / FF_PHASES, discards `FF_SKIP_REVS` revolutions of the faster
/// motor, then averages over `FF_AVG_BEATS` whole beat periods 2 pi / offset (16 revolutions
/// for offset = 0). The creep within a beat is a staircase whose steps depend on how the
/// revolutions fall in the beat, so one short run is noisy (+-20 %); the mean of the runs is
/// the displacement projected on the body x axis at the start, over the total averaging time.
pub fn feedforward_velocity(platform: &PlatformParams, position: &PositionControllerParams, w: f64) -> f64 {
    let off = position.offset;
    let mag_d = (w + 0.5 * off).max(0.0);
    let mag_e = (w - 0.5 * off).max(0.0);
    if mag_d == 0.0 && mag_e == 0.0 {
        return 0.0;
    }
    // Direction: s_d = -1 (w_d < 0, w_e > 0) moves +x (docs/paper-reading.md section 2).
    let dir = -position.spin_sign_d;
    let rev = TAU / mag_d.max(mag_e);
    let span =
        if (mag_d - mag_e).abs() > 1e-9 { FF_AVG_BEATS as f64 * TAU / (mag_d - mag_e).abs() } else { 16.0 * rev };
    let h = CHARACTERISE_STEP;
    let n_skip = (FF_SKIP_REVS as f64 * rev / h).round() as usize;
    let n_avg = (span / h).round() as usize;
    let drive = [position.spin_sign_d * mag_d, position.spin_sign_e * mag_e];
    dir * mean_creep_along_x(platform, drive, 0.0, FF_PHASES, [n_skip, n_avg])
}

/// Mean creep speed (m/s) along the body x axis at the start, with the motors held at the
/// signed speeds `omega` = [w_d, w_e] and relative phase `psi`: the mean over `phases` runs
/// with theta_d(0) = k 2 pi / phases, theta_e(0) = psi - theta_d(0), each discarding
/// `steps[0]` steps of `CHARACTERISE_STEP` and averaging the displacement over `steps[1]`.
pub fn mean_creep_along_x(
    platform: &PlatformParams,
    omega: [f64; 2],
    psi: f64,
    phases: usize,
    steps: [usize; 2],
) -> f64 {
    let h = CHARACTERISE_STEP;
    let [n_skip, n_avg] = steps;
    let (c, s) = (platform.theta0.cos(), platform.theta0.sin());
    let mut along = 0.0;
    for k in 0..phases {
        let phase = k as f64 * TAU / phases as f64;
        let mut p = Platform::new(platform.clone()).expect("valid platform parameters");
        let mut drive = PrescribedDrive::new(platform, omega[0], omega[1], phase, psi - phase);
        run_prescribed(&mut p, &mut drive, 0.0, h, n_skip, |_, _, _| {});
        let a = p.outputs();
        run_prescribed(&mut p, &mut drive, n_skip as f64 * h, h, n_avg, |_, _, _| {});
        let b = p.outputs();
        along += (b.x - a.x) * c + (b.y - a.y) * s;
    }
    along / (phases as f64 * n_avg as f64 * h)
}

/// Map rows (w, speed) from raw speeds: running maximum (monotone non-decreasing), speeds below
/// `dead_zone_speed` (and negative ones) counted as 0.
pub fn monotone_rows(omegas: &[f64], raw: &[f64], dead_zone_speed: f64) -> Vec<(f64, f64)> {
    let mut best = 0.0f64;
    omegas
        .iter()
        .zip(raw)
        .map(|(&w, &v)| {
            best = best.max(if v < dead_zone_speed { 0.0 } else { v });
            (w, best)
        })
        .collect()
}

/// The feed-forward map over `omegas`: (w, creep speed) rows with the raw speeds made monotone
/// non-decreasing (running maximum, negative speeds clipped to 0). Returns (rows, raw speeds).
pub fn feedforward_map(
    platform: &PlatformParams,
    position: &PositionControllerParams,
    omegas: &[f64],
) -> (Vec<(f64, f64)>, Vec<f64>) {
    measured_map(omegas, 0.0, |w| feedforward_velocity(platform, position, w))
}

/// `velocity` at each of `omegas`: the `monotone_rows` of the raw speeds, and the raw speeds.
fn measured_map(omegas: &[f64], dead_zone_speed: f64, velocity: impl Fn(f64) -> f64) -> (Vec<(f64, f64)>, Vec<f64>) {
    let raw: Vec<f64> = omegas.iter().map(|&w| velocity(w)).collect();
    (monotone_rows(omegas, &raw, dead_zone_speed), raw)
}

/// The speeds of the shipped map: 0, then 600..=1300 rad/s in steps of 10.
pub fn feedforward_omegas() -> Vec<f64> {
    let mut w = vec![0.0];
    w.extend((0..=70).map(|i| 600.0 + 10.0 * i as f64));
    w
}

/// The shipped `data/feedforward.csv` text for the default scenario (c): `feedforward_map` of
/// `scenario_c_platform()` with the default position controller's offset and spin signs.
pub fn feedforward_csv() -> String {
    let platform = scenario_c_platform();
    let position = PositionControllerParams::default();
    let omegas = feedforward_omegas();
    let (rows, raw) = feedforward_map(&platform, &position, &omegas);
    format_feedforward_csv(&platform, &position, &rows, &raw)
}

/// Formats map rows as the CSV `FeedforwardTable::parse` reads, with a header comment saying
/// how it was made and which rows were clipped to keep it monotone.
pub fn format_feedforward_csv(
    platform: &PlatformParams,
    position: &PositionControllerParams,
    rows: &[(f64, f64)],
    raw: &[f64],
) -> String {
    let clipped: Vec<String> =
        rows.iter().zip(raw).filter(|((_, v), r)| *v != **r).map(|((w, _), r)| format!("{w} ({r:.3e})")).collect();
    let mut out = String::new();
    out.push_str("# Open-loop velocity-vs-speed map of the plant for the position controller's feed-forward.\n");
    out.push_str("# Generated by microrobot_models::feedforward::feedforward_csv (CLI: microrobot characterise);\n");
    out.push_str("# do not edit by hand.\n");
    out.push_str(&format!(
        "# Plant: docs/paper-reading.md default robot, M = {} kg, CM = ({}, {}) mm (scenario (c)), mu = {};\n",
        platform.mass,
        platform.cm_x * 1e3,
        platform.cm_y * 1e3,
        platform.mu_s
    ));
    out.push_str(&format!(
        "# motors held at |w_d| = w + offset/2, |w_e| = w - offset/2, offset = {} rad/s, spin signs\n",
        position.offset
    ));
    out.push_str(&format!(
        "# s_d = {}, s_e = {}; mean of {} runs (translation phase at start, common phases k 2pi/{}),\n# each over {} beat periods after {} revolutions discarded.\n",
        position.spin_sign_d, position.spin_sign_e, FF_PHASES, FF_PHASES, FF_AVG_BEATS, FF_SKIP_REVS
    ));
    out.push_str("# omega_rad_per_s: mean spin magnitude (|w_d| + |w_e|)/2 with the position controller's speed\n");
    out.push_str("# offset applied between the motors; velocity_m_per_s: mean creep speed along the commanded\n");
    out.push_str("# direction of body x (positive).\n");
    if clipped.is_empty() {
        out.push_str("# No row needed clipping: the raw map is monotone.\n");
    } else {
        out.push_str("# Clipped to the running maximum (monotone non-decreasing; raw value in brackets):\n");
        for chunk in clipped.chunks(6) {
            out.push_str(&format!("#   {}\n", chunk.join(", ")));
        }
    }
    push_rows(&mut out, rows);
    out
}

/// The header line and the rows of a map CSV (5 significant digits, exact zeros).
pub fn push_rows(out: &mut String, rows: &[(f64, f64)]) {
    out.push_str(FEEDFORWARD_HEADER);
    out.push('\n');
    for (w, v) in rows {
        if *v == 0.0 {
            out.push_str(&format!("{w},0\n"));
        } else {
            out.push_str(&format!("{w},{v:.4e}\n"));
        }
    }
}

// ---------------------------------------------------------------------------------------------
// The phase law's map (beyond the paper).

/// Runs per map point (common phases k 2 pi / PHASES), revolutions discarded and averaged.
const PHASES: usize = 4;
const SKIP_REVS: usize = 4;
const AVG_REVS: usize = 16;

/// Mean creep speed along the commanded direction (m/s, positive = the direction the spin
/// signs command) with both motors held at |w| (spin signs from `position`), locked at the
/// relative phase psi_0 of `position`: the mean over `PHASES` runs with the common
/// phases theta_d(0) = k 2 pi / PHASES, theta_e(0) = psi_0 - theta_d(0), each over `AVG_REVS`
/// revolutions after `SKIP_REVS`, of the displacement projected on the body x axis at the start.
pub fn phase_feedforward_velocity(platform: &PlatformParams, position: &PositionControllerParams, w: f64) -> f64 {
    let w = w.abs();
    if w == 0.0 {
        return 0.0;
    }
    let h = CHARACTERISE_STEP;
    let rev = TAU / w;
    let steps = [(SKIP_REVS as f64 * rev / h).round() as usize, (AVG_REVS as f64 * rev / h).round() as usize];
    let drive = [position.spin_sign_d * w, position.spin_sign_e * w];
    // s_d = -1 moves +x (docs/paper-reading.md section 2).
    -position.spin_sign_d * mean_creep_along_x(platform, drive, position.psi_0, PHASES, steps)
}

/// Creep below this speed, m/s, counts as none: the dead zone's numerical creep (~1e-10 m/s)
/// would otherwise put the map's v = 0 end at 620 rad/s instead of the dead zone's edge.
pub const DEAD_ZONE_SPEED: f64 = 1e-8;

/// The phase law's map over `omegas`: (w, speed) rows made monotone (running maximum, negative
/// speeds and speeds below `DEAD_ZONE_SPEED` set to 0), and the raw speeds.
pub fn phase_feedforward_map(
    platform: &PlatformParams,
    position: &PositionControllerParams,
    omegas: &[f64],
) -> (Vec<(f64, f64)>, Vec<f64>) {
    measured_map(omegas, DEAD_ZONE_SPEED, |w| phase_feedforward_velocity(platform, position, w))
}

/// The shipped `data/feedforward_phase.csv`: `phase_feedforward_map` of scenario (c)'s platform
/// with the default spin signs and psi_0, over `feedforward_omegas()`.
pub fn phase_feedforward_csv() -> String {
    let platform = scenario_c_platform();
    let position = PositionControllerParams::default();
    let omegas = feedforward_omegas();
    let (rows, raw) = phase_feedforward_map(&platform, &position, &omegas);
    let mut out = String::new();
    out.push_str("# Open-loop velocity-vs-speed map for the phase law's feed-forward (beyond the paper).\n");
    out.push_str("# Generated by microrobot_models::feedforward::phase_feedforward_csv; do not edit by hand.\n");
    out.push_str(&format!(
        "# Plant: docs/paper-reading.md default robot, CM = ({}, {}) mm (scenario (c)); both motors held at |w|, spin signs\n",
        platform.cm_x * 1e3,
        platform.cm_y * 1e3
    ));
    out.push_str(&format!(
        "# s_d = {}, s_e = {}, locked at the relative phase psi_0 = theta_d + theta_e = {} rad; mean of {} runs\n",
        position.spin_sign_d, position.spin_sign_e, position.psi_0, PHASES
    ));
    out.push_str(&format!(
        "# (common phases k 2pi/{PHASES}), each over {AVG_REVS} revolutions after {SKIP_REVS} discarded.\n"
    ));
    out.push_str("# Raw speeds below a running maximum (the dead zone creeps backwards slightly) are clipped to it,\n");
    out.push_str(&format!("# speeds below {DEAD_ZONE_SPEED:e} m/s (the dead zone's numerical creep) set to 0.\n"));
    let clipped = rows.iter().zip(&raw).filter(|((_, v), r)| *v != **r).count();
    out.push_str(&format!("# {clipped} row(s) clipped.\n"));
    push_rows(&mut out, &rows);
    out
}

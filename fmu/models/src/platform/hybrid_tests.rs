//! Unit tests of the hybrid model (hybrid.rs) and its Co-Simulation integrator (event_step.rs).

use super::*;
use crate::characterise::{creep_velocity, run_prescribed, PrescribedDrive};

fn hybrid(event_step: f64) -> PlatformParams {
    PlatformParams { event_step, ..PlatformParams::default() }
}

#[test]
fn stuck_robot_below_the_slip_threshold_stays_exactly_at_rest() {
    let params = hybrid(1e-5);
    for spin in [1.0, -1.0] {
        let mut p = Platform::new(params.clone()).unwrap();
        let mut drive = PrescribedDrive::translation(&params, spin * 700.0);
        run_prescribed(&mut p, &mut drive, 0.0, 1e-5, 20_000, |_, p, lifted| {
            let o = p.outputs();
            assert_eq!((o.x, o.y, o.theta, o.vx, o.vy), (0.0, 0.0, 0.0, 0.0, 0.0));
            assert_eq!(p.modes(), [LegMode::Stuck; 3]);
            assert!(!lifted);
        });
    }
}

#[test]
fn stick_to_slip_indicator_changes_sign_where_the_mode_changes() {
    // Scale a horizontal actuator load: the stuck indicator mu_s N - |F| crosses 0 at the same
    // load where update_modes lets leg 1 slide.
    let params = hybrid(1e-5);
    let at = |f: f64| {
        let mut loads = ActuatorLoads::at_rest(&params);
        (loads.d.f_x, loads.e.f_x) = (f, f);
        loads
    };
    let p = Platform::new(params.clone()).unwrap();
    let z = |f: f64| {
        let mut z = [0.0; 6];
        p.event_indicators(&at(f), &mut z);
        z
    };
    // Bisect the load where the first leg's indicator crosses 0.
    let (mut lo, mut hi) = (0.0, 1.0);
    assert!(z(lo).iter().step_by(2).all(|&v| v > 0.0));
    assert!(z(hi).iter().step_by(2).any(|&v| v < 0.0));
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if z(mid).iter().step_by(2).all(|&v| v >= 0.0) {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let mut below = p.clone();
    assert!(!below.update_modes(&at(lo)).modes_changed);
    assert_eq!(below.modes(), [LegMode::Stuck; 3]);
    let mut above = p.clone();
    assert!(above.update_modes(&at(hi)).modes_changed);
    assert!(above.modes().contains(&LegMode::Sliding), "{:?}", above.modes());
}

#[test]
fn normal_force_indicator_changes_sign_where_a_leg_lifts() {
    // A pitch moment n_y unloads the front or back legs; N_i is the indicator itself.
    let params = hybrid(1e-5);
    let p = Platform::new(params.clone()).unwrap();
    let at = |n: f64| {
        let mut loads = ActuatorLoads::at_rest(&params);
        loads.d.n_y = n;
        loads
    };
    let z = |n: f64| {
        let mut z = [0.0; 6];
        p.event_indicators(&at(n), &mut z);
        z[3]
    };
    let (mut lo, mut hi) = (0.0, -1.0);
    assert!(z(lo) > 0.0 && z(hi) < 0.0, "leg 2: {} {}", z(lo), z(hi));
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if z(mid) >= 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    let mut below = p.clone();
    below.update_modes(&at(lo));
    assert_ne!(below.modes()[1], LegMode::Lifted);
    let mut above = p.clone();
    let change = above.update_modes(&at(hi));
    assert_eq!(above.modes()[1], LegMode::Lifted);
    assert_eq!(change.lift_off, [false, true, false]);
}

#[test]
fn continuous_states_round_trip_and_derivatives_vanish_at_rest() {
    let params = hybrid(1e-5);
    let mut p = Platform::new(params.clone()).unwrap();
    let mut x = [0.0; Platform::CONTINUOUS_STATES];
    p.continuous_states(&mut x);
    let mut dx = [1.0; Platform::CONTINUOUS_STATES];
    p.state_derivatives(&ActuatorLoads::at_rest(&params), &mut dx);
    assert_eq!(dx, [0.0; 12]);
    x[2] = 1e-3;
    p.set_continuous_states(&x);
    let mut back = [0.0; 12];
    p.continuous_states(&mut back);
    assert_eq!(back, x);
}

#[test]
fn hybrid_creep_converges_to_the_fine_leapfrog() {
    // The hybrid at 5e-6 s (10x the leapfrog's solver_step) against the leapfrog at a tenth of its
    // own: within 0.3 % at 1000 rad/s (the creep is a small residue of larger slips there) and
    // 0.1 % at 1100-1200 rad/s.
    for (w, tol) in [(1000.0, 3e-3), (1100.0, 1e-3), (1200.0, 1e-3)] {
        let fine = creep_velocity(&PlatformParams { solver_step: 5e-8, ..PlatformParams::default() }, w, 1.0);
        let v = creep_velocity(&hybrid(5e-6), w, 1.0);
        eprintln!("{w} rad/s: leapfrog 5e-8 s {fine:e}, hybrid 5e-6 s {v:e}");
        assert!((v - fine).abs() < tol * fine.abs(), "{w}: {v} vs {fine}");
    }
}

#[test]
fn hybrid_symmetric_robot_in_translation_has_no_y_or_theta_drift() {
    let params = hybrid(5e-6);
    let mut p = Platform::new(params.clone()).unwrap();
    let mut drive = PrescribedDrive::translation(&params, 1200.0);
    let (mut max_y, mut max_th) = (0.0f64, 0.0f64);
    run_prescribed(&mut p, &mut drive, 0.0, 1e-5, 30_000, |_, p, _| {
        let o = p.outputs();
        (max_y, max_th) = (max_y.max(o.y.abs()), max_th.max(o.theta.abs()));
    });
    let x = p.outputs().x;
    assert!(x.abs() > 1e-4, "it moves: x = {x}");
    assert!(max_y <= 1e-12 && max_th <= 1e-12, "y {max_y}, theta {max_th}");
}

#[test]
fn hybrid_reversing_both_spins_reverses_vx() {
    for w in [1100.0, 1200.0] {
        let fwd = creep_velocity(&hybrid(5e-6), w, 1.0);
        let back = creep_velocity(&hybrid(5e-6), w, -1.0);
        assert!(fwd * back < 0.0);
        assert!((fwd + back).abs() < 0.01 * fwd.abs(), "{fwd} vs {back}");
    }
}

/// Actuation power, friction and dashpot dissipation rates (W) and the base's kinetic plus spring
/// energy (J) of platform `p` under `loads`, from its state alone (the same for both
/// integrators): friction by the Coulomb law, -mu(|v|) N_i |v_i| on every moving leg in contact.
fn energy_terms(p: &Platform, loads: &ActuatorLoads) -> ([f64; 3], f64) {
    let x = p.state();
    let (s, c) = p.rotation_of(&x);
    let normal = p.normal_forces(loads);
    let (mut act, mut fric, mut dash, mut energy) = (0.0, 0.0, 0.0, 0.0);
    for i in 0..3 {
        let (vx, vy) = (x[4 * i + 2], x[4 * i + 3]);
        let f = p.share_d[i] * loads.d.f_x + p.share_e[i] * loads.e.f_x;
        act += c * f * vx + s * f * vy;
        let speed = (vx * vx + vy * vy).sqrt();
        if speed > 0.0 && normal[i] >= 0.0 {
            fric += p.mu_kinetic(speed) * normal[i] * speed;
        }
        energy += 0.5 * p.masses[i] * speed * speed;
    }
    for (k, &(i, j)) in SPRINGS.iter().enumerate() {
        let (dx, dy) = (x[4 * j] - x[4 * i], x[4 * j + 1] - x[4 * i + 1]);
        let (dvx, dvy) = (x[4 * j + 2] - x[4 * i + 2], x[4 * j + 3] - x[4 * i + 3]);
        let strain = dx * dx + dy * dy - p.rest_len2;
        // Eq (5)'s spring force is the gradient of k/(8 L^2) (|d|^2 - L^2)^2.
        energy += 0.25 * p.spring_coef * strain * strain;
        let rate = dvx * dx + dvy * dy;
        dash += p.damper_coef[k] * rate * rate;
    }
    ([act, fric, dash], energy)
}

/// Over scenario (b)'s drive (omega_D = 1200, omega_E = -1050 rad/s, c = (2, 2) mm, 0.4 s) the
/// actuation work equals the change of kinetic and spring energy plus what friction and the
/// dashpots dissipate (powers integrated by the trapezoid rule at h = 1e-6 s); returns
/// (actuation work, relative imbalance).
fn energy_balance(params: PlatformParams) -> (f64, f64) {
    let params = PlatformParams { cm_x: 2e-3, cm_y: 2e-3, ..params };
    let mut p = Platform::new(params.clone()).unwrap();
    let mut drive = PrescribedDrive::new(&params, 1200.0, -1050.0, 0.0, 0.0);
    let h = 1e-6;
    let (mut work, mut dissipated) = (0.0, 0.0);
    let (_, e0) = energy_terms(&p, &drive.loads(0.0));
    for k in 0..400_000 {
        let loads = drive.loads((k as f64 + 0.5) * h);
        let (before, _) = energy_terms(&p, &loads);
        p.advance(&loads, h);
        let (after, _) = energy_terms(&p, &loads);
        work += 0.5 * h * (before[0] + after[0]);
        dissipated += 0.5 * h * (before[1] + after[1] + before[2] + after[2]);
    }
    let (_, e1) = energy_terms(&p, &drive.loads(0.4));
    (work, (work - (e1 - e0) - dissipated).abs() / work)
}

#[test]
fn energy_balance_holds_within_1e_3_for_both_integrators() {
    for (name, params) in [("leapfrog", PlatformParams::default()), ("hybrid", hybrid(1e-5))] {
        let (work, imbalance) = energy_balance(params);
        eprintln!("{name}: actuation work {work:e} J, imbalance {imbalance:e} of it");
        assert!(work > 0.0 && imbalance < 1e-3, "{name}: {imbalance}");
    }
}

#[test]
fn interpolated_step_keeps_the_at_rest_exit_only_where_the_bound_proves_it() {
    let params = hybrid(1e-5);
    let rest = ActuatorLoads::at_rest(&params);
    let h = 1e-4;
    // f_x of both motors ramps at `rate` N/s from 0: with a small rate no leg can reach mu_s N_i
    // within h (the bound holds), so the step takes no RK4 step and nothing moves.
    let step = |rate: f64| {
        let mut p = Platform::new(params.clone()).unwrap();
        let loads_at = |s: f64| {
            let mut l = rest;
            (l.d.f_x, l.e.f_x) = (rate * s, rate * s);
            l
        };
        let mut deviation = ActuatorLoads::default();
        (deviation.d.f_x, deviation.e.f_x) = (rate.abs() * h, rate.abs() * h);
        let report = p.advance_bounded(loads_at, &deviation, h);
        (report, p.outputs())
    };
    let (quiet, o) = step(10.0);
    assert_eq!((quiet.rk4_steps, o.x, o.vx), (0, 0.0, 0.0));
    // A ramp to 1 N per motor within h, more than mu_s (M + m_d + m_e) g = 0.47 N: the bound
    // fails, the step is integrated, and the robot moves.
    let (loud, o) = step(1e4);
    assert!(loud.rk4_steps > 0 && o.x != 0.0, "{loud:?} {}", o.x);
}

/// Loads that break leg contacts loose: both actuators push along body x.
fn pushing(params: &PlatformParams, f: f64) -> ActuatorLoads {
    let mut loads = ActuatorLoads::at_rest(params);
    (loads.d.f_x, loads.e.f_x) = (f, f);
    loads
}

/// A platform started in Model Exchange under 1 N per motor along body x: it, its loads,
/// the first leg that broke away, that leg's slide direction and the continuous states.
fn sliding_in_model_exchange() -> (Platform, ActuatorLoads, usize, [f64; 2], [f64; 12]) {
    let params = hybrid(1e-5);
    let loads = pushing(&params, 1.0);
    let mut p = Platform::new(params).unwrap();
    p.start_model_exchange(&loads);
    let i = (0..3).find(|&i| p.modes()[i] == LegMode::Sliding).expect("a leg broke away");
    let u = p.slide_dir[i];
    let mut x = [0.0; 12];
    p.continuous_states(&mut x);
    (p, loads, i, u, x)
}

#[test]
fn model_exchange_break_away_starts_strictly_inside_the_sliding_mode() {
    let params = hybrid(1e-5);
    let loads = pushing(&params, 1.0);
    // Co-Simulation: a fresh slide's indicator is exactly 0 (its integrator re-anchors first).
    let mut cs = Platform::new(params.clone()).unwrap();
    cs.update_modes(&loads);
    // Model Exchange: the band puts it at +STOP_BAND, so the importer sees no crossing there.
    let mut me = Platform::new(params.clone()).unwrap();
    me.start_model_exchange(&ActuatorLoads::at_rest(&params));
    assert_eq!(me.modes(), [LegMode::Stuck; 3]);
    let change = me.update_modes(&loads);
    assert!(change.modes_changed && !change.state_changed);
    let (mut z_cs, mut z_me) = ([0.0; 6], [0.0; 6]);
    cs.event_indicators(&loads, &mut z_cs);
    me.event_indicators(&loads, &mut z_me);
    let sliding: Vec<usize> = (0..3).filter(|&i| me.modes()[i] == LegMode::Sliding).collect();
    assert!(!sliding.is_empty());
    for &i in &sliding {
        assert_eq!(z_cs[2 * i], 0.0);
        assert_eq!(z_me[2 * i], STOP_BAND);
    }
}

#[test]
fn model_exchange_reversal_beyond_the_band_stops_the_leg_and_zeroes_its_velocity() {
    let (mut p, loads, i, u, mut x) = sliding_in_model_exchange();
    let indicator = |p: &Platform| {
        let mut z = [0.0; 6];
        p.event_indicators(&loads, &mut z);
        z[2 * i]
    };
    // Inside the band (0.5 nm/s backwards): still sliding, indicator positive.
    (x[4 * i + 2], x[4 * i + 3]) = (-0.5e-9 * u[0], -0.5e-9 * u[1]);
    p.set_continuous_states(&x);
    assert!(indicator(&p) > 0.0);
    // Beyond it: the indicator is negative and the event stops the leg (velocity exactly 0).
    (x[4 * i + 2], x[4 * i + 3]) = (-2e-9 * u[0], -2e-9 * u[1]);
    p.set_continuous_states(&x);
    assert!(indicator(&p) < 0.0);
    let change = p.update_modes(&loads);
    assert!(change.state_changed);
    p.continuous_states(&mut x);
    assert_eq!((x[4 * i + 2], x[4 * i + 3]), (0.0, 0.0));
    // The loads still beat static friction: it breaks away again, inside its mode.
    assert_eq!(p.modes()[i], LegMode::Sliding);
    assert!(indicator(&p) > 0.0);
}

#[test]
fn model_exchange_slow_band_holds_the_friction_direction_until_2_um_per_s() {
    let (mut p, loads, i, u, mut x) = sliding_in_model_exchange();
    assert!(p.slow[i]);
    // At 45 degrees to u, 1.4 um/s: in the band the friction stays along -u, whatever v's direction.
    (x[4 * i + 2], x[4 * i + 3]) = (1e-6 * (u[0] - u[1]), 1e-6 * (u[1] + u[0]));
    p.set_continuous_states(&x);
    let friction = p.outputs_from_state(&loads).friction[i];
    let along = friction[0] * u[0] + friction[1] * u[1];
    assert!(along < 0.0 && (friction[0] * u[1] - friction[1] * u[0]).abs() < 1e-12 * along.abs());
    // Still in the band after an event at 1.4 um/s < 2 um/s; out of it at 3 um/s.
    p.update_modes(&loads);
    assert!(p.slow[i]);
    (x[4 * i + 2], x[4 * i + 3]) = (3e-6 * u[0], 3e-6 * u[1]);
    p.set_continuous_states(&x);
    p.update_modes(&loads);
    assert!(!p.slow[i] && p.modes()[i] == LegMode::Sliding);
}

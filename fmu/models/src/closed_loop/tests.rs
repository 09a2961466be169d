use super::*;
use crate::characterise::{run_prescribed, PrescribedDrive};
use crate::feedforward::{feedforward_omegas, feedforward_velocity};
use std::f64::consts::TAU;
use std::time::Instant;

/// Closed loop with e_x held at 0 (x_des follows the body-x projection of the pose) at the
/// cruise feed-forward speed, starting at theta0 with theta_des = 0. Returns theta per step.
fn theta_response(position: PositionControllerParams, theta0: f64, seconds: f64) -> Vec<f64> {
    let base = ClosedLoopConfig::default();
    let config = ClosedLoopConfig { platform: PlatformParams { theta0, ..base.platform.clone() }, position, ..base };
    let mut cl = ClosedLoop::new(config).unwrap();
    let n = (seconds / cl.config.h).round() as usize;
    let mut out = Vec::with_capacity(n);
    for _ in 0..n {
        let o = cl.platform.outputs();
        let x_body = o.x * o.theta.cos() + o.y * o.theta.sin();
        let reference = TrajectoryOutputs { x_des: x_body, v_des: 1.5e-4, a_des: 0.0, theta_des: 0.0 };
        let s = cl.step_with_reference(reference);
        assert_eq!(s.e_x, 0.0);
        out.push(s.theta);
    }
    out
}

fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

#[test]
fn default_theta_gains_turn_the_robot_toward_theta_des() {
    // theta0 = -1e-4 rad, theta_des = 0: e_theta = +1e-4 must make theta grow.
    let good = theta_response(PositionControllerParams::default(), -1e-4, 0.3);
    let d = PositionControllerParams::default();
    let negated = PositionControllerParams {
        k_theta_d_pos: -d.k_theta_d_pos,
        k_theta_d_neg: -d.k_theta_d_neg,
        k_theta_e_pos: -d.k_theta_e_pos,
        k_theta_e_neg: -d.k_theta_e_neg,
        ..d.clone()
    };
    let bad = theta_response(negated, -1e-4, 0.3);
    let tail = |v: &[f64]| mean(&v[v.len() - 10_000..]);
    let (g, b) = (tail(&good), tail(&bad));
    eprintln!("theta0 = -1e-4: mean theta over 0.2-0.3 s: default gains {g:.3e}, negated {b:.3e}");
    // Default gains: from -1e-4 toward 0 (the beat rocks theta by ~1e-4, hence the means).
    assert!(g > -0.5e-4 && g.abs() < 0.5e-4, "{g}");
    // Negated gains: away from 0, further than where it started.
    assert!(b < -1e-4 && b < g, "{b}");
}

#[test]
fn plant_facts_behind_the_default_signs() {
    // 1. s_d = -1, s_e = +1 moves +x; the opposite signs move -x (eq (2)'s convention).
    let platform = scenario_c_platform();
    let d = PositionControllerParams::default();
    let plus = feedforward_velocity(&platform, &d, 1150.0);
    let flipped = PositionControllerParams { spin_sign_d: 1.0, spin_sign_e: -1.0, ..d.clone() };
    let v_flip = feedforward_velocity(&platform, &flipped, 1150.0);
    eprintln!("creep along the commanded direction at 1150 rad/s: default signs {plus:.3e}, flipped {v_flip:.3e}");
    assert!(plus > 2e-4 && v_flip > 2e-4, "{plus} {v_flip}");
    // (feedforward_velocity reports along the commanded direction, -s_d x: both positive.)
    // 2. At the operating speed, D faster than E turns the robot clockwise (theta down),
    //    so e_theta > 0 must lower |w_d| and raise |w_e|: positive theta gains.
    let rate = |delta: f64| {
        let w = 1100.0;
        let mut p = Platform::new(platform.clone()).unwrap();
        let mut drive = PrescribedDrive::new(&platform, -(w + delta / 2.0), w - delta / 2.0, 0.0, 0.0);
        let h = crate::characterise::CHARACTERISE_STEP;
        let n = (4.0 * TAU / delta.abs() / h).round() as usize;
        run_prescribed(&mut p, &mut drive, 0.0, h, n, |_, _, _| {});
        p.outputs().theta / (n as f64 * h)
    };
    let (slow_d, fast_d) = (rate(d.offset - 100.0), rate(d.offset + 100.0));
    eprintln!("mean theta rate at offset -/+ 100 rad/s: {slow_d:.3e}, {fast_d:.3e} rad/s");
    assert!(fast_d < slow_d, "{fast_d} vs {slow_d}");
    assert!(d.k_theta_d_pos > 0.0 && d.k_theta_d_neg > 0.0 && d.k_theta_e_pos > 0.0 && d.k_theta_e_neg > 0.0);
    assert_eq!((d.spin_sign_d, d.spin_sign_e), (-1.0, 1.0));
}

#[test]
fn scenario_c_meets_the_targets_with_the_defaults() {
    let start = Instant::now();
    let (samples, s) = run_config(ClosedLoopConfig::default()).unwrap();
    let elapsed = start.elapsed();
    eprintln!(
        "scenario (c): max |e_x| {:.2} um, e_x(0.9 s) {:+.2} um, max |theta| {:.2e} rad, \
         lifted fraction {:.4}, max |omega| {:.0} rad/s; {} samples in {elapsed:?}",
        s.max_abs_e_x * 1e6,
        s.e_x_at_tf * 1e6,
        s.max_abs_theta,
        s.lifted_fraction,
        s.max_abs_omega,
        samples.len()
    );
    assert!(s.max_abs_e_x <= 10e-6, "{s:?}");
    assert!(s.e_x_at_tf.abs() <= 3e-6, "{s:?}");
    assert!(s.max_abs_theta <= 2e-4, "{s:?}");
    // Below lift-off all the way.
    assert_eq!(s.lifted_fraction, 0.0);
    assert!(s.max_abs_omega < 1250.0);
    let last = samples.last().unwrap();
    assert!((last.time - 0.9).abs() < 1e-9 && (last.x_des - 100e-6).abs() < 1e-15);
}

#[test]
fn start_is_asynchronous_and_in_equilibrium() {
    let config = ClosedLoopConfig { stop_time: 1e-3, ..ClosedLoopConfig::default() };
    let cl = ClosedLoop::new(config.clone()).unwrap();
    let first = cl.peek();
    assert_eq!(first.time, 0.0);
    assert_eq!((first.w_d, first.w_e), (first.w_ref_d, first.w_ref_e));
    // |w_d| - |w_e| = offset, D negative and E positive for +x.
    assert!(first.w_d < 0.0 && first.w_e > 0.0);
    assert!((first.w_d.abs() - first.w_e.abs() - config.position.offset).abs() < 1e-9);
    assert_eq!(cl.speed_d.state.integral, cl.speed_d.equilibrium_integral());
    let mut cl = cl;
    let samples = cl.run(config.stop_time);
    assert_eq!(samples.len(), 101);
    assert_eq!(samples[0], first);
    assert!(samples.windows(2).all(|w| (w[1].time - w[0].time - 1e-5).abs() < 1e-15));
    // No spin-up from rest: the speeds never fall below where they started (the feed-forward
    // then raises the references as v_des grows).
    assert!(samples.iter().all(|s| s.w_d.abs() >= first.w_d.abs() - 1.0 && s.w_e.abs() >= first.w_e.abs() - 1.0));
    let every = ClosedLoop::new(config).unwrap().run_every(1e-3, 10);
    assert_eq!(every.len(), 11);
    assert_eq!(every[1], samples[10]);
}

#[test]
fn bad_config_is_rejected_with_a_name() {
    let e = ClosedLoop::new(ClosedLoopConfig { h: 0.0, ..Default::default() }).unwrap_err();
    assert!(e.contains("h ="), "{e}");
    let mut c = ClosedLoopConfig::default();
    c.trajectory.v_c = 1.5e-2;
    assert!(ClosedLoop::new(c).unwrap_err().contains("trajectory"));
    let mut c = ClosedLoopConfig::default();
    c.motor_e.inertia = 0.0;
    assert!(ClosedLoop::new(c).unwrap_err().contains("motor E"));
}

#[test]
fn bundled_map_is_the_regenerated_plant_map() {
    let table = FeedforwardTable::bundled().unwrap();
    assert_eq!(table.omegas(), feedforward_omegas().as_slice());
    assert!(table.speeds().windows(2).all(|w| w[1] >= w[0]));
    // Spot checks against the plant (the full table is compared by the root crate's
    // characterise test, which regenerates it).
    let platform = scenario_c_platform();
    let d = PositionControllerParams::default();
    for w in [1050.0, 1200.0] {
        let v = feedforward_velocity(&platform, &d, w);
        let shipped = table.velocity_for_omega(w);
        eprintln!("w {w}: plant {v:.4e}, shipped {shipped:.4e}");
        assert!((v - shipped).abs() <= 1e-4 * v, "{w}: {v} vs {shipped}");
    }
    // Header comment says how it was made and parses.
    assert!(BUNDLED.contains("CM = (2, 2) mm") && BUNDLED.contains("offset = 230 rad/s"));
}

const BUNDLED: &str = crate::position_controller::BUNDLED_FEEDFORWARD_CSV;

//! What limits theta in the paper's closed loop (issue 14, docs/angle-bound.md): sweeps of the
//! in-process closed loop (`closed_loop::ClosedLoop`, scenario (c)) over the theta gains of
//! eq (11) and their sign-dependent split, the speed loop's gains (eq 10), the speed offset
//! between the motors, V_max and the communication step, plus an open-loop measurement of how
//! far one beat rocks theta at prescribed speeds. Prints markdown tables.
//!
//! `nice -n 10 cargo run -p microrobot-models --release --example angle_bound [-- section...]`
//! with sections `open`, `gains`, `split`, `speed`, `offset`, `vmax`, `step`, `law` (default: all).

use microrobot_models::characterise::{run_prescribed, PrescribedDrive, CHARACTERISE_STEP};
use microrobot_models::closed_loop::{run_config, ClosedLoopConfig, Sample};
use microrobot_models::feedforward::scenario_c_platform;
use microrobot_models::platform::{Platform, PlatformParams};
use microrobot_models::position_controller::PositionControllerParams;
use std::f64::consts::TAU;

/// One closed-loop run's figures.
struct Row {
    label: String,
    max_theta: f64,
    /// max theta - min theta over the cruise 0.3-0.6 s.
    cruise_pp: f64,
    max_e_x: f64,
    e_x_tf: f64,
    lifted: f64,
    max_omega: f64,
}

fn run(label: impl Into<String>, config: ClosedLoopConfig) -> Row {
    let label = label.into();
    match run_config(config) {
        Ok((samples, s)) => Row {
            label,
            max_theta: s.max_abs_theta,
            cruise_pp: cruise_pp(&samples),
            max_e_x: s.max_abs_e_x,
            e_x_tf: s.e_x_at_tf,
            lifted: s.lifted_fraction,
            max_omega: s.max_abs_omega,
        },
        Err(e) => panic!("{label}: {e}"),
    }
}

fn cruise_pp(samples: &[Sample]) -> f64 {
    let (lo, hi) = samples
        .iter()
        .filter(|s| (0.3..=0.6).contains(&s.time))
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), s| (a.min(s.theta), b.max(s.theta)));
    hi - lo
}

fn header(title: &str, first: &str) {
    println!("\n### {title}\n");
    println!("| {first} | max \\|theta\\| (urad) | theta p-p 0.3-0.6 s (urad) | max \\|e_x\\| (um) | e_x(0.9 s) (um) | lifted | max \\|omega\\| (rad/s) |");
    println!("|---|---:|---:|---:|---:|---:|---:|");
}

fn print(r: &Row) {
    println!(
        "| {} | {:.1} | {:.1} | {:.2} | {:+.2} | {:.4} | {:.0} |",
        r.label,
        r.max_theta * 1e6,
        r.cruise_pp * 1e6,
        r.max_e_x * 1e6,
        r.e_x_tf * 1e6,
        r.lifted,
        r.max_omega
    );
}

fn with_position(f: impl FnOnce(&mut PositionControllerParams)) -> ClosedLoopConfig {
    let mut c = ClosedLoopConfig::default();
    f(&mut c.position);
    c
}

fn theta_gains(k_d_pos: f64, k_d_neg: f64, k_e_pos: f64, k_e_neg: f64) -> ClosedLoopConfig {
    with_position(|p| {
        p.k_theta_d_pos = k_d_pos;
        p.k_theta_d_neg = k_d_neg;
        p.k_theta_e_pos = k_e_pos;
        p.k_theta_e_neg = k_e_neg;
    })
}

/// Open loop: motors held at |w_d| = w + offset/2, |w_e| = w - offset/2 (the controller's spin
/// signs, translation phase at t = 0), platform of scenario (c). Returns (theta p-p within each
/// beat averaged over 4 beats after 4 revolutions, mean rotation rate).
fn beat_rocking(w: f64, offset: f64) -> (f64, f64) {
    let platform = scenario_c_platform();
    let d = PositionControllerParams::default();
    let (md, me) = (w + 0.5 * offset, w - 0.5 * offset);
    let mut p = Platform::new(platform.clone()).unwrap();
    let mut drive = PrescribedDrive::new(&platform, d.spin_sign_d * md, d.spin_sign_e * me, 0.0, 0.0);
    let h = CHARACTERISE_STEP;
    let skip = (4.0 * TAU / md / h).round() as usize;
    run_prescribed(&mut p, &mut drive, 0.0, h, skip, |_, _, _| {});
    let beats = 4usize;
    let per_beat =
        if offset > 0.0 { (TAU / offset / h).round() as usize } else { (16.0 * TAU / md / h).round() as usize };
    let theta0 = p.outputs().theta;
    let mut pp_sum = 0.0;
    let mut t = skip as f64 * h;
    for _ in 0..beats {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        run_prescribed(&mut p, &mut drive, t, h, per_beat, |_, pl, _| {
            let th = pl.outputs().theta;
            lo = lo.min(th);
            hi = hi.max(th);
        });
        t += per_beat as f64 * h;
        pp_sum += hi - lo;
    }
    let rate = (p.outputs().theta - theta0) / (beats * per_beat) as f64 / h;
    (pp_sum / beats as f64, rate)
}

/// Open loop, both motors at the same magnitude w (the controller's spin signs) with relative
/// phase psi = theta_d + theta_e (0 = translation phase): mean rotation rate, mean speed along
/// the commanded direction, and theta and x p-p within one revolution (means of 16 after 4).
fn phase_rates(platform: &PlatformParams, w: f64, psi: f64) -> (f64, f64, f64, f64) {
    let platform = platform.clone();
    let d = PositionControllerParams::default();
    let mut p = Platform::new(platform.clone()).unwrap();
    let mut drive = PrescribedDrive::new(&platform, d.spin_sign_d * w, d.spin_sign_e * w, 0.0, psi);
    let h = CHARACTERISE_STEP;
    let rev = (TAU / w / h).round() as usize;
    run_prescribed(&mut p, &mut drive, 0.0, h, 4 * rev, |_, _, _| {});
    let a = p.outputs();
    // theta p-p within each revolution, averaged over the 16.
    let (mut pp, mut xpp) = (0.0, 0.0);
    for k in 0..16 {
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        let (mut xlo, mut xhi) = (f64::INFINITY, f64::NEG_INFINITY);
        run_prescribed(&mut p, &mut drive, ((4 + k) * rev) as f64 * h, h, rev, |_, pl, _| {
            let o = pl.outputs();
            lo = lo.min(o.theta);
            hi = hi.max(o.theta);
            xlo = xlo.min(o.x);
            xhi = xhi.max(o.x);
        });
        pp += (hi - lo) / 16.0;
        xpp += (xhi - xlo) / 16.0;
    }
    let b = p.outputs();
    let span = (16 * rev) as f64 * h;
    ((b.theta - a.theta) / span, -d.spin_sign_d * (b.x - a.x) / span, pp, xpp)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.first().map(String::as_str) == Some("phase-map") {
        // The phase law's shipped map: > fmu/models/data/feedforward_phase.csv
        print!("{}", microrobot_models::feedforward::phase_feedforward_csv());
        return;
    }
    if args.first().map(String::as_str) == Some("trace") {
        // trace [eq11|phase]: t, theta, e_x, w_d, w_e, psi every 1 ms as CSV.
        let config = if args.get(1).map(String::as_str) == Some("eq11") {
            ClosedLoopConfig::default()
        } else {
            ClosedLoopConfig::phase_law()
        };
        let mut cl = microrobot_models::closed_loop::ClosedLoop::new(config).unwrap();
        println!("t,theta_urad,e_x_um,w_d,w_e,psi,w_ref_d,w_ref_e");
        while cl.time() < 0.9 - 1e-9 {
            let psi = cl.motor_d.state.theta + cl.motor_e.state.theta;
            let s = cl.step();
            if cl.steps % 100 == 1 {
                println!(
                    "{:.4},{:.2},{:.3},{:.1},{:.1},{:.3},{:.1},{:.1}",
                    s.time,
                    s.theta * 1e6,
                    s.e_x * 1e6,
                    s.w_d,
                    s.w_e,
                    microrobot_models::phase_control::wrap(psi),
                    s.w_ref_d,
                    s.w_ref_e
                );
            }
        }
        return;
    }
    let want = |s: &str| args.is_empty() || args.iter().any(|a| a == s);
    let d = PositionControllerParams::default();

    if want("open") {
        println!("\n### Open loop: theta rocking per beat at prescribed speeds (no controller)\n");
        println!("Mean speed w, |w_d| = w + offset/2, |w_e| = w - offset/2, scenario (c) robot, translation phase at t = 0.\n");
        println!("| w (rad/s) | offset (rad/s) | beat period (ms) | theta p-p per beat (urad) | p-p x offset (urad rad/s) | mean rate (urad/s) |");
        println!("|---:|---:|---:|---:|---:|---:|");
        for w in [1000.0, 1060.0, 1120.0] {
            for offset in [50.0, 100.0, 230.0, 400.0] {
                let (pp, rate) = beat_rocking(w, offset);
                println!(
                    "| {w:.0} | {offset:.0} | {:.1} | {:.1} | {:.0} | {:+.0} |",
                    TAU / offset * 1e3,
                    pp * 1e6,
                    pp * 1e6 * offset,
                    rate * 1e6
                );
            }
        }
    }

    for (name, platform) in [("phase", scenario_c_platform()), ("phase-cm0", PlatformParams::default())] {
        if !want(name) {
            continue;
        }
        println!(
            "\n### Open loop: synchronous speeds, relative phase psi = theta_d + theta_e, CM at ({}, {}) mm\n",
            platform.cm_x * 1e3,
            platform.cm_y * 1e3
        );
        println!("| w (rad/s) | psi (mrad) | rotation rate (urad/s) | speed (um/s) | theta p-p per revolution (urad) | x p-p per revolution (um) |");
        println!("|---:|---:|---:|---:|---:|---:|");
        for w in [960.0, 980.0, 1000.0, 1100.0] {
            for psi in [0.0, 0.25, 0.5, 0.55, 0.6, 0.75] {
                let (rate, v, pp, xpp) = phase_rates(&platform, w, psi);
                println!(
                    "| {w:.0} | {:.0} | {:+.1} | {:.1} | {:.1} | {:.2} |",
                    psi * 1e3,
                    rate * 1e6,
                    v * 1e6,
                    pp * 1e6,
                    xpp * 1e6
                );
            }
        }
    }

    if want("gains") {
        header("Theta gains of eq (11) (all four equal; k_x, k_ix, offset at the defaults)", "k_theta (rad/s per rad)");
        for k in [0.0, 5e4, 1e5, 2e5, 4e5, 8e5, 1.6e6] {
            print(&run(
                format!("{k:.0e}{}", if k == d.k_theta_d_pos { " (default)" } else { "" }),
                theta_gains(k, k, k, k),
            ));
        }
    }

    if want("split") {
        header(
            "Sign-dependent split of the theta gains (eq 11: k_theta_d, k_theta_e per sign of e_theta)",
            "k_d+, k_d-, k_e+, k_e- (x 1e5)",
        );
        let k = d.k_theta_d_pos;
        for (a, b, c, e) in [
            (1.0, 1.0, 1.0, 1.0),
            (2.0, 0.0, 2.0, 0.0),
            (0.0, 2.0, 0.0, 2.0),
            (2.0, 2.0, 0.0, 0.0),
            (0.0, 0.0, 2.0, 2.0),
            (4.0, 0.0, 0.0, 4.0),
            (0.0, 4.0, 4.0, 0.0),
            (2.0, 1.0, 2.0, 1.0),
            (1.0, 2.0, 1.0, 2.0),
        ] {
            let label = format!("{:.0}, {:.0}, {:.0}, {:.0}", 2.0 * a, 2.0 * b, 2.0 * c, 2.0 * e);
            print(&run(label, theta_gains(a * k, b * k, c * k, e * k)));
        }
    }

    if want("speed") {
        header("Speed loop gains (eq 10), both motors", "K_P (V s/rad), K_I (V/rad)");
        for (kp, ki) in [(0.0036, 0.18), (0.0072, 0.72), (0.0108, 1.62), (0.0144, 2.88), (0.0216, 6.48)] {
            let mut c = ClosedLoopConfig::default();
            for s in [&mut c.speed_d, &mut c.speed_e] {
                s.k_p = kp;
                s.k_i = ki;
            }
            print(&run(format!("{kp}, {ki}"), c));
        }
    }

    if want("offset") {
        header(
            "Speed offset |w_d| - |w_e| (the bundled map was made for 230 rad/s; k_ix absorbs the rest)",
            "offset (rad/s)",
        );
        for off in [0.0, 50.0, 100.0, 150.0, 200.0, 230.0, 260.0, 300.0, 400.0] {
            print(&run(format!("{off:.0}"), with_position(|p| p.offset = off)));
        }
    }

    if want("vmax") {
        header("Voltage limit V_max (both speed controllers)", "V_max (V)");
        for v in [1.2, 1.5, 2.0, 3.0, 6.0] {
            let mut c = ClosedLoopConfig::default();
            c.speed_d.v_max = v;
            c.speed_e.v_max = v;
            print(&run(format!("{v}"), c));
        }
    }

    if want("step") {
        header("Communication step h", "h (s)");
        for h in [5e-6, 1e-5, 2e-5, 5e-5, 1e-4] {
            print(&run(format!("{h:e}"), ClosedLoopConfig { h, ..ClosedLoopConfig::default() }));
        }
    }

    if args.first().map(String::as_str) == Some("tune") {
        // tune k_x,k_ix,k_theta_psi,k_itheta_psi,k_psi,psi_0[,filter_tau] ...: one phase-law row per tuple.
        header("Phase law tuning", "k_x, k_ix, k_theta_psi, k_itheta_psi, k_psi, psi_0, filter_tau");
        for tuple in &args[1..] {
            let v: Vec<f64> = tuple.split(',').map(|x| x.parse().unwrap()).collect();
            let mut c = ClosedLoopConfig::phase_law();
            let g = &mut c.position;
            (g.phase_k_x, g.phase_k_ix, g.k_theta_psi, g.k_itheta_psi, g.k_psi, g.psi_0) =
                (v[0], v[1], v[2], v[3], v[4], v[5]);
            if let Some(&tau) = v.get(6) {
                g.filter_tau = tau;
            }
            if let Some(&slope) = v.get(7) {
                g.psi_slope = slope;
            }
            print(&run(tuple.clone(), c));
        }
        return;
    }
    if want("law") {
        header("Phase law (beyond the paper) against eq (11), scenario (c)", "law");
        print(&run("eq (11), defaults", ClosedLoopConfig::default()));
        print(&run("phase law, defaults", ClosedLoopConfig::phase_law()));
        for (kp, ki) in [(0.0108, 1.62)] {
            let mut c = ClosedLoopConfig::phase_law();
            for s in [&mut c.speed_d, &mut c.speed_e] {
                s.k_p = kp;
                s.k_i = ki;
            }
            print(&run(format!("phase law, K_P {kp}, K_I {ki}"), c));
        }
        let mut c = ClosedLoopConfig::phase_law();
        c.position.filter_tau = 0.0065;
        print(&run("phase law, filter_tau 6.5 ms", c));
        let mut c = ClosedLoopConfig::phase_law();
        c.position.psi_slope = 0.0;
        print(&run("phase law, no psi schedule (psi_slope 0)", c));
    }
}

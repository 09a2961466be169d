//! Unit tests of the position controller (`position_controller.rs`).

use super::*;

const SIMPLE: &str = "# test map\nomega_rad_per_s,velocity_m_per_s\n0,0\n700,0\n800,1e-4\n1000,5e-4\n1200,1.3e-3\n";

fn table() -> FeedforwardTable {
    FeedforwardTable::parse(SIMPLE).unwrap()
}

fn controller(params: PositionControllerParams) -> PositionController {
    PositionController::new(params, table()).unwrap()
}

/// Paper-like signs (s_d = +1, s_e = -1), no offset, symmetric theta gains, P law.
fn plain() -> PositionControllerParams {
    PositionControllerParams { offset: 0.0, k_ix: 0.0, spin_sign_d: 1.0, spin_sign_e: -1.0, ..Default::default() }
}

fn at(x_des: f64, v_des: f64, theta: f64) -> PositionControllerInputs {
    PositionControllerInputs { x: 0.0, y: 0.0, theta, x_des, v_des, theta_des: 0.0 }
}

#[test]
fn feedforward_interpolation_and_clamping() {
    let t = table();
    assert_eq!(t.omega_for_velocity(1e-4), 800.0);
    assert!((t.omega_for_velocity(3e-4) - 900.0).abs() < 1e-9);
    assert!((t.omega_for_velocity(0.5e-4) - 750.0).abs() < 1e-9);
    // Only |v| counts.
    assert_eq!(t.omega_for_velocity(-3e-4), t.omega_for_velocity(3e-4));
    // v = 0 gives the edge of the dead zone, not 0.
    assert_eq!(t.omega_for_velocity(0.0), 700.0);
    // Above the table: clamped to the top row.
    assert_eq!(t.omega_for_velocity(1.0), 1200.0);
    assert!((t.velocity_for_omega(900.0) - 3e-4).abs() < 1e-18);
    assert_eq!(t.velocity_for_omega(5000.0), 1.3e-3);
    // Round trip over the moving part.
    for w in [720.0, 810.0, 999.0, 1150.0] {
        assert!((t.omega_for_velocity(t.velocity_for_omega(w)) - w).abs() < 1e-9);
    }
}

#[test]
fn signed_velocity_column_is_accepted() {
    let t = FeedforwardTable::parse("omega_rad_per_s,velocity_m_per_s\n700,0\n800,-1e-4\n1000,-5e-4\n").unwrap();
    assert!((t.omega_for_velocity(3e-4) - 900.0).abs() < 1e-9);
}

#[test]
fn bundled_map_parses_and_is_plausible() {
    // data/feedforward.csv is regenerated from the plant (feedforward::feedforward_csv) for
    // the default offset 230 rad/s and the scenario (c) CM (2, 2) mm.
    let t = FeedforwardTable::bundled().unwrap();
    assert!(t.velocity_for_omega(650.0) == 0.0);
    let v1100 = t.velocity_for_omega(1100.0);
    let v1250 = t.velocity_for_omega(1250.0);
    assert!((0.2e-3..0.4e-3).contains(&v1100) && (0.8e-3..1.2e-3).contains(&v1250), "{v1100} {v1250}");
    let w = t.omega_for_velocity(1.5e-4);
    assert!((1040.0..1080.0).contains(&w), "{w}");
    assert_eq!(t.omega_for_velocity(0.0), 660.0);
    let from_file = FeedforwardTable::from_file(concat!(env!("CARGO_MANIFEST_DIR"), "/data/feedforward.csv")).unwrap();
    assert_eq!(from_file, t);
}

#[test]
fn parse_errors_name_line_and_problem() {
    let h = "omega_rad_per_s,velocity_m_per_s\n";
    let cases: [(String, &str); 10] = [
        (format!("{h}0,0\n800,abc\n"), "line 3: velocity_m_per_s value 'abc' is not a number"),
        (format!("{h}0,0\n800\n"), "line 3: missing value for velocity_m_per_s"),
        (format!("{h}0,0\n,1e-4\n"), "line 3: missing value for omega_rad_per_s"),
        (format!("{h}0,0\n800,1,2\n"), "line 3: expected 2"),
        (format!("{h}# c\n0,0\n900,1e-4\n800,2e-4\n"), "line 5: unsorted"),
        (format!("{h}0,0\n900,2e-4\n\n1000,1e-4\n"), "line 5: non-monotone"),
        (format!("{h}0,1e-4\n900,-2e-4\n"), "line 3: velocity_m_per_s = -0.0002 has the opposite sign"),
        (format!("{h}0,0\n"), "at least 2"),
        (format!("{h}0,0\n800,0\n"), "cannot be inverted"),
        ("omega,v\n0,0\n".to_string(), "line 1: expected the header"),
    ];
    for (text, expected) in cases {
        let err = FeedforwardTable::parse(&text).unwrap_err();
        assert!(err.contains(expected), "{text:?}: got '{err}', wanted '{expected}'");
    }
    let err = FeedforwardTable::parse("").unwrap_err();
    assert!(err.contains("missing header"), "{err}");
    let err = FeedforwardTable::parse("# only comments\n\n").unwrap_err();
    assert!(err.contains("line 3 (end of input): missing header"), "{err}");
    let err = FeedforwardTable::parse(h).unwrap_err();
    assert!(err.contains("0 data row(s)"), "{err}");
    // NaN and negative speeds.
    assert!(FeedforwardTable::parse(&format!("{h}0,0\nNaN,1\n"))
        .unwrap_err()
        .contains("line 3: omega_rad_per_s value 'NaN' is not finite"));
    assert!(FeedforwardTable::parse(&format!("{h}-5,0\n1,1\n"))
        .unwrap_err()
        .contains("line 2: omega_rad_per_s = -5 must be >= 0"));
    // Inline comments and spaces are fine.
    assert!(FeedforwardTable::parse(" omega_rad_per_s , velocity_m_per_s # hdr\n 0 , 0 \n10,1 # row\n").is_ok());
}

#[test]
fn from_file_errors_include_the_path() {
    let err = FeedforwardTable::from_file("/nonexistent/ff.csv").unwrap_err();
    assert!(err.contains("/nonexistent/ff.csv"), "{err}");
    let dir = std::env::temp_dir().join(format!("ff-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bad.csv");
    std::fs::write(&path, "omega_rad_per_s,velocity_m_per_s\n0,0\nx,1\n").unwrap();
    let err = FeedforwardTable::from_file(&path).unwrap_err();
    assert!(err.contains(&path.display().to_string()) && err.contains("line 3"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn controller_state_round_trips_through_postcard() {
    let mut c =
        PositionController::new(PositionControllerParams::default(), FeedforwardTable::bundled().unwrap()).unwrap();
    c.state.integral_e_x = 3.25e-9;
    let d: PositionController = postcard::from_bytes(&postcard::to_allocvec(&c).unwrap()).unwrap();
    assert_eq!(d, c);
    for v in [0.0, 1e-5, 1.1e-4, 2e-4, 1e-3, -1.1e-4] {
        let i = at(1e-6, v, 2e-4);
        assert_eq!(c.output(&i).omega_ff.to_bits(), d.output(&i).omega_ff.to_bits(), "v_des = {v:e}");
    }
}

#[test]
fn feedforward_and_offset_at_zero_error() {
    let c = controller(PositionControllerParams { offset: 150.0, ..plain() });
    let o = c.output(&at(0.0, 1e-4, 0.0));
    assert_eq!(o.omega_ff, 800.0);
    assert_eq!(o.omega_ref_d, 875.0);
    assert_eq!(o.omega_ref_e, -725.0);
    assert_eq!((o.e_x, o.e_theta), (0.0, 0.0));
}

#[test]
fn positive_e_x_raises_both_magnitudes() {
    let c = controller(plain());
    let base = c.output(&at(0.0, 3e-4, 0.0));
    let o = c.output(&at(10e-6, 3e-4, 0.0));
    assert_eq!(o.e_x, 10e-6);
    // k_x = 1.5e7: 10 um -> +150 rad/s on both.
    assert!((o.omega_ref_d.abs() - base.omega_ref_d.abs() - 150.0).abs() < 1e-9);
    assert!((o.omega_ref_e.abs() - base.omega_ref_e.abs() - 150.0).abs() < 1e-9);
    assert!(o.omega_ref_d > 0.0 && o.omega_ref_e < 0.0);
}

#[test]
fn e_x_uses_the_body_x_projection() {
    let c = controller(plain());
    let theta = 0.3;
    let i = PositionControllerInputs { x: 2e-6, y: 5e-6, theta, x_des: 10e-6, v_des: 0.0, theta_des: 0.0 };
    let o = c.output(&i);
    assert!((o.e_x - (10e-6 - (2e-6 * theta.cos() + 5e-6 * theta.sin()))).abs() < 1e-20);
    assert_eq!(o.e_theta, -0.3);
}

#[test]
fn positive_e_theta_lowers_d_and_raises_e() {
    let c = controller(plain());
    let base = c.output(&at(0.0, 3e-4, 0.0));
    // theta = -1e-3 with theta_des = 0: e_theta = +1e-3, gains 2e5 -> 200 rad/s.
    let o = c.output(&at(0.0, 3e-4, -1e-3));
    assert!((o.e_theta - 1e-3).abs() < 1e-18);
    assert!((o.omega_ref_d.abs() - (base.omega_ref_d.abs() - 200.0)).abs() < 1e-9);
    assert!((o.omega_ref_e.abs() - (base.omega_ref_e.abs() + 200.0)).abs() < 1e-9);
}

#[test]
fn spin_signs_flip_the_references() {
    let i = at(5e-6, 3e-4, 1e-4);
    let a = controller(plain()).output(&i);
    let b = controller(PositionControllerParams { spin_sign_d: -1.0, spin_sign_e: 1.0, ..plain() }).output(&i);
    assert_eq!(a.omega_ref_d, -b.omega_ref_d);
    assert_eq!(a.omega_ref_e, -b.omega_ref_e);
    // The default: D negative, E positive.
    let d = controller(PositionControllerParams::default()).output(&i);
    assert!(d.omega_ref_d < 0.0 && d.omega_ref_e > 0.0);
}

#[test]
fn theta_gains_selected_by_sign_of_e_theta() {
    let p = PositionControllerParams {
        k_theta_d_pos: 1e5,
        k_theta_d_neg: 2e5,
        k_theta_e_pos: 3e5,
        k_theta_e_neg: -4e5,
        ..plain()
    };
    let c = controller(p);
    let ff = 900.0;
    // e_theta = +1e-4: d uses 1e5, e uses 3e5.
    let o = c.output(&at(0.0, 3e-4, -1e-4));
    assert!((o.omega_ref_d - (ff - 10.0)).abs() < 1e-9, "{o:?}");
    assert!((o.omega_ref_e + (ff + 30.0)).abs() < 1e-9, "{o:?}");
    // e_theta = -1e-4: d uses 2e5, e uses -4e5 (negative gains allowed).
    let o = c.output(&at(0.0, 3e-4, 1e-4));
    assert!((o.omega_ref_d - (ff + 20.0)).abs() < 1e-9, "{o:?}");
    assert!((o.omega_ref_e + (ff + 40.0)).abs() < 1e-9, "{o:?}");
}

#[test]
fn limits_clamp_the_magnitudes() {
    let c = controller(PositionControllerParams { omega_min: 0.0, omega_max: 1300.0, ..plain() });
    let o = c.output(&at(100e-6, 1.0, 0.0)); // 1200 + 1000
    assert_eq!((o.omega_ref_d, o.omega_ref_e), (1300.0, -1300.0));
    let o = c.output(&at(-200e-6, 0.0, 0.0)); // 700 - 2000
    assert_eq!((o.omega_ref_d, o.omega_ref_e), (0.0, 0.0));
    // A nonzero floor holds the magnitude, the sign still comes from s.
    let c = controller(PositionControllerParams { omega_min: 500.0, ..plain() });
    let o = c.output(&at(-200e-6, 0.0, 0.0));
    assert_eq!((o.omega_ref_d, o.omega_ref_e), (500.0, -500.0));
}

#[test]
fn p_law_keeps_no_state_and_output_is_pure() {
    let mut c = controller(plain());
    let i = at(3e-6, 1e-4, 0.0);
    let a = c.output(&i);
    assert_eq!(a, c.output(&i));
    c.advance(&i, 0.1);
    assert_eq!(c.state.integral_e_x, 0.0);
    assert_eq!(a, c.output(&i));
}

#[test]
fn pi_integral_with_anti_windup() {
    let mut c = controller(PositionControllerParams { k_ix: 1e8, ..plain() });
    // Unsaturated: integral gains e_x h exactly, and feeds both magnitudes.
    let i = at(2e-6, 3e-4, 0.0);
    let before = c.output(&i);
    c.advance(&i, 0.01);
    assert!((c.state.integral_e_x - 2e-8).abs() < 1e-22);
    let after = c.output(&i);
    assert!((after.omega_ref_d - before.omega_ref_d - 2.0).abs() < 1e-9);
    assert!((after.omega_ref_e - before.omega_ref_e + 2.0).abs() < 1e-9);
    // At the upper limit with positive error: frozen, however long.
    let high = at(60e-6, 1.0, 0.0); // 1200 + 900 > 1250
    let frozen = c.state.integral_e_x;
    for _ in 0..1000 {
        c.advance(&high, 0.01);
    }
    assert_eq!(c.state.integral_e_x, frozen);
    // But an error that unwinds is integrated even while limited.
    // e_x = -1 um, e_theta = +1e-3: |w_e| = 1200 - 15 + 2 + 200 > 1250, |w_d| = 987.
    let high_neg = PositionControllerInputs { x: 61e-6, ..at(60e-6, 1.0, -1e-3) };
    let o = c.output(&high_neg);
    assert!(o.e_x < 0.0 && o.omega_ref_e == -1250.0);
    c.advance(&high_neg, 0.01);
    assert!(c.state.integral_e_x < frozen);
    // At the lower limit with negative error: frozen.
    let low = at(-100e-6, 0.0, 0.0); // 700 - 1500 < 0
    let frozen = c.state.integral_e_x;
    c.advance(&low, 1.0);
    assert_eq!(c.state.integral_e_x, frozen);
    // One motor limited is enough to freeze (the offset puts E at the floor first).
    let mut c = controller(PositionControllerParams { k_ix: 1e8, offset: 1000.0, ..plain() });
    // |w_d| = 900 + 500 - 15 above omega_max but e_x < 0 unwinds; |w_e| = 385 is free.
    let i = at(-1e-6, 3e-4, 0.0);
    c.advance(&i, 0.01);
    assert!(c.state.integral_e_x < 0.0);
    // |w_e| = 900 - 500 - 750 - 1 < 0 = omega_min with e_x < 0; |w_d| = 649 is free.
    let i = at(-50e-6, 3e-4, 0.0);
    let frozen = c.state.integral_e_x;
    c.advance(&i, 0.01);
    assert_eq!(c.state.integral_e_x, frozen);
}

#[test]
fn validate_names_the_bad_parameter() {
    let d = PositionControllerParams::default;
    assert!(d().validate().is_ok());
    assert!(PositionControllerParams { spin_sign_d: 0.5, ..d() }.validate().unwrap_err().contains("spin_sign_d"));
    assert!(PositionControllerParams { spin_sign_e: 0.0, ..d() }.validate().unwrap_err().contains("spin_sign_e"));
    assert!(PositionControllerParams { omega_max: -1.0, ..d() }.validate().unwrap_err().contains("omega_max"));
    assert!(PositionControllerParams { k_x: -1.0, ..d() }.validate().unwrap_err().contains("k_x"));
    assert!(PositionControllerParams { k_theta_e_neg: f64::NAN, ..d() }
        .validate()
        .unwrap_err()
        .contains("k_theta_e_neg"));
    assert!(PositionControllerParams { k_theta_d_neg: -3e5, ..d() }.validate().is_ok());
    assert!(PositionController::new(PositionControllerParams { omega_min: -1.0, ..d() }, table()).is_err());
}

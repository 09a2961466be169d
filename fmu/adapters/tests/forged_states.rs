//! Regression tests of fuzzing findings (issue 16, fuzz/fuzz_targets/fmu_state.rs): a state
//! from fmi2DeSerializeFMUstate is the model struct as the bytes say, so the model's internal
//! copy of solver_step may differ from the variable. fmi2DoStep's check must bound the work by
//! the copy the integrator uses: a forged 1e-300 s internal step made fmi2DoStep loop ~1e297
//! times (a hang) while the variable said 1e-6 s.

use fmi_export::{FmuModel, InstanceContext, Messages};
use microrobot_fmus::{
    motor::VibrationMotorFmu, one_dof::OneDofFmu, platform::PlatformFmu, speed_controller::SpeedControllerFmu,
};

fn initialized<M: FmuModel>() -> M {
    let mut m = M::new(&InstanceContext::default());
    m.initialize(0.0, &mut Messages::default()).expect("default parameters initialize");
    m
}

fn refused(r: Result<(), String>) -> String {
    let e = r.expect_err("the step was accepted");
    assert!(e.contains("internal steps"), "{e}");
    e
}

/// The model's postcard encoding (what a serialized state carries) with the last occurrence of
/// `solver_step` (the internal copy, after the variables) replaced by 1e-300: the internal
/// parameters are private, so they are forged the way a state would be.
fn forge<M: FmuModel>(m: &M, solver_step: f64) -> M {
    let mut bytes = postcard::to_allocvec(m).unwrap();
    let needle = solver_step.to_le_bytes();
    let at = bytes.windows(8).rposition(|w| w == needle).expect("solver_step in the encoding");
    assert!(bytes.windows(8).position(|w| w == needle).unwrap() < at, "only one copy of solver_step");
    bytes[at..at + 8].copy_from_slice(&1e-300f64.to_le_bytes());
    postcard::from_bytes(&bytes).unwrap()
}

#[test]
fn motor_with_a_forged_internal_solver_step_refuses_the_step() {
    let mut m: VibrationMotorFmu = initialized();
    assert!(m.check_step(1e-3).is_ok());
    m.motor.params.solver_step = 1e-300;
    refused(m.check_step(1e-3));
}

/// A model whose internal solver step is private: initialized, it accepts a step; forged
/// (see `forge`) from the variable `solver_step` gives, it refuses the same step.
fn forged_internal_solver_step_refuses_the_step<M: FmuModel>(solver_step: fn(&M) -> f64) {
    let m: M = initialized();
    assert!(m.check_step(1e-3).is_ok());
    let forged: M = forge(&m, solver_step(&m));
    refused(forged.check_step(1e-3));
}

#[test]
fn one_dof_with_a_forged_internal_solver_step_refuses_the_step() {
    forged_internal_solver_step_refuses_the_step::<OneDofFmu>(|m| m.vars.p.solver_step);
}

#[test]
fn platform_with_a_forged_internal_solver_step_refuses_the_step() {
    forged_internal_solver_step_refuses_the_step::<PlatformFmu>(|m| m.vars.p.solver_step);
}

#[test]
fn speed_controller_with_a_forged_negative_or_nan_v_max_does_not_panic() {
    // Found by the fmu_state target: V_max = -1.2e109 in a deserialized state made
    // f64::clamp panic (min > max) in calculate_outputs; the export layer caught it as fmi2Fatal.
    for v_max in [-1.2476990830144737e109, f64::NAN] {
        let mut m: SpeedControllerFmu = initialized();
        m.controller.params.v_max = v_max;
        m.calculate_outputs();
        assert!(m.vars.V_s.is_nan(), "V_s = {} for V_max = {v_max}", m.vars.V_s);
    }
    // A valid limit still saturates as before.
    let mut m: SpeedControllerFmu = initialized();
    m.calculate_outputs();
    assert!(m.vars.V_s.is_finite() && m.vars.V_s.abs() <= m.controller.params.v_max);
}

#[test]
fn feedforward_lookups_of_nan_give_nan_not_a_panic() {
    // Found by the feedforward_table target: velocity_for_omega(NaN) indexed row -1.
    let t = microrobot_models::position_controller::FeedforwardTable::parse(
        microrobot_models::position_controller::BUNDLED_FEEDFORWARD_CSV,
    )
    .unwrap();
    assert!(t.velocity_for_omega(f64::NAN).is_nan());
    assert!(t.omega_for_velocity(f64::NAN).is_nan());
    let w = t.omegas()[1];
    assert_eq!(t.velocity_for_omega(w), t.speeds()[1]);
}

#[test]
fn platform_with_a_forged_huge_or_infinite_theta_steps_in_bounded_time() {
    // Found by the fmu_state target: a theta of ~1e300 (or inf) in a deserialized Platform
    // made update_theta's wrapping loops run forever. The platform's theta is private: forge it
    // in the encoding, as a state would, from a distinctive theta_start.
    use fmi_export::FmuModel;
    for forged_theta in [1e300, f64::INFINITY, f64::NAN] {
        let mut m = PlatformFmu::new(&InstanceContext::default());
        m.vars.p.theta0 = 0.123456789;
        m.initialize(0.0, &mut Messages::default()).unwrap();
        let mut bytes = postcard::to_allocvec(&m).unwrap();
        let needle = 0.123456789f64.to_le_bytes();
        let first = bytes.windows(8).position(|w| w == needle).unwrap();
        let mut replaced = 0;
        for i in first + 8..bytes.len() - 7 {
            if bytes[i..i + 8] == needle {
                bytes[i..i + 8].copy_from_slice(&forged_theta.to_le_bytes());
                replaced += 1;
            }
        }
        assert!(replaced >= 1, "theta not found in the encoding");
        let mut forged: PlatformFmu = postcard::from_bytes(&bytes).unwrap();
        let start = std::time::Instant::now();
        let _ = forged.do_step(0.0, 1e-5, &mut Messages::default());
        // Not a speed measurement: the unfixed loop never returns at all.
        assert!(start.elapsed() < std::time::Duration::from_secs(5));
    }
}

#[test]
fn position_controller_with_forged_crossed_speed_limits_does_not_panic() {
    // Found by the fmu_state target: omega_max < omega_min in a deserialized state made f64::clamp
    // panic in calculate_outputs (caught by the export layer as fmi2Fatal).
    use microrobot_fmus::position_controller::PositionControllerFmu;
    let resources = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../position-controller/resources");
    let context = InstanceContext { instance_name: "t".into(), resource_dir: Some(resources) };
    let mut m = PositionControllerFmu::new(&context);
    m.initialize(0.0, &mut Messages::default()).expect("default parameters initialize");
    m.calculate_outputs();
    assert!(m.vars.omega_ref_d.is_finite() && m.vars.omega_ref_e.is_finite());
    let c = m.controller.as_mut().expect("initialized");
    c.params.omega_max = -4.840739893561648e-118;
    c.params.omega_min = 0.0;
    m.calculate_outputs();
    assert!(m.vars.omega_ref_d.is_nan() && m.vars.omega_ref_e.is_nan());
}

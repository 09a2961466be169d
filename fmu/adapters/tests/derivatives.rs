//! Issue 13 at the model level (no FFI): every output derivative an FMU gives against finite
//! differences of its own outputs, its partial derivatives against finite differences in its
//! inputs, and input interpolation: with no derivatives set (or zero ones) a step is the held
//! step bit for bit, and with derivatives the inputs follow their polynomials.

use fmi_export::{Causality, FmuModel, InstanceContext, Messages, VarType, Variables};
use microrobot_fmus::{
    motor::VibrationMotorFmu, platform::PlatformFmu, position_controller::PositionControllerFmu,
    speed_controller::SpeedControllerFmu, trajectory::TrajectoryFmu,
};
use std::path::PathBuf;

fn context() -> InstanceContext {
    let resources = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../position-controller/resources");
    InstanceContext { instance_name: "d".into(), resource_dir: Some(resources) }
}

fn initialized<M: FmuModel>(set: &[(&str, f64)]) -> M {
    let mut m = M::new(&context());
    for (name, value) in set {
        assert!(m.vars_mut().set_real(vr::<M>(name), *value), "{name}");
    }
    m.initialize_checked(0.0, &mut Messages::default()).expect("initializes");
    m.calculate_outputs();
    m
}

fn vr<M: FmuModel>(name: &str) -> u32 {
    M::Vars::declarations().iter().find(|d| d.name == name).unwrap_or_else(|| panic!("no {name}")).value_reference
}

fn real(m: &impl FmuModel, vr: u32) -> f64 {
    m.vars().get_real(vr).unwrap()
}

/// An input following u(s) = value + d1 s + d2 s^2/2 from now on.
#[derive(Clone, Copy)]
struct Ramp {
    vr: u32,
    value: f64,
    d1: f64,
    d2: f64,
}

impl Ramp {
    /// Sets the input and its derivatives at s (what an interpolating master does each step).
    fn apply<M: FmuModel>(&self, m: &mut M, s: f64) {
        assert!(m.vars_mut().set_real(self.vr, self.value + s * (self.d1 + 0.5 * s * self.d2)));
        m.set_input_derivative(self.vr, 1, self.d1 + s * self.d2);
        m.set_input_derivative(self.vr, 2, self.d2);
    }
}

/// Steps `m` (at time `t0`) by `h` twice with the inputs on their ramps; the outputs `vrs` at
/// t0, t0 + h, t0 + 2h.
/// One output derivative, asked alone through the batched hook.
fn derivative(m: &impl FmuModel, vr: u32, order: u32) -> Option<f64> {
    let mut out = [None];
    m.output_derivatives(&[vr], &[order], &mut out);
    out[0]
}

/// All of `vrs` at orders 1 and 2 in one call answer as each asked alone (one set of jets).
fn batched_equals_single(m: &impl FmuModel, vrs: &[u32]) {
    let all: Vec<u32> = vrs.iter().flat_map(|&v| [v, v]).collect();
    let orders: Vec<u32> = vrs.iter().flat_map(|_| [1, 2]).collect();
    let mut out = vec![None; all.len()];
    m.output_derivatives(&all, &orders, &mut out);
    for ((&v, &k), got) in all.iter().zip(&orders).zip(&out) {
        assert_eq!(got.map(f64::to_bits), derivative(m, v, k).map(f64::to_bits), "vr {v} order {k}");
    }
}

fn trace<M: FmuModel>(m: &M, t0: f64, ramps: &[Ramp], vrs: &[u32], h: f64) -> Vec<[f64; 3]> {
    let mut m = m.clone();
    let mut out = vec![[0.0; 3]; vrs.len()];
    for k in 0..3 {
        let s = k as f64 * h;
        for r in ramps {
            r.apply(&mut m, s);
        }
        m.calculate_outputs();
        for (o, &v) in out.iter_mut().zip(vrs) {
            o[k] = real(&m, v);
        }
        if k < 2 {
            m.do_step(t0 + s, h, &mut Messages::default()).unwrap();
        }
    }
    out
}

/// Each listed output's first and second derivatives (where given) against one-sided differences
/// of the outputs over two steps of `h` from time `t0`, within `rel` of the derivative's scale
/// (plus the differences' rounding noise).
fn check_output_derivatives<M: FmuModel>(m: &M, t0: f64, ramps: &[Ramp], names: &[&str], h: f64, rel: f64) {
    let mut m0 = m.clone();
    for r in ramps {
        r.apply(&mut m0, 0.0);
    }
    m0.calculate_outputs();
    let vrs: Vec<u32> = names.iter().map(|n| vr::<M>(n)).collect();
    batched_equals_single(&m0, &vrs);
    let ys = trace(m, t0, ramps, &vrs, h);
    for ((name, &v), y) in names.iter().zip(&vrs).zip(&ys) {
        let fd1 = (-3.0 * y[0] + 4.0 * y[1] - y[2]) / (2.0 * h);
        let fd2 = (y[0] - 2.0 * y[1] + y[2]) / (h * h);
        let noise = 1e-15 * y.iter().fold(0.0f64, |a, x| a.max(x.abs()));
        let d1 = derivative(&m0, v, 1).unwrap_or_else(|| panic!("{name}: no first derivative"));
        let scale1 = d1.abs().max(fd1.abs());
        assert!((d1 - fd1).abs() <= rel * scale1 + noise / h, "{name}': {d1} vs differences {fd1}");
        if let Some(d2) = derivative(&m0, v, 2) {
            let scale2 = d2.abs().max(fd2.abs());
            let tol = rel * scale2 + 1e-9 * scale1 / h + 4.0 * noise / (h * h);
            assert!((d2 - fd2).abs() <= tol, "{name}'': {d2} vs differences {fd2}");
        }
    }
}

/// Every (Real output, Real input) partial against central differences of the outputs in
/// that input, within `rel` of the larger of the two (plus `abs`).
fn check_partials<M: FmuModel>(m: &M, rel: f64, abs: f64) {
    let decls = M::Vars::declarations();
    let real_of = |c: Causality| decls.iter().filter(move |d| d.causality == c && d.var_type == VarType::Real);
    for input in real_of(Causality::Input) {
        let u = real(m, input.value_reference);
        let delta = 1e-4 * u.abs().max(1e-3);
        let at = |x: f64| {
            let mut p = m.clone();
            p.vars_mut().set_real(input.value_reference, x);
            p.calculate_outputs();
            p
        };
        let (plus, minus) = (at(u + delta), at(u - delta));
        for output in real_of(Causality::Output) {
            let z = output.value_reference;
            let fd = (real(&plus, z) - real(&minus, z)) / (2.0 * delta);
            let partial = m.output_partial(z, input.value_reference).unwrap_or_else(|| {
                panic!("{}: d {}/d {} not given", M::info().model_identifier, output.name, input.name)
            });
            let ok = (partial - fd).abs() <= rel * partial.abs().max(fd.abs()) + abs;
            assert!(
                ok,
                "{}: d {}/d {} = {partial}, differences {fd}",
                M::info().model_identifier,
                output.name,
                input.name
            );
            if !output.depends_on.contains(&input.name) {
                assert_eq!(partial, 0.0, "{}: undeclared dependency", output.name);
            }
        }
    }
}

fn spinning_motor() -> VibrationMotorFmu {
    let mut m: VibrationMotorFmu = initialized(&[("omega_start", 900.0), ("theta_start", 0.4), ("V_s", 1.0)]);
    m.do_step(0.0, 1e-3, &mut Messages::default()).unwrap();
    m
}

#[test]
fn motor_derivatives_are_the_finite_differences_of_its_outputs() {
    let m = spinning_motor();
    let outputs = ["theta", "omega", "f_x", "f_z", "n_y", "current"];
    // Held voltage, then a voltage ramp with curvature (the derivatives go into eq (6)).
    check_output_derivatives(&m, 1e-3, &[], &outputs, 2e-7, 2e-3);
    let ramp = Ramp { vr: vr::<VibrationMotorFmu>("V_s"), value: 1.0, d1: 200.0, d2: -4e5 };
    check_output_derivatives(&m, 1e-3, &[ramp], &outputs, 2e-7, 2e-3);
    check_partials(&m, 1e-6, 1e-12);
}

#[test]
fn platform_pose_derivatives_are_the_finite_differences_of_its_outputs() {
    // Sliding under a motor's push (no stick-slip transition inside the two steps).
    let push = [("f_x_d", 0.4), ("f_x_e", 0.25)];
    let mut m: PlatformFmu = initialized(&push);
    for k in 0..200 {
        m.do_step(k as f64 * 1e-5, 1e-5, &mut Messages::default()).unwrap();
    }
    assert!(!m.vars.stuck_1 && !m.vars.stuck_2 && !m.vars.stuck_3, "the legs slide");
    // The half-step velocity leads the differences by dt/2 a: a steps of solver_step keep it small.
    check_output_derivatives(&m, 2e-3, &[], &["x", "y", "theta", "v_x", "v_y", "omega_z"], 1e-5, 0.05);
    check_partials(&m, 0.0, 0.0);
}

#[test]
fn speed_controller_derivatives_follow_the_inputs_polynomials() {
    let m: SpeedControllerFmu = initialized(&[("omega_ref", 1000.0), ("omega", 950.0), ("theta", 0.3)]);
    let ramps = [
        Ramp { vr: vr::<SpeedControllerFmu>("omega_ref"), value: 1000.0, d1: 5e3, d2: -2e6 },
        Ramp { vr: vr::<SpeedControllerFmu>("omega"), value: 950.0, d1: 1e4, d2: 3e6 },
        Ramp { vr: vr::<SpeedControllerFmu>("theta"), value: 0.3, d1: 950.0, d2: 1e4 },
    ];
    check_output_derivatives(&m, 0.0, &ramps, &["V_s", "V_unsaturated"], 1e-6, 2e-3);
    check_output_derivatives(&m, 0.0, &[], &["V_s", "V_unsaturated"], 1e-6, 1e-6);
    check_partials(&m, 1e-6, 1e-8);
    // Saturated: V_s is held at V_max, its derivative and partials are 0.
    let sat: SpeedControllerFmu = initialized(&[("omega_ref", 5000.0), ("omega", 100.0)]);
    assert!(sat.vars.saturated);
    assert_eq!(derivative(&sat, vr::<SpeedControllerFmu>("V_s"), 1), Some(0.0));
    check_partials(&sat, 1e-6, 1e-8);
}

#[test]
fn position_controller_derivatives_follow_the_inputs_polynomials() {
    let start = [("x", 2e-5), ("y", 1e-6), ("theta", 1e-5), ("x_des", 3e-5), ("v_des", 1.2e-4)];
    let m: PositionControllerFmu = initialized(&start);
    let name = |n: &str| vr::<PositionControllerFmu>(n);
    let ramps = [
        Ramp { vr: name("x"), value: 2e-5, d1: 1.1e-4, d2: 2e-3 },
        Ramp { vr: name("y"), value: 1e-6, d1: -2e-5, d2: 0.0 },
        Ramp { vr: name("theta"), value: 1e-5, d1: 2e-3, d2: -1.0 },
        Ramp { vr: name("x_des"), value: 3e-5, d1: 1.2e-4, d2: 0.0 },
        Ramp { vr: name("v_des"), value: 1.2e-4, d1: 1e-4, d2: 0.0 },
    ];
    let outputs = ["omega_ref_d", "omega_ref_e", "e_x", "e_theta", "omega_ff"];
    check_output_derivatives(&m, 0.0, &ramps, &outputs, 1e-6, 2e-3);
    check_partials(&m, 1e-5, 1e-6);
}

#[test]
fn trajectory_derivatives_are_the_finite_differences_of_its_outputs() {
    let m: TrajectoryFmu = initialized(&[]);
    let mut m = m;
    m.do_step(0.0, 0.05, &mut Messages::default()).unwrap();
    check_output_derivatives(&m, 0.05, &[], &["x_des", "v_des", "theta_des"], 1e-5, 1e-6);
}

/// Steps a model 50 times with held inputs, and again with zero derivatives set before every
/// step (the interpolating path with nothing to interpolate): the same bits.
fn zero_derivatives_change_nothing<M: FmuModel>(m: M, h: f64) {
    let inputs: Vec<u32> = M::Vars::declarations()
        .iter()
        .filter(|d| d.causality == Causality::Input && d.var_type == VarType::Real)
        .map(|d| d.value_reference)
        .collect();
    let (mut held, mut zero) = (m.clone(), m);
    for k in 0..50 {
        let t = k as f64 * h;
        for &v in &inputs {
            zero.set_input_derivative(v, 1, 0.0);
            zero.set_input_derivative(v, 2, 0.0);
        }
        held.do_step(t, h, &mut Messages::default()).unwrap();
        zero.do_step(t, h, &mut Messages::default()).unwrap();
        let bits = |m: &M| postcard::to_allocvec(m).unwrap();
        assert_eq!(bits(&held), bits(&zero), "{} differs after step {k}", M::info().model_identifier);
    }
}

#[test]
fn zero_input_derivatives_are_the_held_step_bit_for_bit() {
    zero_derivatives_change_nothing(spinning_motor(), 1e-4);
    zero_derivatives_change_nothing(initialized::<PlatformFmu>(&[("f_x_d", 0.02), ("f_z_e", -0.01)]), 1e-4);
    let speed: SpeedControllerFmu = initialized(&[("omega_ref", 1000.0), ("omega", 950.0), ("theta", 0.3)]);
    zero_derivatives_change_nothing(speed, 1e-4);
    let position: PositionControllerFmu = initialized(&[("x_des", 3e-5), ("v_des", 1.2e-4)]);
    zero_derivatives_change_nothing(position, 1e-4);
}

#[test]
fn input_derivatives_apply_to_the_next_step_only() {
    let m = spinning_motor();
    let (mut with, mut held) = (m.clone(), m);
    with.set_input_derivative(vr::<VibrationMotorFmu>("V_s"), 1, 500.0);
    with.do_step(0.0, 1e-4, &mut Messages::default()).unwrap();
    held.do_step(0.0, 1e-4, &mut Messages::default()).unwrap();
    assert!(with.motor.state.omega > held.motor.state.omega, "a rising voltage speeds the rotor up");
    // The next step holds V_s again: from the same state both runs step alike.
    held.motor = with.motor.clone();
    with.do_step(1e-4, 1e-4, &mut Messages::default()).unwrap();
    held.do_step(1e-4, 1e-4, &mut Messages::default()).unwrap();
    assert_eq!(with.motor, held.motor);
}

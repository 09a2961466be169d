//! Issue 13 through the C ABI of the packaged FMUs: fmi2GetRealOutputDerivatives against finite
//! differences of fmi2GetReal over fmi2DoStep, fmi2SetRealInputDerivatives acting on the next step
//! only and travelling with a serialized FMU state, fmi2GetDirectionalDerivative against finite
//! differences of fmi2SetReal/fmi2GetReal.

mod common;

use common::*;
use std::ptr::null_mut;

fn output_derivatives(inst: &Instance, vrs: &[u32], order: i32) -> Vec<f64> {
    let orders = vec![order; vrs.len()];
    let mut v = vec![f64::NAN; vrs.len()];
    let s = unsafe {
        inst.fmu.lib.fmi2GetRealOutputDerivatives(inst.c, vrs.as_ptr(), vrs.len(), orders.as_ptr(), v.as_mut_ptr())
    };
    assert_eq!(s, OK, "{}: fmi2GetRealOutputDerivatives: {}", inst.fmu.id, inst.messages());
    v
}

fn set_input_derivative(inst: &Instance, vr: u32, order: i32, value: f64) {
    let s = unsafe { inst.fmu.lib.fmi2SetRealInputDerivatives(inst.c, &vr, 1, &order, &value) };
    assert_eq!(s, OK, "{}: fmi2SetRealInputDerivatives: {}", inst.fmu.id, inst.messages());
}

fn spinning_motor(fmu: &Fmu) -> Instance<'_> {
    let vr = |n: &str| fmu.var(n).vr;
    let mut inst = Instance::new(fmu, "derivatives");
    inst.init_with(&[(vr("omega_start"), 900.0), (vr("theta_start"), 0.4), (vr("V_s"), 1.0)]);
    inst.step(1e-3);
    inst
}

#[test]
fn motor_output_derivatives_are_the_differences_of_its_outputs() {
    let fmu = Fmu::load("VibrationMotor");
    let names = ["theta", "omega", "f_x", "f_z", "n_y", "current"];
    let vrs: Vec<u32> = names.iter().map(|n| fmu.var(n).vr).collect();
    let mut inst = spinning_motor(&fmu);
    let (d1, d2) = (output_derivatives(&inst, &vrs, 1), output_derivatives(&inst, &vrs, 2));
    let h = 2e-7;
    let y0 = inst.reals(&vrs);
    inst.step(h);
    let y1 = inst.reals(&vrs);
    inst.step(h);
    let y2 = inst.reals(&vrs);
    for i in 0..names.len() {
        let fd1 = (-3.0 * y0[i] + 4.0 * y1[i] - y2[i]) / (2.0 * h);
        let fd2 = (y0[i] - 2.0 * y1[i] + y2[i]) / (h * h);
        assert!((d1[i] - fd1).abs() <= 2e-3 * d1[i].abs().max(fd1.abs()), "{}': {} vs {fd1}", names[i], d1[i]);
        let tol = 2e-3 * d2[i].abs().max(fd2.abs()) + 1e-9 * d1[i].abs() / h;
        assert!((d2[i] - fd2).abs() <= tol, "{}'': {} vs {fd2}", names[i], d2[i]);
    }
}

#[test]
fn input_derivatives_act_on_the_next_step_and_belong_to_the_state() {
    let fmu = Fmu::load("VibrationMotor");
    let (v_s, omega) = (fmu.var("V_s").vr, fmu.var("omega").vr);
    let mut held = spinning_motor(&fmu);
    let mut ramped = spinning_motor(&fmu);
    set_input_derivative(&ramped, v_s, 1, 500.0);
    // The pending derivative travels with a serialized state into a third instance.
    let mut state = null_mut();
    assert_eq!(ramped.get_fmu_state(&mut state), OK);
    let bytes = ramped.serialize(state).unwrap();
    let mut copy = Instance::new(&fmu, "copy");
    copy.init();
    let mut restored = null_mut();
    assert_eq!(copy.deserialize(&bytes, &mut restored), OK, "{}", copy.messages());
    assert_eq!(copy.set_fmu_state(restored), OK, "{}", copy.messages());
    copy.t = ramped.t;
    for inst in [&mut held, &mut ramped, &mut copy] {
        inst.step(1e-4);
    }
    let speed = |i: &Instance| i.reals(&[omega])[0];
    assert!(speed(&ramped) > speed(&held), "a rising V_s speeds the rotor up");
    assert_eq!(speed(&copy).to_bits(), speed(&ramped).to_bits());
    // Cleared by the step: the next one holds V_s in both.
    let before = (speed(&held), speed(&ramped));
    held.step(1e-4);
    ramped.step(1e-4);
    let gain = |i: &Instance, b: f64| speed(i) - b;
    assert!((gain(&held, before.0) - gain(&ramped, before.1)).abs() < 1e-3 * gain(&held, before.0).abs().max(1.0));
    let _ = ramped.free_fmu_state(&mut state);
    let _ = copy.free_fmu_state(&mut restored);
}

#[test]
fn speed_controller_directional_derivatives_are_the_differences_of_its_outputs() {
    let fmu = Fmu::load("SpeedController");
    let vr = |n: &str| fmu.var(n).vr;
    let knowns = [vr("omega_ref"), vr("omega"), vr("theta")];
    let unknowns = [vr("V_s"), vr("V_unsaturated")];
    let point = [1000.0, 950.0, 0.3];
    let mut inst = Instance::new(&fmu, "partials");
    inst.init_with(&[]);
    for (k, &known) in knowns.iter().enumerate() {
        assert_eq!(inst.set_real(&knowns, &point), OK);
        let mut seed = [0.0; 3];
        seed[k] = 1.0;
        let (s, dz) = inst.directional(&unknowns, &knowns, &seed);
        assert_eq!(s, OK, "{}", inst.messages());
        let delta = 1e-6 * point[k].abs();
        let at = |x: f64| {
            assert_eq!(inst.set_real(&[known], &[x]), OK);
            inst.reals(&unknowns)
        };
        let (plus, minus) = (at(point[k] + delta), at(point[k] - delta));
        for j in 0..2 {
            let fd = (plus[j] - minus[j]) / (2.0 * delta);
            assert!((dz[j] - fd).abs() <= 1e-6 * fd.abs().max(dz[j].abs()) + 1e-9, "d{j}/d{k}: {} vs {fd}", dz[j]);
        }
    }
}

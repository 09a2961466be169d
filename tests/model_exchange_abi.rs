//! Model Exchange through the C ABI (FMI 2.0): an RK4 importer of our own integrates the
//! VibrationMotor's continuous states with its event indicator and event updates, and agrees
//! with the Co-Simulation FMU; the ME state machine refuses Co-Simulation calls and vice versa;
//! a freed instance's handle is refused without reading freed memory (the handle outlives it).

mod common;

use common::model_exchange::{MeCall, MeInstance};
use common::*;

type Me<'a> = MeInstance<'a, Fmu>;

/// The event update, which must not ask for another.
fn event_update(me: &Me) -> common::model_exchange::Update {
    let (s, update) = me.update();
    assert_eq!(s, OK, "{}", me.messages());
    assert!(!update.new_discrete_states_needed);
    update
}

fn derivatives(me: &Me, t: f64, x: &[f64]) -> Vec<f64> {
    assert_eq!(me.call(MeCall::SetTime(t)), OK);
    assert_eq!(me.call(MeCall::SetX(x.as_ptr(), x.len())), OK);
    let (s, dx) = me.dx();
    assert_eq!(s, OK);
    dx
}

fn indicators(me: &Me) -> Vec<f64> {
    let (s, z) = me.z();
    assert_eq!(s, OK);
    z
}

/// V_s = 1.2 V for 40 ms, then 0: the rotor spins up and friction stops it at a state event.
#[test]
fn rk4_importer_integrates_the_motor_with_its_stick_event() {
    let fmu = Fmu::load("VibrationMotor");
    let (v_s, omega, theta) = (fmu.var("V_s").vr, fmu.var("omega").vr, fmu.var("theta").vr);
    let n_z = fmu.md.number_of_event_indicators.unwrap() as usize;
    assert_eq!(n_z, 1);
    let me = Me::new(&fmu, "me");
    let lib = &fmu.lib;
    unsafe {
        assert_eq!(lib.fmi2SetupExperiment(me.c, 0, 0.0, 0.0, 0, 0.0), OK);
        assert_eq!(lib.fmi2EnterInitializationMode(me.c), OK);
        assert_eq!(lib.fmi2SetReal(me.c, &v_s, 1, &1.2), OK);
        assert_eq!(lib.fmi2ExitInitializationMode(me.c), OK);
        // Event Mode: Co-Simulation's doStep is refused.
        assert_eq!(lib.fmi2DoStep(me.c, 0.0, 1e-5, 1), ERROR);
    }
    event_update(&me);
    assert_eq!(unsafe { lib.fmi2EnterContinuousTimeMode(me.c) }, OK);
    let mut x = vec![0.0; 2];
    assert_eq!(unsafe { lib.fmi2GetContinuousStates(me.c, x.as_mut_ptr(), 2) }, OK);
    let (h, stop): (f64, f64) = (1e-5, 0.1);
    let mut z = indicators(&me);
    let (mut t, mut events) = (0.0f64, 0);
    while t < stop - h / 2.0 {
        if (t - 0.04).abs() < h / 2.0 {
            // The input jumps: an event the importer signals.
            unsafe {
                assert_eq!(lib.fmi2EnterEventMode(me.c), OK);
                assert_eq!(lib.fmi2SetReal(me.c, &v_s, 1, &0.0), OK);
            }
            event_update(&me);
            assert_eq!(unsafe { lib.fmi2EnterContinuousTimeMode(me.c) }, OK);
            z = indicators(&me);
        }
        let k1 = derivatives(&me, t, &x);
        let at = |k: &[f64], s: f64| x.iter().zip(k).map(|(x, k)| x + s * k).collect::<Vec<_>>();
        let k2 = derivatives(&me, t + h / 2.0, &at(&k1, h / 2.0));
        let k3 = derivatives(&me, t + h / 2.0, &at(&k2, h / 2.0));
        let k4 = derivatives(&me, t + h, &at(&k3, h));
        for i in 0..2 {
            x[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
        t += h;
        derivatives(&me, t, &x);
        let mut flags = (0, 0);
        assert_eq!(unsafe { lib.fmi2CompletedIntegratorStep(me.c, 1, &mut flags.0, &mut flags.1) }, OK);
        assert_eq!(flags, (0, 0));
        let now = indicators(&me);
        // A crossing: the sign changed from a nonzero value (an indicator that starts at 0, as
        // the turning rotor's omega at break-away, has not crossed).
        if now.iter().zip(&z).any(|(&a, &b)| b != 0.0 && (a > 0.0) != (b > 0.0)) {
            events += 1;
            unsafe { assert_eq!(lib.fmi2EnterEventMode(me.c), OK) };
            let info = event_update(&me);
            if info.values_changed {
                assert_eq!(unsafe { lib.fmi2GetContinuousStates(me.c, x.as_mut_ptr(), 2) }, OK);
            }
            assert_eq!(unsafe { lib.fmi2EnterContinuousTimeMode(me.c) }, OK);
            z = indicators(&me);
        } else {
            z = now;
        }
    }
    // The rotor stopped at one state event and stays stuck: omega exactly 0.
    assert_eq!(events, 1, "state events");
    let mut out = [0.0; 2];
    assert_eq!(unsafe { lib.fmi2GetReal(me.c, [omega, theta].as_ptr(), 2, out.as_mut_ptr()) }, OK);
    assert_eq!(out[0], 0.0);
    // Co-Simulation of the same input: the rotor stops at the same angle.
    let mut cs = Instance::new(&fmu, "cs");
    cs.setup(0.0, None);
    cs.enter_init();
    cs.set_real(&[v_s], &[1.2]);
    cs.exit_init();
    while cs.t < stop - h / 2.0 {
        if (cs.t - 0.04).abs() < h / 2.0 {
            cs.set_real(&[v_s], &[0.0]);
        }
        cs.step(h);
    }
    let reference = cs.reals(&[omega, theta]);
    assert_eq!(reference[0], 0.0);
    // Both are RK4 at 1e-5 s; they differ by where the stop falls inside its step (CS sticks at
    // the end of the sub-step that reverses omega, this importer at the end of the step whose
    // indicator changed sign), where omega is already near 0: well under 1e-4 of the angle.
    assert!((out[1] - reference[1]).abs() < 1e-4 * reference[1].abs(), "theta ME {} CS {}", out[1], reference[1]);
}

#[test]
fn each_interface_refuses_the_others_functions() {
    let fmu = Fmu::load("VibrationMotor");
    let mut cs = Instance::new(&fmu, "cs");
    cs.init();
    assert_eq!(unsafe { fmu.lib.fmi2SetTime(cs.c, 0.0) }, ERROR);
    assert!(cs.messages().contains("Model Exchange function"), "{}", cs.messages());
    let mut x = [0.0; 2];
    assert_eq!(unsafe { fmu.lib.fmi2GetContinuousStates(cs.c, x.as_mut_ptr(), 2) }, ERROR);
    let me = Me::new(&fmu, "me");
    // Instantiated: no doStep, no derivatives yet; the nominals are there.
    assert_eq!(unsafe { fmu.lib.fmi2GetDerivatives(me.c, x.as_mut_ptr(), 2) }, ERROR);
    assert_eq!(unsafe { fmu.lib.fmi2GetNominalsOfContinuousStates(me.c, x.as_mut_ptr(), 2) }, OK);
    assert_eq!(x, [1.0, 1000.0]);
    // The wrong number of states is refused.
    assert_eq!(unsafe { fmu.lib.fmi2GetNominalsOfContinuousStates(me.c, x.as_mut_ptr(), 1) }, ERROR);
}

/// A freed handle is refused by every call without reading the freed memory (the handle is a
/// block that outlives its instance; conformance_memory runs such calls under valgrind).
#[test]
fn a_freed_instance_is_refused() {
    let fmu = Fmu::load("VibrationMotor");
    let cs = Instance::new(&fmu, "gone");
    let c = cs.c;
    unsafe { fmu.lib.fmi2FreeInstance(c) };
    std::mem::forget(cs);
    let mut x = [0.0];
    unsafe {
        assert_eq!(fmu.lib.fmi2DoStep(c, 0.0, 1e-5, 1), ERROR);
        assert_eq!(fmu.lib.fmi2GetReal(c, [0].as_ptr(), 1, x.as_mut_ptr()), ERROR);
        assert_eq!(fmu.lib.fmi2SetTime(c, 0.0), ERROR);
        // Freeing it again does nothing.
        fmu.lib.fmi2FreeInstance(c);
    }
    // A pointer into memory that never was an instance.
    let foreign = Box::new([0u64; 64]);
    let f = &*foreign as *const [u64; 64] as fmi2Component;
    assert_eq!(unsafe { fmu.lib.fmi2Terminate(f) }, ERROR);
}

//! The VibrationMotor FMU: one motor with its eccentric (eq 6), applying eq (2)'s force and
//! moment to the platform. The mount angle phi makes the same FMU serve motor D and motor E.

use crate::InputDerivatives;
use fmi_export::{
    fmu_variables, ContinuousState, DefaultExperiment, EventUpdate, FmuModel, InstanceContext, Messages, ModelInfo,
};
use microrobot_models::motor::{Motor, MotorParams, MotorState, RotorMode};
use microrobot_models::taylor::Jet;
use serde::{Deserialize, Serialize};

/// The description and documentation, in `doc/VibrationMotor.html`.
const DOC: crate::Doc = crate::Doc::new(include_str!("../doc/VibrationMotor.html"));

fmu_variables! {
    /// The VibrationMotor's variables: the single place they are declared.
    pub struct MotorVariables {
        #[parameters] p: MotorParams;
        input V_s: f64 = 0.0, "V", "Supply voltage V_s (eq 6)";
        output theta: f64 = 0.0, "rad" in "deg", "Eccentric angle theta from the downward vertical", depends();
        output omega: f64 = 0.0, "rad/s" in "rpm", "Rotor speed omega = dtheta/dt", depends();
        output f_x: f64 = 0.0, "N", "Force on the platform along body x, eq (2) f_x = -m r omega^2 sin(phi) sin(theta)", depends();
        output f_z: f64 = 0.0, "N", "Force on the platform along body z, eq (2) f_z = -m g - m r omega^2 cos(theta)", depends();
        output n_y: f64 = 0.0, "N.m", "Moment on the platform about body y, eq (2) n_y = -m g r sin(phi) sin(theta)", depends();
        output current: f64 = 0.0, "A", "Armature current (V_s - k_T omega)/R", depends(V_s);
        local der_theta: f64 = 0.0, "rad/s", "Model Exchange: dtheta/dt = omega (zero while the rotor is stuck)";
        local der_omega: f64 = 0.0, "rad/s2", "Model Exchange: domega/dt from eq (6) in the current friction mode";
        local friction_indicator: f64 = 0.0, "1", "Model Exchange event indicator: turning, omega times its direction (rad/s); stuck, c - |drive torque| (N.m); the friction mode ends where it crosses zero";
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct VibrationMotorFmu {
    pub vars: MotorVariables,
    pub motor: Motor,
    /// V_s' and V_s'' for the next step (fmi2SetRealInputDerivatives).
    pub input_derivatives: InputDerivatives,
    /// The rotor's friction mode: Model Exchange changes it only at an event; Co-Simulation
    /// sets it after each step from the state its RK4 reached (for der_theta, der_omega).
    #[serde(default)]
    pub mode: RotorMode,
}

impl VibrationMotorFmu {
    /// V_s as a jet in time: its derivatives set for the coming step, else held.
    fn voltage(&self) -> Jet {
        self.input_derivatives.jet(0, self.vars.V_s)
    }
}

impl FmuModel for VibrationMotorFmu {
    fn info() -> ModelInfo {
        DOC.info("VibrationMotor", DefaultExperiment { start_time: 0.0, stop_time: 0.2, step_size: 1e-5 })
    }

    fn new(_context: &InstanceContext) -> Self {
        let vars = MotorVariables::default();
        let motor = Motor::new(MotorParams::default(), MotorState::default());
        Self { vars, motor, input_derivatives: InputDerivatives::default(), mode: RotorMode::Stuck }
    }

    fmi_export::vars_in_field!(vars: MotorVariables);

    fn initialize(&mut self, _start_time: f64, _messages: &mut Messages) -> Result<(), String> {
        let params = self.vars.p.clone();
        params.validate()?;
        self.motor = Motor::new(params.clone(), params.initial_state());
        self.mode = self.motor.implied_mode(self.vars.V_s);
        Ok(())
    }

    fn calculate_outputs(&mut self) {
        let forces = self.motor.forces();
        let v = &mut self.vars;
        v.theta = self.motor.state.theta;
        v.omega = self.motor.state.omega;
        v.f_x = forces.f_x;
        v.f_z = forces.f_z;
        v.n_y = forces.n_y;
        v.current = self.motor.current(v.V_s);
        (v.der_theta, v.der_omega) = self.motor.mode_rates(self.mode, v.V_s);
        v.friction_indicator = self.motor.mode_indicator(self.mode, v.V_s);
    }

    fn check_step(&self, h: f64) -> Result<(), String> {
        // The motor's own copy too: a state from fmi2DeSerializeFMUstate may set it apart.
        crate::check_substeps(h, self.vars.p.solver_step)?;
        crate::check_substeps(h, self.motor.params.solver_step)
    }

    fn do_step(&mut self, _time: f64, h: f64, _messages: &mut Messages) -> Result<(), String> {
        if self.input_derivatives.any() {
            // V_s(t0 + s) = V_s + V_s' s + V_s'' s^2/2, evaluated at each RK4 stage's time.
            self.motor.advance_polynomial(&self.voltage(), h);
            self.input_derivatives.clear();
        } else {
            self.motor.advance(self.vars.V_s, h);
        }
        self.mode = self.motor.implied_mode(self.vars.V_s);
        self.calculate_outputs();
        Ok(())
    }

    const MAX_OUTPUT_DERIVATIVE_ORDER: u32 = 2;

    /// theta, omega (eq 6) and the eq (2) loads from the rotor's state, with V_s as set for the
    /// coming step (held unless its derivatives are set); current = (V_s - k_T omega)/R.
    fn output_derivatives(&self, vrs: &[u32], orders: &[u32], out: &mut [Option<f64>]) {
        let voltage = self.voltage();
        let (theta, omega) = self.motor.state_jets(&voltage);
        let [f_x, f_z, n_y] = self.motor.force_jets(theta, omega);
        let p = &self.motor.params;
        let current = (voltage - omega.scale(p.torque_constant)).scale(1.0 / p.resistance);
        crate::answer_from_jets(vrs, orders, out, |vr| match vr {
            MotorVariables::theta => Some((theta, 0)),
            MotorVariables::omega => Some((omega, 0)),
            MotorVariables::f_x => Some((f_x, 0)),
            MotorVariables::f_z => Some((f_z, 0)),
            MotorVariables::n_y => Some((n_y, 0)),
            MotorVariables::current => Some((current, 0)),
            _ => None,
        });
    }

    const MAX_INPUT_DERIVATIVE_ORDER: u32 = 2;

    fn set_input_derivative(&mut self, vr: u32, order: u32, value: f64) {
        self.input_derivatives.set(vr - MotorVariables::V_s, order, value);
    }

    const MODEL_EXCHANGE: bool = true;

    /// theta and omega (eq 6).
    const CONTINUOUS_STATES: &'static [ContinuousState] = &[
        ContinuousState { state: "theta", derivative: "der_theta", nominal: 1.0 },
        ContinuousState { state: "omega", derivative: "der_omega", nominal: 1000.0 },
    ];

    /// The rotor's friction mode ends where `Motor::mode_indicator` crosses zero.
    const EVENT_INDICATORS: &'static [&'static str] = &["friction_indicator"];

    fn set_continuous_states(&mut self, x: &[f64]) {
        self.motor.set_state(MotorState { theta: x[0], omega: x[1] });
    }

    /// Stick, break away or reverse (eq 6's Coulomb friction): a sticking rotor's omega is set
    /// to exactly 0, which changes a continuous state.
    fn update_discrete_states(&mut self, _time: f64, messages: &mut Messages) -> Result<EventUpdate, String> {
        let (mode, zeroed) = self.motor.decide_mode(self.mode, self.vars.V_s);
        if mode != self.mode {
            messages.event(format!("rotor {:?} -> {mode:?} at omega = {} rad/s", self.mode, self.motor.state.omega));
        }
        self.mode = mode;
        Ok(EventUpdate { values_of_continuous_states_changed: zeroed, ..EventUpdate::default() })
    }

    /// Only the current feeds through: d current / d V_s = 1/R.
    fn output_partial(&self, unknown: u32, known: u32) -> Option<f64> {
        match (unknown, known) {
            (MotorVariables::current, MotorVariables::V_s) => Some(1.0 / self.motor.params.resistance),
            _ => Some(0.0),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fmi_export::Variables;

    #[test]
    fn declarations_are_consistent() {
        fmi_export::check_declarations::<VibrationMotorFmu>().unwrap();
        assert_eq!(MotorVariables::declaration(MotorVariables::V_s).unwrap().name, "V_s");
    }

    #[test]
    fn bad_parameters_are_refused_at_initialization() {
        let mut fmu = VibrationMotorFmu::new(&InstanceContext::default());
        fmu.vars.p.inertia = 0.0;
        let err = fmu.initialize(0.0, &mut Messages::default()).unwrap_err();
        assert!(err.contains("J"), "{err}");
        fmu.vars.p.inertia = 1e-9;
        fmu.vars.p.theta0 = f64::NAN;
        assert!(fmu.initialize(0.0, &mut Messages::default()).unwrap_err().contains("theta_start"));
    }
}

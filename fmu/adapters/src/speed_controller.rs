//! The SpeedController FMU: eq (10) as corrected in docs/paper-reading.md section 4, one instance per motor.

use crate::InputDerivatives;
use fmi_export::{
    fmu_variables, ContinuousState, DefaultExperiment, EventUpdate, FmuModel, InstanceContext, Messages, ModelInfo,
};
use microrobot_models::speed_controller::{
    SpeedController, SpeedControllerInputs, SpeedControllerJets, SpeedControllerModes, SpeedControllerParams,
};
use microrobot_models::taylor::Jet;
use serde::{Deserialize, Serialize};

/// The description and documentation, in `doc/SpeedController.html`.
const DOC: crate::Doc = crate::Doc::new(include_str!("../doc/SpeedController.html"));

fmu_variables! {
    /// The SpeedController's variables: the single place they are declared.
    pub struct SpeedControllerVariables {
        #[parameters] p: SpeedControllerParams;
        parameter integral_start: f64 = 0.0, "rad", "Initial value of the integral of (omega_ref - omega)";
        input omega_ref: f64 = 0.0, "rad/s" in "rpm", "Speed reference omega_ref";
        input omega: f64 = 0.0, "rad/s" in "rpm", "Measured motor speed omega";
        input theta: f64 = 0.0, "rad" in "deg", "Measured eccentric angle theta (for the gravity term of eq 10)";
        output V_s: f64 = 0.0, "V", "Motor voltage V_s after saturation (eq 10)", depends(omega_ref, omega, theta);
        output V_unsaturated: f64 = 0.0, "V", "Voltage eq (10) asks for before saturation", depends(omega_ref, omega, theta);
        output saturated: bool = false, "", "True while |V_s| is held at V_max", depends(omega_ref, omega, theta);
        local integral: f64 = 0.0, "rad", "Integral of (omega_ref - omega) dt (eq 10's PI state)";
        local der_integral: f64 = 0.0, "rad/s", "Model Exchange: d integral/dt, the speed error or 0 while conditional integration holds it";
        local upper_limit_indicator: f64 = 0.0, "V", "Model Exchange event indicator: V_unsaturated - V_max";
        local lower_limit_indicator: f64 = 0.0, "V", "Model Exchange event indicator: V_unsaturated + V_max";
        local error_indicator: f64 = 0.0, "rad/s", "Model Exchange event indicator: omega_ref - omega while saturated or while the integral is held (conditional integration); 1 otherwise, where its sign changes no mode";
        local direction_indicator: f64 = 0.0, "rad/s", "Model Exchange event indicator: omega (the Coulomb compensation's sign)";
        local release_indicator: f64 = 0.0, "V", "Model Exchange event indicator: while the integral is held, |V_unsaturated| - (V_max - 1 mV); 1 while it integrates";
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SpeedControllerFmu {
    pub vars: SpeedControllerVariables,
    pub controller: SpeedController,
    /// The inputs' derivatives for the next step (fmi2SetRealInputDerivatives).
    pub input_derivatives: InputDerivatives,
    /// Model Exchange: the modes held between events (None: Co-Simulation decides them live).
    #[serde(default)]
    pub modes: Option<SpeedControllerModes>,
}

impl SpeedControllerFmu {
    fn inputs(&self) -> SpeedControllerInputs {
        SpeedControllerInputs { omega_ref: self.vars.omega_ref, omega: self.vars.omega, theta: self.vars.theta }
    }

    /// The inputs as time jets: their derivatives set for the coming step, else held.
    fn input_jets(&self) -> SpeedControllerJets {
        let (d, v) = (&self.input_derivatives, &self.vars);
        SpeedControllerJets { omega_ref: d.jet(0, v.omega_ref), omega: d.jet(1, v.omega), theta: d.jet(2, v.theta) }
    }
}

impl SpeedControllerFmu {
    /// Model Exchange's event update: saturation as Co-Simulation decides it, conditional
    /// integration with its release band (eq 10 with its anti-windup).
    fn decide_modes(&mut self) {
        self.modes = Some(self.controller.modes_after_event(&self.inputs(), self.modes));
    }
}

impl FmuModel for SpeedControllerFmu {
    fn info() -> ModelInfo {
        DOC.info("SpeedController", DefaultExperiment { start_time: 0.0, stop_time: 0.1, step_size: 1e-5 })
    }

    fn new(_context: &InstanceContext) -> Self {
        let controller = SpeedController::new(SpeedControllerParams::default()).expect("default parameters are valid");
        Self {
            vars: SpeedControllerVariables::default(),
            controller,
            input_derivatives: InputDerivatives::default(),
            modes: None,
        }
    }

    fmi_export::vars_in_field!(vars: SpeedControllerVariables);

    fn initialize(&mut self, _start_time: f64, _messages: &mut Messages) -> Result<(), String> {
        self.controller = SpeedController::new(self.vars.p.clone())?;
        self.controller.state.integral = self.vars.integral_start;
        Ok(())
    }

    fn calculate_outputs(&mut self) {
        let inputs = self.inputs();
        let out = self.controller.output(&inputs);
        let v = &mut self.vars;
        v.V_s = out.voltage;
        v.V_unsaturated = out.voltage_unsaturated;
        v.integral = self.controller.state.integral;
        let modes = self.modes.unwrap_or(SpeedControllerModes {
            frozen: self.controller.winding_up(&inputs),
            saturated: out.saturated,
            signs: [0.0; 5],
        });
        v.saturated = modes.saturated;
        v.der_integral = self.controller.integral_rate(&inputs, modes.frozen);
        [
            v.upper_limit_indicator,
            v.lower_limit_indicator,
            v.error_indicator,
            v.direction_indicator,
            v.release_indicator,
        ] = self.controller.switching_functions(&inputs, modes.frozen, modes.saturated);
    }

    fn do_step(&mut self, _time: f64, h: f64, _messages: &mut Messages) -> Result<(), String> {
        if self.input_derivatives.any() {
            // The integral of the error polynomial over the step.
            let jets = self.input_jets();
            self.controller.advance_polynomial(&jets, h);
            self.input_derivatives.clear();
        } else {
            let inputs = self.inputs();
            self.controller.advance(&inputs, h);
        }
        self.calculate_outputs();
        Ok(())
    }

    const MODEL_EXCHANGE: bool = true;

    /// The PI integral of eq (10).
    const CONTINUOUS_STATES: &'static [ContinuousState] =
        &[ContinuousState { state: "integral", derivative: "der_integral", nominal: 1.0 }];

    /// Saturation (both limits), the error's sign (conditional integration), omega's (the
    /// Coulomb compensation) and the release of a held integral.
    const EVENT_INDICATORS: &'static [&'static str] = &[
        "upper_limit_indicator",
        "lower_limit_indicator",
        "error_indicator",
        "direction_indicator",
        "release_indicator",
    ];

    fn start_model_exchange(&mut self) {
        self.modes = None;
        self.decide_modes();
    }

    fn set_continuous_states(&mut self, x: &[f64]) {
        self.controller.state.integral = x[0];
    }

    fn update_discrete_states(&mut self, _time: f64, messages: &mut Messages) -> Result<EventUpdate, String> {
        let before = self.modes;
        self.decide_modes();
        let flags = |m: Option<SpeedControllerModes>| m.map(|m| (m.frozen, m.saturated));
        if flags(self.modes) != flags(before) {
            let (b, a) = (before.unwrap_or_default(), self.modes.unwrap_or_default());
            messages.event(format!(
                "speed controller: saturated {} -> {}, integral held {} -> {}",
                b.saturated, a.saturated, b.frozen, a.frozen
            ));
        }
        Ok(EventUpdate::default())
    }

    const MAX_OUTPUT_DERIVATIVE_ORDER: u32 = 2;

    /// V_s and V_unsaturated from eq (10) with the inputs' derivatives set for the coming step
    /// (zero, i.e. held inputs, if none were set) and the integral's own rate.
    fn output_derivatives(&self, vrs: &[u32], orders: &[u32], out: &mut [Option<f64>]) {
        let jets = self.input_jets();
        let (raw, voltage) = self.controller.output_jets(&jets, self.controller.integral_jet(&jets));
        crate::answer_from_jets(vrs, orders, out, |vr| match vr {
            SpeedControllerVariables::V_s => Some((voltage, 0)),
            SpeedControllerVariables::V_unsaturated => Some((raw, 0)),
            _ => None,
        });
    }

    const MAX_INPUT_DERIVATIVE_ORDER: u32 = 2;

    fn set_input_derivative(&mut self, vr: u32, order: u32, value: f64) {
        self.input_derivatives.set(vr - SpeedControllerVariables::omega_ref, order, value);
    }

    /// Eq (10)'s partials (forward mode: the `known` input's jet has rate 1, the integral none);
    /// 0 for V_s while it is saturated.
    fn output_partial(&self, unknown: u32, known: u32) -> Option<f64> {
        let v = &self.vars;
        let along = |vr: u32, value: f64| Jet::new(value, if vr == known { 1.0 } else { 0.0 }, 0.0);
        let jets = SpeedControllerJets {
            omega_ref: along(SpeedControllerVariables::omega_ref, v.omega_ref),
            omega: along(SpeedControllerVariables::omega, v.omega),
            theta: along(SpeedControllerVariables::theta, v.theta),
        };
        let (raw, voltage) = self.controller.output_jets(&jets, Jet::constant(self.controller.state.integral));
        match unknown {
            SpeedControllerVariables::V_s => Some(voltage.d1),
            SpeedControllerVariables::V_unsaturated => Some(raw.d1),
            _ => None,
        }
    }
}

//! The PositionController FMU: eq (11) as a P/PI law on the two speed references, plus the
//! feed-forward speed read from the plant's open-loop map in the FMU's `resources/` folder.

use crate::InputDerivatives;
use fmi_export::{
    fmu_variables, ContinuousState, DefaultExperiment, EventUpdate, FmuModel, InstanceContext, Messages, ModelInfo,
};
use microrobot_models::position_controller::{
    FeedforwardTable, MotorAngles, PositionController, PositionControllerInputs, PositionControllerJets,
    PositionControllerModes, PositionControllerParams, POSITION_INDICATORS,
};
use microrobot_models::taylor::Jet;
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

/// The description and documentation, in `doc/PositionController.html`.
const DOC: crate::Doc = crate::Doc::new(include_str!("../doc/PositionController.html"));

fmu_variables! {
    /// The PositionController's variables: the single place they are declared.
    pub struct PositionControllerVariables {
        #[parameters] p: PositionControllerParams;
        parameter feedforward_table: String = "feedforward.csv", "", "Feed-forward map (CSV omega_rad_per_s,velocity_m_per_s): a file in the FMU's resources folder, or an absolute path";
        input x: f64 = 0.0, "m" in "um", "Platform x in the inertial frame";
        input y: f64 = 0.0, "m" in "um", "Platform y in the inertial frame";
        input theta: f64 = 0.0, "rad" in "urad", "Platform angle theta";
        input x_des: f64 = 0.0, "m" in "um", "Desired position along body x";
        input v_des: f64 = 0.0, "m/s" in "mm/s", "Desired velocity along body x (selects the feed-forward speed)";
        input theta_des: f64 = 0.0, "rad" in "urad", "Desired angle";
        input theta_d: f64 = 0.0, "rad" in "deg", "Angle of eccentric D (only the phase law uses it)";
        input theta_e: f64 = 0.0, "rad" in "deg", "Angle of eccentric E (only the phase law uses it)";
        output omega_ref_d: f64 = 0.0, "rad/s" in "rpm", "Speed reference of motor D", depends(x, y, theta, x_des, v_des, theta_des, theta_d, theta_e);
        output omega_ref_e: f64 = 0.0, "rad/s" in "rpm", "Speed reference of motor E", depends(x, y, theta, x_des, v_des, theta_des, theta_d, theta_e);
        output e_x: f64 = 0.0, "m" in "um", "e_x = x_des - (x cos(theta) + y sin(theta)): error along the body x axis", depends(x, y, theta, x_des);
        output e_theta: f64 = 0.0, "rad" in "urad", "e_theta = theta_des - theta", depends(theta, theta_des);
        output omega_ff: f64 = 0.0, "rad/s" in "rpm", "Feed-forward speed magnitude for v_des from the map", depends(v_des);
        // units.rs has no m.s or rad.s yet: the integrals' units are in their descriptions.
        local integral_e_x: f64 = 0.0, "m.s", "Integral of e_x dt, eq (11)'s optional PI state";
        local integral_e_theta: f64 = 0.0, "rad.s", "Phase law: integral of e_theta dt; 0 under eq (11)";
        local e_x_filtered: f64 = 0.0, "m", "Phase law: e_x through the low-pass of time constant filter_tau; 0 without it";
        local e_theta_filtered: f64 = 0.0, "rad", "Phase law: e_theta through the low-pass of time constant filter_tau; 0 without it";
        local der_integral_e_x: f64 = 0.0, "m", "Model Exchange: d integral_e_x/dt, e_x or 0 while conditional integration holds it";
        local der_integral_e_theta: f64 = 0.0, "rad", "Model Exchange: d integral_e_theta/dt, e_theta or 0 while it is held";
        local der_e_x_filtered: f64 = 0.0, "m/s", "Model Exchange: d e_x_filtered/dt = (e_x - e_x_filtered)/filter_tau";
        local der_e_theta_filtered: f64 = 0.0, "rad/s", "Model Exchange: d e_theta_filtered/dt = (e_theta - e_theta_filtered)/filter_tau";
        local theta_gain_indicator: f64 = 0.0, "rad", "Model Exchange event indicator: e_theta, where eq (11)'s theta gains switch (1 while the _pos and _neg gains are equal)";
        local upper_limit_indicator: f64 = 0.0, "rad/s", "Model Exchange event indicator: the larger speed magnitude minus omega_max (0.1 rad/s less while it holds the integral)";
        local lower_limit_indicator: f64 = 0.0, "rad/s", "Model Exchange event indicator: the smaller speed magnitude minus omega_min (0.1 rad/s more while it holds the integral)";
        local e_x_indicator: f64 = 0.0, "m", "Model Exchange event indicator: e_x while a speed limit is active (conditional integration), else 1";
        local lock_indicator: f64 = 0.0, "rad", "Model Exchange event indicator, phase law: |phase error| - lock_tol, else 1";
        local hold_indicator: f64 = 0.0, "rad/s", "Model Exchange event indicator, phase law: the common speed w_c minus omega_hold, else 1";
        local wrap_indicator: f64 = 0.0, "rad", "Model Exchange event indicator, phase law: pi + 0.1 rad - |phase error| (the error's branch), else 1";
        local phase_offset_indicator: f64 = 0.0, "rad", "Model Exchange event indicator, phase law: |phase offset| - psi_max, else 1";
        local e_theta_indicator: f64 = 0.0, "rad", "Model Exchange event indicator, phase law: e_theta while the phase offset is at its limit, else 1";
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PositionControllerFmu {
    pub vars: PositionControllerVariables,
    pub controller: Option<PositionController>,
    /// The inputs' derivatives for the next step (fmi2SetRealInputDerivatives).
    pub input_derivatives: InputDerivatives,
    /// This instance's resources folder: not part of a (portable) FMU state.
    #[serde(skip)]
    pub resource_dir: Option<PathBuf>,
    /// Model Exchange: the modes held between events (None: Co-Simulation decides them live).
    #[serde(default)]
    pub modes: Option<PositionControllerModes>,
}

impl PositionControllerFmu {
    fn inputs(&self) -> PositionControllerInputs {
        let v = &self.vars;
        PositionControllerInputs {
            x: v.x,
            y: v.y,
            theta: v.theta,
            x_des: v.x_des,
            v_des: v.v_des,
            theta_des: v.theta_des,
        }
    }

    /// The inputs as jets along one direction: input `index` (declaration order) has the rates
    /// `rates(index)`.
    fn jets(&self, rates: impl Fn(usize, f64) -> Jet) -> (PositionControllerJets, MotorAngles) {
        let v = &self.vars;
        let jets = PositionControllerJets {
            x: rates(0, v.x),
            y: rates(1, v.y),
            theta: rates(2, v.theta),
            x_des: rates(3, v.x_des),
            v_des: rates(4, v.v_des),
            theta_des: rates(5, v.theta_des),
        };
        (jets, self.angles())
    }

    /// The inputs as time jets: their derivatives set for the coming step, else held.
    fn time_jets(&self) -> (PositionControllerJets, MotorAngles) {
        self.jets(|i, value| self.input_derivatives.jet(i, value))
    }

    fn angles(&self) -> MotorAngles {
        MotorAngles { theta_d: self.vars.theta_d, theta_e: self.vars.theta_e }
    }

    /// The table's path: absolute as given, else inside the resources folder.
    fn table_path(&self) -> Result<PathBuf, String> {
        let name = PathBuf::from(&self.vars.feedforward_table);
        if name.is_absolute() {
            return Ok(name);
        }
        match &self.resource_dir {
            Some(dir) => Ok(dir.join(name)),
            None => Err(format!(
                "feed-forward table {name:?} cannot be found: the host gave no (valid) fmuResourceLocation"
            )),
        }
    }
}

impl FmuModel for PositionControllerFmu {
    fn info() -> ModelInfo {
        DOC.info("PositionController", DefaultExperiment { start_time: 0.0, stop_time: 1.0, step_size: 1e-5 })
    }

    fn new(context: &InstanceContext) -> Self {
        Self {
            vars: PositionControllerVariables::default(),
            controller: None,
            input_derivatives: InputDerivatives::default(),
            resource_dir: context.resource_dir.clone(),
            modes: None,
        }
    }

    fn adopt_context(&mut self, context: &InstanceContext) {
        self.resource_dir = context.resource_dir.clone();
    }

    fmi_export::vars_in_field!(vars: PositionControllerVariables);

    fn initialize(&mut self, _start_time: f64, _messages: &mut Messages) -> Result<(), String> {
        let path = self.table_path()?;
        let table = FeedforwardTable::from_file(&path)?;
        self.controller = Some(PositionController::new(self.vars.p.clone(), table)?);
        Ok(())
    }

    fn calculate_outputs(&mut self) {
        let Some(controller) = &self.controller else { return };
        let (inputs, angles) = (self.inputs(), self.angles());
        let out = controller.output_in_modes(&inputs, &angles, self.modes.as_ref());
        let states = controller.continuous_states();
        let v = &mut self.vars;
        v.omega_ref_d = out.omega_ref_d;
        v.omega_ref_e = out.omega_ref_e;
        v.e_x = out.e_x;
        v.e_theta = out.e_theta;
        v.omega_ff = out.omega_ff;
        [v.integral_e_x, v.integral_e_theta, v.e_x_filtered, v.e_theta_filtered] = states;
        // The derivatives and event indicators only where an importer's solver reads them: in
        // Co-Simulation they would cost three more evaluations of the law per call (5 % of
        // scenario (c)'s run), so there they keep their start values, as the Platform's do.
        let Some(modes) = self.modes else { return };
        let rates = controller.state_rates(&inputs, &angles, &modes);
        let indicators = controller.switching_functions(&inputs, &angles, &modes);
        [v.der_integral_e_x, v.der_integral_e_theta, v.der_e_x_filtered, v.der_e_theta_filtered] = rates;
        [
            v.theta_gain_indicator,
            v.upper_limit_indicator,
            v.lower_limit_indicator,
            v.e_x_indicator,
            v.lock_indicator,
            v.hold_indicator,
            v.wrap_indicator,
            v.phase_offset_indicator,
            v.e_theta_indicator,
        ] = indicators;
    }

    fn do_step(&mut self, _time: f64, h: f64, _messages: &mut Messages) -> Result<(), String> {
        if self.input_derivatives.any() {
            // The integrals of the error polynomials over the step.
            let (jets, angles) = self.time_jets();
            let controller = self.controller.as_mut().ok_or("the controller was not initialized")?;
            controller.advance_polynomial(&jets, &angles, h);
            self.input_derivatives.clear();
        } else {
            let inputs = self.inputs();
            let angles = self.angles();
            let controller = self.controller.as_mut().ok_or("the controller was not initialized")?;
            controller.advance_with_angles(&inputs, &angles, h);
        }
        self.calculate_outputs();
        Ok(())
    }

    const MODEL_EXCHANGE: bool = true;

    /// Eq (11)'s e_x integral and the phase law's e_theta integral and low-pass.
    const CONTINUOUS_STATES: &'static [ContinuousState] = &[
        ContinuousState { state: "integral_e_x", derivative: "der_integral_e_x", nominal: 1e-6 },
        ContinuousState { state: "integral_e_theta", derivative: "der_integral_e_theta", nominal: 1e-6 },
        ContinuousState { state: "e_x_filtered", derivative: "der_e_x_filtered", nominal: 1e-6 },
        ContinuousState { state: "e_theta_filtered", derivative: "der_e_theta_filtered", nominal: 1e-4 },
    ];

    /// The law's switches (`PositionController::switching_functions`).
    const EVENT_INDICATORS: &'static [&'static str] = &POSITION_INDICATORS;

    fn start_model_exchange(&mut self) {
        self.modes = None;
        self.modes = self.controller.as_ref().map(|c| c.modes_after_event(&self.inputs(), &self.angles(), None));
    }

    fn set_continuous_states(&mut self, x: &[f64]) {
        if let (Some(controller), Ok(x)) = (self.controller.as_mut(), <&[f64; 4]>::try_from(x)) {
            controller.set_continuous_states(x);
        }
    }

    fn update_discrete_states(&mut self, _time: f64, messages: &mut Messages) -> Result<EventUpdate, String> {
        let controller = self.controller.as_ref().ok_or("the controller was not initialized")?;
        let before = self.modes;
        let after = controller.modes_after_event(&self.inputs(), &self.angles(), before);
        let flags = |m: &PositionControllerModes| {
            format!(
                "theta gains {}, int(e_x) {}, int(e_theta) {}, cap {}, branch {}",
                if m.theta_positive { "pos" } else { "neg" },
                if m.frozen_x { "held" } else { "running" },
                if m.frozen_theta { "held" } else { "running" },
                if m.holding { "on" } else { "off" },
                m.turns
            )
        };
        let (was, now) = (before.as_ref().map(flags), flags(&after));
        if was.as_ref() != Some(&now) {
            messages.event(format!("position controller: {} -> {now}", was.as_deref().unwrap_or("start")));
        }
        self.modes = Some(after);
        Ok(EventUpdate::default())
    }

    const MAX_OUTPUT_DERIVATIVE_ORDER: u32 = 2;

    /// Eq (11) with the inputs' derivatives set for the coming step (zero, i.e. held inputs, if
    /// none were set) and the integral's own rate. Under the phase law the speed references
    /// give none.
    fn output_derivatives(&self, vrs: &[u32], orders: &[u32], out: &mut [Option<f64>]) {
        let Some(controller) = self.controller.as_ref() else { return out.fill(None) };
        let (jets, _) = self.time_jets();
        let (references, [e_x, e_theta, omega_ff]) = controller.output_jets(&jets, controller.integral_jet(&jets));
        crate::answer_from_jets(vrs, orders, out, |vr| match vr {
            PositionControllerVariables::omega_ref_d => Some((references?[0], 0)),
            PositionControllerVariables::omega_ref_e => Some((references?[1], 0)),
            PositionControllerVariables::e_x => Some((e_x, 0)),
            PositionControllerVariables::e_theta => Some((e_theta, 0)),
            PositionControllerVariables::omega_ff => Some((omega_ff, 0)),
            _ => None,
        });
    }

    const MAX_INPUT_DERIVATIVE_ORDER: u32 = 2;

    fn set_input_derivative(&mut self, vr: u32, order: u32, value: f64) {
        self.input_derivatives.set(vr - PositionControllerVariables::x, order, value);
    }

    /// Eq (11)'s partials (forward mode: the `known` input's jet has rate 1, the integral none).
    /// theta_d and theta_e only enter the phase law, whose speed references give none.
    fn output_partial(&self, unknown: u32, known: u32) -> Option<f64> {
        let controller = self.controller.as_ref()?;
        let first = PositionControllerVariables::x;
        let (jets, _) = self.jets(|i, value| Jet::new(value, if i as u32 + first == known { 1.0 } else { 0.0 }, 0.0));
        let (references, [e_x, e_theta, omega_ff]) =
            controller.output_jets(&jets, Jet::constant(controller.state.integral_e_x));
        let jet = match unknown {
            PositionControllerVariables::omega_ref_d => references?[0],
            PositionControllerVariables::omega_ref_e => references?[1],
            PositionControllerVariables::e_x => e_x,
            PositionControllerVariables::e_theta => e_theta,
            PositionControllerVariables::omega_ff => omega_ff,
            _ => return None,
        };
        Some(jet.d1)
    }
}

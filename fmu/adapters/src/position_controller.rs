//! The PositionController FMU: eq (11) as a P/PI law on the two speed references, plus the
//! feed-forward speed read from the plant's open-loop map in the FMU's `resources/` folder.

use crate::InputDerivatives;
use fmi_export::{fmu_variables, DefaultExperiment, FmuModel, InstanceContext, Messages, ModelInfo};
use microrobot_models::position_controller::MotorAngles;
use microrobot_models::position_controller::{
    FeedforwardTable, PositionController, PositionControllerInputs, PositionControllerJets, PositionControllerParams,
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
        let out = controller.output_with_angles(&self.inputs(), &self.angles());
        let v = &mut self.vars;
        v.omega_ref_d = out.omega_ref_d;
        v.omega_ref_e = out.omega_ref_e;
        v.e_x = out.e_x;
        v.e_theta = out.e_theta;
        v.omega_ff = out.omega_ff;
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

//! The OneDof FMU: the paper's 1-dof example (Figs. 1-2), a block on a line driven by one
//! VibrationMotor FMU.

use fmi_export::{fmu_variables, DefaultExperiment, FmuModel, InstanceContext, Messages, ModelInfo};
use microrobot_models::motor::MotorForces;
use microrobot_models::one_dof::{OneDof, OneDofParams};
use serde::{Deserialize, Serialize};

/// The description and documentation, in `doc/OneDof.html`.
const DOC: crate::Doc = crate::Doc::new(include_str!("../doc/OneDof.html"));

const DEFAULTS: OneDofParams = OneDofParams::DEFAULT;

fmu_variables! {
    /// The OneDof block's variables: the single place they are declared.
    pub struct OneDofVariables {
        #[parameters] p: OneDofParams;
        input f_x: f64 = 0.0, "N", "Motor force along the line (the VibrationMotor's f_x, eq 1-2)";
        input f_z: f64 = -DEFAULTS.eccentric_mass * DEFAULTS.gravity, "N", "Motor vertical force (the VibrationMotor's f_z, eq 1-2)";
        output y: f64 = 0.0, "m" in "um", "Block position along the line", depends();
        output v: f64 = 0.0, "m/s" in "mm/s", "Block velocity", depends();
        output N: f64 = 0.0, "N", "Normal force N = M g - f_z = (M+m) g + m r omega^2 cos(theta)", depends();
        output F: f64 = 0.0, "N", "Friction force on the block", depends();
        output stuck: bool = true, "", "Held by static friction", depends();
        output lifted: bool = false, "", "The normal force would be negative: the block hops", depends();
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct OneDofFmu {
    pub vars: OneDofVariables,
    pub block: Option<OneDof>,
}

impl FmuModel for OneDofFmu {
    fn info() -> ModelInfo {
        DOC.info("OneDof", DefaultExperiment { start_time: 0.0, stop_time: 0.1, step_size: 1e-5 })
    }

    fn new(_context: &InstanceContext) -> Self {
        Self { vars: OneDofVariables::default(), block: None }
    }

    fmi_export::vars_in_field!(vars: OneDofVariables);

    fn initialize(&mut self, _start_time: f64, _messages: &mut Messages) -> Result<(), String> {
        let params = self.vars.p.clone();
        self.block = Some(OneDof::new(params)?);
        Ok(())
    }

    fn calculate_outputs(&mut self) {
        let Some(block) = &self.block else { return };
        let o = block.outputs();
        let v = &mut self.vars;
        (v.y, v.v, v.N, v.F, v.stuck, v.lifted) = (o.y, o.v, o.normal, o.friction, o.stuck, o.lifted);
    }

    fn check_step(&self, h: f64) -> Result<(), String> {
        // The block's own copy too: a state from fmi2DeSerializeFMUstate may set it apart.
        crate::check_substeps(h, self.vars.p.solver_step)?;
        self.block.as_ref().map_or(Ok(()), |b| crate::check_substeps(h, b.solver_step()))
    }

    fn do_step(&mut self, time: f64, h: f64, messages: &mut Messages) -> Result<(), String> {
        let forces = MotorForces { f_x: self.vars.f_x, f_z: self.vars.f_z, n_y: 0.0 };
        let block = self.block.as_mut().ok_or("the block was not initialized")?;
        let was_lifted = block.outputs().lifted;
        block.advance(&forces, h);
        if block.outputs().lifted && !was_lifted {
            messages.event(format!("t = {time:.6} s: the block lifted off"));
        }
        self.calculate_outputs();
        Ok(())
    }
}

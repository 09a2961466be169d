//! The OneDof FMU: the paper's 1-dof example (Figs. 1-2), a block on a line driven by one
//! VibrationMotor FMU.

use fmi_export::{
    fmu_variables, ContinuousState, DefaultExperiment, EventUpdate, FmuModel, InstanceContext, Messages, ModelInfo,
};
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
        local der_y: f64 = 0.0, "m/s", "Model Exchange: dy/dt = v (0 while the block sticks)";
        local der_v: f64 = 0.0, "m/s2", "Model Exchange: dv/dt, (f_x + F)/(M + m) in the current contact mode";
        local friction_indicator: f64 = 0.0, "1", "Model Exchange event indicator: stuck, mu_s N - |f_x| (N); sliding, v times its direction at the last event + 1e-9 m/s (m/s); lifted, 1";
        local contact_indicator: f64 = 0.0, "N", "Model Exchange event indicator: the normal force M g - f_z the floor must supply (lift-off below 0)";
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct OneDofFmu {
    pub vars: OneDofVariables,
    pub block: Option<OneDof>,
    /// A Model Exchange instance: the contact's mode changes only in `update_discrete_states`.
    #[serde(default)]
    pub model_exchange: bool,
}

impl OneDofFmu {
    fn forces(&self) -> MotorForces {
        MotorForces { f_x: self.vars.f_x, f_z: self.vars.f_z, n_y: 0.0 }
    }
}

impl FmuModel for OneDofFmu {
    fn info() -> ModelInfo {
        DOC.info("OneDof", DefaultExperiment { start_time: 0.0, stop_time: 0.1, step_size: 1e-5 })
    }

    fn new(_context: &InstanceContext) -> Self {
        Self { vars: OneDofVariables::default(), block: None, model_exchange: false }
    }

    fmi_export::vars_in_field!(vars: OneDofVariables);

    fn initialize(&mut self, _start_time: f64, _messages: &mut Messages) -> Result<(), String> {
        let params = self.vars.p.clone();
        self.block = Some(OneDof::new(params)?);
        Ok(())
    }

    fn calculate_outputs(&mut self) {
        let forces = self.forces();
        let Some(block) = &self.block else { return };
        let o = if self.model_exchange { block.outputs_in_mode(&forces) } else { block.outputs() };
        let v = &mut self.vars;
        (v.y, v.v, v.N, v.F, v.stuck, v.lifted) = (o.y, o.v, o.normal, o.friction, o.stuck, o.lifted);
        if self.model_exchange {
            [v.der_y, v.der_v] = block.state_derivatives(&forces);
            [v.friction_indicator, v.contact_indicator] = block.event_indicators(&forces);
        }
    }

    fn check_step(&self, h: f64) -> Result<(), String> {
        // The block's own copy too: a state from fmi2DeSerializeFMUstate may set it apart.
        crate::check_substeps(h, self.vars.p.solver_step)?;
        self.block.as_ref().map_or(Ok(()), |b| crate::check_substeps(h, b.solver_step()))
    }

    fn do_step(&mut self, time: f64, h: f64, messages: &mut Messages) -> Result<(), String> {
        let forces = self.forces();
        let block = self.block.as_mut().ok_or("the block was not initialized")?;
        let was_lifted = block.outputs().lifted;
        block.advance(&forces, h);
        if block.outputs().lifted && !was_lifted {
            messages.event(format!("t = {time:.6} s: the block lifted off"));
        }
        self.calculate_outputs();
        Ok(())
    }

    const MODEL_EXCHANGE: bool = true;

    /// The block's position and velocity; nominals as the Platform's legs (um creep, mm/s).
    const CONTINUOUS_STATES: &'static [ContinuousState] = &[
        ContinuousState { state: "y", derivative: "der_y", nominal: 1e-4 },
        ContinuousState { state: "v", derivative: "der_v", nominal: 1e-3 },
    ];

    /// Stick-slip and lift-off (`OneDof::event_indicators`).
    const EVENT_INDICATORS: &'static [&'static str] = &["friction_indicator", "contact_indicator"];

    fn start_model_exchange(&mut self) {
        self.model_exchange = true;
        let forces = self.forces();
        if let Some(block) = self.block.as_mut() {
            block.update_modes(&forces);
        }
    }

    fn set_continuous_states(&mut self, x: &[f64]) {
        if let Some(block) = self.block.as_mut() {
            block.set_continuous_states(x);
        }
    }

    /// The contact's mode re-decided (`OneDof::update_modes`); a block that sticks has its
    /// residual velocity set to 0, a jump of the continuous states. Each change is logged.
    fn update_discrete_states(&mut self, time: f64, messages: &mut Messages) -> Result<EventUpdate, String> {
        let forces = self.forces();
        let block = self.block.as_mut().ok_or("the block was not initialized")?;
        let before = block.mode();
        let change = block.update_modes(&forces);
        if change.modes_changed {
            messages.event(format!("t = {time:.9} s: the block {before:?} -> {:?}", block.mode()));
        }
        Ok(EventUpdate { values_of_continuous_states_changed: change.state_changed, ..EventUpdate::default() })
    }
}

//! The TrajectoryGenerator FMU: the LSPB time law ("second order blended polynomials") of section VI.

use fmi_export::{fmu_variables, DefaultExperiment, EventUpdate, FmuModel, InstanceContext, Messages, ModelInfo};
use microrobot_models::trajectory::{Trajectory, TrajectoryParams};
use serde::{Deserialize, Serialize};

/// The description and documentation, in `doc/TrajectoryGenerator.html`.
const DOC: crate::Doc = crate::Doc::new(include_str!("../doc/TrajectoryGenerator.html"));

fmu_variables! {
    /// The TrajectoryGenerator's variables: the single place they are declared.
    pub struct TrajectoryVariables {
        #[parameters] p: TrajectoryParams;
        output x_des: f64 = 0.0, "m" in "um", "Desired position along body x", depends();
        output v_des: f64 = 0.0, "m/s" in "mm/s", "Desired velocity", depends();
        output a_des: f64 = 0.0, "m/s2" in "mm/s2", "Desired acceleration", depends();
        output theta_des: f64 = 0.0, "rad" in "urad", "Desired angle", depends();
        output blend_time: f64 = 0.0, "s", "Blend time t_b = (q_0 - q_f + v_c t_f)/v_c", depends();
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct TrajectoryFmu {
    pub vars: TrajectoryVariables,
    pub trajectory: Trajectory,
    pub time: f64,
}

impl FmuModel for TrajectoryFmu {
    fn info() -> ModelInfo {
        DOC.info("TrajectoryGenerator", DefaultExperiment { start_time: 0.0, stop_time: 1.0, step_size: 1e-3 })
    }

    fn new(_context: &InstanceContext) -> Self {
        let trajectory = Trajectory::new(TrajectoryParams::default()).expect("default parameters are valid");
        Self { vars: TrajectoryVariables::default(), trajectory, time: 0.0 }
    }

    fmi_export::vars_in_field!(vars: TrajectoryVariables);

    fn initialize(&mut self, start_time: f64, _messages: &mut Messages) -> Result<(), String> {
        self.trajectory = Trajectory::new(self.vars.p.clone())?;
        self.time = start_time;
        Ok(())
    }

    fn calculate_outputs(&mut self) {
        let out = self.trajectory.output(self.time);
        self.vars.x_des = out.x_des;
        self.vars.v_des = out.v_des;
        self.vars.a_des = out.a_des;
        self.vars.theta_des = out.theta_des;
        self.vars.blend_time = self.trajectory.blend_time();
    }

    fn do_step(&mut self, time: f64, h: f64, _messages: &mut Messages) -> Result<(), String> {
        self.time = time + h;
        self.calculate_outputs();
        Ok(())
    }

    const MAX_OUTPUT_DERIVATIVE_ORDER: u32 = 2;

    /// x_des and v_des from the LSPB's own segments (right derivatives at a segment boundary, as
    /// the outputs are right-continuous): x' = v_des, x'' = a_des, v' = a_des, v'' = 0;
    /// theta_des is constant. a_des jumps at t_b, t_f - t_b and t_f, so it gives none.
    fn output_derivative(&self, vr: u32, order: u32) -> Option<f64> {
        let out = self.trajectory.output(self.time);
        match (vr, order) {
            (TrajectoryVariables::x_des, 1) => Some(out.v_des),
            (TrajectoryVariables::x_des, 2) | (TrajectoryVariables::v_des, 1) => Some(out.a_des),
            (TrajectoryVariables::v_des, 2) | (TrajectoryVariables::theta_des, _) => Some(0.0),
            _ => None,
        }
    }

    /// No continuous states: the LSPB is a function of time, and a_des jumps at the segment
    /// boundaries, which are time events.
    const MODEL_EXCHANGE: bool = true;

    fn set_time(&mut self, time: f64) {
        self.time = time;
    }

    fn update_discrete_states(&mut self, time: f64, _messages: &mut Messages) -> Result<EventUpdate, String> {
        Ok(EventUpdate { next_event_time: self.trajectory.next_boundary(time), ..EventUpdate::default() })
    }
}

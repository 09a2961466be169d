//! The TrajectoryGenerator FMU: the LSPB time law ("second order blended polynomials") of section VI.

use crate::trajectory::{Trajectory, TrajectoryParams};
use fmi_export::{fmu_variables, DefaultExperiment, FmuModel, InstanceContext, Messages, ModelInfo};
use serde::{Deserialize, Serialize};

fn defaults() -> TrajectoryParams {
    TrajectoryParams::default()
}

fmu_variables! {
    /// The TrajectoryGenerator's variables: the single place they are declared.
    pub struct TrajectoryVariables {
        parameter q_0: f64 = defaults().q_0, "m", "Start position q_0 along body x";
        parameter q_f: f64 = defaults().q_f, "m", "Final position q_f along body x";
        parameter t_f: f64 = defaults().t_f, "s", "Duration t_f of the move";
        parameter v_c: f64 = defaults().v_c, "m/s", "Cruise velocity v_c; feasible for |q_f - q_0|/t_f < |v_c| <= 2 |q_f - q_0|/t_f";
        parameter theta_target: f64 = defaults().theta_des, "rad", "Angle the robot is regulated to";
        output x_des: f64 = 0.0, "m", "Desired position along body x", depends();
        output v_des: f64 = 0.0, "m/s", "Desired velocity", depends();
        output a_des: f64 = 0.0, "m/s2", "Desired acceleration", depends();
        output theta_des: f64 = 0.0, "rad", "Desired angle", depends();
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
    type Vars = TrajectoryVariables;

    fn info() -> ModelInfo {
        ModelInfo {
            model_identifier: "TrajectoryGenerator",
            description: "LSPB trajectory (linear segment with parabolic blends) for the body-fixed x, and the desired angle",
            default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 1.0, step_size: 1e-3 },
            documentation_html: DOC,
        }
    }

    fn new(_context: &InstanceContext) -> Self {
        let trajectory = Trajectory::new(defaults()).expect("default parameters are valid");
        Self { vars: TrajectoryVariables::default(), trajectory, time: 0.0 }
    }

    fn vars(&self) -> &TrajectoryVariables {
        &self.vars
    }

    fn vars_mut(&mut self) -> &mut TrajectoryVariables {
        &mut self.vars
    }

    fn initialize(&mut self, start_time: f64, _messages: &mut Messages) -> Result<(), String> {
        let v = &self.vars;
        let params = TrajectoryParams { q_0: v.q_0, q_f: v.q_f, t_f: v.t_f, v_c: v.v_c, theta_des: v.theta_target };
        self.trajectory = Trajectory::new(params)?;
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
}

const DOC: &str = r#"
<h2>Equations</h2>
<p>Section VI: "second order blended polynomials", i.e. a linear segment with parabolic blends (LSPB), from q_0 at t = 0 to q_f at t_f
with cruise velocity v_c. Blend time t_b = (q_0 - q_f + v_c t_f)/v_c, acceleration a = v_c/t_b:</p>
<pre>x(t) = q_0 + a t^2/2                      0 &lt;= t &lt; t_b
x(t) = (q_f + q_0 - v_c t_f)/2 + v_c t     t_b &lt;= t &lt; t_f - t_b
x(t) = q_f - a (t_f - t)^2/2              t_f - t_b &lt;= t &lt;= t_f</pre>
<p>Before 0 the output holds q_0, after t_f it holds q_f with zero velocity.</p>
<p>fmi2GetRealOutputDerivatives (maxOutputDerivativeOrder = 2) gives, at the current communication point, dx_des/dt = v_des,
d2x_des/dt2 = dv_des/dt = a_des, d2v_des/dt2 = 0 and 0 for theta_des, from the segment that starts there (right derivatives at
t_b, t_f - t_b and t_f). a_des jumps at those instants and blend_time is a parameter's function: the call refuses them.</p>
<h2>Assumptions beyond the paper</h2>
<ul>
<li>The printed cruise velocity "1.510^-2 m/s" cannot be right (15 mm/s would need a blend longer than t_f/2); the default is 1.5e-4 m/s,
which gives t_b = 0.233 s for 100 um in 0.9 s (NOTES.md section 4).</li>
<li>A v_c outside (|q_f - q_0|/t_f, 2 |q_f - q_0|/t_f] is refused at fmi2ExitInitializationMode with the feasible range in the message.</li>
<li>The direction is sign(q_f - q_0); the sign of v_c is ignored.</li>
</ul>
"#;

//! The OneDof FMU: the paper's 1-dof example (Figs. 1-2), a block on a line driven by one
//! VibrationMotor FMU.

use crate::motor::MotorForces;
use crate::one_dof::{OneDof, OneDofParams};
use fmi_export::{fmu_variables, DefaultExperiment, FmuModel, InstanceContext, Messages, ModelInfo};
use serde::{Deserialize, Serialize};

fn defaults() -> OneDofParams {
    OneDofParams::default()
}

fmu_variables! {
    /// The OneDof block's variables: the single place they are declared.
    pub struct OneDofVariables {
        parameter M: f64 = defaults().mass, "kg", "Block mass M without the eccentric";
        parameter m: f64 = defaults().eccentric_mass, "kg", "Eccentric mass m (moves with the block)";
        parameter mu_s: f64 = defaults().mu_s, "1", "Static friction coefficient";
        parameter mu_k: f64 = defaults().mu_k, "1", "Kinetic friction coefficient";
        parameter v_stribeck: f64 = defaults().stribeck_velocity, "m/s", "Stribeck velocity v_s; 0 = off";
        parameter y_start: f64 = defaults().y0, "m", "Initial position";
        parameter solver_step: f64 = defaults().solver_step, "s", "Longest internal step inside each doStep";
        parameter g: f64 = defaults().gravity, "m/s2", "Acceleration of gravity g";
        input f_x: f64 = 0.0, "N", "Motor force along the line (the VibrationMotor's f_x, eq 1-2)";
        input f_z: f64 = -defaults().eccentric_mass * defaults().gravity, "N", "Motor vertical force (the VibrationMotor's f_z, eq 1-2)";
        output y: f64 = 0.0, "m", "Block position along the line", depends();
        output v: f64 = 0.0, "m/s", "Block velocity", depends();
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
    type Vars = OneDofVariables;

    fn info() -> ModelInfo {
        ModelInfo {
            model_identifier: "OneDof",
            description: "The paper's 1-dof example (Figs. 1-2): a block with one rotating eccentric, Coulomb stick-slip friction",
            default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 0.1, step_size: 1e-5 },
            documentation_html: DOC,
        }
    }

    fn new(_context: &InstanceContext) -> Self {
        Self { vars: OneDofVariables::default(), block: None }
    }

    fn vars(&self) -> &OneDofVariables {
        &self.vars
    }

    fn vars_mut(&mut self) -> &mut OneDofVariables {
        &mut self.vars
    }

    fn initialize(&mut self, _start_time: f64, _messages: &mut Messages) -> Result<(), String> {
        let v = &self.vars;
        let params = OneDofParams {
            mass: v.M,
            eccentric_mass: v.m,
            mu_s: v.mu_s,
            mu_k: v.mu_k,
            stribeck_velocity: v.v_stribeck,
            y0: v.y_start,
            solver_step: v.solver_step,
            gravity: v.g,
        };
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
        super::check_substeps(h, self.vars.solver_step)?;
        self.block.as_ref().map_or(Ok(()), |b| super::check_substeps(h, b.solver_step()))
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

const DOC: &str = r#"
<h2>Equations</h2>
<p>Section II, Figs. 1-2: a block of mass M on a line carries a motor turning an eccentric m at radius r. Eq (1) gives the eccentric's force;
the block takes it through the VibrationMotor FMU's f_x (along the line) and f_z:</p>
<pre>(M + m) y'' = f_x + F,    N = M g - f_z = (M + m) g + m r omega^2 cos(theta)                      (1)</pre>
<p>with Coulomb friction F, |F| &lt;= mu_s N while stuck, F = -mu_k N sign(y') while sliding (exact stick-slip).</p>
<h2>Assumptions beyond the paper</h2>
<ul>
<li>The paper gives no numbers for this example: M = 0.06 kg (half the robot, one motor), so the block slips above about 770 rad/s and lifts
off above about 1260 rad/s.</li>
<li>Motor D's mount angle phi = +90 deg gives f_x = -m r omega^2 sin(theta), the paper's eq (1) with the opposite sign: with positive spin the
block moves in -y. The net displacement per revolution reverses with the spin, as Fig. 2 shows.</li>
<li>A normal force that would be negative means the block lifted: N = 0, no friction, logged under logEvents.</li>
</ul>
"#;

//! The SpeedController FMU: eq (10) as corrected in NOTES.md section 4, one instance per motor.

use crate::speed_controller::{SpeedController, SpeedControllerInputs, SpeedControllerParams};
use fmi_export::{fmu_variables, DefaultExperiment, FmuModel, InstanceContext, Messages, ModelInfo};
use serde::{Deserialize, Serialize};

fn defaults() -> SpeedControllerParams {
    SpeedControllerParams::default()
}

fmu_variables! {
    /// The SpeedController's variables: the single place they are declared.
    pub struct SpeedControllerVariables {
        parameter K_P: f64 = defaults().k_p, "V.s/rad", "Proportional gain K_P of u (eq 10)";
        parameter K_I: f64 = defaults().k_i, "V/rad", "Integral gain K_I of u (eq 10)";
        parameter d: f64 = defaults().disturbance, "V", "Disturbance d: a systematic error of the inverse dynamics (eq 10)";
        parameter V_max: f64 = defaults().v_max, "V", "Supply limit: |V_s| <= V_max, with anti-windup (conditional integration)";
        parameter k_T: f64 = defaults().torque_constant, "N.m/A", "Controller's model of the torque constant k_T (eq 10)";
        parameter R: f64 = defaults().resistance, "Ohm", "Controller's model of the resistance R (eq 10)";
        parameter b: f64 = defaults().viscous_friction, "N.m.s/rad", "Controller's model of the viscous friction b (eq 10)";
        parameter c: f64 = defaults().coulomb_friction, "N.m", "Controller's model of the Coulomb friction c (eq 10)";
        parameter m: f64 = defaults().eccentric_mass, "kg", "Controller's model of the eccentric mass m (eq 10)";
        parameter r: f64 = defaults().eccentricity, "m", "Controller's model of the eccentricity r (eq 10)";
        parameter g: f64 = defaults().gravity, "m/s2", "Acceleration of gravity g";
        parameter integral_start: f64 = 0.0, "rad", "Initial value of the integral of (omega_ref - omega)";
        input omega_ref: f64 = 0.0, "rad/s", "Speed reference omega_ref";
        input omega: f64 = 0.0, "rad/s", "Measured motor speed omega";
        input theta: f64 = 0.0, "rad", "Measured eccentric angle theta (for the gravity term of eq 10)";
        output V_s: f64 = 0.0, "V", "Motor voltage V_s after saturation (eq 10)", depends(omega_ref, omega, theta);
        output V_unsaturated: f64 = 0.0, "V", "Voltage eq (10) asks for before saturation", depends(omega_ref, omega, theta);
        output saturated: bool = false, "", "True while |V_s| is held at V_max", depends(omega_ref, omega, theta);
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct SpeedControllerFmu {
    pub vars: SpeedControllerVariables,
    pub controller: SpeedController,
}

impl SpeedControllerFmu {
    fn params(&self) -> SpeedControllerParams {
        let v = &self.vars;
        SpeedControllerParams {
            k_p: v.K_P,
            k_i: v.K_I,
            disturbance: v.d,
            v_max: v.V_max,
            torque_constant: v.k_T,
            resistance: v.R,
            viscous_friction: v.b,
            coulomb_friction: v.c,
            eccentric_mass: v.m,
            eccentricity: v.r,
            gravity: v.g,
        }
    }

    fn inputs(&self) -> SpeedControllerInputs {
        SpeedControllerInputs { omega_ref: self.vars.omega_ref, omega: self.vars.omega, theta: self.vars.theta }
    }
}

impl FmuModel for SpeedControllerFmu {
    type Vars = SpeedControllerVariables;

    fn info() -> ModelInfo {
        ModelInfo {
            model_identifier: "SpeedController",
            description: "Motor speed controller: inverse dynamics plus PI, eq (10) as corrected in NOTES.md, with saturation and anti-windup",
            default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 0.1, step_size: 1e-5 },
            documentation_html: DOC,
        }
    }

    fn new(_context: &InstanceContext) -> Self {
        let controller = SpeedController::new(defaults()).expect("default parameters are valid");
        Self { vars: SpeedControllerVariables::default(), controller }
    }

    fn vars(&self) -> &SpeedControllerVariables {
        &self.vars
    }

    fn vars_mut(&mut self) -> &mut SpeedControllerVariables {
        &mut self.vars
    }

    fn initialize(&mut self, _start_time: f64, _messages: &mut Messages) -> Result<(), String> {
        if !self.vars.integral_start.is_finite() {
            return Err(format!("parameter integral_start = {} is not a finite number", self.vars.integral_start));
        }
        self.controller = SpeedController::new(self.params())?;
        self.controller.state.integral = self.vars.integral_start;
        Ok(())
    }

    fn calculate_outputs(&mut self) {
        let out = self.controller.output(&self.inputs());
        self.vars.V_s = out.voltage;
        self.vars.V_unsaturated = out.voltage_unsaturated;
        self.vars.saturated = out.saturated;
    }

    fn do_step(&mut self, _time: f64, h: f64, _messages: &mut Messages) -> Result<(), String> {
        let inputs = self.inputs();
        self.controller.advance(&inputs, h);
        self.calculate_outputs();
        Ok(())
    }
}

const DOC: &str = r#"
<h2>Equations</h2>
<p>Eq (10) as NOTES.md section 4 reads it (the paper prints sin(omega t) for sin(theta), drops sign(omega) and flips the error sign):</p>
<pre>V_s = [(k_T^2 + R b) omega + R m g r sin(theta) + c R sign(omega)] / k_T + d + u
u   = K_P (omega_ref - omega) + K_I * integral(omega_ref - omega) dt                         (10)</pre>
<p>The inverse dynamics cancel eq (6), so the loop is J omega' = (k_T/R)(d + u). |V_s| is limited to V_max.</p>
<h2>Assumptions beyond the paper</h2>
<ul>
<li>Anti-windup by conditional integration: the integral is frozen while the unsaturated voltage exceeds V_max and the error would push it further.</li>
<li>sign(0) = 0: a rotor at rest gets no Coulomb compensation; the PI term breaks it away.</li>
<li>The controller's motor parameters are its own, so model mismatch can be studied; defaults equal the VibrationMotor's (NOTES.md section 1).</li>
<li>Inputs are sampled at communication points and held (zero-order hold); V_s depends directly on omega_ref, omega and theta.</li>
<li>Default gains K_P = 0.0072 V s/rad, K_I = 0.72 V/rad (NOTES.md): a 1200 to 1000 rad/s step settles into +-2 % of the final value in 15 ms
(27 ms into +-2 % of the step size).</li>
</ul>
"#;

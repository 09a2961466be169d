//! The VibrationMotor FMU: one motor with its eccentric (eq 6), applying eq (2)'s force and
//! moment to the platform. The mount angle phi makes the same FMU serve motor D and motor E.

use crate::motor::{Motor, MotorParams, MotorState};
use fmi_export::{fmu_variables, DefaultExperiment, FmuModel, InstanceContext, Messages, ModelInfo};
use serde::{Deserialize, Serialize};

fn defaults() -> MotorParams {
    MotorParams::default()
}

fmu_variables! {
    /// The VibrationMotor's variables: the single place they are declared.
    pub struct MotorVariables {
        parameter k_T: f64 = defaults().torque_constant, "N.m/A", "Torque constant k_T (eq 6)";
        parameter R: f64 = defaults().resistance, "Ohm", "Armature resistance R (eq 6)";
        parameter J: f64 = defaults().inertia, "kg.m2", "Inertia J of rotor plus eccentric (eq 6)";
        parameter c: f64 = defaults().coulomb_friction, "N.m", "Coulomb friction torque c (eq 6)";
        parameter b: f64 = defaults().viscous_friction, "N.m.s/rad", "Viscous friction b (eq 6)";
        parameter m: f64 = defaults().eccentric_mass, "kg", "Eccentric point mass m (eqs 2, 6)";
        parameter r: f64 = defaults().eccentricity, "m", "Eccentricity r of the mass (eqs 2, 6)";
        parameter phi: f64 = defaults().mount_angle, "rad", "Angle phi of the motor's position vector in eq (2): +pi/2 for motor D, -pi/2 for motor E";
        parameter g: f64 = crate::GRAVITY, "m/s2", "Acceleration of gravity g";
        parameter theta_start: f64 = 0.0, "rad", "Initial eccentric angle from the downward vertical";
        parameter omega_start: f64 = 0.0, "rad/s", "Initial rotor speed";
        parameter solver_step: f64 = defaults().solver_step, "s", "Longest internal RK4 step inside each doStep";
        input V_s: f64 = 0.0, "V", "Supply voltage V_s (eq 6)";
        output theta: f64 = 0.0, "rad", "Eccentric angle theta from the downward vertical", depends();
        output omega: f64 = 0.0, "rad/s", "Rotor speed omega = dtheta/dt", depends();
        output f_x: f64 = 0.0, "N", "Force on the platform along body x, eq (2) f_x = -m r omega^2 sin(phi) sin(theta)", depends();
        output f_z: f64 = 0.0, "N", "Force on the platform along body z, eq (2) f_z = -m g - m r omega^2 cos(theta)", depends();
        output n_y: f64 = 0.0, "N.m", "Moment on the platform about body y, eq (2) n_y = -m g r sin(phi) sin(theta)", depends();
        output current: f64 = 0.0, "A", "Armature current (V_s - k_T omega)/R", depends(V_s);
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct VibrationMotorFmu {
    pub vars: MotorVariables,
    pub motor: Motor,
}

impl VibrationMotorFmu {
    fn params(&self) -> MotorParams {
        let v = &self.vars;
        MotorParams {
            torque_constant: v.k_T,
            resistance: v.R,
            inertia: v.J,
            coulomb_friction: v.c,
            viscous_friction: v.b,
            eccentric_mass: v.m,
            eccentricity: v.r,
            mount_angle: v.phi,
            gravity: v.g,
            solver_step: v.solver_step,
        }
    }
}

impl FmuModel for VibrationMotorFmu {
    type Vars = MotorVariables;

    fn info() -> ModelInfo {
        ModelInfo {
            model_identifier: "VibrationMotor",
            description: "DC vibration micro-motor with an eccentric mass (eq 6), applying the force and moment of eq (2) to the platform",
            default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 0.2, step_size: 1e-5 },
            documentation_html: DOC,
        }
    }

    fn new(_context: &InstanceContext) -> Self {
        let vars = MotorVariables::default();
        let motor = Motor::new(MotorParams::default(), MotorState::default());
        Self { vars, motor }
    }

    fn vars(&self) -> &MotorVariables {
        &self.vars
    }

    fn vars_mut(&mut self) -> &mut MotorVariables {
        &mut self.vars
    }

    fn initialize(&mut self, _start_time: f64, _messages: &mut Messages) -> Result<(), String> {
        let params = self.params();
        params.validate()?;
        for (name, value) in [("theta_start", self.vars.theta_start), ("omega_start", self.vars.omega_start)] {
            if !value.is_finite() {
                return Err(format!("parameter {name} = {value} is not a finite number"));
            }
        }
        self.motor = Motor::new(params, MotorState { theta: self.vars.theta_start, omega: self.vars.omega_start });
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
    }

    fn check_step(&self, h: f64) -> Result<(), String> {
        // The motor's own copy too: a state from fmi2DeSerializeFMUstate may set it apart.
        super::check_substeps(h, self.vars.solver_step)?;
        super::check_substeps(h, self.motor.params.solver_step)
    }

    fn do_step(&mut self, _time: f64, h: f64, _messages: &mut Messages) -> Result<(), String> {
        self.motor.advance(self.vars.V_s, h);
        self.calculate_outputs();
        Ok(())
    }
}

const DOC: &str = r#"
<h2>Equations</h2>
<p>Eq (6), the DC motor with its imbalance load, integrated with RK4 in sub-steps of at most
<code>solver_step</code> inside each communication step, the input held constant:</p>
<pre>J theta'' = -(k_T^2/R) theta' - m g r sin(theta) - c sign(theta') - b theta' + (k_T/R) V_s      (6)</pre>
<p>Eq (2), the force and moment the rotating eccentric applies to the platform, in the body frame:</p>
<pre>f_x = -m r omega^2 sin(phi) sin(theta)
f_z = -m g - m r omega^2 cos(theta)
n_y = -m g r sin(phi) sin(theta)                                                               (2)</pre>
<h2>Assumptions beyond the paper</h2>
<ul>
<li>Motor data (k_T, R, J, c, b) are not in the paper; the defaults are those of NOTES.md section 1:
no-load speed at 1.2 V is (k_T V/R - c)/(k_T^2/R + b) = 1265 rad/s, time constant J/(k_T^2/R + b) = 21.7 ms.</li>
<li>Stick-slip of the rotor: at omega = 0 the rotor stays exactly still while |k_T V/R - m g r sin(theta)| &lt;= c;
a speed reversal inside a sub-step stops it (omega = 0) instead of letting sign() chatter.</li>
<li>The reaction of the point mass also has a tangential part m r theta''; like the paper, eq (2) leaves it out.</li>
<li>Sign convention: eq (2) exactly as printed, theta from the downward vertical; motor D at phi = +90 deg, motor E at phi = -90 deg.</li>
</ul>
"#;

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
        fmu.vars.J = 0.0;
        let err = fmu.initialize(0.0, &mut Messages::default()).unwrap_err();
        assert!(err.contains("J"), "{err}");
        fmu.vars.J = 1e-9;
        fmu.vars.theta_start = f64::NAN;
        assert!(fmu.initialize(0.0, &mut Messages::default()).unwrap_err().contains("theta_start"));
    }
}

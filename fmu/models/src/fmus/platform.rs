//! The Platform FMU: the planar robot on three legs, eqs (3)-(5) as NOTES.md section 3 reads
//! them, driven by the force outputs of the two VibrationMotor FMUs.

use crate::motor::MotorForces;
use crate::platform::{ActuatorLoads, Platform, PlatformParams};
use fmi_export::{fmu_variables, DefaultExperiment, FmuModel, InstanceContext, Messages, ModelInfo};
use serde::{Deserialize, Serialize};

fn defaults() -> PlatformParams {
    PlatformParams::default()
}

fmu_variables! {
    /// The Platform's variables: the single place they are declared.
    pub struct PlatformVariables {
        parameter M: f64 = defaults().mass, "kg", "Platform mass M without the two eccentric masses";
        parameter c_x: f64 = defaults().cm_x, "m", "CM x coordinate c_x in the body frame (eq 4)";
        parameter c_y: f64 = defaults().cm_y, "m", "CM y coordinate c_y in the body frame (eq 4)";
        parameter l: f64 = defaults().side, "m", "Side l of the equilateral support triangle (eq 4)";
        parameter d: f64 = defaults().motor_offset, "m", "Distance d of each motor axis from the body origin along body y (eq 4)";
        parameter h_o: f64 = defaults().axis_height, "m", "Height h_o of the motor axes above the contact plane";
        parameter mu_s: f64 = defaults().mu_s, "1", "Static friction coefficient at the legs";
        parameter mu_k: f64 = defaults().mu_k, "1", "Kinetic friction coefficient at the legs";
        parameter v_stribeck: f64 = defaults().stribeck_velocity, "m/s", "Stribeck velocity v_s; 0 = off, else mu(v) = mu_k + (mu_s - mu_k) exp(-(|v|/v_s)^2)";
        parameter k: f64 = defaults().stiffness, "N/m", "Stiffness k of each of the three springs of the lumped base (eq 5)";
        parameter zeta: f64 = defaults().damping_ratio, "1", "Damping ratio of the dashpot in parallel with each spring";
        parameter m_d: f64 = defaults().eccentric_mass_d, "kg", "Eccentric mass m_d of motor D (eq 4)";
        parameter m_e: f64 = defaults().eccentric_mass_e, "kg", "Eccentric mass m_e of motor E (eq 4)";
        parameter x_start: f64 = defaults().x0, "m", "Initial x of the body origin, inertial frame";
        parameter y_start: f64 = defaults().y0, "m", "Initial y of the body origin, inertial frame";
        parameter theta_start: f64 = defaults().theta0, "rad", "Initial rotation about z";
        parameter solver_step: f64 = defaults().solver_step, "s", "Longest internal step inside each doStep";
        parameter g: f64 = defaults().gravity, "m/s2", "Acceleration of gravity g";
        input f_x_d: f64 = 0.0, "N", "Force of motor D along body x (eq 2)";
        input f_z_d: f64 = -defaults().eccentric_mass_d * defaults().gravity, "N", "Force of motor D along body z (eq 2)";
        input n_y_d: f64 = 0.0, "N.m", "Moment of motor D about body y (eq 2)";
        input f_x_e: f64 = 0.0, "N", "Force of motor E along body x (eq 2)";
        input f_z_e: f64 = -defaults().eccentric_mass_e * defaults().gravity, "N", "Force of motor E along body z (eq 2)";
        input n_y_e: f64 = 0.0, "N.m", "Moment of motor E about body y (eq 2)";
        output x: f64 = 0.0, "m", "x of the body origin (mean of the three legs), inertial frame", depends();
        output y: f64 = 0.0, "m", "y of the body origin (mean of the three legs), inertial frame", depends();
        output theta: f64 = 0.0, "rad", "Rotation about z: best-fit rotation of the leg triangle", depends();
        output v_x: f64 = 0.0, "m/s", "Velocity of the body origin along inertial x", depends();
        output v_y: f64 = 0.0, "m/s", "Velocity of the body origin along inertial y", depends();
        output omega_z: f64 = 0.0, "rad/s", "Rotation rate about z", depends();
        output N_1: f64 = 0.0, "N", "Normal force at leg 1 (-H/3, -l/2)", depends();
        output N_2: f64 = 0.0, "N", "Normal force at leg 2 (2H/3, 0)", depends();
        output N_3: f64 = 0.0, "N", "Normal force at leg 3 (-H/3, +l/2)", depends();
        output F_1x: f64 = 0.0, "N", "Friction force at leg 1, inertial x", depends();
        output F_1y: f64 = 0.0, "N", "Friction force at leg 1, inertial y", depends();
        output F_2x: f64 = 0.0, "N", "Friction force at leg 2, inertial x", depends();
        output F_2y: f64 = 0.0, "N", "Friction force at leg 2, inertial y", depends();
        output F_3x: f64 = 0.0, "N", "Friction force at leg 3, inertial x", depends();
        output F_3y: f64 = 0.0, "N", "Friction force at leg 3, inertial y", depends();
        output stuck_1: bool = true, "", "Leg 1 is held by static friction", depends();
        output stuck_2: bool = true, "", "Leg 2 is held by static friction", depends();
        output stuck_3: bool = true, "", "Leg 3 is held by static friction", depends();
        output lifted_1: bool = false, "", "Leg 1 would need a negative normal force: it has lifted off", depends();
        output lifted_2: bool = false, "", "Leg 2 would need a negative normal force: it has lifted off", depends();
        output lifted_3: bool = false, "", "Leg 3 would need a negative normal force: it has lifted off", depends();
        output hopping: bool = false, "", "At least one leg lifted off during the last step", depends();
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PlatformFmu {
    pub vars: PlatformVariables,
    pub platform: Option<Platform>,
    /// Whether this run already warned about hopping (warned once, then logged as events).
    pub warned_hopping: bool,
    pub hopping: bool,
}

impl PlatformFmu {
    fn params(&self) -> PlatformParams {
        let v = &self.vars;
        PlatformParams {
            mass: v.M,
            cm_x: v.c_x,
            cm_y: v.c_y,
            side: v.l,
            motor_offset: v.d,
            axis_height: v.h_o,
            mu_s: v.mu_s,
            mu_k: v.mu_k,
            stribeck_velocity: v.v_stribeck,
            stiffness: v.k,
            damping_ratio: v.zeta,
            eccentric_mass_d: v.m_d,
            eccentric_mass_e: v.m_e,
            x0: v.x_start,
            y0: v.y_start,
            theta0: v.theta_start,
            solver_step: v.solver_step,
            gravity: v.g,
        }
    }

    fn loads(&self) -> ActuatorLoads {
        let v = &self.vars;
        ActuatorLoads {
            d: MotorForces { f_x: v.f_x_d, f_z: v.f_z_d, n_y: v.n_y_d },
            e: MotorForces { f_x: v.f_x_e, f_z: v.f_z_e, n_y: v.n_y_e },
        }
    }
}

impl FmuModel for PlatformFmu {
    type Vars = PlatformVariables;

    fn info() -> ModelInfo {
        ModelInfo {
            model_identifier: "Platform",
            description: "Planar micro-robot platform on three legs: quasi-static normal forces, lumped deformable base (eqs 4-5), exact Coulomb stick-slip",
            default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 0.5, step_size: 1e-5 },
            documentation_html: DOC,
        }
    }

    fn new(_context: &InstanceContext) -> Self {
        Self { vars: PlatformVariables::default(), platform: None, warned_hopping: false, hopping: false }
    }

    fn vars(&self) -> &PlatformVariables {
        &self.vars
    }

    fn vars_mut(&mut self) -> &mut PlatformVariables {
        &mut self.vars
    }

    fn initialize(&mut self, _start_time: f64, _messages: &mut Messages) -> Result<(), String> {
        self.platform = Some(Platform::new(self.params())?);
        self.warned_hopping = false;
        self.hopping = false;
        Ok(())
    }

    fn calculate_outputs(&mut self) {
        let Some(platform) = &self.platform else { return };
        let o = platform.outputs();
        let v = &mut self.vars;
        (v.x, v.y, v.theta, v.v_x, v.v_y, v.omega_z) = (o.x, o.y, o.theta, o.vx, o.vy, o.omega_z);
        [v.N_1, v.N_2, v.N_3] = o.normal;
        [[v.F_1x, v.F_1y], [v.F_2x, v.F_2y], [v.F_3x, v.F_3y]] = o.friction;
        [v.stuck_1, v.stuck_2, v.stuck_3] = o.stuck;
        [v.lifted_1, v.lifted_2, v.lifted_3] = o.lifted;
        v.hopping = self.hopping;
    }

    fn check_step(&self, h: f64) -> Result<(), String> {
        // The platform's own copy too: a state from fmi2DeSerializeFMUstate may set it apart.
        super::check_substeps(h, self.vars.solver_step)?;
        self.platform.as_ref().map_or(Ok(()), |p| super::check_substeps(h, p.solver_step()))
    }

    fn do_step(&mut self, time: f64, h: f64, messages: &mut Messages) -> Result<(), String> {
        let loads = self.loads();
        let platform = self.platform.as_mut().ok_or("the platform was not initialized")?;
        let report = platform.advance(&loads, h);
        self.hopping = report.lifted_any;
        if report.new_lift_off {
            let lifted = platform.outputs().lifted;
            let legs: Vec<String> = (1..=3).filter(|i| lifted[i - 1]).map(|i| i.to_string()).collect();
            let text = format!("t = {time:.6} s: leg(s) {} lifted off (the robot hops); no friction there", legs.join(", "));
            if !self.warned_hopping {
                self.warned_hopping = true;
                messages.warning(format!("{text}. Further lift-offs are logged under logEvents only."));
            } else {
                messages.event(text);
            }
        }
        self.calculate_outputs();
        Ok(())
    }
}

const DOC: &str = r#"
<h2>Equations</h2>
<p>Body frame B: origin at the centroid of the support triangle, z up; H = l sqrt(3)/2, legs 1 (-H/3, -l/2), 2 (2H/3, 0),
3 (-H/3, +l/2); motor D at (0, +d, h_o), E at (0, -d, h_o). Inputs are eq (2)'s forces and moments of the two motors.</p>
<ul>
<li>Normal forces N_1..N_3: quasi-static balance of vertical force, roll and pitch (the planar reduction of eqs 3a-3b), with gravity M g at the CM,
each motor's f_z at its axis point, the moments n_y and the pitch moment h_o f_x. A 3x3 linear system, factored once.</li>
<li>Eq (4): lumped masses M_i = N_i,static / g at the legs (they sum to M + m_d + m_e).</li>
<li>Eq (5): M x'' = A x + f_a + f_f for the six in-plane coordinates of the three masses, joined by three springs of stiffness k along the
triangle's sides, with a dashpot in parallel. The motors' f_x (rotated by theta into the inertial frame) are shared between the masses with
the barycentric weights of the motor points, which preserves the resultant and the z-moment.</li>
<li>Friction per mass: Coulomb, magnitude mu N_i(t), exact stick-slip: a stuck mass stays exactly still while the force needed to hold it is
within mu_s N_i; a sliding one feels mu_k N_i (or the Stribeck mu(v)) against its velocity; a velocity reversal inside a step sticks it.</li>
<li>Pose: x, y = mean of the three leg points; theta = best-fit (least-squares) rotation of the leg triangle.</li>
</ul>
<h2>Assumptions beyond the paper</h2>
<ul>
<li>Geometry and default parameters of NOTES.md: d = 0.01 m, k = 1e7 N/m, damping ratio 0.1 (dashpot c_ij = 2 zeta sqrt(k M_i M_j/(M_i+M_j))),
mu_s = mu_k = 0.4, M = 0.12 kg, l = 0.03 m, h_o = 4 mm, m_d = m_e = 0.21 g.</li>
<li>Eq (4)'s printed term -(m_d - m_e) d has the sign of motor D at -y; with NOTES.md's layout (D at +y) the quasi-static solve gives
+(m_d - m_e) d. The two agree for m_d = m_e (the default).</li>
<li>Springs: the small-strain force k/(2L^2)(|r|^2 - L^2) r along the current side, which is exactly unaffected by rigid rotation.</li>
<li>A leg whose N_i would be negative has lifted: N_i = 0 and no friction, reported by lifted_i and hopping, warned once under
logStatusWarning and then logged under logEvents. The model has no vertical (flight) dynamics.</li>
<li>The motors' loads are held constant over each communication step (zero-order hold); normal forces and the rotation of the loads into the
inertial frame are evaluated once per step. Integration: leapfrog (symplectic Euler) with sub-steps of at most solver_step, stick and
break-away instants resolved inside a sub-step, and the remaining sub-steps skipped while all legs stick (exact).</li>
<li>Sign convention: eq (2) as printed; the translation phase omega_e = -omega_d with omega_d &gt; 0 moves the robot in -x.</li>
</ul>
"#;

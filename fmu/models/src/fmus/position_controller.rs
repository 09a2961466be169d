//! The PositionController FMU: eq (11) as a P/PI law on the two speed references, plus the
//! feed-forward speed read from the plant's open-loop map in the FMU's `resources/` folder.

use crate::phase_control::{MotorAngles, PhaseLawParams};
use crate::position_controller::{FeedforwardTable, PositionController, PositionControllerInputs, PositionControllerParams};
use fmi_export::{fmu_variables, DefaultExperiment, FmuModel, InstanceContext, Messages, ModelInfo};
use serde::{Deserialize, Serialize};
use std::path::PathBuf;

fn defaults() -> PositionControllerParams {
    PositionControllerParams::default()
}

fmu_variables! {
    /// The PositionController's variables: the single place they are declared.
    pub struct PositionControllerVariables {
        parameter k_x: f64 = defaults().k_x, "rad/(s.m)", "Gain k_x of e_x on both speed magnitudes (eq 11)";
        parameter k_ix: f64 = defaults().k_ix, "rad/(s2.m)", "Integral gain on e_x (0 = the paper's P law)";
        parameter k_theta_d_pos: f64 = defaults().k_theta_d_pos, "rad/s", "Gain k_theta_d of e_theta on |omega_d| when e_theta >= 0 (eq 11), per rad";
        parameter k_theta_d_neg: f64 = defaults().k_theta_d_neg, "rad/s", "Gain k_theta_d of e_theta on |omega_d| when e_theta < 0 (eq 11), per rad";
        parameter k_theta_e_pos: f64 = defaults().k_theta_e_pos, "rad/s", "Gain k_theta_e of e_theta on |omega_e| when e_theta >= 0 (eq 11), per rad";
        parameter k_theta_e_neg: f64 = defaults().k_theta_e_neg, "rad/s", "Gain k_theta_e of e_theta on |omega_e| when e_theta < 0 (eq 11), per rad";
        parameter offset: f64 = defaults().offset, "rad/s", "Constant speed offset |omega_d| - |omega_e| that keeps the asynchronous (beat) regime";
        parameter omega_min: f64 = defaults().omega_min, "rad/s", "Lower limit of each speed magnitude";
        parameter omega_max: f64 = defaults().omega_max, "rad/s", "Upper limit of each speed magnitude";
        parameter spin_sign_d: f64 = defaults().spin_sign_d, "1", "Spin sign of motor D (+1 or -1)";
        parameter spin_sign_e: f64 = defaults().spin_sign_e, "1", "Spin sign of motor E (+1 or -1)";
        parameter law: i32 = defaults().law, "", "Position law: 0 = eq (11) (default), 1 = phase-locked law (beyond the paper; needs theta_d, theta_e)";
        parameter k_psi: f64 = defaults().phase.k_psi, "1/s", "Phase law: speed difference per rad of relative-phase error (beyond the paper)";
        parameter psi_0: f64 = defaults().phase.psi_0, "rad", "Phase law: nominal relative phase theta_d + theta_e (beyond the paper)";
        parameter k_theta_psi: f64 = defaults().phase.k_theta_psi, "1", "Phase law: phase offset per rad of e_theta (beyond the paper)";
        parameter k_itheta_psi: f64 = defaults().phase.k_itheta_psi, "1/s", "Phase law: phase offset per rad s of int(e_theta) (beyond the paper)";
        parameter psi_max: f64 = defaults().phase.psi_max, "rad", "Phase law: limit of the phase offset (beyond the paper)";
        parameter delta_max: f64 = defaults().phase.delta_max, "rad/s", "Phase law: limit of the speed difference (beyond the paper)";
        parameter phase_k_x: f64 = defaults().phase.k_x, "rad/(s.m)", "Phase law: gain of e_x on the common speed (beyond the paper)";
        parameter phase_k_ix: f64 = defaults().phase.k_ix, "rad/(s2.m)", "Phase law: integral gain on e_x (beyond the paper)";
        parameter omega_hold: f64 = defaults().phase.omega_hold, "rad/s", "Phase law: cap of the common speed until the phase has locked (beyond the paper)";
        parameter lock_tol: f64 = defaults().phase.lock_tol, "rad", "Phase law: phase error within which the phase counts as locked (beyond the paper)";
        parameter filter_tau: f64 = defaults().phase.filter_tau, "s", "Phase law: time constant of the low-pass on e_x and e_theta in its proportional terms, 0 = none (beyond the paper)";
        parameter psi_slope: f64 = defaults().phase.psi_slope, "s", "Phase law (rad per rad/s): psi_0 scheduled as psi_0 + psi_slope (w_c - omega_psi_0), within +-0.1 rad (beyond the paper)";
        parameter omega_psi_0: f64 = defaults().phase.omega_psi_0, "rad/s", "Phase law: speed at which the scheduled phase is psi_0 (beyond the paper)";
        parameter feedforward_table: String = "feedforward.csv", "", "Feed-forward map (CSV omega_rad_per_s,velocity_m_per_s): a file in the FMU's resources folder, or an absolute path";
        input x: f64 = 0.0, "m", "Platform x in the inertial frame";
        input y: f64 = 0.0, "m", "Platform y in the inertial frame";
        input theta: f64 = 0.0, "rad", "Platform angle theta";
        input x_des: f64 = 0.0, "m", "Desired position along body x";
        input v_des: f64 = 0.0, "m/s", "Desired velocity along body x (selects the feed-forward speed)";
        input theta_des: f64 = 0.0, "rad", "Desired angle";
        input theta_d: f64 = 0.0, "rad", "Angle of eccentric D (only the phase law uses it)";
        input theta_e: f64 = 0.0, "rad", "Angle of eccentric E (only the phase law uses it)";
        output omega_ref_d: f64 = 0.0, "rad/s", "Speed reference of motor D", depends(x, y, theta, x_des, v_des, theta_des, theta_d, theta_e);
        output omega_ref_e: f64 = 0.0, "rad/s", "Speed reference of motor E", depends(x, y, theta, x_des, v_des, theta_des, theta_d, theta_e);
        output e_x: f64 = 0.0, "m", "e_x = x_des - (x cos(theta) + y sin(theta)): error along the body x axis", depends(x, y, theta, x_des);
        output e_theta: f64 = 0.0, "rad", "e_theta = theta_des - theta", depends(theta, theta_des);
        output omega_ff: f64 = 0.0, "rad/s", "Feed-forward speed magnitude for v_des from the map", depends(v_des);
    }
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct PositionControllerFmu {
    pub vars: PositionControllerVariables,
    pub controller: Option<PositionController>,
    /// This instance's resources folder: not part of a (portable) FMU state.
    #[serde(skip)]
    pub resource_dir: Option<PathBuf>,
}

impl PositionControllerFmu {
    fn params(&self) -> PositionControllerParams {
        let v = &self.vars;
        PositionControllerParams {
            k_x: v.k_x,
            k_ix: v.k_ix,
            k_theta_d_pos: v.k_theta_d_pos,
            k_theta_d_neg: v.k_theta_d_neg,
            k_theta_e_pos: v.k_theta_e_pos,
            k_theta_e_neg: v.k_theta_e_neg,
            offset: v.offset,
            omega_min: v.omega_min,
            omega_max: v.omega_max,
            spin_sign_d: v.spin_sign_d,
            spin_sign_e: v.spin_sign_e,
            law: v.law,
            phase: PhaseLawParams {
                k_psi: v.k_psi,
                psi_0: v.psi_0,
                k_theta_psi: v.k_theta_psi,
                k_itheta_psi: v.k_itheta_psi,
                psi_max: v.psi_max,
                delta_max: v.delta_max,
                k_x: v.phase_k_x,
                k_ix: v.phase_k_ix,
                omega_hold: v.omega_hold,
                lock_tol: v.lock_tol,
                filter_tau: v.filter_tau,
                psi_slope: v.psi_slope,
                omega_psi_0: v.omega_psi_0,
            },
        }
    }

    fn inputs(&self) -> PositionControllerInputs {
        let v = &self.vars;
        PositionControllerInputs { x: v.x, y: v.y, theta: v.theta, x_des: v.x_des, v_des: v.v_des, theta_des: v.theta_des }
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
    type Vars = PositionControllerVariables;

    fn info() -> ModelInfo {
        ModelInfo {
            model_identifier: "PositionController",
            description: "Robot position controller: eq (11) as P/PI on the two motor speed references, with feed-forward from the open-loop map",
            default_experiment: DefaultExperiment { start_time: 0.0, stop_time: 1.0, step_size: 1e-5 },
            documentation_html: DOC,
        }
    }

    fn new(context: &InstanceContext) -> Self {
        Self { vars: PositionControllerVariables::default(), controller: None, resource_dir: context.resource_dir.clone() }
    }

    fn adopt_context(&mut self, context: &InstanceContext) {
        self.resource_dir = context.resource_dir.clone();
    }

    fn vars(&self) -> &PositionControllerVariables {
        &self.vars
    }

    fn vars_mut(&mut self) -> &mut PositionControllerVariables {
        &mut self.vars
    }

    fn initialize(&mut self, _start_time: f64, _messages: &mut Messages) -> Result<(), String> {
        let path = self.table_path()?;
        let table = FeedforwardTable::from_file(&path)?;
        self.controller = Some(PositionController::new(self.params(), table)?);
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
        let inputs = self.inputs();
        let angles = self.angles();
        let controller = self.controller.as_mut().ok_or("the controller was not initialized")?;
        controller.advance_with_angles(&inputs, &angles, h);
        self.calculate_outputs();
        Ok(())
    }
}

const DOC: &str = r#"
<h2>Equations</h2>
<p>Eq (11), in the paper's convention (omega_d &gt; 0, omega_e &lt; 0):</p>
<pre>d omega_d/dt =  k_x e_x - k_theta_d e_theta
d omega_e/dt = -k_x e_x - k_theta_e e_theta                                                   (11)</pre>
<p>Read literally eq (11) integrates; as NOTES.md section 4 suggests, this FMU applies it as a P (or PI) law on the speed
magnitudes, adds the feed-forward speed omega_ff(v_des) of the open-loop map, and keeps the beat regime with a constant offset:</p>
<pre>e_x     = x_des - (x cos(theta) + y sin(theta))
e_theta = theta_des - theta
|omega_d| = clamp(omega_ff + k_x e_x + k_ix int(e_x) + offset/2 - k_theta_d(sign e_theta) e_theta, omega_min, omega_max)
|omega_e| = clamp(omega_ff + k_x e_x + k_ix int(e_x) - offset/2 + k_theta_e(sign e_theta) e_theta, omega_min, omega_max)
omega_ref_d = spin_sign_d |omega_d|,   omega_ref_e = spin_sign_e |omega_e|</pre>
<h2>Assumptions beyond the paper</h2>
<ul>
<li>P/PI on the references instead of the literal integrator of eq (11); feed-forward from the plant's open-loop velocity-vs-speed map
(the paper says a feed-forward is computed "using the dynamic analysis").</li>
<li>The map is <code>resources/feedforward.csv</code> (columns omega_rad_per_s, velocity_m_per_s), read through fmuResourceLocation at
fmi2ExitInitializationMode; the parameter feedforward_table may name another file in resources/ or an absolute path. A missing or
garbled table is refused with fmi2Error and a message naming the path. Only |v_des| is looked up; direction comes from the spin signs.</li>
<li>Sign convention: eq (2) as printed, under which the paper's spins (+, -) move the robot in -x; the defaults spin_sign_d = -1,
spin_sign_e = +1 move it in +x.</li>
<li>Anti-windup of the optional integral by conditional integration at the speed limits.</li>
<li>Optional law beyond the paper (parameter law = 1): both motors at one speed magnitude w_c = omega_ff + k_x e_x + k_ix int(e_x),
locked at the relative phase psi = theta_d + theta_e = psi_ref = psi_0 + clamp(psi_slope (w_c - omega_psi_0), +-0.1)
+ clamp(k_theta_psi e_theta + k_itheta_psi int(e_theta), +-psi_max)
by a speed difference Delta = clamp(k_psi wrap(psi_ref - psi), +-delta_max): omega_ref_i = spin_sign_i w_c + Delta/2; its x gains are
phase_k_x, phase_k_ix, w_c is capped at omega_hold while |wrap(psi_ref - psi)| &gt; lock_tol, and filter_tau &gt; 0 low-passes the
errors of its proportional terms. It needs the inputs
theta_d, theta_e (the motors' angles) and its own map (feedforward_table = feedforward_phase.csv in resources/).</li>
</ul>
"#;

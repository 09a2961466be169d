//! The platform's parameters, geometry and quasi-static balance: the normal forces at the
//! legs and the lumped masses of eq (4) (docs/paper-reading.md sections 2-3).

use crate::motor::MotorForces;
use model_params::{model_params, Params};
use nalgebra::{Matrix3, Vector3};
use serde::{Deserialize, Serialize};

model_params! {
    /// Parameters of the platform, declared once (the Platform FMU's parameters are these).
    /// Defaults: docs/paper-reading.md sections 1-3.
    pub struct PlatformParams {
        mass as "M": "kg" = 0.12, positive, "Platform mass M without the two eccentric masses";
        cm_x as "c_x": "m" in "mm" = 0.0, finite, "CM x coordinate c_x in the body frame (eq 4)";
        cm_y as "c_y": "m" in "mm" = 0.0, finite, "CM y coordinate c_y in the body frame (eq 4)";
        side as "l": "m" in "mm" = 0.03, positive, "Side l of the equilateral support triangle (eq 4)";
        motor_offset as "d": "m" in "mm" = 0.01, finite, "Distance d of each motor axis from the body origin along body y (eq 4)";
        axis_height as "h_o": "m" in "mm" = 4e-3, non_negative, "Height h_o of the motor axes above the contact plane";
        mu_s as "mu_s": "1" = 0.4, non_negative, "Static friction coefficient at the legs";
        mu_k as "mu_k": "1" = 0.4, non_negative, "Kinetic friction coefficient at the legs";
        stribeck_velocity as "v_stribeck": "m/s" in "mm/s" = 0.0, non_negative, "Stribeck velocity v_s; 0 = off, else mu(v) = mu_k + (mu_s - mu_k) exp(-(|v|/v_s)^2)";
        stiffness as "k": "N/m" = 1e7, positive, "Stiffness k of each of the three springs of the lumped base (eq 5)";
        /// Our addition (docs/paper-reading.md section 1).
        damping_ratio as "zeta": "1" = 0.1, non_negative, "Damping ratio of the dashpot in parallel with each spring";
        eccentric_mass_d as "m_d": "kg" = 0.21e-3, non_negative, "Eccentric mass m_d of motor D (eq 4)";
        eccentric_mass_e as "m_e": "kg" = 0.21e-3, non_negative, "Eccentric mass m_e of motor E (eq 4)";
        x0 as "x_start": "m" in "um" = 0.0, finite, "Initial x of the body origin, inertial frame";
        y0 as "y_start": "m" in "um" = 0.0, finite, "Initial y of the body origin, inertial frame";
        theta0 as "theta_start": "rad" in "urad" = 0.0, finite, "Initial rotation about z";
        /// Halving it changes x after 1 s of creep by < 0.1 % at 1000-1200 rad/s
        /// (1e-6 gives 0.2 % at 1000 rad/s).
        solver_step as "solver_step": "s" = 5e-7, positive, "Longest internal step inside each doStep";
        /// Our addition (issue 23): RK4 between stick-slip events located inside the step
        /// (platform/hybrid.rs, event_step.rs) instead of the leapfrog at `solver_step`.
        event_step as "event_step": "s" = 0.0, non_negative, "Internal step of the hybrid integrator (RK4 between located stick-slip events); 0 = leapfrog at solver_step";
        /// The lumped masses are N_i,static / g (eq 4), hence > 0.
        gravity as "g": "m/s2" = crate::GRAVITY, positive, "Acceleration of gravity g";
    }
}

impl PlatformParams {
    /// Rejects parameters the equations cannot use; the message names the parameter and why.
    /// Each parameter's own range is declared above (and checked there, also by the FMU when
    /// leaving Initialization Mode); the checks here relate several parameters and are the
    /// model's: mu_k <= mu_s, the CM inside the support triangle, no leg unloaded (tipping).
    pub fn validate(&self) -> Result<(), String> {
        self.check_ranges()?;
        crate::kinetic_not_above_static(self.mu_k, self.mu_s)?;
        let lambda = barycentric(self.side, self.cm_x, self.cm_y);
        if lambda.iter().any(|&w| w <= 0.0) {
            return Err(format!(
                "parameters c_x = {}, c_y = {}: the CM lies outside the support triangle (l = {})",
                self.cm_x, self.cm_y, self.side
            ));
        }
        let masses = static_lumped_masses(self);
        if let Some(i) = masses.iter().position(|&m| m <= 0.0) {
            return Err(format!(
                "parameters c_x, c_y, d, m_d, m_e: static load of leg {} is {} N <= 0 (the robot tips over)",
                i + 1,
                masses[i] * self.gravity
            ));
        }
        Ok(())
    }

    /// H = l sqrt(3)/2, the height of the support triangle, m.
    pub fn triangle_height(&self) -> f64 {
        self.side * 3f64.sqrt() / 2.0
    }

    /// Total mass carried by the legs, M + m_d + m_e, kg.
    pub fn total_mass(&self) -> f64 {
        self.mass + self.eccentric_mass_d + self.eccentric_mass_e
    }
}

/// Body-frame leg positions [x, y] of legs 1, 2, 3 (docs/paper-reading.md section 2).
pub fn leg_points(side: f64) -> [[f64; 2]; 3] {
    let h = side * 3f64.sqrt() / 2.0;
    [[-h / 3.0, -side / 2.0], [2.0 * h / 3.0, 0.0], [-h / 3.0, side / 2.0]]
}

/// Barycentric weights of the body point (px, py) in the leg triangle, closed form
/// (exactly mirror-symmetric under y -> -y, legs 1 <-> 3).
pub(super) fn barycentric(side: f64, px: f64, py: f64) -> [f64; 3] {
    let h = side * 3f64.sqrt() / 2.0;
    let a = 1.0 / 3.0 - px / (2.0 * h);
    [a - py / side, 1.0 / 3.0 + px / h, a + py / side]
}

/// The loads of the two motors on the platform, body frame, eq (2): D at (0, +d, h_o),
/// E at (0, -d, h_o). `f_z` includes the eccentric's weight (-m g).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct ActuatorLoads {
    pub d: MotorForces,
    pub e: MotorForces,
}

impl ActuatorLoads {
    /// Loads of motors at rest with their eccentrics hanging down: only their weight.
    pub fn at_rest(params: &PlatformParams) -> Self {
        let g = params.gravity;
        Self {
            d: MotorForces { f_x: 0.0, f_z: -params.eccentric_mass_d * g, n_y: 0.0 },
            e: MotorForces { f_x: 0.0, f_z: -params.eccentric_mass_e * g, n_y: 0.0 },
        }
    }
}

/// The 3x3 quasi-static balance matrix: rows vertical force, roll (moment about x), pitch
/// (moment about y, as sum x_i N_i) of the leg reactions N_1..N_3.
pub(super) fn balance_matrix(side: f64) -> Matrix3<f64> {
    let p = leg_points(side);
    Matrix3::new(
        1.0, 1.0, 1.0, //
        p[0][1], p[1][1], p[2][1], //
        p[0][0], p[1][0], p[2][0],
    )
}

/// Right-hand side of the balance: [sum N, sum y_i N_i, sum x_i N_i] required by gravity at
/// the CM, each motor's f_z at its axis point, the moments n_y and the pitch moment h_o f_x.
pub(super) fn balance_rhs(params: &PlatformParams, loads: &ActuatorLoads) -> [f64; 3] {
    let w = params.mass * params.gravity;
    let (d, h_o) = (params.motor_offset, params.axis_height);
    let (fd, fe) = (&loads.d, &loads.e);
    [
        // Vertical: sum N - M g + f_zd + f_ze = 0.
        w - fd.f_z - fe.f_z,
        // Roll: sum y_i N_i - c_y M g + d f_zd - d f_ze = 0.
        params.cm_y * w - d * fd.f_z + d * fe.f_z,
        // Pitch: -sum x_i N_i + c_x M g + h_o (f_xd + f_xe) + n_yd + n_ye = 0.
        params.cm_x * w + h_o * (fd.f_x + fe.f_x) + fd.n_y + fe.n_y,
    ]
}

/// Quasi-static leg reactions N_1..N_3, N (docs/paper-reading.md section 3). Negative = that leg would
/// pull on the ground, i.e. it lifts off. Solves the 3x3 system afresh; `Platform::normal_forces`
/// uses the inverse factored once at construction.
pub fn normal_forces(params: &PlatformParams, loads: &ActuatorLoads) -> [f64; 3] {
    let inv = balance_matrix(params.side).try_inverse().expect("non-degenerate triangle");
    let n = inv * Vector3::from(balance_rhs(params, loads));
    [n[0], n[1], n[2]]
}

/// Eq (4): lumped masses M_i = N_i,static / g, from the quasi-static solve with motors at rest.
/// Their sum is M + m_d + m_e.
///
/// Layout note: with motor D at +y (docs/paper-reading.md) the eccentric term enters as
/// M_1 = (2Hl(M+m_d+m_e) - 3lMc_x - 6H(Mc_y + (m_d - m_e)d))/(6Hl) and M_3 likewise with
/// +6H(...): the opposite sign of the printed eq (4), whose "-(m_d - m_e)d" corresponds to D at -y.
/// With m_d = m_e (default) both agree.
pub fn static_lumped_masses(params: &PlatformParams) -> [f64; 3] {
    let n = normal_forces(params, &ActuatorLoads::at_rest(params));
    n.map(|ni| ni / params.gravity)
}

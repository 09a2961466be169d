//! The platform: three point masses at the legs joined by three stiff springs (eqs 4-5),
//! quasi-static normal forces at the legs, and exact Coulomb stick-slip at the supports.
//! NOTES.md sections 2-3.
//!
//! Body frame B: origin at the centroid of the support triangle, z up, contact plane z = 0.
//! With H = l sqrt(3)/2 the legs are 1: (-H/3, -l/2), 2: (2H/3, 0), 3: (-H/3, +l/2); motor D sits
//! at (0, +d, h_o), motor E at (0, -d, h_o).
//!
//! Integration: fixed sub-steps, symplectic (semi-implicit) Euler for the spring-mass system,
//! with the stick-slip logic per mass applied inside each sub-step (see `Platform::sub_step`).

use crate::motor::MotorForces;
use nalgebra::{Matrix3, Vector3};
use model_params::{model_params, Params};
use serde::{Deserialize, Serialize};

model_params! {
    /// Parameters of the platform, declared once (the Platform FMU's parameters are these).
    /// Defaults: docs/paper-reading.md sections 1-3.
    pub struct PlatformParams {
        mass as "M": "kg" = 0.12, positive, "Platform mass M without the two eccentric masses";
        cm_x as "c_x": "m" = 0.0, finite, "CM x coordinate c_x in the body frame (eq 4)";
        cm_y as "c_y": "m" = 0.0, finite, "CM y coordinate c_y in the body frame (eq 4)";
        side as "l": "m" = 0.03, positive, "Side l of the equilateral support triangle (eq 4)";
        motor_offset as "d": "m" = 0.01, finite, "Distance d of each motor axis from the body origin along body y (eq 4)";
        axis_height as "h_o": "m" = 4e-3, non_negative, "Height h_o of the motor axes above the contact plane";
        mu_s as "mu_s": "1" = 0.4, non_negative, "Static friction coefficient at the legs";
        mu_k as "mu_k": "1" = 0.4, non_negative, "Kinetic friction coefficient at the legs";
        stribeck_velocity as "v_stribeck": "m/s" = 0.0, non_negative, "Stribeck velocity v_s; 0 = off, else mu(v) = mu_k + (mu_s - mu_k) exp(-(|v|/v_s)^2)";
        stiffness as "k": "N/m" = 1e7, positive, "Stiffness k of each of the three springs of the lumped base (eq 5)";
        /// Our addition (docs/paper-reading.md section 1).
        damping_ratio as "zeta": "1" = 0.1, non_negative, "Damping ratio of the dashpot in parallel with each spring";
        eccentric_mass_d as "m_d": "kg" = 0.21e-3, non_negative, "Eccentric mass m_d of motor D (eq 4)";
        eccentric_mass_e as "m_e": "kg" = 0.21e-3, non_negative, "Eccentric mass m_e of motor E (eq 4)";
        x0 as "x_start": "m" = 0.0, finite, "Initial x of the body origin, inertial frame";
        y0 as "y_start": "m" = 0.0, finite, "Initial y of the body origin, inertial frame";
        theta0 as "theta_start": "rad" = 0.0, finite, "Initial rotation about z";
        /// Halving it changes x after 1 s of creep by < 0.1 % at 1000-1200 rad/s
        /// (1e-6 gives 0.2 % at 1000 rad/s).
        solver_step as "solver_step": "s" = 5e-7, positive, "Longest internal step inside each doStep";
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
        if self.mu_k > self.mu_s {
            return Err(format!(
                "parameter mu_k = {} must not exceed mu_s = {}",
                self.mu_k, self.mu_s
            ));
        }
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

/// Body-frame leg positions [x, y] of legs 1, 2, 3 (NOTES.md section 2).
pub fn leg_points(side: f64) -> [[f64; 2]; 3] {
    let h = side * 3f64.sqrt() / 2.0;
    [[-h / 3.0, -side / 2.0], [2.0 * h / 3.0, 0.0], [-h / 3.0, side / 2.0]]
}

/// Barycentric weights of the body point (px, py) in the leg triangle, closed form
/// (exactly mirror-symmetric under y -> -y, legs 1 <-> 3).
fn barycentric(side: f64, px: f64, py: f64) -> [f64; 3] {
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
fn balance_matrix(side: f64) -> Matrix3<f64> {
    let p = leg_points(side);
    Matrix3::new(
        1.0, 1.0, 1.0, //
        p[0][1], p[1][1], p[2][1], //
        p[0][0], p[1][0], p[2][0],
    )
}

/// Right-hand side of the balance: [sum N, sum y_i N_i, sum x_i N_i] required by gravity at
/// the CM, each motor's f_z at its axis point, the moments n_y and the pitch moment h_o f_x.
fn balance_rhs(params: &PlatformParams, loads: &ActuatorLoads) -> [f64; 3] {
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

/// Quasi-static leg reactions N_1..N_3, N (NOTES.md section 3). Negative = that leg would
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
/// Layout note: with motor D at +y (NOTES.md) the eccentric term enters as
/// M_1 = (2Hl(M+m_d+m_e) - 3lMc_x - 6H(Mc_y + (m_d - m_e)d))/(6Hl) and M_3 likewise with
/// +6H(...): the opposite sign of the printed eq (4), whose "-(m_d - m_e)d" corresponds to D at -y.
/// With m_d = m_e (default) both agree.
pub fn static_lumped_masses(params: &PlatformParams) -> [f64; 3] {
    let n = normal_forces(params, &ActuatorLoads::at_rest(params));
    n.map(|ni| ni / params.gravity)
}

/// Spring pairs (leg indices) along the triangle sides.
const SPRINGS: [(usize, usize); 3] = [(0, 1), (1, 2), (2, 0)];

/// What happened during one `advance` call.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct AdvanceReport {
    /// At least one leg was lifted (N_i < 0) during this step.
    pub lifted_any: bool,
    /// A leg in contact at the start of this step lifted during it.
    pub new_lift_off: bool,
}

/// Everything the platform exposes, inertial frame.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PlatformOutputs {
    /// Body origin (mean of the three leg points), m.
    pub x: f64,
    pub y: f64,
    /// Best-fit rotation of the leg triangle (2-D Procrustes), rad, continuous (unwrapped).
    pub theta: f64,
    /// Rates of the above: m/s, m/s, rad/s.
    pub vx: f64,
    pub vy: f64,
    pub omega_z: f64,
    /// Leg reactions N_1..N_3 used in the last step, N (0 for a lifted leg).
    pub normal: [f64; 3],
    /// Friction force [F_x, F_y] on each leg mass during the last sub-step, N.
    pub friction: [[f64; 2]; 3],
    /// Leg in contact and at rest (velocity exactly 0).
    pub stuck: [bool; 3],
    /// Leg lifted off (its quasi-static N_i was negative).
    pub lifted: [bool; 3],
}

/// The platform: parameters, constants derived from them, and state.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Platform {
    params: PlatformParams,
    // --- derived, constant ---
    /// Inverse of the balance matrix (factored once).
    balance_inv: [[f64; 3]; 3],
    /// Lumped masses M_i (eq 4) and their inverses.
    masses: [f64; 3],
    inv_masses: [f64; 3],
    /// Barycentric weights of motor points D and E.
    share_d: [f64; 3],
    share_e: [f64; 3],
    /// Body-frame leg points (centred: their mean is the origin).
    body: [[f64; 2]; 3],
    /// Rest length squared, L^2.
    rest_len2: f64,
    /// k / (2 L^2): spring force vector = this * (|d|^2 - L^2) * d.
    spring_coef: f64,
    /// c_ij / L^2 per spring: dashpot force vector = this * (dv . d) * d.
    damper_coef: [f64; 3],
    // --- state ---
    /// Leg positions relative to (x0, y0), inertial, m.
    qx: [f64; 3],
    qy: [f64; 3],
    /// Leg velocities, m/s.
    vx: [f64; 3],
    vy: [f64; 3],
    /// Unwrapped Procrustes angle, updated at the end of each `advance`.
    theta: f64,
    normal: [f64; 3],
    lifted: [bool; 3],
    friction: [[f64; 2]; 3],
    /// |F|^2 of the force that held each mass in the previous sub-step; negative if it was not
    /// held. Used to place a break-away inside the sub-step.
    held_f2: [f64; 3],
    /// Loads and sub-step length of the previous `advance` (for the kick that straddles the
    /// communication point), `None` before the first step.
    previous: Option<(StepLoads, f64)>,
    /// (theta, sin theta, cos theta) for the body-to-inertial rotation: from the Procrustes sums
    /// when `update_theta` sets theta, else from libm; state, so a restored run repeats exactly.
    trig: (f64, f64, f64),
    /// (h, n, dt) of the last `advance` with h > 0: a cache, not state (h = 0 never matches).
    #[serde(skip)]
    substeps: (f64, u64, f64),
}

/// Per-`advance` constants of the sub-step (loads are held constant over h).
#[derive(Clone, Debug, Serialize, Deserialize)]
struct StepLoads {
    /// Actuator force share on each mass, inertial frame.
    ax: [f64; 3],
    ay: [f64; 3],
    /// Friction limits mu_s N_i (squared) and N_i.
    hold2: [f64; 3],
    hold: [f64; 3],
    /// Kinetic friction at zero speed, mu(0) N_i.
    kinetic0: [f64; 3],
    normal: [f64; 3],
    lifted: [bool; 3],
}

/// `Platform::leg` result flags: the mass moved at the start or end of the sub-step (or stopped in
/// it); it is in contact and moving at the end (the next sub-step takes the sliding branch).
const CHANGED: u8 = 1;
const SLIDING: u8 = 2;

/// The masses' positions, velocities, held forces and friction during the sub-steps of one
/// `advance` (locals: the fields of `Platform` are written once at the end).
struct Masses {
    q: [[f64; 2]; 3],
    v: [[f64; 2]; 3],
    held_f2: [f64; 3],
    friction: [[f64; 2]; 3],
}

/// Constants of a run of sub-steps, derived per `advance` (not state).
struct Kick<'a> {
    loads: &'a StepLoads,
    /// Kick and drift lengths, s.
    dt: f64,
    drift: f64,
    /// dt / M_i: velocity change per unit force.
    gain: [f64; 3],
    /// -kinetic0 (sliding friction without Stribeck is -kinetic0 v/|v|).
    neg_kinetic0: [f64; 3],
}

impl<'a> Kick<'a> {
    #[inline(always)]
    fn new(loads: &'a StepLoads, dt: f64, drift: f64, inv_masses: &[f64; 3]) -> Self {
        Self { loads, dt, drift, gain: inv_masses.map(|m| dt * m), neg_kinetic0: loads.kinetic0.map(|k| -k) }
    }
}

impl Platform {
    pub fn new(params: PlatformParams) -> Result<Self, String> {
        params.validate()?;
        let inv = balance_matrix(params.side)
            .try_inverse()
            .ok_or_else(|| format!("parameter l = {}: degenerate support triangle", params.side))?;
        let mut balance_inv = [[0.0; 3]; 3];
        for (r, row) in balance_inv.iter_mut().enumerate() {
            for (c, v) in row.iter_mut().enumerate() {
                *v = inv[(r, c)];
            }
        }
        let static_n = {
            let rhs = balance_rhs(&params, &ActuatorLoads::at_rest(&params));
            mat_vec(&balance_inv, &rhs)
        };
        let masses = static_n.map(|n| n / params.gravity);
        let inv_masses = masses.map(|m| 1.0 / m);
        let share_d = barycentric(params.side, 0.0, params.motor_offset);
        let share_e = barycentric(params.side, 0.0, -params.motor_offset);
        let body = leg_points(params.side);
        let l2 = params.side * params.side;
        // Dashpot of spring ij: c_ij = 2 zeta sqrt(k m_ij), m_ij = M_i M_j / (M_i + M_j) the
        // reduced mass of the pair (critical damping of that two-mass spring is zeta = 1).
        let damper_coef = SPRINGS.map(|(i, j)| {
            let m_red = masses[i] * masses[j] / (masses[i] + masses[j]);
            2.0 * params.damping_ratio * (params.stiffness * m_red).sqrt() / l2
        });
        let (s, c) = params.theta0.sin_cos();
        let mut qx = [0.0; 3];
        let mut qy = [0.0; 3];
        for i in 0..3 {
            qx[i] = c * body[i][0] - s * body[i][1];
            qy[i] = s * body[i][0] + c * body[i][1];
        }
        Ok(Self {
            spring_coef: params.stiffness / (2.0 * l2),
            theta: params.theta0,
            normal: static_n,
            params,
            balance_inv,
            masses,
            inv_masses,
            share_d,
            share_e,
            body,
            rest_len2: l2,
            damper_coef,
            qx,
            qy,
            vx: [0.0; 3],
            vy: [0.0; 3],
            lifted: [false; 3],
            friction: [[0.0; 2]; 3],
            held_f2: [-1.0; 3],
            previous: None,
            trig: (f64::NAN, 0.0, 0.0),
            substeps: (0.0, 0, 0.0),
        })
    }

    pub fn params(&self) -> &PlatformParams {
        &self.params
    }

    /// The lumped masses M_1..M_3 in use (eq 4), kg.
    pub fn lumped_masses(&self) -> [f64; 3] {
        self.masses
    }

    /// Quasi-static leg reactions for `loads`, N; negative = that leg lifts (see `normal_forces`).
    pub fn normal_forces(&self, loads: &ActuatorLoads) -> [f64; 3] {
        mat_vec(&self.balance_inv, &balance_rhs(&self.params, loads))
    }

    /// Advances by `h` seconds with `loads` held constant, in n = ceil(h/solver_step) equal
    /// sub-steps. The body-to-inertial rotation of the actuator forces uses the pose at the start
    /// of the call.
    pub fn advance(&mut self, loads: &ActuatorLoads, h: f64) -> AdvanceReport {
        let raw = self.normal_forces(loads);
        let lifted = raw.map(|n| n < 0.0);
        let normal = raw.map(|n| n.max(0.0));
        let report = AdvanceReport {
            lifted_any: lifted.iter().any(|&l| l),
            new_lift_off: (0..3).any(|i| lifted[i] && !self.lifted[i]),
        };
        self.normal = normal;
        self.lifted = lifted;
        if h.is_nan() || h <= 0.0 {
            return report;
        }
        // Horizontal actuator forces (body x) shared with barycentric weights, rotated to O.
        if self.trig.0 != self.theta {
            let (s, c) = self.theta.sin_cos();
            self.trig = (self.theta, s, c);
        }
        let (_, s, c) = self.trig;
        let mut ax = [0.0; 3];
        let mut ay = [0.0; 3];
        for i in 0..3 {
            let f = self.share_d[i] * loads.d.f_x + self.share_e[i] * loads.e.f_x;
            ax[i] = c * f;
            ay[i] = s * f;
        }
        let step = self.step_loads(ax, ay, normal, lifted);
        let (n, dt) = if h == self.substeps.0 {
            (self.substeps.1, self.substeps.2)
        } else {
            // Guard against h/solver_step landing a rounding error above an integer.
            let n = (h / self.params.solver_step * (1.0 - 1e-12)).ceil().max(1.0) as u64;
            let dt = h / n as f64;
            self.substeps = (h, n, dt);
            (n, dt)
        };
        // Leapfrog: velocities live at half steps, so the first kick spans the communication
        // point, half a previous sub-step under the previous loads and half a sub-step under
        // the new ones. Blending them there keeps piecewise-constant loads integrated exactly
        // (otherwise the loads would act dt/2 late: a first-order error).
        let first = match self.previous.take() {
            Some((old, dt_old)) => {
                let (wo, wn) = (dt_old / (dt_old + dt), dt / (dt_old + dt));
                let blend = |a: [f64; 3], b: [f64; 3]| std::array::from_fn(|i| wo * a[i] + wn * b[i]);
                let lifted_both = std::array::from_fn(|i| old.lifted[i] && lifted[i]);
                let ld = self.step_loads(
                    blend(old.ax, ax),
                    blend(old.ay, ay),
                    blend(old.normal, normal),
                    lifted_both,
                );
                (ld, 0.5 * (dt_old + dt))
            }
            None => (step.clone(), 0.5 * dt),
        };
        // The Stribeck test is per parameter set: decide it once, outside the sub-step loop.
        let changed = if self.params.stribeck_velocity > 0.0 {
            self.sub_steps::<true>(&first.0, first.1, &step, dt, n)
        } else {
            self.sub_steps::<false>(&first.0, first.1, &step, dt, n)
        };
        self.previous = Some((step, dt));
        if changed {
            self.update_theta();
        }
        report
    }

    /// The `n` sub-steps of one `advance`: the first kicks by `dt_first` with `first`, the rest
    /// by `dt` with `step`; all drift by `dt`. Returns whether the state changed.
    #[inline(always)]
    fn sub_steps<const STRIBECK: bool>(&mut self, first: &StepLoads, dt_first: f64, step: &StepLoads, dt: f64, n: u64) -> bool {
        // The masses' state lives in locals for the run (written back once).
        let mut m = Masses {
            q: std::array::from_fn(|i| [self.qx[i], self.qy[i]]),
            v: std::array::from_fn(|i| [self.vx[i], self.vy[i]]),
            held_f2: self.held_f2,
            friction: self.friction,
        };
        // While all three masses slide (in contact, v != 0) the sub-step can skip the lifted and
        // stuck tests. `first.lifted` is a subset of `step.lifted`, so no lift in `step` means none.
        let contact = !step.lifted.iter().any(|&l| l);
        let kick = Kick::new(first, dt_first, dt, &self.inv_masses);
        let mut sliding = contact && m.v.iter().all(|v| v[0] != 0.0 || v[1] != 0.0);
        let mut changed = true;
        if sliding {
            sliding = self.sub_step_sliding::<STRIBECK>(&mut m, &kick);
        } else {
            let r = self.sub_step::<STRIBECK>(&mut m, &kick);
            changed = r & CHANGED != 0;
            sliding = contact && r & SLIDING != 0;
        }
        let kick = Kick::new(step, dt, dt, &self.inv_masses);
        for _ in 1..n {
            if sliding {
                sliding = self.sub_step_sliding::<STRIBECK>(&mut m, &kick);
            } else {
                let r = self.sub_step::<STRIBECK>(&mut m, &kick);
                if r & CHANGED == 0 {
                    // Everything at rest and held: the state is a fixed point for the rest of h.
                    break;
                }
                // (SLIDING for all three implies none is lifted under `step`.)
                sliding = r & SLIDING != 0;
            }
            changed = true;
        }
        for i in 0..3 {
            [self.qx[i], self.qy[i]] = m.q[i];
            [self.vx[i], self.vy[i]] = m.v[i];
        }
        self.held_f2 = m.held_f2;
        self.friction = m.friction;
        changed
    }

    fn step_loads(&self, ax: [f64; 3], ay: [f64; 3], normal: [f64; 3], lifted: [bool; 3]) -> StepLoads {
        let mu_s = self.params.mu_s;
        let mu0 = self.mu_kinetic(0.0);
        StepLoads {
            ax,
            ay,
            hold2: normal.map(|n| (mu_s * n) * (mu_s * n)),
            hold: normal.map(|n| mu_s * n),
            kinetic0: normal.map(|n| mu0 * n),
            normal,
            lifted,
        }
    }

    /// Kinetic friction coefficient at sliding speed `speed`.
    #[inline(always)]
    fn mu_kinetic(&self, speed: f64) -> f64 {
        if self.params.stribeck_velocity > 0.0 {
            self.mu_stribeck(speed)
        } else {
            self.params.mu_k
        }
    }

    /// mu(v) = mu_k + (mu_s - mu_k) exp(-(|v|/v_s)^2), for v_s > 0.
    #[inline(always)]
    fn mu_stribeck(&self, speed: f64) -> f64 {
        let p = &self.params;
        let r = speed / p.stribeck_velocity;
        p.mu_k + (p.mu_s - p.mu_k) * (-r * r).exp()
    }

    /// Eq (5): actuator shares plus spring and dashpot forces (f_a + A x) on each mass.
    #[inline(always)]
    fn forces(&self, m: &Masses, ld: &StepLoads) -> ([f64; 3], [f64; 3]) {
        let mut fx = ld.ax;
        let mut fy = ld.ay;
        for (s, &(i, j)) in SPRINGS.iter().enumerate() {
            let dx = m.q[j][0] - m.q[i][0];
            let dy = m.q[j][1] - m.q[i][1];
            let dvx = m.v[j][0] - m.v[i][0];
            let dvy = m.v[j][1] - m.v[i][1];
            // Small strain: k (|d| - L) d/|d| = k/(2L^2) (|d|^2 - L^2) d to first order, and
            // exactly invariant under rigid rotation of the triangle.
            let t = self.spring_coef * (dx * dx + dy * dy - self.rest_len2)
                + self.damper_coef[s] * (dvx * dx + dvy * dy);
            fx[i] += t * dx;
            fy[i] += t * dy;
            fx[j] -= t * dx;
            fy[j] -= t * dy;
        }
        (fx, fy)
    }

    /// One leapfrog (symplectic Euler) sub-step of eq (5) with exact stick-slip: a kick of the
    /// half-step velocities by `kick.dt` (forces at the current positions), then a drift of the
    /// positions by `kick.drift`. Returns `CHANGED` unless the state did not change (all masses
    /// at rest before and after), so that further sub-steps with the same loads would not change
    /// it either; `SLIDING` if all three masses end up sliding.
    #[inline(always)]
    fn sub_step<const STRIBECK: bool>(&self, m: &mut Masses, kick: &Kick) -> u8 {
        let (fx, fy) = self.forces(m, kick.loads);
        let a = self.leg::<STRIBECK>(m, 0, fx[0], fy[0], kick);
        let b = self.leg::<STRIBECK>(m, 1, fx[1], fy[1], kick);
        let c = self.leg::<STRIBECK>(m, 2, fx[2], fy[2], kick);
        ((a | b | c) & CHANGED) | (a & b & c & SLIDING)
    }

    /// `sub_step` when all three masses are in contact and moving (so the state changes).
    /// Returns whether they all still slide.
    #[inline(always)]
    fn sub_step_sliding<const STRIBECK: bool>(&self, m: &mut Masses, kick: &Kick) -> bool {
        let (fx, fy) = self.forces(m, kick.loads);
        let a = self.slide::<STRIBECK>(m, 0, fx[0], fy[0], kick);
        let b = self.slide::<STRIBECK>(m, 1, fx[1], fy[1], kick);
        let c = self.slide::<STRIBECK>(m, 2, fx[2], fy[2], kick);
        a & b & c & SLIDING != 0
    }

    /// Stick-slip of mass `i` under the net non-friction force (f_x, f_y) for one sub-step.
    #[inline(always)]
    fn leg<const STRIBECK: bool>(&self, m: &mut Masses, i: usize, f_x: f64, f_y: f64, kick: &Kick) -> u8 {
        let (ld, dt, k) = (kick.loads, kick.dt, kick.gain[i]);
        let [vx, vy] = m.v[i];
        if ld.lifted[i] {
            // No contact, no friction.
            m.friction[i] = [0.0, 0.0];
            m.held_f2[i] = -1.0;
            let (nvx, nvy) = (vx + k * f_x, vy + k * f_y);
            m.v[i] = [nvx, nvy];
            m.q[i][0] += kick.drift * nvx;
            m.q[i][1] += kick.drift * nvy;
            let moved = vx != 0.0 || vy != 0.0 || nvx != 0.0 || nvy != 0.0;
            return if moved { CHANGED } else { 0 };
        }
        if vx == 0.0 && vy == 0.0 {
            let f2 = f_x * f_x + f_y * f_y;
            if f2 <= ld.hold2[i] {
                // Stuck: static friction holds it exactly.
                m.friction[i] = [-f_x, -f_y];
                m.held_f2[i] = f2;
                return 0;
            }
            let prev = m.held_f2[i];
            self.break_away(m, i, f_x, f_y, f2, prev, ld, dt, dt);
            m.q[i][0] += kick.drift * m.v[i][0];
            m.q[i][1] += kick.drift * m.v[i][1];
            return if m.v[i][0] != 0.0 || m.v[i][1] != 0.0 { CHANGED | SLIDING } else { 0 };
        }
        self.slide::<STRIBECK>(m, i, f_x, f_y, kick)
    }

    /// `leg` for a mass in contact and moving (v != 0).
    #[inline(always)]
    fn slide<const STRIBECK: bool>(&self, m: &mut Masses, i: usize, f_x: f64, f_y: f64, kick: &Kick) -> u8 {
        let (ld, k) = (kick.loads, kick.gain[i]);
        let [vx, vy] = m.v[i];
        // held_f2[i] is already -1: every path that leaves a mass moving sets it.
        let speed = (vx * vx + vy * vy).sqrt();
        // -mu N / |v|; without Stribeck mu N = kinetic0, negated once per `advance`.
        let neg_mag = if STRIBECK {
            -(self.mu_stribeck(speed) * ld.normal[i] / speed)
        } else {
            kick.neg_kinetic0[i] / speed
        };
        let (rx, ry) = (neg_mag * vx, neg_mag * vy);
        m.friction[i] = [rx, ry];
        let (ax, ay) = (f_x + rx, f_y + ry);
        let nvx = vx + k * ax;
        let nvy = vy + k * ay;
        if nvx * vx + nvy * vy <= 0.0 {
            return self.reversal(m, i, f_x, f_y, speed, [ax, ay], kick);
        }
        // Still sliding (and so v != 0).
        m.v[i] = [nvx, nvy];
        m.q[i][0] += kick.drift * nvx;
        m.q[i][1] += kick.drift * nvy;
        CHANGED | SLIDING
    }

    /// Velocity reversal inside the step: friction stopped the sliding mass `i` (speed `speed`,
    /// acceleration force `a` = F + F_f) at s* = m |v|^2 / (-(F + F_f) . v) into the step. It
    /// sticks if static friction can hold it; otherwise it breaks away along the net force for
    /// the rest of the step (resolving s* avoids losing up to a step per reversal).
    #[allow(clippy::too_many_arguments)]
    #[cold]
    #[inline(never)]
    fn reversal(&self, m: &mut Masses, i: usize, f_x: f64, f_y: f64, speed: f64, a: [f64; 2], kick: &Kick) -> u8 {
        let (ld, dt) = (kick.loads, kick.dt);
        let [vx, vy] = m.v[i];
        let [ax, ay] = a;
        let inv_m = self.inv_masses[i];
        let s_stop = (speed * speed / (-(ax * vx + ay * vy) * inv_m)).min(dt);
        // The position at the step start assumed the motion went on past the stop
        // (or not yet to it): correct by -a tau^2/2, tau = stop time - now.
        let tau = s_stop - 0.5 * dt;
        let c = -0.5 * inv_m * tau * tau;
        m.q[i][0] += c * ax;
        m.q[i][1] += c * ay;
        let f2 = f_x * f_x + f_y * f_y;
        if f2 <= ld.hold2[i] || s_stop >= dt {
            m.v[i] = [0.0, 0.0];
            m.held_f2[i] = f2;
            return CHANGED;
        }
        // It was not held in the previous sub-step (it was moving).
        self.break_away(m, i, f_x, f_y, f2, -1.0, ld, dt, dt - s_stop);
        m.q[i][0] += kick.drift * m.v[i][0];
        m.q[i][1] += kick.drift * m.v[i][1];
        if m.v[i][0] != 0.0 || m.v[i][1] != 0.0 {
            CHANGED | SLIDING
        } else {
            CHANGED
        }
    }

    /// A held mass whose holding force F (|F|^2 = f2) exceeds mu_s N breaks away along F with
    /// kinetic friction. `avail` is the part of the sub-step after it came to rest; `prev` is
    /// |F|^2 of the previous sub-step if the mass was held then, else negative.
    ///
    /// Symplectic Euler carries velocities at half steps. If the mass was held in the previous
    /// sub-step too, |F| is taken as linear between the two sub-steps: the crossing of mu_s N is
    /// placed at fraction u of the sub-step before now, and the half-step velocity is the exact
    /// integral of (|F(t)| - mu_k N)/M_i from that crossing. Without this, a break-away driven by a
    /// fast spring force would be late by up to one sub-step (a first-order error).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    fn break_away(&self, m: &mut Masses, i: usize, f_x: f64, f_y: f64, f2: f64, prev: f64, ld: &StepLoads, dt: f64, avail: f64) {
        let fm = f2.sqrt();
        m.held_f2[i] = -1.0;
        let impulse = if prev >= 0.0 && avail == dt {
            let fp = prev.sqrt();
            let u = (fm - ld.hold[i]) / (fm - fp);
            let tau = (u + 0.5) * dt;
            let slope = (fm - fp) / dt;
            (ld.hold[i] - ld.kinetic0[i]) * tau + 0.5 * slope * tau * tau
        } else {
            (fm - ld.kinetic0[i]) * avail
        };
        let mag = ld.kinetic0[i] / fm;
        m.friction[i] = [-mag * f_x, -mag * f_y];
        let dv = impulse * self.inv_masses[i] / fm;
        m.v[i] = [dv * f_x, dv * f_y];
    }

    /// Centred leg positions and velocities.
    fn centred(&self) -> ([[f64; 2]; 3], [[f64; 2]; 3]) {
        let mx = (self.qx[0] + self.qx[1] + self.qx[2]) / 3.0;
        let my = (self.qy[0] + self.qy[1] + self.qy[2]) / 3.0;
        let mvx = (self.vx[0] + self.vx[1] + self.vx[2]) / 3.0;
        let mvy = (self.vy[0] + self.vy[1] + self.vy[2]) / 3.0;
        let mut c = [[0.0; 2]; 3];
        let mut cv = [[0.0; 2]; 3];
        for i in 0..3 {
            c[i] = [self.qx[i] - mx, self.qy[i] - my];
            cv[i] = [self.vx[i] - mvx, self.vy[i] - mvy];
        }
        (c, cv)
    }

    /// 2-D Procrustes sums: S = sum b_i x c_i, C = sum b_i . c_i; theta = atan2(S, C).
    fn procrustes(&self, c: &[[f64; 2]; 3]) -> (f64, f64) {
        let (mut s, mut cc) = (0.0, 0.0);
        for (b, c) in self.body.iter().zip(c) {
            s += b[0] * c[1] - b[1] * c[0];
            cc += b[0] * c[0] + b[1] * c[1];
        }
        (s, cc)
    }

    fn update_theta(&mut self) {
        let (c, _) = self.centred();
        let (s, cc) = self.procrustes(&c);
        let raw = s.atan2(cc);
        use std::f64::consts::{PI, TAU};
        let mut delta = raw - self.theta;
        while delta > PI {
            delta -= TAU;
        }
        while delta < -PI {
            delta += TAU;
        }
        self.theta += delta;
        // The rotation's sine and cosine are S/r and C/r: no libm sin_cos for the next advance.
        let r = (s * s + cc * cc).sqrt();
        if r > 0.0 && r.is_finite() {
            self.trig = (self.theta, s / r, cc / r);
        }
    }

    pub fn outputs(&self) -> PlatformOutputs {
        let p = &self.params;
        let (c, cv) = self.centred();
        let (s, cc) = self.procrustes(&c);
        // d/dt atan2(S, C) = (C S' - S C') / (S^2 + C^2).
        let (mut ds, mut dc) = (0.0, 0.0);
        for (b, v) in self.body.iter().zip(&cv) {
            ds += b[0] * v[1] - b[1] * v[0];
            dc += b[0] * v[0] + b[1] * v[1];
        }
        let omega_z = (cc * ds - s * dc) / (s * s + cc * cc);
        PlatformOutputs {
            x: p.x0 + (self.qx[0] + self.qx[1] + self.qx[2]) / 3.0,
            y: p.y0 + (self.qy[0] + self.qy[1] + self.qy[2]) / 3.0,
            theta: self.theta,
            vx: (self.vx[0] + self.vx[1] + self.vx[2]) / 3.0,
            vy: (self.vy[0] + self.vy[1] + self.vy[2]) / 3.0,
            omega_z,
            normal: self.normal,
            friction: self.friction,
            stuck: std::array::from_fn(|i| {
                !self.lifted[i] && self.vx[i] == 0.0 && self.vy[i] == 0.0
            }),
            lifted: self.lifted,
        }
    }

    /// Inertial leg positions [x, y], m.
    pub fn leg_positions(&self) -> [[f64; 2]; 3] {
        std::array::from_fn(|i| [self.params.x0 + self.qx[i], self.params.y0 + self.qy[i]])
    }
}

fn mat_vec(m: &[[f64; 3]; 3], v: &[f64; 3]) -> [f64; 3] {
    std::array::from_fn(|r| m[r][0] * v[0] + m[r][1] * v[1] + m[r][2] * v[2])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::characterise::{creep_velocity, run_prescribed, PrescribedDrive};
    use std::f64::consts::TAU;

    const H: f64 = 5e-6;

    /// Runs `duration` s with the drive; returns the outputs after every communication step.
    fn trace(params: &PlatformParams, mut drive: PrescribedDrive, duration: f64) -> Vec<(f64, PlatformOutputs, bool)> {
        let mut p = Platform::new(params.clone()).unwrap();
        let steps = (duration / H).round() as usize;
        let mut out = Vec::with_capacity(steps);
        run_prescribed(&mut p, &mut drive, 0.0, H, steps, |t, p, l| out.push((t, p.outputs(), l)));
        out
    }

    fn final_outputs(params: &PlatformParams, mut drive: PrescribedDrive, duration: f64) -> PlatformOutputs {
        let mut p = Platform::new(params.clone()).unwrap();
        let steps = (duration / H).round() as usize;
        run_prescribed(&mut p, &mut drive, 0.0, H, steps, |_, _, _| {});
        p.outputs()
    }

    #[test]
    fn below_slip_threshold_displacement_is_exactly_zero() {
        let params = PlatformParams::default();
        for spin in [1.0, -1.0] {
            let tr = trace(&params, PrescribedDrive::translation(&params, spin * 700.0), 0.2);
            for (_, o, lifted) in &tr {
                assert_eq!(o.x, 0.0);
                assert_eq!(o.y, 0.0);
                assert_eq!(o.theta, 0.0);
                assert_eq!(o.vx, 0.0);
                assert_eq!(o.stuck, [true; 3]);
                assert!(!lifted);
            }
        }
    }

    #[test]
    fn symmetric_robot_in_translation_has_no_y_or_theta_drift() {
        let params = PlatformParams::default();
        let tr = trace(&params, PrescribedDrive::translation(&params, 1200.0), 0.5);
        let max_y = tr.iter().map(|(_, o, _)| o.y.abs()).fold(0.0, f64::max);
        let max_th = tr.iter().map(|(_, o, _)| o.theta.abs()).fold(0.0, f64::max);
        let x = tr.last().unwrap().1.x;
        eprintln!("symmetric: x {x:e}, max |y| {max_y:e}, max |theta| {max_th:e}");
        assert!(x.abs() > 1e-4, "it moves: x = {x}");
        assert!(max_y <= 1e-12 && max_th <= 1e-12, "y {max_y}, theta {max_th}");
    }

    #[test]
    fn reversing_both_spins_reverses_vx() {
        let params = PlatformParams::default();
        // (The triangle is not symmetric under x -> -x, so the magnitudes are not identical:
        // at 1000 rad/s, where the net creep is a small residue of larger back-and-forth
        // slips, they differ by about 1.4 %.)
        for w in [1100.0, 1200.0] {
            let fwd = creep_velocity(&params, w, 1.0);
            let back = creep_velocity(&params, w, -1.0);
            eprintln!("{w} rad/s: v_x(+) {fwd:e}, v_x(-) {back:e}");
            assert!(fwd * back < 0.0);
            assert!((fwd + back).abs() < 0.01 * fwd.abs(), "{fwd} vs {back}");
        }
    }

    #[test]
    fn positive_spin_translation_moves_minus_x() {
        // (w_d, w_e) = (+1200, -1200) under eq (2)'s convention moves in -x (NOTES.md section 2).
        let params = PlatformParams::default();
        let v = creep_velocity(&params, 1200.0, 1.0);
        assert!(v < -1e-3 && v > -2.5e-3, "v_x = {v}");
        assert!(creep_velocity(&params, 1200.0, -1.0) > 1e-3);
    }

    #[test]
    fn halving_solver_step_changes_x_by_less_than_0_1_percent() {
        for w in [1000.0, 1100.0, 1200.0] {
            let p1 = PlatformParams::default();
            let p2 = PlatformParams { solver_step: 0.5 * p1.solver_step, ..p1.clone() };
            let x1 = final_outputs(&p1, PrescribedDrive::translation(&p1, w), 1.0).x;
            let x2 = final_outputs(&p2, PrescribedDrive::translation(&p2, w), 1.0).x;
            let rel = (x1 - x2).abs() / x2.abs();
            eprintln!("{w} rad/s: x(step) {x1:e}, x(step/2) {x2:e}: {:.4} %", rel * 100.0);
            assert!(rel < 1e-3, "{w}: {x1} vs {x2}");
        }
    }

    #[test]
    fn communication_step_does_not_matter_for_constant_loads() {
        // The same constant loads over 1 ms in one call or in 100 calls.
        let params = PlatformParams::default();
        let mut drive = PrescribedDrive::translation(&params, 1200.0);
        let loads = drive.loads(1.0e-3);
        let mut a = Platform::new(params.clone()).unwrap();
        let mut b = Platform::new(params.clone()).unwrap();
        a.advance(&loads, 1e-3);
        for _ in 0..100 {
            b.advance(&loads, 1e-5);
        }
        let (oa, ob) = (a.outputs(), b.outputs());
        assert!(oa.x != 0.0);
        assert!((oa.x - ob.x).abs() < 1e-9 * oa.x.abs(), "{} vs {}", oa.x, ob.x);
    }

    #[test]
    fn asynchronous_drive_is_a_staircase_at_the_beat_frequency() {
        let params = PlatformParams { cm_x: 2e-3, cm_y: 2e-3, ..PlatformParams::default() };
        let (wd, we) = (1200.0, -1050.0);
        let tr = trace(&params, PrescribedDrive::new(&params, wd, we, 0.0, 0.0), 1.0);
        // Bin-averaged v_x at 2 kHz (from displacement differences), skip the first 50 ms.
        let per_bin = 100; // 0.5 ms
        let xs: Vec<f64> = tr.iter().map(|(_, o, _)| o.x).collect();
        let skip = 10_000;
        let v: Vec<f64> = xs[skip..]
            .chunks_exact(per_bin)
            .zip(xs[skip - 1..].chunks_exact(per_bin))
            .map(|(c, p)| (c[per_bin - 1] - p[0]) / (per_bin as f64 * H))
            .collect();
        let n = v.len();
        let mean = v.iter().sum::<f64>() / n as f64;
        let dt = per_bin as f64 * H;
        let hann = |k: usize| 0.5 - 0.5 * (TAU * k as f64 / (n - 1) as f64).cos();
        let power = |f: f64| {
            let (mut re, mut im) = (0.0, 0.0);
            for (k, vk) in v.iter().enumerate() {
                let (s, c) = (TAU * f * k as f64 * dt).sin_cos();
                re += hann(k) * (vk - mean) * c;
                im += hann(k) * (vk - mean) * s;
            }
            re * re + im * im
        };
        let (mut best_f, mut best_p) = (0.0, 0.0);
        let mut f = 5.0;
        while f <= 100.0 {
            let p = power(f);
            if p > best_p {
                (best_f, best_p) = (f, p);
            }
            f += 0.02;
        }
        let beat = (wd + we) / TAU; // 23.87 Hz, period 41.9 ms
        eprintln!("async: spectral peak {best_f:.2} Hz, beat {beat:.2} Hz, mean v_x {mean:e}");
        assert!((best_f - beat).abs() < 0.03 * beat, "peak {best_f} Hz vs beat {beat} Hz");
        // Staircase: within each beat period most of the x progress happens in one half
        // of it (the translation-phase half of the beat; in the other half the drive is in its
        // rotation phase and x rests), and every period advances x in the same direction.
        let period = TAU / (wd + we);
        let bins_per_beat = (period / dt).floor() as usize;
        let mut increments = Vec::new();
        let mut fractions = Vec::new();
        for beat_k in 0..20 {
            let bins = &v[beat_k * bins_per_beat..(beat_k + 1) * bins_per_beat];
            let mut mags: Vec<f64> = bins.iter().map(|b| (b * dt).abs()).collect();
            let total: f64 = mags.iter().sum();
            mags.sort_by(|a, b| b.total_cmp(a));
            let top_half: f64 = mags[..bins_per_beat / 2].iter().sum();
            fractions.push(top_half / total);
            assert!(top_half > 0.9 * total, "beat {beat_k}: top half of the bins carry {:.3}", top_half / total);
            increments.push(bins.iter().sum::<f64>() * dt);
        }
        eprintln!("async: x increments per beat {:?}", &increments[..4]);
        eprintln!("async: share of |dx| in the busiest half of each beat {:?}", &fractions[..6]);
        assert!(increments.iter().all(|d| *d < 0.0) || increments.iter().all(|d| *d > 0.0));
    }

    #[test]
    fn normal_forces_balance_weight_and_actuator_vertical_forces() {
        let params = PlatformParams { cm_x: 1e-3, cm_y: -2e-3, ..PlatformParams::default() };
        let p = Platform::new(params.clone()).unwrap();
        let mut drive = PrescribedDrive::new(&params, 1100.0, -900.0, 0.3, 1.1);
        for k in 0..50 {
            let loads = drive.loads(k as f64 * 1.3e-4);
            let n = p.normal_forces(&loads);
            let expected = params.mass * params.gravity - loads.d.f_z - loads.e.f_z;
            assert!((n.iter().sum::<f64>() - expected).abs() < 1e-12, "{n:?} vs {expected}");
            let free = normal_forces(&params, &loads);
            for i in 0..3 {
                assert!((n[i] - free[i]).abs() < 1e-12);
            }
        }
    }

    #[test]
    fn rotation_trig_from_procrustes_matches_libm() {
        // Unequal speeds turn the robot; the rotation's sin/cos then come from the Procrustes
        // sums, which must agree with libm at the unwrapped theta to rounding.
        let params = PlatformParams { cm_x: 1e-3, cm_y: 2e-3, ..PlatformParams::default() };
        let mut p = Platform::new(params.clone()).unwrap();
        let mut drive = PrescribedDrive::new(&params, 1250.0, -700.0, 0.0, 0.4);
        let (mut checked, mut worst) = (0, 0.0f64);
        for k in 0..20_000 {
            p.advance(&drive.loads((k as f64 + 0.5) * 1e-5), 1e-5);
            let (theta, s, c) = p.trig;
            if theta == p.theta {
                let (ls, lc) = p.theta.sin_cos();
                worst = worst.max((s - ls).abs()).max((c - lc).abs());
                checked += 1;
            }
        }
        assert!(checked > 10_000 && p.theta.abs() > 1e-3, "{checked} checks, theta {}", p.theta);
        assert!(worst <= 1e-15, "worst |trig - libm| {worst:e}");
    }

    #[test]
    fn static_lumped_masses_match_eq4() {
        for (cx, cy, md, me) in [(0.0, 0.0, 0.21e-3, 0.21e-3), (2e-3, 2e-3, 0.21e-3, 0.21e-3), (-1e-3, 3e-3, 0.5e-3, 0.1e-3)] {
            let p = PlatformParams { cm_x: cx, cm_y: cy, eccentric_mass_d: md, eccentric_mass_e: me, ..PlatformParams::default() };
            let (m, l, d, h) = (p.mass, p.side, p.motor_offset, p.triangle_height());
            // Eq (4) with the sign of the (m_d - m_e) d term for motor D at +y (NOTES layout);
            // the paper prints -(m_d - m_e) d, which is the layout with D at -y.
            let m1 = (2.0 * h * l * (m + md + me) - 3.0 * l * m * cx - 6.0 * h * (m * cy + (md - me) * d)) / (6.0 * h * l);
            let m2 = (md + me + m + 3.0 * m * cx / h) / 3.0;
            let m3 = (2.0 * h * l * (m + md + me) - 3.0 * l * m * cx + 6.0 * h * (m * cy + (md - me) * d)) / (6.0 * h * l);
            let got = static_lumped_masses(&p);
            for (g, e) in got.iter().zip([m1, m2, m3]) {
                assert!((g - e).abs() < 1e-15, "{got:?} vs {:?}", [m1, m2, m3]);
            }
            assert!((got.iter().sum::<f64>() - p.total_mass()).abs() < 1e-15);
            // Printed eq (4) = ours with the motors swapped (d -> -d).
            let swapped = static_lumped_masses(&PlatformParams { motor_offset: -d, ..p.clone() });
            let printed_m1 = (2.0 * h * l * (m + md + me) - 3.0 * l * m * cx - 6.0 * h * (m * cy - (md - me) * d)) / (6.0 * h * l);
            assert!((swapped[0] - printed_m1).abs() < 1e-15);
            assert_eq!(Platform::new(p).unwrap().lumped_masses(), got);
        }
    }

    #[test]
    fn lift_off_is_reported() {
        let params = PlatformParams::default();
        let mut p = Platform::new(params.clone()).unwrap();
        // Both eccentrics at the top (theta = pi) at 1300 rad/s: 2 m r w^2 > total weight.
        let mut drive = PrescribedDrive::translation(&params, 1300.0);
        let up = drive.loads(std::f64::consts::PI / 1300.0);
        let r = p.advance(&up, 1e-5);
        assert!(r.lifted_any && r.new_lift_off);
        let o = p.outputs();
        assert_eq!(o.lifted, [true; 3]);
        assert_eq!(o.normal, [0.0; 3]);
        assert_eq!(o.friction, [[0.0; 2]; 3]);
        let r = p.advance(&up, 1e-5);
        assert!(r.lifted_any && !r.new_lift_off);
        let down = drive.loads(0.0);
        let r = p.advance(&down, 1e-5);
        assert!(!r.lifted_any && p.outputs().lifted == [false; 3]);
    }

    #[test]
    fn stuck_legs_do_not_creep() {
        // Async drive: during each rest interval positions stay bit-identical.
        let params = PlatformParams { cm_x: 2e-3, cm_y: 2e-3, ..PlatformParams::default() };
        let mut p = Platform::new(params.clone()).unwrap();
        let mut drive = PrescribedDrive::new(&params, 1200.0, -1050.0, 0.0, 0.0);
        let mut prev = p.leg_positions();
        let mut prev_stuck = [true; 3];
        let mut checked = 0;
        for k in 0..40_000 {
            let loads = drive.loads((k as f64 + 0.5) * H);
            p.advance(&loads, H);
            let (pos, o) = (p.leg_positions(), p.outputs());
            for i in 0..3 {
                if prev_stuck[i] && o.stuck[i] {
                    assert_eq!(pos[i], prev[i]);
                    checked += 1;
                }
            }
            prev = pos;
            prev_stuck = o.stuck;
        }
        assert!(checked > 10_000);
    }

    #[test]
    fn validate_names_the_bad_parameter() {
        let d = PlatformParams::default();
        assert!(d.validate().is_ok());
        let cases: Vec<(PlatformParams, &str)> = vec![
            (PlatformParams { side: 0.0, ..d.clone() }, "l ="),
            (PlatformParams { side: -0.03, ..d.clone() }, "l ="),
            (PlatformParams { cm_x: 0.02, ..d.clone() }, "c_x"),
            (PlatformParams { cm_y: -0.016, ..d.clone() }, "c_y"),
            (PlatformParams { mass: -0.1, ..d.clone() }, "M ="),
            (PlatformParams { eccentric_mass_d: -1e-4, ..d.clone() }, "m_d"),
            (PlatformParams { eccentric_mass_e: -1e-4, ..d.clone() }, "m_e"),
            (PlatformParams { mu_s: -0.1, mu_k: -0.2, ..d.clone() }, "mu_s"),
            (PlatformParams { mu_k: -0.1, ..d.clone() }, "mu_k"),
            (PlatformParams { mu_k: 0.5, ..d.clone() }, "mu_k"),
            (PlatformParams { stiffness: 0.0, ..d.clone() }, "k ="),
            (PlatformParams { stiffness: f64::INFINITY, ..d.clone() }, "k ="),
            (PlatformParams { axis_height: f64::NAN, ..d.clone() }, "h_o"),
            (PlatformParams { solver_step: 0.0, ..d.clone() }, "solver_step"),
            (PlatformParams { damping_ratio: -0.1, ..d.clone() }, "zeta"),
            (PlatformParams { gravity: 0.0, ..d.clone() }, "g ="),
            (PlatformParams { stribeck_velocity: -1e-4, ..d.clone() }, "v_stribeck"),
            (PlatformParams { x0: f64::NAN, ..d.clone() }, "x_start"),
        ];
        for (p, name) in cases {
            let e = p.validate().unwrap_err();
            assert!(e.contains(name), "expected '{name}' in: {e}");
            assert!(Platform::new(p).is_err());
        }
    }

    #[test]
    fn initial_pose_is_respected() {
        let params = PlatformParams { x0: 0.1, y0: -0.2, theta0: 0.7, ..PlatformParams::default() };
        let mut p = Platform::new(params.clone()).unwrap();
        let o = p.outputs();
        assert!((o.x - 0.1).abs() < 1e-15 && (o.y + 0.2).abs() < 1e-15 && (o.theta - 0.7).abs() < 1e-15);
        // Translation phase moves along the rotated body x axis.
        let mut drive = PrescribedDrive::translation(&params, 1200.0);
        run_prescribed(&mut p, &mut drive, 0.0, H, 20_000, |_, _, _| {});
        let o = p.outputs();
        let (dx, dy) = (o.x - 0.1, o.y + 0.2);
        assert!((dy.atan2(dx) - (0.7 - std::f64::consts::PI)).abs() < 1e-6, "direction {}", dy.atan2(dx));
    }
}

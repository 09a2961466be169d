//! The platform: three point masses at the legs joined by three stiff springs (eqs 4-5),
//! quasi-static normal forces at the legs, and exact Coulomb stick-slip at the supports.
//! docs/paper-reading.md sections 2-3.
//!
//! Body frame B: origin at the centroid of the support triangle, z up, contact plane z = 0.
//! With H = l sqrt(3)/2 the legs are 1: (-H/3, -l/2), 2: (2H/3, 0), 3: (-H/3, +l/2); motor D sits
//! at (0, +d, h_o), motor E at (0, -d, h_o).
//!
//! Integration: fixed sub-steps, symplectic (semi-implicit) Euler for the spring-mass system,
//! with the stick-slip logic per mass applied inside each sub-step (see `Platform::sub_step`).

use serde::{Deserialize, Serialize};

mod event_step;
mod hybrid;
mod interpolation;
mod statics;
pub use event_step::LoadChange;
pub(crate) use hybrid::STOP_BAND;
pub use hybrid::{LegMode, ModeChange};
pub use interpolation::PoseJets;
use statics::{balance_matrix, balance_rhs, barycentric};
pub use statics::{leg_points, normal_forces, static_lumped_masses, ActuatorLoads, PlatformParams};

/// Spring pairs (leg indices) along the triangle sides.
const SPRINGS: [(usize, usize); 3] = [(0, 1), (1, 2), (2, 0)];

/// What happened during one `advance` call.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct AdvanceReport {
    /// At least one leg was lifted (N_i < 0) during this step.
    pub lifted_any: bool,
    /// A leg in contact at the start of this step lifted during it.
    pub new_lift_off: bool,
    /// Hybrid integrator only: events located and RK4 steps taken in this step.
    pub events: u32,
    pub rk4_steps: u32,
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
    /// The hybrid model's discrete state (hybrid.rs): each leg's mode, and for a sliding leg the
    /// unit direction and speed of its velocity at the last mode update (the anchor).
    modes: [LegMode; 3],
    slide_dir: [[f64; 2]; 3],
    slide_speed: [f64; 3],
    /// Co-Simulation only, within one RK4 step: the sliding legs whose friction direction is
    /// frozen at the anchor (event_step.rs, `anchor_step`); false outside `advance_events`.
    #[serde(skip)]
    frozen: [bool; 3],
    /// Model Exchange only (hybrid.rs, `SLOW_SPEED`): the interface is Model Exchange, and the
    /// sliding legs in the slow band, whose friction direction is held at the anchor.
    #[serde(default)]
    model_exchange: bool,
    #[serde(default)]
    slow: [bool; 3],
    /// The legs' positions at the start: Model Exchange's states are displacements from them.
    #[serde(default)]
    origin: [[f64; 2]; 3],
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
    /// The longest internal step `advance` takes (the platform's own copy of the parameter).
    pub fn solver_step(&self) -> f64 {
        self.params.solver_step
    }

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
            modes: [LegMode::Stuck; 3],
            slide_dir: [[1.0, 0.0]; 3],
            slide_speed: [0.0; 3],
            frozen: [false; 3],
            model_exchange: false,
            slow: [false; 3],
            origin: std::array::from_fn(|i| [qx[i], qy[i]]),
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
        if self.uses_events() {
            return self.advance_events(&|_| *loads, LoadChange::Held, h);
        }
        let raw = self.normal_forces(loads);
        let lifted = raw.map(|n| n < 0.0);
        let normal = raw.map(|n| n.max(0.0));
        let report = AdvanceReport {
            lifted_any: lifted.iter().any(|&l| l),
            new_lift_off: (0..3).any(|i| lifted[i] && !self.lifted[i]),
            ..AdvanceReport::default()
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
        let (n, dt) = self.sub_step_count(h);
        // Leapfrog: velocities live at half steps, so the first kick spans the communication
        // point, half a previous sub-step under the previous loads and half a sub-step under
        // the new ones. Blending them there keeps piecewise-constant loads integrated exactly
        // (otherwise the loads would act dt/2 late: a first-order error).
        let first = match self.previous.take() {
            Some((old, dt_old)) => (self.blend(&old, dt_old, &step, dt), 0.5 * (dt_old + dt)),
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

    /// n = ceil(h/solver_step) and the sub-step h/n (cached for a repeated h).
    fn sub_step_count(&mut self, h: f64) -> (u64, f64) {
        if h == self.substeps.0 {
            return (self.substeps.1, self.substeps.2);
        }
        // Guard against h/solver_step landing a rounding error above an integer.
        let n = (h / self.params.solver_step * (1.0 - 1e-12)).ceil().max(1.0) as u64;
        let dt = h / n as f64;
        self.substeps = (h, n, dt);
        (n, dt)
    }

    /// The loads of the kick that straddles a communication point: `old` over half a sub-step
    /// `dt_old`, `new` over half a sub-step `dt`, weighted by time (lifted only if both are).
    fn blend(&self, old: &StepLoads, dt_old: f64, new: &StepLoads, dt: f64) -> StepLoads {
        let (wo, wn) = (dt_old / (dt_old + dt), dt / (dt_old + dt));
        let blend = |a: [f64; 3], b: [f64; 3]| std::array::from_fn(|i| wo * a[i] + wn * b[i]);
        let lifted_both = std::array::from_fn(|i| old.lifted[i] && new.lifted[i]);
        self.step_loads(blend(old.ax, new.ax), blend(old.ay, new.ay), blend(old.normal, new.normal), lifted_both)
    }

    /// The masses' state as the sub-steps' locals.
    #[inline(always)]
    fn masses_now(&self) -> Masses {
        Masses {
            q: std::array::from_fn(|i| [self.qx[i], self.qy[i]]),
            v: std::array::from_fn(|i| [self.vx[i], self.vy[i]]),
            held_f2: self.held_f2,
            friction: self.friction,
        }
    }

    /// Writes the sub-steps' locals back.
    #[inline(always)]
    fn store_masses(&mut self, m: Masses) {
        for i in 0..3 {
            [self.qx[i], self.qy[i]] = m.q[i];
            [self.vx[i], self.vy[i]] = m.v[i];
        }
        self.held_f2 = m.held_f2;
        self.friction = m.friction;
    }

    /// The `n` sub-steps of one `advance`: the first kicks by `dt_first` with `first`, the rest
    /// by `dt` with `step`; all drift by `dt`. Returns whether the state changed.
    #[inline(always)]
    fn sub_steps<const STRIBECK: bool>(
        &mut self,
        first: &StepLoads,
        dt_first: f64,
        step: &StepLoads,
        dt: f64,
        n: u64,
    ) -> bool {
        // The masses' state lives in locals for the run (written back once).
        let mut m = self.masses_now();
        let kick = Kick::new(first, dt_first, dt, &self.inv_masses);
        let mut changed = self.sub_step::<STRIBECK>(&mut m, &kick);
        let kick = Kick::new(step, dt, dt, &self.inv_masses);
        for _ in 1..n {
            if !self.sub_step::<STRIBECK>(&mut m, &kick) {
                // Everything at rest and held: the state is a fixed point for the rest of h.
                break;
            }
            changed = true;
        }
        self.store_masses(m);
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
            let t =
                self.spring_coef * (dx * dx + dy * dy - self.rest_len2) + self.damper_coef[s] * (dvx * dx + dvy * dy);
            fx[i] += t * dx;
            fy[i] += t * dy;
            fx[j] -= t * dx;
            fy[j] -= t * dy;
        }
        (fx, fy)
    }

    /// One leapfrog (symplectic Euler) sub-step of eq (5) with exact stick-slip: a kick of the
    /// half-step velocities by `kick.dt` (forces at the current positions), then a drift of the
    /// positions by `kick.drift`. Returns whether the state changed: if not (all masses at rest
    /// before and after), further sub-steps with the same loads would not change it either.
    #[inline(always)]
    fn sub_step<const STRIBECK: bool>(&self, m: &mut Masses, kick: &Kick) -> bool {
        let (fx, fy) = self.forces(m, kick.loads);
        let a = self.leg::<STRIBECK>(m, 0, fx[0], fy[0], kick);
        let b = self.leg::<STRIBECK>(m, 1, fx[1], fy[1], kick);
        let c = self.leg::<STRIBECK>(m, 2, fx[2], fy[2], kick);
        (a | b | c) & CHANGED != 0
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
            return if m.v[i][0] != 0.0 || m.v[i][1] != 0.0 { CHANGED } else { 0 };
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
        let neg_mag =
            if STRIBECK { -(self.mu_stribeck(speed) * ld.normal[i] / speed) } else { kick.neg_kinetic0[i] / speed };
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
        CHANGED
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
        CHANGED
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
    fn break_away(
        &self,
        m: &mut Masses,
        i: usize,
        f_x: f64,
        f_y: f64,
        f2: f64,
        prev: f64,
        ld: &StepLoads,
        dt: f64,
        avail: f64,
    ) {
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
        if delta.is_nan() || delta.abs() > 4.0 * TAU {
            // Only from a state fmi2DeSerializeFMUstate took as given (a huge or non-finite
            // theta): wrap in one operation, as the loops below would never end (fuzzing finding).
            delta = (delta + PI).rem_euclid(TAU) - PI;
        }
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
            stuck: std::array::from_fn(|i| match self.uses_events() {
                true => self.modes[i] == LegMode::Stuck,
                false => !self.lifted[i] && self.vx[i] == 0.0 && self.vy[i] == 0.0,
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
mod tests;

#[cfg(test)]
mod hybrid_tests;

//! Co-Simulation on the hybrid model (hybrid.rs): classical RK4 on `derivatives_of` between
//! events, each event located inside the internal step by root finding on the same event
//! indicators, and the same `update_modes` applied there.
//!
//! Why RK4 at a step 10-20x the leapfrog's: the leapfrog needed 5e-7 s for its first-order errors
//! at every stick-slip transition, not for the base's stiffness (omega_n dt = 0.014 there). With
//! the transitions located, the dynamics between events are smooth and RK4's error per step is
//! (omega_n dt)^5/120 relative: at dt = 1e-5 s (omega_n ~ 3e4 rad/s) about 2e-7 of the
//! vibration amplitude per step (docs/performance.md measures the result against the converged
//! reference).

use super::hybrid::{LegMode, State};
use super::{ActuatorLoads, AdvanceReport, Platform};

/// Events located in one communication step before the rest of it is stepped without location
/// (a guard against an endless chatter of events; never reached in the scenarios).
const MAX_EVENTS_PER_STEP: usize = 100_000;
/// An event is located to this fraction of the internal step.
const TIME_TOLERANCE: f64 = 1e-10;
/// The largest turn of a sliding leg's velocity in one RK4 step, rad (RK4's error in the turn:
/// about MAX_TURN^5/120 relative), and the shortest step that limit makes, as a fraction of
/// `event_step`.
const MAX_TURN: f64 = 0.2;
const MIN_SPAN: f64 = 1e-6;
/// Root-finding iterations per event (Illinois; bisection where it stalls).
const MAX_ITERATIONS: usize = 80;

/// What the caller knows of how the loads change over a step (for the at-rest exit).
#[derive(Clone, Copy, Debug)]
pub enum LoadChange {
    /// Constant over the step.
    Held,
    /// Each component moves at most this much from its value at the step start (non-negative).
    Bounded(ActuatorLoads),
    /// Anything.
    Unknown,
}

/// The start of an RK4 step: state, its derivative, and its time into the communication step.
struct Start {
    x: State,
    k1: State,
    t: f64,
}

impl Platform {
    /// The hybrid integrator is selected (parameter `event_step` > 0).
    pub fn uses_events(&self) -> bool {
        self.params.event_step > 0.0
    }

    /// The longest internal step `advance` takes: `event_step` if the hybrid integrator is
    /// selected, else `solver_step`.
    pub fn internal_step(&self) -> f64 {
        if self.uses_events() {
            self.params.event_step
        } else {
            self.params.solver_step
        }
    }

    /// Advances by `h` with the loads `loads_at(s)` at `s` seconds into the step (`held`: they
    /// do not change over it), in n = ceil(h/event_step) RK4 steps, each cut at the events
    /// located inside it.
    pub fn advance_events(
        &mut self,
        loads_at: &impl Fn(f64) -> ActuatorLoads,
        change: LoadChange,
        h: f64,
    ) -> AdvanceReport {
        let held = matches!(change, LoadChange::Held);
        // The loads may have jumped at the communication point: an event iteration there.
        let first = self.update_modes(&loads_at(0.0));
        let mut report = AdvanceReport {
            lifted_any: self.modes.contains(&LegMode::Lifted),
            new_lift_off: first.lift_off.contains(&true),
            ..AdvanceReport::default()
        };
        if h.is_nan() || h <= 0.0 {
            self.finish_events(&loads_at(0.0), first.state_changed);
            return report;
        }
        if let LoadChange::Bounded(deviation) = change {
            if self.stays_stuck(&loads_at(0.0), &deviation) {
                self.finish_events(&loads_at(h), first.state_changed);
                return report;
            }
        }
        let n = (h / self.params.event_step * (1.0 - 1e-12)).ceil().max(1.0) as u64;
        let dt = h / n as f64;
        let (mut t, mut events, mut moved) = (0.0, 0, first.state_changed);
        'steps: for k in 1..=n {
            let end = if k == n { h } else { k as f64 * dt };
            while t < end {
                if held && self.at_rest(&loads_at(t)) {
                    // Every leg held with margin under constant loads: a fixed point.
                    break 'steps;
                }
                moved = true;
                let x0 = self.state();
                self.anchor_step(&x0, &loads_at(t), end - t);
                let start = Start { x: x0, k1: self.derivatives_of(&x0, &loads_at(t)), t };
                let span = self.rotation_limited(&x0, &start.k1, end - t, dt);
                let (x1, z1) = self.rk4(&start, span, loads_at);
                report.rk4_steps += 1;
                if events >= MAX_EVENTS_PER_STEP || !self.due(&z1).contains(&true) {
                    self.set_state(&x1);
                    t = if span >= end - t { end } else { t + span };
                    continue;
                }
                let (s, x, due) = self.locate(&start, span, x1, &z1, loads_at);
                self.set_state(&x);
                t = if s >= end - t { end } else { t + s };
                events += 1;
                report.events += 1;
                // A sliding leg found reversing stops here (its residual speed is the location error).
                let stopping = std::array::from_fn(|i| due[2 * i] && self.modes[i] == LegMode::Sliding);
                let change = self.update_modes_stopping(&loads_at(t), stopping);
                report.lifted_any |= self.modes.contains(&LegMode::Lifted);
                report.new_lift_off |= change.lift_off.contains(&true);
            }
        }
        self.frozen = [false; 3];
        self.finish_events(&loads_at(h), moved);
        report
    }

    /// Anchors each sliding leg for the RK4 step of up to `span` from state `x0`. A fast leg
    /// (friction could not stop it within the step: M |v| >= span mu N) keeps the exact Coulomb
    /// law, anchored at its velocity. A slow one (just broken away, or about to stop) has its
    /// velocity's direction locked to the force by friction within M |v| / (mu N) seconds, too
    /// fast for an explicit step: its friction direction is frozen for the step at that of
    /// M v + span F (the implicit Coulomb step's), so the step stays smooth and a stop shows as
    /// the velocity along it crossing zero. The error is the turn of that direction within the
    /// step, which follows the slow turn of the force.
    fn anchor_step(&mut self, x0: &State, loads: &ActuatorLoads, span: f64) {
        let lf = self.leg_forces(x0, loads);
        for i in 0..3 {
            self.frozen[i] = false;
            if self.modes[i] != LegMode::Sliding {
                continue;
            }
            let (vx, vy) = (x0[4 * i + 2], x0[4 * i + 3]);
            let speed = (vx * vx + vy * vy).sqrt();
            let m = self.masses[i];
            let limit = span * self.mu_kinetic(speed) * lf.normal[i].max(0.0);
            let (wx, wy) = (m * vx + span * lf.f[i][0], m * vy + span * lf.f[i][1]);
            let w = (wx * wx + wy * wy).sqrt();
            if m * speed < limit && w > 0.0 {
                self.frozen[i] = true;
                self.slide_dir[i] = [wx / w, wy / w];
                self.slide_speed[i] = speed;
            } else {
                self.anchor(i);
            }
        }
    }

    /// All legs stuck with |F_i| < mu_s N_i: nothing moves while the loads stay.
    fn at_rest(&self, loads: &ActuatorLoads) -> bool {
        if self.modes != [LegMode::Stuck; 3] {
            return false;
        }
        let z = self.indicators_of(&self.state(), loads);
        (0..3).all(|i| z[2 * i] > 0.0 && z[2 * i + 1] >= 0.0)
    }

    /// Every leg stuck now and provably for the whole step, whatever the loads do within
    /// `deviation` of `loads`. With all legs stuck the state is frozen, so leg i's holding force
    /// changes only by its actuator share: |F_i(s)| <= |F_i(0)| + dF_i, dF_i = |w_di| df_xd +
    /// |w_ei| df_xe (w the barycentric weights, df the deviations). The balance's right-hand side
    /// moves by at most r = (df_zd + df_ze, d (df_zd + df_ze), h_o (df_xd + df_xe) + dn_yd +
    /// dn_ye), so N_i(s) >= N_i(0) - dN_i, dN_i = sum_j |inv(B)_ij| r_j. The bound: if
    /// |F_i(0)| + dF_i < mu_s (N_i(0) - dN_i) for every leg, none can break loose or lift.
    fn stays_stuck(&self, loads: &ActuatorLoads, deviation: &ActuatorLoads) -> bool {
        if self.modes != [LegMode::Stuck; 3] {
            return false;
        }
        let lf = self.leg_forces(&self.state(), loads);
        let (dd, de) = (&deviation.d, &deviation.e);
        let dz = dd.f_z.abs() + de.f_z.abs();
        let p = &self.params;
        let drhs = [
            dz,
            p.motor_offset.abs() * dz,
            p.axis_height * (dd.f_x.abs() + de.f_x.abs()) + dd.n_y.abs() + de.n_y.abs(),
        ];
        (0..3).all(|i| {
            let [fx, fy] = lf.f[i];
            let df = self.share_d[i].abs() * dd.f_x.abs() + self.share_e[i].abs() * de.f_x.abs();
            let dn: f64 = (0..3).map(|j| self.balance_inv[i][j].abs() * drhs[j]).sum();
            let n_low = lf.normal[i] - dn;
            n_low >= 0.0 && (fx * fx + fy * fy).sqrt() + df < p.mu_s * n_low
        })
    }

    /// The outputs' fields after a hybrid step (the leapfrog's `outputs` reads them).
    fn finish_events(&mut self, loads: &ActuatorLoads, moved: bool) {
        let o = self.outputs_from_state(loads);
        (self.normal, self.friction, self.lifted) = (o.normal, o.friction, o.lifted);
        self.previous = None;
        if moved {
            self.update_theta();
        }
    }

    /// Classical RK4 over `s` from state `x0` at `t` into the step, modes fixed; with the end
    /// state, the event indicators there. A sliding leg's indicator is the smallest velocity along
    /// its anchor over the end state and the last stage's (x0 + s k3, the midpoint rule's
    /// prediction): past a stop, Coulomb friction flips with the velocity in the stages and the
    /// end state alone can miss the reversal; the stage sees it, to the midpoint rule's O(s^3).
    fn rk4(&self, start: &Start, s: f64, loads_at: &impl Fn(f64) -> ActuatorLoads) -> (State, [f64; 6]) {
        let (x0, k1, t) = (&start.x, start.k1, start.t);
        let (lm, l1) = (loads_at(t + 0.5 * s), loads_at(t + s));
        let add = |a: &State, k: &State, c: f64| -> State { std::array::from_fn(|j| a[j] + c * k[j]) };
        let k2 = self.derivatives_of(&add(x0, &k1, 0.5 * s), &lm);
        let k3 = self.derivatives_of(&add(x0, &k2, 0.5 * s), &lm);
        let last_stage = add(x0, &k3, s);
        let k4 = self.derivatives_of(&last_stage, &l1);
        let x: State = std::array::from_fn(|j| x0[j] + s / 6.0 * (k1[j] + 2.0 * (k2[j] + k3[j]) + k4[j]));
        let z = self.indicators_of(&x, &l1);
        (x, z)
    }

    /// `span` shortened so that no sliding leg's velocity turns by more than `MAX_TURN` rad in
    /// it (at the rate |a x v|/|v|^2 of the step start), but not below `MIN_SPAN` of `dt`. Where
    /// a leg's speed passes close to zero without stopping (its force beats friction), Coulomb
    /// friction swings round within |v|/|a| seconds; RK4 must resolve that swing, or it makes an
    /// error of order |a| dt in the velocity at every such passage (first order in dt).
    fn rotation_limited(&self, x0: &State, k1: &State, span: f64, dt: f64) -> f64 {
        let mut limit = span;
        for i in 0..3 {
            if self.modes[i] != LegMode::Sliding || self.frozen[i] {
                continue;
            }
            let (vx, vy, ax, ay) = (x0[4 * i + 2], x0[4 * i + 3], k1[4 * i + 2], k1[4 * i + 3]);
            let turn_rate = (ax * vy - ay * vx).abs() / (vx * vx + vy * vy);
            if turn_rate * limit > MAX_TURN {
                limit = MAX_TURN / turn_rate;
            }
        }
        limit.max(MIN_SPAN * dt).min(span)
    }

    /// Which indicators say a mode change is due (the boundary cases as `update_modes` decides
    /// them: a stuck leg at exactly mu_s N_i and a leg at exactly N_i = 0 stay).
    fn due(&self, z: &[f64; 6]) -> [bool; 6] {
        std::array::from_fn(|j| {
            let mode = self.modes[j / 2];
            match (mode, j % 2) {
                (LegMode::Stuck, 0) => z[j] < 0.0,
                (LegMode::Sliding, 0) => z[j] <= 0.0,
                (LegMode::Lifted, 0) => false,
                (LegMode::Lifted, _) => z[j] >= 0.0,
                (_, _) => z[j] < 0.0,
            }
        })
    }

    /// Indicator `j` signed so that it decreases through 0 where its event is due.
    fn margin(&self, z: &[f64; 6], j: usize) -> f64 {
        if j % 2 == 1 && self.modes[j / 2] == LegMode::Lifted {
            -z[j]
        } else {
            z[j]
        }
    }

    /// The earliest event in (0, s]: the state just past it and its time into the RK4 step.
    /// Illinois regula falsi on the smallest margin of the indicators found due, bracketed by
    /// whether any indicator is due (so the bracket stays valid whatever the proposals).
    fn locate(
        &self,
        start: &Start,
        s: f64,
        x_end: State,
        z_end: &[f64; 6],
        loads_at: &impl Fn(f64) -> ActuatorLoads,
    ) -> (f64, State, [bool; 6]) {
        let mut due = self.due(z_end);
        let smallest = |z: &[f64; 6], due: &[bool; 6]| {
            (0..6).filter(|&j| due[j]).map(|j| self.margin(z, j)).fold(f64::INFINITY, f64::min)
        };
        let z0 = self.indicators_of(&start.x, &loads_at(start.t));
        let mut due_hi = due;
        let (mut lo, mut hi) = (0.0, s);
        let (mut g_lo, mut g_hi) = (smallest(&z0, &due), smallest(z_end, &due));
        let mut x_hi = x_end;
        let mut last_side = 0i8;
        for _ in 0..MAX_ITERATIONS {
            let w = hi - lo;
            if w <= TIME_TOLERANCE * s {
                break;
            }
            let guess = if g_lo > 0.0 && g_hi <= 0.0 { lo + w * g_lo / (g_lo - g_hi) } else { lo + 0.5 * w };
            let sigma = guess.clamp(lo + 1e-3 * w, hi - 1e-3 * w);
            let (x, z) = self.rk4(start, sigma, loads_at);
            let now_due = self.due(&z);
            if now_due.contains(&true) {
                for j in 0..6 {
                    due[j] |= now_due[j];
                }
                (hi, x_hi, g_hi, due_hi) = (sigma, x, smallest(&z, &due), now_due);
                if last_side == 1 {
                    g_lo *= 0.5;
                }
                last_side = 1;
            } else {
                (lo, g_lo) = (sigma, smallest(&z, &due));
                if last_side == -1 {
                    g_hi *= 0.5;
                }
                last_side = -1;
            }
        }
        (hi, x_hi, due_hi)
    }
}

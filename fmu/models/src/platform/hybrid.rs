//! The Platform as the hybrid system it is: per leg a discrete mode (stuck, sliding, lifted),
//! continuous base dynamics in each mode (eqs 4-5), and the event functions at which a mode
//! changes. Co-Simulation (`Platform::advance_events`, event_step.rs) and Model Exchange use these
//! same functions, so the two interfaces cannot drift apart.
//!
//! API (the contract with the Model Exchange interface):
//! - `LegMode` per leg, changed only by `update_modes` (ME: Event Mode; CS: at a located event).
//! - `CONTINUOUS_STATES` = 12: per leg i, `x[4i..4i+4]` = q_x, q_y, v_x, v_y, the leg mass's
//!   displacement from its start position and its velocity, inertial frame.
//!   `continuous_states`, `set_continuous_states`.
//! - `state_derivatives(loads, dx)`: eq (5) in the current modes with the actuator loads of eq (2).
//! - `EVENT_INDICATORS` = 6: per leg i, `z[2i]` the friction indicator and `z[2i+1]` = N_i:
//!   - stuck: mu_s N_i - |F_i| (F_i the force static friction must hold); stick-to-slip below 0;
//!   - sliding: v_i . u_i (+ STOP_BAND in Model Exchange), with v_i . u_i the velocity along the
//!     unit direction u_i it had at the last mode update (the anchor); slip-to-stick when it
//!     reaches 0 (see below);
//!   - lifted: 1 (no friction event);
//!   - N_i (quasi-static, docs/paper-reading.md section 3): lift-off when it goes below 0,
//!     touch-down when it comes back to >= 0.
//! - `update_modes(loads) -> ModeChange`: re-decides every leg's mode from the state and loads.
//! - `outputs_from_state(loads)`: pose, rates, normal and friction forces, stuck/lifted flags.
//!
//! Slip-to-stick in 2-D: a sliding leg's velocity under Coulomb friction does not pass through
//! zero along a line; it shrinks to zero in finite time while its direction may turn. Its speed
//! |v| only touches zero (no sign change), so the indicator is the velocity's component along the
//! anchor u_i (v/|v| at the last update): it crosses zero linearly where the leg stops. It also
//! crosses zero if the velocity turns by 90 degrees without stopping; `update_modes` tells the
//! two apart by the speed left (a stop leaves at most `STOP_FRACTION` of the anchor speed, or
//! `STOP_FLOOR`) and in the second case only re-anchors u_i. The CS integrator re-anchors at
//! every internal step and limits each step to a small turn of a sliding leg's velocity
//! (event_step.rs, `anchor_step`, `rotation_limited`), so there a crossing is always a stop.
//! Beyond a stop (v . u_i <= 0) the sliding mode's field keeps friction along -u_i, so that
//! the state and the indicator pass the event smoothly for the root finder.
//! Model Exchange declares the stop at v . u_i = -STOP_BAND rather than at 0 (1e-9 m/s, far below
//! the legs' mm/s vibration): a leg that breaks away starts sliding at v = 0 with its anchor along
//! the force, so an indicator v . u_i would start at exactly 0, and a variable-step importer
//! (FMPy's CVode) takes 0 -> positive as a crossing, an event at every step (some 150k events in
//! 0.6 ms). With the band a fresh slide starts at +STOP_BAND, strictly inside its mode. The CS
//! integrator re-anchors a fresh slide before its first step (`anchor_step`), so it needs no
//! band, and keeps none: its results stay those of issue 23.
//! Model Exchange only, a numerical device like the CS integrator's frozen direction: below
//! `SLOW_SPEED` a sliding leg's friction keeps the direction of its anchor (-u_i, exact magnitude
//! mu N_i) instead of -v/|v|. Near v = 0 the exact law's direction turns at a rate mu N/(M |v|),
//! unbounded: an implicit solver's corrector has no solution once friction could stop the leg
//! within the step, and CVode accepted metres per second there. A leg enters the band (anchored
//! at its velocity) when its speed falls below SLOW_SPEED or when it breaks away (anchored along
//! F_i), and leaves it above 2 SLOW_SPEED (the hysteresis keeps the indicator away from 0 after
//! the event); its friction indicator is the smaller of the stop indicator and the distance to
//! the band's edge. A leg in the band that reverses along its anchor stops (its speed left is
//! below 2 SLOW_SPEED). `start_model_exchange` selects this; Co-Simulation never sets it.
//! A stopped leg sticks if |F_i| <= mu_s N_i; otherwise it breaks away at once along F_i with
//! kinetic friction (mode sliding at v = 0, anchor F_i/|F_i|). Friction is exact Coulomb
//! (Stribeck optional), never regularised.

use super::statics::balance_rhs;
use super::{mat_vec, ActuatorLoads, Platform, PlatformOutputs, SPRINGS};
use serde::{Deserialize, Serialize};

/// Per leg, changed only at an event (Model Exchange: Event Mode; Co-Simulation: at a located event).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum LegMode {
    /// In contact and at rest, held by static friction (v = 0, q fixed).
    #[default]
    Stuck,
    /// In contact and sliding against kinetic friction (possibly at v = 0 just after break-away).
    Sliding,
    /// N_i < 0: off the floor, no friction.
    Lifted,
}

/// What `update_modes` changed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ModeChange {
    /// Some leg's mode changed.
    pub modes_changed: bool,
    /// Some continuous state jumped (a stopping leg's residual velocity set to 0).
    pub state_changed: bool,
    /// Legs that lifted off / touched down at this update (for the log).
    pub lift_off: [bool; 3],
    pub touch_down: [bool; 3],
}

/// A velocity reversal is a stop if the speed left is at most this fraction of the anchor speed.
const STOP_FRACTION: f64 = 1e-3;
/// ... or at most this speed, m/s (after a break-away the anchor speed is 0).
const STOP_FLOOR: f64 = 1e-9;
/// Model Exchange's slip-to-stick band, m/s: a sliding leg stops where its velocity along the
/// anchor reaches -STOP_BAND (see the module comment).
pub(crate) const STOP_BAND: f64 = 1e-9;

/// Model Exchange: below this speed, m/s, a sliding leg's friction direction is its anchor's
/// (see the module comment); 1 um/s, where the exact law's turn rate mu g/|v| is ~4e6 1/s.
const SLOW_SPEED: f64 = 1e-6;

/// The 12 continuous states (see the module comment).
pub type State = [f64; 12];

/// The non-friction force on each leg mass and the raw normal forces at one instant.
pub(super) struct LegForces {
    /// Actuator share + springs + dashpots (eq 5), inertial, N.
    pub f: [[f64; 2]; 3],
    /// Quasi-static N_i, N; negative = that leg lifts.
    pub normal: [f64; 3],
}

impl Platform {
    pub const CONTINUOUS_STATES: usize = 12;
    pub const EVENT_INDICATORS: usize = 6;

    /// The legs' modes.
    pub fn modes(&self) -> [LegMode; 3] {
        self.modes
    }

    pub(super) fn state(&self) -> State {
        std::array::from_fn(|k| {
            let i = k / 4;
            [self.qx[i], self.qy[i], self.vx[i], self.vy[i]][k % 4]
        })
    }

    pub(super) fn set_state(&mut self, x: &State) {
        for i in 0..3 {
            [self.qx[i], self.qy[i], self.vx[i], self.vy[i]] = [x[4 * i], x[4 * i + 1], x[4 * i + 2], x[4 * i + 3]];
        }
    }

    /// Copies the 12 continuous states into `x` (at least 12 long): each leg's displacement from
    /// its start position, and its velocity. Displacements, not positions: the base's springs act
    /// on nm differences of cm-sized positions, which an importer's error control relative to
    /// the positions (rtol |q| ~ 1e-8 m at rtol = 1e-6) cannot resolve.
    pub fn continuous_states(&self, x: &mut [f64]) {
        let s = self.state();
        for i in 0..3 {
            x[4 * i] = s[4 * i] - self.origin[i][0];
            x[4 * i + 1] = s[4 * i + 1] - self.origin[i][1];
            x[4 * i + 2..4 * i + 4].copy_from_slice(&s[4 * i + 2..4 * i + 4]);
        }
    }

    /// Sets the 12 continuous states (as `continuous_states` gives them) and follows the pose's
    /// unwrapped angle.
    pub fn set_continuous_states(&mut self, x: &[f64]) {
        let s: State = std::array::from_fn(|k| match k % 4 {
            0 => x[k] + self.origin[k / 4][0],
            1 => x[k] + self.origin[k / 4][1],
            _ => x[k],
        });
        self.set_state(&s);
        self.update_theta();
    }

    /// (sin, cos) of the leg triangle's rotation in state `x`: S/r, C/r of the Procrustes sums.
    pub(super) fn rotation_of(&self, x: &State) -> (f64, f64) {
        let mx = (x[0] + x[4] + x[8]) / 3.0;
        let my = (x[1] + x[5] + x[9]) / 3.0;
        let (mut s, mut c) = (0.0, 0.0);
        for (i, b) in self.body.iter().enumerate() {
            let (px, py) = (x[4 * i] - mx, x[4 * i + 1] - my);
            s += b[0] * py - b[1] * px;
            c += b[0] * px + b[1] * py;
        }
        let r = (s * s + c * c).sqrt();
        if r > 0.0 && r.is_finite() {
            (s / r, c / r)
        } else {
            (0.0, 1.0)
        }
    }

    /// Eq (5) without friction, and the quasi-static N_i: the actuators' horizontal forces shared
    /// with barycentric weights and rotated by the triangle's current angle, plus the springs and
    /// dashpots of the lumped base (small strain: k/(2L^2) (|d|^2 - L^2) d, rigid-rotation invariant).
    pub(super) fn leg_forces(&self, x: &State, loads: &ActuatorLoads) -> LegForces {
        let (s, c) = self.rotation_of(x);
        let mut f: [[f64; 2]; 3] = std::array::from_fn(|i| {
            let fx = self.share_d[i] * loads.d.f_x + self.share_e[i] * loads.e.f_x;
            [c * fx, s * fx]
        });
        for (k, &(i, j)) in SPRINGS.iter().enumerate() {
            let (dx, dy) = (x[4 * j] - x[4 * i], x[4 * j + 1] - x[4 * i + 1]);
            let (dvx, dvy) = (x[4 * j + 2] - x[4 * i + 2], x[4 * j + 3] - x[4 * i + 3]);
            let t =
                self.spring_coef * (dx * dx + dy * dy - self.rest_len2) + self.damper_coef[k] * (dvx * dx + dvy * dy);
            f[i][0] += t * dx;
            f[i][1] += t * dy;
            f[j][0] -= t * dx;
            f[j][1] -= t * dy;
        }
        LegForces { f, normal: mat_vec(&self.balance_inv, &balance_rhs(&self.params, loads)) }
    }

    /// The friction force on leg `i` in its mode, given its non-friction force `f` and raw `normal`.
    #[inline(always)]
    fn friction_of(&self, i: usize, x: &State, f: [f64; 2], normal: f64) -> [f64; 2] {
        match self.modes[i] {
            LegMode::Lifted => [0.0, 0.0],
            LegMode::Stuck => [-f[0], -f[1]],
            LegMode::Sliding => {
                let n = normal.max(0.0);
                let (vx, vy) = (x[4 * i + 2], x[4 * i + 3]);
                let speed = (vx * vx + vy * vy).sqrt();
                let dir = self.slide_dir[i];
                if !self.frozen[i] && !self.slow[i] && vx * dir[0] + vy * dir[1] > 0.0 {
                    let k = -self.mu_kinetic(speed) * n / speed;
                    [k * vx, k * vy]
                } else {
                    // Just broken away (v = 0): kinetic friction against the anchor, the break-away
                    // force's direction. Past a stop (v . u_i <= 0, beyond the mode's domain): the
                    // same, so that the state and the indicator go on smoothly through the event
                    // instead of friction flipping with the velocity. Frozen: see `anchor_step`.
                    let k = -self.mu_kinetic(speed) * n;
                    [k * dir[0], k * dir[1]]
                }
            }
        }
    }

    /// dx/dt of state `x` in the current modes under `loads` (eqs 4-5): a stuck leg does not move.
    pub(super) fn derivatives_of(&self, x: &State, loads: &ActuatorLoads) -> State {
        let lf = self.leg_forces(x, loads);
        let mut dx = [0.0; 12];
        for i in 0..3 {
            if self.modes[i] == LegMode::Stuck {
                continue;
            }
            let fr = self.friction_of(i, x, lf.f[i], lf.normal[i]);
            let inv_m = self.inv_masses[i];
            dx[4 * i] = x[4 * i + 2];
            dx[4 * i + 1] = x[4 * i + 3];
            dx[4 * i + 2] = (lf.f[i][0] + fr[0]) * inv_m;
            dx[4 * i + 3] = (lf.f[i][1] + fr[1]) * inv_m;
        }
        dx
    }

    /// dx/dt in the current modes with the actuator loads at this instant (eqs 4-5; eq 2's loads).
    pub fn state_derivatives(&self, loads: &ActuatorLoads, dx: &mut [f64]) {
        dx[..12].copy_from_slice(&self.derivatives_of(&self.state(), loads));
    }

    /// The event indicators of state `x` (see the module comment).
    pub(super) fn indicators_of(&self, x: &State, loads: &ActuatorLoads) -> [f64; 6] {
        let lf = self.leg_forces(x, loads);
        let mut z = [0.0; 6];
        for i in 0..3 {
            z[2 * i] = match self.modes[i] {
                LegMode::Stuck => {
                    let [fx, fy] = lf.f[i];
                    self.params.mu_s * lf.normal[i] - (fx * fx + fy * fy).sqrt()
                }
                LegMode::Sliding => {
                    let (vx, vy) = (x[4 * i + 2], x[4 * i + 3]);
                    let stop = vx * self.slide_dir[i][0] + vy * self.slide_dir[i][1] + self.stop_band();
                    match self.model_exchange {
                        false => stop,
                        true => {
                            let speed = (vx * vx + vy * vy).sqrt();
                            let band = if self.slow[i] { 2.0 * SLOW_SPEED - speed } else { speed - SLOW_SPEED };
                            stop.min(band)
                        }
                    }
                }
                LegMode::Lifted => 1.0,
            };
            z[2 * i + 1] = lf.normal[i];
        }
        z
    }

    /// Event indicators in the current modes: a zero crossing means a mode change is due
    /// (stuck: mu_s N_i - |holding force|; sliding: the velocity along its anchor plus the stop
    /// band; contact: N_i).
    pub fn event_indicators(&self, loads: &ActuatorLoads, z: &mut [f64]) {
        z[..6].copy_from_slice(&self.indicators_of(&self.state(), loads));
    }

    /// Sets leg `i`'s anchor to its current velocity (sliding legs that move only).
    pub(super) fn anchor(&mut self, i: usize) {
        let (vx, vy) = (self.vx[i], self.vy[i]);
        let speed = (vx * vx + vy * vy).sqrt();
        if speed > 0.0 {
            self.slide_dir[i] = [vx / speed, vy / speed];
            self.slide_speed[i] = speed;
        }
    }

    /// Re-anchors every sliding leg that moves (no mode or state change).
    pub fn anchor_sliding(&mut self) {
        for i in 0..3 {
            if self.modes[i] == LegMode::Sliding {
                self.anchor(i);
            }
        }
    }

    /// Where a sliding leg's velocity along its anchor counts as reversed: -STOP_BAND in Model
    /// Exchange, 0 in Co-Simulation (see the module comment).
    #[inline(always)]
    fn stop_band(&self) -> f64 {
        if self.model_exchange {
            STOP_BAND
        } else {
            0.0
        }
    }

    /// Selects Model Exchange's treatment of slow sliding legs (see the module comment) and
    /// decides the modes at the start.
    pub fn start_model_exchange(&mut self, loads: &ActuatorLoads) -> ModeChange {
        self.model_exchange = true;
        self.frozen = [false; 3];
        self.update_modes(loads)
    }

    /// Event update: re-decides each leg's mode from the current state and loads (zeroing a
    /// velocity that sticks); reports whether a mode or a state changed and what to log.
    pub fn update_modes(&mut self, loads: &ActuatorLoads) -> ModeChange {
        self.update_modes_stopping(loads, [false; 3])
    }

    /// `update_modes`, with the sliding legs in `stopping` taken as stopped (the CS integrator
    /// located their velocity reversal).
    #[allow(clippy::needless_range_loop)]
    pub(super) fn update_modes_stopping(&mut self, loads: &ActuatorLoads, stopping: [bool; 3]) -> ModeChange {
        let x = self.state();
        let lf = self.leg_forces(&x, loads);
        let mut change = ModeChange::default();
        for i in 0..3 {
            let old = self.modes[i];
            if lf.normal[i] < 0.0 {
                self.modes[i] = LegMode::Lifted;
                self.slow[i] = false;
                change.lift_off[i] = old != LegMode::Lifted;
                change.modes_changed |= change.lift_off[i];
                continue;
            }
            let (vx, vy) = (self.vx[i], self.vy[i]);
            let speed = (vx * vx + vy * vy).sqrt();
            let stop = match old {
                LegMode::Lifted => {
                    change.touch_down[i] = true;
                    speed == 0.0
                }
                LegMode::Stuck => true,
                LegMode::Sliding => {
                    let along = vx * self.slide_dir[i][0] + vy * self.slide_dir[i][1];
                    let slow = self.slow[i] || speed <= (STOP_FRACTION * self.slide_speed[i]).max(STOP_FLOOR);
                    speed == 0.0 || stopping[i] || (along + self.stop_band() <= 0.0 && slow)
                }
            };
            if !stop {
                // Moving on (sliding, or touching down while moving): anchor at the velocity now.
                self.modes[i] = LegMode::Sliding;
                self.anchor(i);
                let threshold = if self.slow[i] { 2.0 * SLOW_SPEED } else { SLOW_SPEED };
                self.slow[i] = self.model_exchange && speed < threshold;
            } else {
                // At rest (or stopping): static friction holds it, or it breaks away along F_i.
                if speed > 0.0 {
                    (self.vx[i], self.vy[i]) = (0.0, 0.0);
                    change.state_changed = true;
                }
                let [fx, fy] = lf.f[i];
                let f2 = fx * fx + fy * fy;
                let hold = self.params.mu_s * lf.normal[i];
                // Model Exchange: a stuck leg whose indicator reached exactly 0 breaks away (the
                // importer may locate the root there; staying stuck would leave the indicator at
                // 0, then negative, with no further crossing to report).
                let at_limit_breaks = self.model_exchange && old == LegMode::Stuck;
                if f2 < hold * hold || (f2 == hold * hold && !at_limit_breaks) {
                    self.modes[i] = LegMode::Stuck;
                    self.slow[i] = false;
                } else {
                    self.modes[i] = LegMode::Sliding;
                    let fm = f2.sqrt();
                    self.slide_dir[i] = [fx / fm, fy / fm];
                    self.slide_speed[i] = 0.0;
                    self.slow[i] = self.model_exchange;
                }
            }
            change.modes_changed |= self.modes[i] != old;
        }
        change
    }

    /// Outputs (pose, rates, normal and friction forces, stuck/lifted flags) from the state.
    pub fn outputs_from_state(&self, loads: &ActuatorLoads) -> PlatformOutputs {
        let x = self.state();
        let lf = self.leg_forces(&x, loads);
        let mut o = self.outputs();
        for i in 0..3 {
            o.normal[i] = lf.normal[i].max(0.0);
            o.friction[i] = self.friction_of(i, &x, lf.f[i], lf.normal[i]);
            o.stuck[i] = self.modes[i] == LegMode::Stuck;
            o.lifted[i] = self.modes[i] == LegMode::Lifted;
        }
        o
    }
}

//! Model Exchange for the position controller: the integrals (and the phase law's low-pass) as
//! continuous states, and the law's switches as modes decided at events from the signs of
//! switching functions, held in between. The equations are the Co-Simulation ones
//! (`PositionController::law`, `phase_control::law`), evaluated in the held modes.
//!
//! Modes and what ends them (switching function, in `POSITION_INDICATORS` order):
//! - eq (11)'s theta gains, by the sign of e_theta (0); only while the `_pos` and `_neg` gains
//!   differ, else the function is held at 1 (the branch cannot change the law);
//! - a speed magnitude above omega_max (1) or below omega_min (2), and with it conditional
//!   integration of e_x, which also needs e_x's sign (3), read only while a limit is active;
//! - the phase law's cap of w_c until the phase locks: |phase error| - lock_tol (4) and
//!   w_c - omega_hold (5);
//! - the phase law's branch of wrap(psi_ref - psi) (6);
//! - the phase offset at +-psi_max (7), and e_theta's sign (8) while it is, for conditional
//!   integration of int(e_theta).
//!
//! A function that cannot change a mode is held at 1, so that a quantity resting at 0 (e_x or
//! e_theta of a loop at rest) gives no events. Beyond the paper (docs/assumptions.md): a held
//! conditional integration is released only `LIMIT_RELEASE_BAND` (`OFFSET_RELEASE_BAND`) inside
//! its limit, as the SpeedController's, so the integral does not slide along the limit by
//! switching at every instant; and the phase error's branch is kept until |error| reaches
//! pi + `WRAP_OVERLAP`, where the phase law's Delta is at +-delta_max on both branches, so a
//! new branch starts well inside (-pi, pi).

use super::{MotorAngles, PositionController, PositionControllerInputs, LAW_PHASE};
use crate::phase_control;
use crate::switching::{sign, sign_after_event};
use serde::{Deserialize, Serialize};
use std::f64::consts::{PI, TAU};

/// The event indicators' names, in the order of `PositionController::switching_functions`.
pub const POSITION_INDICATORS: [&str; 9] = [
    "theta_gain_indicator",
    "upper_limit_indicator",
    "lower_limit_indicator",
    "e_x_indicator",
    "lock_indicator",
    "hold_indicator",
    "wrap_indicator",
    "phase_offset_indicator",
    "e_theta_indicator",
];

/// How close to 0 a switching function counts as crossed at an event (`sign_after_event`), in
/// its unit: rad, rad/s, rad/s, m, rad, rad/s, rad, rad, rad.
const MARGINS: [f64; 9] = [1e-12, 1e-9, 1e-9, 1e-15, 1e-12, 1e-9, 1e-12, 1e-12, 1e-12];

/// How far inside omega_max (omega_min) a magnitude must come before a held e_x integral runs
/// again, rad/s.
pub const LIMIT_RELEASE_BAND: f64 = 0.1;
/// How far inside psi_max the phase offset must come before a held e_theta integral runs again, rad.
pub const OFFSET_RELEASE_BAND: f64 = 1e-3;
/// How far past pi the phase error's branch is kept, rad.
pub const WRAP_OVERLAP: f64 = 0.1;

/// Model Exchange's discrete state of the position controller: decided at events, held in between.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct PositionControllerModes {
    /// Eq (11) uses the `_pos` theta gains.
    pub theta_positive: bool,
    /// A speed magnitude is above omega_max (below omega_min).
    pub above: bool,
    pub below: bool,
    /// Conditional integration holds int(e_x) (always, where no integral gain is set).
    pub frozen_x: bool,
    /// The phase law caps w_c at omega_hold.
    pub holding: bool,
    /// The phase error is psi_ref - psi - 2 pi `turns`.
    pub turns: f64,
    /// The phase offset is at +-psi_max.
    pub offset_limited: bool,
    /// Conditional integration holds int(e_theta) (always under eq 11).
    pub frozen_theta: bool,
    /// The sign of each switching function after the event.
    pub signs: [f64; 9],
}

/// The law's quantities the switching functions and rates need, from either law.
struct Terms {
    e_x: f64,
    e_theta: f64,
    mag_d: f64,
    mag_e: f64,
    /// The phase law's only (0 under eq 11).
    w_c: f64,
    gap: f64,
    error: f64,
    offset: f64,
}

impl PositionController {
    fn phase_law(&self) -> bool {
        self.params.law == LAW_PHASE
    }

    fn terms(&self, i: &PositionControllerInputs, a: &MotorAngles, modes: Option<&PositionControllerModes>) -> Terms {
        if self.phase_law() {
            let l = phase_control::law(self, i, a, modes);
            Terms {
                e_x: l.e_x,
                e_theta: l.e_theta,
                mag_d: l.mag_d,
                mag_e: l.mag_e,
                w_c: l.w_c,
                gap: l.gap,
                error: l.error,
                offset: l.offset,
            }
        } else {
            let l = self.law(i, modes);
            let (e_x, e_theta, mag_d, mag_e) = (l.e_x, l.e_theta, l.mag_d, l.mag_e);
            Terms { e_x, e_theta, mag_d, mag_e, w_c: 0.0, gap: 0.0, error: 0.0, offset: 0.0 }
        }
    }

    /// Eq (11)'s theta gains depend on e_theta's sign (the branch can change the law).
    fn theta_branches_differ(&self) -> bool {
        let p = &self.params;
        !self.phase_law() && (p.k_theta_d_pos != p.k_theta_d_neg || p.k_theta_e_pos != p.k_theta_e_neg)
    }

    /// The integral gain on e_x of the law in use.
    fn x_integral_gain(&self) -> f64 {
        if self.phase_law() {
            self.params.phase_k_ix
        } else {
            self.params.k_ix
        }
    }

    /// The continuous states: int(e_x), int(e_theta), low-passed e_x and e_theta.
    pub fn continuous_states(&self) -> [f64; 4] {
        let s = &self.state;
        [s.integral_e_x, s.phase.integral_e_theta, s.phase.e_x_filtered, s.phase.e_theta_filtered]
    }

    pub fn set_continuous_states(&mut self, x: &[f64; 4]) {
        let s = &mut self.state;
        [s.integral_e_x, s.phase.integral_e_theta, s.phase.e_x_filtered, s.phase.e_theta_filtered] = *x;
    }

    /// The continuous states' time derivatives in `modes`: the errors, or 0 while conditional
    /// integration holds an integral (as `advance` integrates them over a step), and the
    /// low-pass (e - e_filtered)/filter_tau (phase law, filter_tau > 0).
    pub fn state_rates(
        &self,
        i: &PositionControllerInputs,
        a: &MotorAngles,
        modes: &PositionControllerModes,
    ) -> [f64; 4] {
        let t = self.terms(i, a, Some(modes));
        let run = |frozen: bool, e: f64| if frozen { 0.0 } else { e };
        let tau = self.params.filter_tau;
        let low_pass = |e: f64, y: f64| if self.phase_law() && tau > 0.0 { (e - y) / tau } else { 0.0 };
        let s = &self.state.phase;
        [
            run(modes.frozen_x, t.e_x),
            run(modes.frozen_theta, t.e_theta),
            low_pass(t.e_x, s.e_x_filtered),
            low_pass(t.e_theta, s.e_theta_filtered),
        ]
    }

    /// The switching functions (module doc), in `modes`; each is 1 while it cannot end a mode.
    pub fn switching_functions(
        &self,
        i: &PositionControllerInputs,
        a: &MotorAngles,
        modes: &PositionControllerModes,
    ) -> [f64; 9] {
        let p = &self.params;
        let t = self.terms(i, a, Some(modes));
        let phase = self.phase_law();
        let band = |held: bool, width: f64| if held { width } else { 0.0 };
        let upper = t.mag_d.max(t.mag_e) - (p.omega_max - band(modes.frozen_x && modes.above, LIMIT_RELEASE_BAND));
        let lower = t.mag_d.min(t.mag_e) - (p.omega_min + band(modes.frozen_x && modes.below, LIMIT_RELEASE_BAND));
        let gated = |open: bool, z: f64| if open { z } else { 1.0 };
        let offset_limit = p.psi_max - band(modes.frozen_theta && modes.offset_limited, OFFSET_RELEASE_BAND);
        [
            gated(self.theta_branches_differ(), t.e_theta),
            upper,
            lower,
            gated((modes.above || modes.below) && self.x_integral_gain() != 0.0, t.e_x),
            gated(phase, t.error.abs() - p.lock_tol),
            gated(phase, t.w_c - p.omega_hold),
            gated(phase, PI + WRAP_OVERLAP - t.error.abs()),
            gated(phase, t.offset.abs() - offset_limit),
            gated(phase && modes.offset_limited && p.k_itheta_psi != 0.0, t.e_theta),
        ]
    }

    /// The modes at the start (Model Exchange's initial event): those Co-Simulation's step
    /// would use at these inputs.
    fn initial_modes(&self, i: &PositionControllerInputs, a: &MotorAngles) -> PositionControllerModes {
        let p = &self.params;
        let t = self.terms(i, a, None);
        let above = t.mag_d > p.omega_max || t.mag_e > p.omega_max;
        let below = t.mag_d < p.omega_min || t.mag_e < p.omega_min;
        let mut modes = PositionControllerModes {
            theta_positive: t.e_theta >= 0.0,
            above,
            below,
            turns: (t.gap / TAU).round(),
            offset_limited: self.phase_law() && t.offset.abs() >= p.psi_max,
            frozen_theta: true,
            ..Default::default()
        };
        if self.phase_law() {
            let l = phase_control::law(self, i, a, None);
            let (run_x, run_theta) = phase_control::integrating(self, &l);
            (modes.frozen_x, modes.frozen_theta, modes.holding) = (!run_x, !run_theta, l.holding);
        } else {
            modes.frozen_x = p.k_ix == 0.0 || self.winding_up(&self.law(i, None));
        }
        modes.signs = self.switching_functions(i, a, &modes).map(sign);
        modes
    }

    /// Model Exchange's event update: the modes after an event at the current inputs and
    /// states, from the modes `before` (None: the initial event). The rules are Co-Simulation's
    /// (`winding_up`, `phase_control::integrating`, the cap), read from the switching functions'
    /// signs, with the release bands and the branch overlap of the module doc.
    pub fn modes_after_event(
        &self,
        i: &PositionControllerInputs,
        a: &MotorAngles,
        before: Option<PositionControllerModes>,
    ) -> PositionControllerModes {
        let Some(b) = before else { return self.initial_modes(i, a) };
        let p = &self.params;
        let z = self.switching_functions(i, a, &b);
        let mut s = [0.0; 9];
        for (k, sk) in s.iter_mut().enumerate() {
            *sk = sign_after_event(z[k], b.signs[k], MARGINS[k]);
        }
        let live = self.terms(i, a, Some(&b));
        // A gated function that was held at 1 gives no sign: the live one.
        let e_x_sign = if b.above || b.below { s[3] } else { sign(live.e_x) };
        let above = s[1] > 0.0;
        let below = s[2] < 0.0;
        let mut modes = PositionControllerModes {
            theta_positive: if self.theta_branches_differ() { s[0] >= 0.0 } else { live.e_theta >= 0.0 },
            above,
            below,
            turns: b.turns,
            frozen_theta: true,
            ..Default::default()
        };
        let winding_up = (above && e_x_sign > 0.0) || (below && e_x_sign < 0.0);
        if self.phase_law() {
            modes.holding = s[4] > 0.0 && s[5] > 0.0;
            if s[6] < 0.0 {
                modes.turns = (live.gap / TAU).round();
            }
            modes.offset_limited = s[7] > 0.0;
            let e_theta_sign = if b.offset_limited { s[8] } else { sign(live.e_theta) };
            let push = sign(p.k_itheta_psi) * e_theta_sign;
            let offset_winding_up = modes.offset_limited && sign(live.offset) * push > 0.0;
            modes.frozen_x = p.phase_k_ix == 0.0 || modes.holding || winding_up;
            modes.frozen_theta = p.k_itheta_psi == 0.0 || offset_winding_up;
        } else {
            modes.frozen_x = p.k_ix == 0.0 || winding_up;
        }
        modes.signs = self.switching_functions(i, a, &modes).map(sign);
        modes
    }
}

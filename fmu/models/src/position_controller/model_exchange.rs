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
                e_x: l.law.e_x,
                e_theta: l.law.e_theta,
                mag_d: l.law.mag_d,
                mag_e: l.law.mag_e,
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::phase_control::BUNDLED_PHASE_FEEDFORWARD_CSV;
    use crate::position_controller::{FeedforwardTable, PositionControllerParams, BUNDLED_FEEDFORWARD_CSV};

    fn controller(params: PositionControllerParams) -> PositionController {
        let csv = if params.law == LAW_PHASE { BUNDLED_PHASE_FEEDFORWARD_CSV } else { BUNDLED_FEEDFORWARD_CSV };
        PositionController::new(params, FeedforwardTable::parse(csv).unwrap()).unwrap()
    }

    fn at(x: f64, theta: f64) -> PositionControllerInputs {
        PositionControllerInputs { x, theta, x_des: 5e-6, v_des: 1e-4, ..Default::default() }
    }

    const AT_REST: MotorAngles = MotorAngles { theta_d: 0.0, theta_e: 0.0 };

    #[test]
    fn rates_are_what_the_co_simulation_step_integrates() {
        for law in [0.0, LAW_PHASE] {
            let params = PositionControllerParams { law, filter_tau: 0.01, ..Default::default() };
            let c = controller(params);
            let (i, a) = (at(2e-6, -3e-5), MotorAngles { theta_d: -1.0, theta_e: 1.6 });
            let modes = c.modes_after_event(&i, &a, None);
            let rates = c.state_rates(&i, &a, &modes);
            let h = 1e-7;
            let mut stepped = c.clone();
            stepped.advance_with_angles(&i, &a, h);
            let (x0, x1) = (c.continuous_states(), stepped.continuous_states());
            // The integrals exactly; the exact low-pass step to first order, h/(2 tau) = 5e-6.
            for k in 0..4 {
                let slope = (x1[k] - x0[k]) / h;
                assert!(
                    (slope - rates[k]).abs() <= 1e-5 * rates[k].abs() + 1e-12,
                    "law {law}, state {k}: {slope} vs {}",
                    rates[k]
                );
            }
            // Both integrals run (the phase law locked: the angles are near psi_ref) under the
            // phase law; only int(e_x) under eq (11).
            assert!((rates[0] - 3e-6).abs() < 1e-14, "law {law}: {rates:?}");
            assert_eq!(rates[1] != 0.0, law == LAW_PHASE, "law {law}: {rates:?}");
        }
    }

    #[test]
    fn theta_gains_switch_only_at_an_event() {
        let params = PositionControllerParams { k_theta_d_neg: 5e5, k_theta_e_neg: -1e5, ..Default::default() };
        let c = controller(params);
        let positive = c.modes_after_event(&at(0.0, -1e-5), &AT_REST, None);
        assert!(positive.theta_positive);
        // e_theta = -1e-5 is past the switch, but the held branch stays until the event.
        let past = at(0.0, 1e-5);
        let z = c.switching_functions(&past, &AT_REST, &positive);
        assert_eq!(z[0], -1e-5);
        let held = c.output_in_modes(&past, &AT_REST, Some(&positive));
        let live = c.output(&past);
        assert_ne!(held.omega_ref_d, live.omega_ref_d);
        let after = c.modes_after_event(&past, &AT_REST, Some(positive));
        assert!(!after.theta_positive);
        assert_eq!(c.output_in_modes(&past, &AT_REST, Some(&after)), live);
        // With equal gains (the default) the branch changes nothing: no indicator.
        let c = controller(PositionControllerParams::default());
        let m = c.modes_after_event(&past, &AT_REST, None);
        assert_eq!(c.switching_functions(&past, &AT_REST, &m)[0], 1.0);
    }

    #[test]
    fn a_loop_at_rest_has_no_indicator_at_zero() {
        // All inputs 0 (the default experiment): e_x = e_theta = 0 must not sit on a switch.
        for law in [0.0, LAW_PHASE] {
            let c = controller(PositionControllerParams { law, ..Default::default() });
            let i = PositionControllerInputs::default();
            let m = c.modes_after_event(&i, &AT_REST, None);
            let z = c.switching_functions(&i, &AT_REST, &m);
            assert!(z.iter().all(|z| *z != 0.0), "law {law}: {z:?}");
        }
    }

    #[test]
    fn conditional_integration_holds_at_the_limit_and_releases_inside_the_band() {
        let c = controller(PositionControllerParams::default());
        // e_x = 60 um: both magnitudes far above omega_max, e_x pushing out.
        let high = at(-55e-6, 0.0);
        let m = c.modes_after_event(&high, &AT_REST, None);
        assert!(m.above && m.frozen_x, "{m:?}");
        assert_eq!(c.state_rates(&high, &AT_REST, &m)[0], 0.0);
        // The e_x indicator is live while the limit is active.
        assert_eq!(c.switching_functions(&high, &AT_REST, &m)[3], high.x_des - high.x);
        // Find the x at which the larger magnitude is 0.05 rad/s below omega_max: still inside
        // the release band, so still held; 0.2 rad/s below: released.
        let below_max = |gap: f64| {
            let mut x = -55e-6;
            for _ in 0..200 {
                let z = c.switching_functions(&at(x, 0.0), &AT_REST, &m)[1] - LIMIT_RELEASE_BAND;
                x += (z + gap) / c.params.k_x;
            }
            at(x, 0.0)
        };
        let inside = below_max(0.05);
        assert!(c.output(&inside).omega_ref_e.abs() < c.params.omega_max);
        assert!(c.modes_after_event(&inside, &AT_REST, Some(m)).frozen_x);
        let released = c.modes_after_event(&below_max(0.2), &AT_REST, Some(m));
        assert!(!released.above && !released.frozen_x, "{released:?}");
        // Far from the limits the e_x indicator is held at 1.
        assert_eq!(c.switching_functions(&below_max(0.2), &AT_REST, &released)[3], 1.0);
    }

    #[test]
    fn phase_error_branch_is_kept_past_pi_then_restarts_inside() {
        let c = controller(PositionControllerParams { law: LAW_PHASE, ..Default::default() });
        let i = at(0.0, 0.0);
        let psi_ref = |c: &PositionController, a: &MotorAngles| {
            c.terms(&i, a, Some(&c.modes_after_event(&i, a, None))).gap + a.theta_d + a.theta_e
        };
        let r = psi_ref(&c, &AT_REST);
        // psi just below psi_ref - pi: the error is just above pi...
        let a = MotorAngles { theta_d: 0.0, theta_e: r - PI + 0.05 };
        let m = c.modes_after_event(&i, &a, None);
        assert_eq!(m.turns, 0.0);
        // ... and moving on by 0.1 rad it wraps in Co-Simulation but not in the held branch.
        let on = MotorAngles { theta_d: 0.0, theta_e: r - PI - 0.05 };
        let z = c.switching_functions(&i, &on, &m);
        assert!(z[6] > 0.0 && z[6] < WRAP_OVERLAP, "{z:?}");
        assert!(c.terms(&i, &on, Some(&m)).error > PI);
        // Past the overlap: the event takes the other branch, well inside.
        let far = MotorAngles { theta_d: 0.0, theta_e: r - PI - 0.15 };
        assert!(c.switching_functions(&i, &far, &m)[6] < 0.0);
        let after = c.modes_after_event(&i, &far, Some(m));
        assert_eq!(after.turns, 1.0);
        let error = c.terms(&i, &far, Some(&after)).error;
        assert!((error + PI - 0.15).abs() < 1e-9, "{error}");
        assert_eq!(c.output_in_modes(&i, &far, Some(&after)), c.output_with_angles(&i, &far));
    }
}

//! The paper's one-dof example (section II, Figs 1-2): a block on a line driven by one rotating
//! eccentric, Coulomb friction with exact stick-slip at the contact.
//!
//! Input is the motor's body-frame `MotorForces` (eq 1 = eq 2 for one motor): f_x acts along the
//! line, and the normal force is N = M g - f_z = (M + m) g + m r w^2 cos(theta), since the motor's
//! f_z = -m g - m r w^2 cos(theta) already carries the eccentric's weight. Moving mass M + m.

use crate::motor::MotorForces;
use crate::platform::{AdvanceReport, LegMode, ModeChange, STOP_BAND};
use model_params::{model_params, Params};
use serde::{Deserialize, Serialize};

model_params! {
    /// Parameters of the one-dof block, declared once (the OneDof FMU's parameters are these).
    pub struct OneDofParams {
        /// Default 0.06 kg: slip threshold m r w^2 sqrt(1 + mu^2) = mu (M + m) g at about
        /// 768 rad/s, lift-off at about 1260 rad/s.
        mass as "M": "kg" = 0.06, positive, "Block mass M without the eccentric";
        eccentric_mass as "m": "kg" = 0.21e-3, non_negative, "Eccentric mass m (moves with the block)";
        mu_s as "mu_s": "1" = 0.4, non_negative, "Static friction coefficient";
        mu_k as "mu_k": "1" = 0.4, non_negative, "Kinetic friction coefficient";
        /// See `PlatformParams::stribeck_velocity`.
        stribeck_velocity as "v_stribeck": "m/s" in "mm/s" = 0.0, non_negative, "Stribeck velocity v_s; 0 = off";
        y0 as "y_start": "m" in "um" = 0.0, finite, "Initial position";
        solver_step as "solver_step": "s" = 1e-6, positive, "Longest internal step inside each doStep";
        gravity as "g": "m/s2" = crate::GRAVITY, non_negative, "Acceleration of gravity g";
    }
}

impl OneDofParams {
    /// Rejects parameters the equations cannot use; the message names the parameter and why.
    /// Each parameter's own range is declared above; mu_k <= mu_s relates two parameters and
    /// is the model's check.
    pub fn validate(&self) -> Result<(), String> {
        self.check_ranges()?;
        crate::kinetic_not_above_static(self.mu_k, self.mu_s)
    }
}

/// Outputs of the one-dof block.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct OneDofOutputs {
    /// Position along the line, m.
    pub y: f64,
    /// Velocity, m/s.
    pub v: f64,
    /// Normal force used in the last step, N (0 when lifted).
    pub normal: f64,
    /// Friction force during the last sub-step, N.
    pub friction: f64,
    /// In contact and at rest (v exactly 0).
    pub stuck: bool,
    /// N would be negative: the block hops.
    pub lifted: bool,
}

/// The block: parameters plus state.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct OneDof {
    params: OneDofParams,
    y: f64,
    v: f64,
    normal: f64,
    friction: f64,
    lifted: bool,
    /// Model Exchange's discrete state, changed only by `update_modes`: the contact's mode and,
    /// sliding, the direction (+1 or -1) of the velocity at the last update (the anchor).
    #[serde(default)]
    mode: LegMode,
    #[serde(default)]
    slide_dir: f64,
}

impl OneDof {
    /// The longest internal step `advance` takes (the block's own copy of the parameter).
    pub fn solver_step(&self) -> f64 {
        self.params.solver_step
    }

    pub fn new(params: OneDofParams) -> Result<Self, String> {
        params.validate()?;
        let normal = (params.mass + params.eccentric_mass) * params.gravity;
        Ok(Self {
            y: params.y0,
            params,
            v: 0.0,
            normal,
            friction: 0.0,
            lifted: false,
            mode: LegMode::Stuck,
            slide_dir: 1.0,
        })
    }

    pub fn params(&self) -> &OneDofParams {
        &self.params
    }

    fn mu_kinetic(&self, speed: f64) -> f64 {
        let p = &self.params;
        if p.stribeck_velocity > 0.0 {
            let r = speed / p.stribeck_velocity;
            p.mu_k + (p.mu_s - p.mu_k) * (-r * r).exp()
        } else {
            p.mu_k
        }
    }

    /// Advances by `h` with `forces` held constant, sub-steps of at most `solver_step`
    /// (exact constant-acceleration kinematics per sub-step, exact stick-slip).
    pub fn advance(&mut self, forces: &MotorForces, h: f64) -> AdvanceReport {
        let p = &self.params;
        let raw = p.mass * p.gravity - forces.f_z;
        let lifted = raw < 0.0;
        let report =
            AdvanceReport { lifted_any: lifted, new_lift_off: lifted && !self.lifted, ..AdvanceReport::default() };
        self.lifted = lifted;
        self.normal = raw.max(0.0);
        if h.is_nan() || h <= 0.0 {
            return report;
        }
        let inv_m = 1.0 / (p.mass + p.eccentric_mass);
        let hold = p.mu_s * self.normal;
        let f = forces.f_x;
        let n = (h / p.solver_step * (1.0 - 1e-12)).ceil().max(1.0) as u64;
        let dt = h / n as f64;
        // Within a sub-step the force and N are constant and (without Stribeck) so is the
        // acceleration between stick events: the kinematics below are exact for that, with the
        // stop time of a velocity reversal resolved inside the sub-step.
        for _ in 0..n {
            if self.lifted {
                self.friction = 0.0;
                let a = inv_m * f;
                self.y += (self.v + 0.5 * a * dt) * dt;
                self.v += a * dt;
                continue;
            }
            let mut rest = dt;
            if self.v != 0.0 {
                self.friction = -self.mu_kinetic(self.v.abs()) * self.normal * self.v.signum();
                let a = inv_m * (f + self.friction);
                let nv = self.v + a * dt;
                if nv * self.v > 0.0 {
                    self.y += (self.v + 0.5 * a * dt) * dt;
                    self.v = nv;
                    continue;
                }
                // Velocity reversal inside the step: friction stops the block at t* = -v/a.
                let t_stop = (-self.v / a).min(dt);
                self.y += 0.5 * self.v * t_stop;
                self.v = 0.0;
                rest = dt - t_stop;
                if f.abs() <= hold || rest <= 0.0 {
                    continue;
                }
            }
            if f.abs() <= hold {
                // Stuck: static friction holds the block exactly; the rest of h changes nothing.
                self.friction = -f;
                break;
            }
            // Break-away along the force, kinetic friction against it.
            self.friction = -self.mu_kinetic(0.0) * self.normal * f.signum();
            let a = inv_m * (f + self.friction);
            self.y += 0.5 * a * rest * rest;
            self.v = a * rest;
        }
        report
    }

    /// The normal force M g - f_z the floor must supply (negative: the block lifts), N.
    fn raw_normal(&self, forces: &MotorForces) -> f64 {
        self.params.mass * self.params.gravity - forces.f_z
    }

    /// The friction force in the current mode (Model Exchange), N: stuck, it holds f_x; sliding,
    /// kinetic friction against the anchor (the velocity's sign while v . dir > 0, and beyond a
    /// stop the same, so that the state passes the event smoothly); lifted, none.
    fn friction_in_mode(&self, forces: &MotorForces) -> f64 {
        match self.mode {
            LegMode::Stuck => -forces.f_x,
            LegMode::Sliding => -self.mu_kinetic(self.v.abs()) * self.raw_normal(forces).max(0.0) * self.slide_dir,
            LegMode::Lifted => 0.0,
        }
    }

    /// Model Exchange's continuous states: [y, v].
    pub fn continuous_states(&self) -> [f64; 2] {
        [self.y, self.v]
    }

    pub fn set_continuous_states(&mut self, x: &[f64]) {
        (self.y, self.v) = (x[0], x[1]);
    }

    /// d[y, v]/dt in the current mode (Newton's law along the line, moving mass M + m).
    pub fn state_derivatives(&self, forces: &MotorForces) -> [f64; 2] {
        if self.mode == LegMode::Stuck {
            return [0.0, 0.0];
        }
        let p = &self.params;
        [self.v, (forces.f_x + self.friction_in_mode(forces)) / (p.mass + p.eccentric_mass)]
    }

    /// The event indicators [friction, contact], as the Platform's legs have them (hybrid.rs):
    /// stuck, mu_s N - |f_x| (stick-to-slip below 0); sliding, v dir + STOP_BAND (slip-to-stick
    /// at v dir = -STOP_BAND, so that a fresh slide starts inside its mode); lifted, 1; and the
    /// normal force M g - f_z (lift-off below 0, touch-down at 0).
    pub fn event_indicators(&self, forces: &MotorForces) -> [f64; 2] {
        let normal = self.raw_normal(forces);
        let friction = match self.mode {
            LegMode::Stuck => self.params.mu_s * normal - forces.f_x.abs(),
            LegMode::Sliding => self.v * self.slide_dir + STOP_BAND,
            LegMode::Lifted => 1.0,
        };
        [friction, normal]
    }

    /// The event update: lifts off below N = 0; a stuck block, a sliding one past its stop or a
    /// landing one at rest sticks if |f_x| <= mu_s N (its velocity set to exactly 0), else
    /// breaks away along f_x; one that moves on is re-anchored at its velocity's sign.
    pub fn update_modes(&mut self, forces: &MotorForces) -> ModeChange {
        let old = self.mode;
        let normal = self.raw_normal(forces);
        let mut change = ModeChange::default();
        if normal < 0.0 {
            self.mode = LegMode::Lifted;
            change.lift_off[0] = old != LegMode::Lifted;
        } else {
            let stop = match old {
                LegMode::Lifted => {
                    change.touch_down[0] = true;
                    self.v == 0.0
                }
                LegMode::Stuck => true,
                LegMode::Sliding => self.v == 0.0 || self.v * self.slide_dir + STOP_BAND <= 0.0,
            };
            if !stop {
                self.mode = LegMode::Sliding;
                self.slide_dir = self.v.signum();
            } else {
                change.state_changed = self.v != 0.0;
                self.v = 0.0;
                // A stuck block at exactly mu_s N breaks away (as the Platform's legs, hybrid.rs).
                let hold = self.params.mu_s * normal;
                if forces.f_x.abs() < hold || (forces.f_x.abs() == hold && old != LegMode::Stuck) {
                    self.mode = LegMode::Stuck;
                } else {
                    self.mode = LegMode::Sliding;
                    self.slide_dir = forces.f_x.signum();
                }
            }
        }
        change.modes_changed = self.mode != old;
        change
    }

    /// The contact's mode (Model Exchange).
    pub fn mode(&self) -> LegMode {
        self.mode
    }

    /// Outputs in the current mode (Model Exchange), from the state and `forces`.
    pub fn outputs_in_mode(&self, forces: &MotorForces) -> OneDofOutputs {
        OneDofOutputs {
            y: self.y,
            v: self.v,
            normal: self.raw_normal(forces).max(0.0),
            friction: self.friction_in_mode(forces),
            stuck: self.mode == LegMode::Stuck,
            lifted: self.mode == LegMode::Lifted,
        }
    }

    pub fn outputs(&self) -> OneDofOutputs {
        OneDofOutputs {
            y: self.y,
            v: self.v,
            normal: self.normal,
            friction: self.friction,
            stuck: !self.lifted && self.v == 0.0,
            lifted: self.lifted,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motor::{Motor, MotorParams, MotorState};

    /// Net displacement over `revs` revolutions after `skip` start-up revolutions, motor D
    /// (phi = +90 deg) at constant `omega`; also the per-revolution increments.
    fn run(omega: f64, skip: usize, revs: usize) -> (f64, Vec<f64>) {
        let mut block = OneDof::new(OneDofParams::default()).unwrap();
        let mut motor = Motor::new(MotorParams::default(), MotorState::default());
        let period = std::f64::consts::TAU / omega.abs();
        let per_rev = 2000;
        let h = period / per_rev as f64;
        let mut marks = Vec::new();
        let mut y_start = 0.0;
        for k in 0..(skip + revs) * per_rev {
            if k % per_rev == 0 {
                if k == skip * per_rev {
                    y_start = block.outputs().y;
                }
                marks.push(block.outputs().y);
            }
            let t = (k as f64 + 0.5) * h;
            motor.state = MotorState { theta: omega * t, omega };
            block.advance(&motor.forces(), h);
        }
        marks.push(block.outputs().y);
        let steps = marks.windows(2).map(|w| w[1] - w[0]).collect();
        (block.outputs().y - y_start, steps)
    }

    #[test]
    fn fig2_net_displacement_per_revolution_reverses_with_spin() {
        let (fwd, steps_fwd) = run(1000.0, 3, 10);
        let (back, _) = run(-1000.0, 3, 10);
        let per_rev = fwd / 10.0;
        eprintln!("one-dof at +1000 rad/s: {:.4e} m per revolution; at -1000: {:.4e}", per_rev, back / 10.0);
        assert!(per_rev.abs() > 1e-8, "net displacement per revolution {per_rev}");
        // Steady: every revolution after the start-up advances by the same amount.
        for s in &steps_fwd[3..] {
            assert!((s - per_rev).abs() < 1e-3 * per_rev.abs(), "{s} vs {per_rev}");
        }
        // Reversal: same magnitude, opposite sign.
        assert!(back * fwd < 0.0);
        assert!((back + fwd).abs() < 1e-6 * fwd.abs(), "{fwd} vs {back}");
    }

    #[test]
    fn one_dof_exactly_still_below_threshold() {
        let (d, _) = run(700.0, 0, 20);
        assert_eq!(d, 0.0);
        let (d, _) = run(-700.0, 0, 20);
        assert_eq!(d, 0.0);
    }

    #[test]
    fn one_dof_lifts_above_liftoff_speed() {
        let p = OneDofParams::default();
        let mut block = OneDof::new(p.clone()).unwrap();
        let mut motor = Motor::new(MotorParams::default(), MotorState { theta: std::f64::consts::PI, omega: 1300.0 });
        let r = block.advance(&motor.forces(), 1e-5);
        assert!(r.lifted_any && r.new_lift_off && block.outputs().lifted);
        motor.state.theta = 0.0;
        let r = block.advance(&motor.forces(), 1e-5);
        assert!(!r.lifted_any && !block.outputs().lifted);
        motor.state.omega = 1200.0;
        motor.state.theta = std::f64::consts::PI;
        assert!(!block.advance(&motor.forces(), 1e-5).lifted_any);
    }

    #[test]
    fn model_exchange_modes_change_where_the_indicators_cross() {
        let p = OneDofParams::default();
        let mut block = OneDof::new(p.clone()).unwrap();
        let f_z = -p.eccentric_mass * p.gravity;
        let normal = p.mass * p.gravity - f_z;
        let at = |f_x: f64| MotorForces { f_x, f_z, n_y: 0.0 };
        // Just below the limit it holds (indicator > 0); exactly at it a stuck block breaks away.
        let limit = p.mu_s * normal;
        assert!(block.event_indicators(&at(0.999 * limit))[0] > 0.0);
        assert!(!block.update_modes(&at(0.999 * limit)).modes_changed);
        assert_eq!(block.event_indicators(&at(limit))[0], 0.0);
        assert!(block.update_modes(&at(limit)).modes_changed);
        assert_eq!(block.mode(), LegMode::Sliding);
        // A fresh slide starts inside its mode; mu_k = mu_s: no acceleration at the limit.
        assert_eq!(block.event_indicators(&at(limit))[0], STOP_BAND);
        assert_eq!(block.state_derivatives(&at(limit)), [0.0, 0.0]);
        let a = block.state_derivatives(&at(1.5 * limit))[1];
        assert!((a - 0.5 * limit / (p.mass + p.eccentric_mass)).abs() < 1e-12 * a);
        // Reversing beyond the band: the event stops it (v set to 0) and, at exactly the limit
        // after a stop, static friction holds it.
        block.set_continuous_states(&[1e-6, -2e-9]);
        assert!(block.event_indicators(&at(limit))[0] < 0.0);
        let change = block.update_modes(&at(limit));
        assert!(change.state_changed && change.modes_changed);
        assert_eq!((block.mode(), block.continuous_states()), (LegMode::Stuck, [1e-6, 0.0]));
        // Lift-off where M g - f_z crosses 0.
        let up = MotorForces { f_x: 0.0, f_z: 1.01 * p.mass * p.gravity, n_y: 0.0 };
        assert!(block.event_indicators(&up)[1] < 0.0);
        assert!(block.update_modes(&up).lift_off[0]);
        assert!(block.outputs_in_mode(&up).lifted);
    }

    #[test]
    fn one_dof_validate_names_the_bad_parameter() {
        let d = OneDofParams::default();
        assert!(d.validate().is_ok());
        let e = OneDofParams { mass: 0.0, ..d.clone() }.validate().unwrap_err();
        assert!(e.contains("M"), "{e}");
        let e = OneDofParams { mu_k: 0.5, ..d.clone() }.validate().unwrap_err();
        assert!(e.contains("mu_k"), "{e}");
        let e = OneDofParams { mu_s: -0.1, mu_k: -0.2, ..d.clone() }.validate().unwrap_err();
        assert!(e.contains("mu_s"), "{e}");
        let e = OneDofParams { solver_step: f64::NAN, ..d.clone() }.validate().unwrap_err();
        assert!(e.contains("solver_step") && e.contains("finite"), "{e}");
        let e = OneDofParams { eccentric_mass: -1e-3, ..d }.validate().unwrap_err();
        assert!(e.contains("m ="), "{e}");
    }

    #[test]
    fn one_dof_is_exact_for_piecewise_constant_loads() {
        // Constant-acceleration kinematics with resolved stop times: the sub-step does not matter.
        let ys: Vec<f64> = [4e-6, 1e-6, 2.5e-7]
            .iter()
            .map(|&step| {
                let mut block = OneDof::new(OneDofParams { solver_step: step, ..OneDofParams::default() }).unwrap();
                let mut motor = Motor::new(MotorParams::default(), MotorState::default());
                let h = 5e-6;
                for k in 0..100_000 {
                    let t = (k as f64 + 0.5) * h;
                    motor.state = MotorState { theta: 1000.0 * t, omega: 1000.0 };
                    block.advance(&motor.forces(), h);
                }
                block.outputs().y
            })
            .collect();
        assert!(ys[0].abs() > 1e-5);
        for y in &ys {
            assert!((y - ys[0]).abs() < 1e-12 * ys[0].abs(), "{ys:?}");
        }
    }
}

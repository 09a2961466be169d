//! The vibration motor: a DC permanent-magnet motor turning an eccentric point mass.
//! Dynamics eq (6), forces on the platform eq (2).

use crate::taylor::Jet;
use model_params::{model_params, Params};
use serde::{Deserialize, Serialize};

model_params! {
    /// Parameters of one motor, declared once (the VibrationMotor FMU's parameters are these).
    /// Defaults: docs/paper-reading.md section 1 (the paper gives no motor data).
    pub struct MotorParams {
        torque_constant as "k_T": "N.m/A" = 8.0e-4, positive, "Torque constant k_T (eq 6)";
        resistance as "R": "Ohm" = 12.0, positive, "Armature resistance R (eq 6)";
        inertia as "J": "kg.m2" = 1.2e-9, positive, "Inertia J of rotor plus eccentric (eq 6)";
        coulomb_friction as "c": "N.m" = 1.0e-5, non_negative, "Coulomb friction torque c (eq 6)";
        viscous_friction as "b": "N.m.s/rad" = 2.0e-9, non_negative, "Viscous friction b (eq 6)";
        eccentric_mass as "m": "kg" = 0.21e-3, non_negative, "Eccentric point mass m (eqs 2, 6)";
        eccentricity as "r": "m" in "mm" = 1.77e-3, non_negative, "Eccentricity r of the mass (eqs 2, 6)";
        mount_angle as "phi": "rad" in "deg" = std::f64::consts::FRAC_PI_2, finite, "Angle phi of the motor's position vector in eq (2): +pi/2 for motor D, -pi/2 for motor E";
        gravity as "g": "m/s2" = crate::GRAVITY, non_negative, "Acceleration of gravity g";
        /// The FMU starts its rotor here; `Motor::new` takes the state it is given.
        theta0 as "theta_start": "rad" in "deg" = 0.0, finite, "Initial eccentric angle from the downward vertical";
        /// The FMU starts its rotor at this speed; `Motor::new` takes the state it is given.
        omega0 as "omega_start": "rad/s" in "rpm" = 0.0, finite, "Initial rotor speed";
        solver_step as "solver_step": "s" = 1.0e-5, positive, "Longest internal RK4 step inside each doStep";
    }
}

impl MotorParams {
    /// Rejects parameters the equations cannot use; the message names the parameter and why.
    /// Every check is a single parameter's declared range: the motor has no check across
    /// parameters.
    pub fn validate(&self) -> Result<(), String> {
        self.check_ranges()
    }

    /// The initial state the parameters declare (theta_start, omega_start).
    pub fn initial_state(&self) -> MotorState {
        MotorState { theta: self.theta0, omega: self.omega0 }
    }

    /// Back-EMF plus viscous damping, k_T^2/R + b (N m s/rad): the linear part of eq (6).
    pub fn damping(&self) -> f64 {
        self.torque_constant * self.torque_constant / self.resistance + self.viscous_friction
    }

    /// Mean steady speed at voltage `v` with the eccentric's gravity torque averaged out:
    /// eq (6) at theta'' = 0, (k_T V/R - c)/(k_T^2/R + b). Zero below the Coulomb threshold.
    pub fn no_load_speed(&self, v: f64) -> f64 {
        let drive = self.torque_constant * v / self.resistance;
        if drive.abs() <= self.coulomb_friction {
            0.0
        } else {
            (drive - self.coulomb_friction * drive.signum()) / self.damping()
        }
    }

    /// Mechanical time constant J/(k_T^2/R + b), s.
    pub fn time_constant(&self) -> f64 {
        self.inertia / self.damping()
    }
}

/// The rotor's state. `omega == 0.0` exactly means the rotor is held by Coulomb friction.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MotorState {
    /// theta, rad, from the downward vertical.
    pub theta: f64,
    /// omega = theta', rad/s.
    pub omega: f64,
}

/// What the motor applies to the platform, in the body frame (eq 2).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct MotorForces {
    /// f_x, N.
    pub f_x: f64,
    /// f_z, N (negative = pressing the platform down).
    pub f_z: f64,
    /// n_y, N m.
    pub n_y: f64,
}

/// sin and cos of one angle, kept with the angle so that a stale pair is never used (callers
/// may set `Motor::state` or `Motor::params` directly).
#[derive(Clone, Copy, Debug)]
struct SinCos {
    angle: f64,
    sin: f64,
    cos: f64,
}

impl Default for SinCos {
    /// Matches no angle but the NaN it holds, whose sin and cos are NaN anyway.
    fn default() -> Self {
        Self { angle: f64::NAN, sin: f64::NAN, cos: f64::NAN }
    }
}

impl SinCos {
    fn of(angle: f64) -> Self {
        let (sin, cos) = angle.sin_cos();
        Self { angle, sin, cos }
    }

    /// (sin, cos) of `angle`: the stored pair if it is for exactly this angle.
    fn at(&self, angle: f64) -> (f64, f64) {
        if angle.to_bits() == self.angle.to_bits() {
            (self.sin, self.cos)
        } else {
            angle.sin_cos()
        }
    }
}

/// Largest |d| (rad) for which `sin_of_sum` uses its polynomials: 0.05 rad covers
/// |omega| <= 5000 rad/s at the default 1e-5 s solver step.
const SMALL_ANGLE: f64 = 0.05;

/// sin(theta + d) for the RK4 stages of eq (6), from sin(theta) and cos(theta) by angle addition:
/// sin(theta) + (sin(theta) (cos d - 1) + cos(theta) sin d), with Taylor polynomials for sin d
/// (to d^9) and cos d - 1 (to d^8; adding the small part to sin(theta) last saves a rounding).
/// For |d| <= 0.05 the first terms left out, d^11/11! < 1.3e-22 and d^10/10! < 2.7e-20, are
/// far below rounding: the result is within 4e-16 of libm's sine of the exact theta + d (libm's
/// `(theta + d).sin()` rounds the angle first: up to 0.5 ulp more, 9e-13 at 1e4 rad).
/// Larger or non-finite d: libm.
#[inline]
fn sin_of_sum(theta: f64, sin_theta: f64, cos_theta: f64, d: f64) -> f64 {
    if d.abs() <= SMALL_ANGLE {
        let d2 = d * d;
        let sin_d = d + d * d2 * (-1.0 / 6.0 + d2 * (1.0 / 120.0 + d2 * (-1.0 / 5040.0 + d2 / 362880.0)));
        let cos_d_m1 = d2 * (-0.5 + d2 * (1.0 / 24.0 + d2 * (-1.0 / 720.0 + d2 / 40320.0)));
        sin_theta + (sin_theta * cos_d_m1 + cos_theta * sin_d)
    } else {
        (theta + d).sin()
    }
}

/// One motor: parameters plus rotor state.
#[derive(Clone, Debug, Serialize, Deserialize)]
#[serde(from = "MotorData")]
pub struct Motor {
    pub params: MotorParams,
    pub state: MotorState,
    /// sin/cos of `state.theta`, refreshed by every sub-step: eq (6) and eq (2) both need them.
    #[serde(skip)]
    theta_trig: SinCos,
    /// sin/cos of `params.mount_angle` (eq 2).
    #[serde(skip)]
    mount_trig: SinCos,
}

/// The serialized form of `Motor` (its caches are not state): deserializing goes through
/// `Motor::new`, which fills them.
#[derive(Deserialize)]
#[serde(rename = "Motor")]
struct MotorData {
    params: MotorParams,
    state: MotorState,
}

impl From<MotorData> for Motor {
    fn from(d: MotorData) -> Self {
        Motor::new(d.params, d.state)
    }
}

/// Equal parameters and state; the caches only hold values derived from them.
impl PartialEq for Motor {
    fn eq(&self, other: &Self) -> bool {
        self.params == other.params && self.state == other.state
    }
}

impl Motor {
    pub fn new(params: MotorParams, state: MotorState) -> Self {
        let theta_trig = SinCos::of(state.theta);
        let mount_trig = SinCos::of(params.mount_angle);
        Self { params, state, theta_trig, mount_trig }
    }

    /// Advances the rotor by `h` seconds at constant voltage, in equal sub-steps no longer
    /// than `solver_step` (up to rounding). Between stick events the motion is smooth, so each sub-step is RK4
    /// with the Coulomb term's sign frozen; a speed that would cross zero sticks the rotor.
    pub fn advance(&mut self, voltage: f64, h: f64) {
        if h <= self.params.solver_step {
            // One sub-step, as the formula below gives; this skips its division and ceil.
            self.sub_step([voltage; 3], h);
            return;
        }
        let (steps, dt) = self.sub_steps(h);
        for _ in 0..steps {
            self.sub_step([voltage; 3], dt);
        }
    }

    /// `advance` with the voltage a polynomial in time from the start of the step,
    /// V(s) = `voltage.at(s)` (input interpolation): each RK4 stage sees V at its own time.
    pub fn advance_polynomial(&mut self, voltage: &Jet, h: f64) {
        let (steps, dt) = if h <= self.params.solver_step { (1, h) } else { self.sub_steps(h) };
        for k in 0..steps {
            let s = k as f64 * dt;
            self.sub_step([voltage.at(s), voltage.at(s + 0.5 * dt), voltage.at(s + dt)], dt);
        }
    }

    /// The number and length of the equal sub-steps of a step `h` longer than solver_step.
    fn sub_steps(&self, h: f64) -> (u64, f64) {
        // Guard against h/solver_step landing a rounding error above an integer (a master's
        // h = t_next - t is often 1 ulp longer than solver_step), which would double the work.
        let steps = (h / self.params.solver_step * (1.0 - 1e-12)).ceil().max(1.0);
        (steps as u64, h / steps)
    }

    /// One RK4 sub-step of eq (6) with the voltages at its start, middle and end (the stages').
    fn sub_step(&mut self, [v_start, v_mid, v_end]: [f64; 3], dt: f64) {
        let MotorState { theta, omega } = self.state;
        // Stages 2-4 get sin(theta + d) from this pair by angle addition (`sin_of_sum`, within
        // 4e-16 of libm) instead of three libm calls. Not bit-identical to libm stages, and the
        // closed loop is chaotic: x(0.9 s) moves by ~1e-5 relative, far inside the targets.
        let (sin_theta, cos_theta) = self.theta_trig.at(theta);
        let p = &self.params;
        let gain = p.torque_constant / p.resistance;
        let weight = p.eccentric_mass * p.gravity * p.eccentricity;
        let damping = p.damping();
        // Torque from the voltage and the eccentric's weight, everything in eq (6) but friction.
        let drive_torque = |voltage: f64, sin_th: f64| gain * voltage - weight * sin_th;
        let dir = if omega != 0.0 {
            omega.signum()
        } else {
            // Stuck: it breaks away only if the drive beats static Coulomb friction (eq 6).
            let drive = drive_torque(v_start, sin_theta);
            if drive.abs() <= p.coulomb_friction {
                return;
            }
            drive.signum()
        };
        // Eq (6) while turning in direction `dir`: (theta', theta'').
        let f = |voltage: f64, sin_th: f64, om: f64| {
            (om, (drive_torque(voltage, sin_th) - damping * om - p.coulomb_friction * dir) / p.inertia)
        };
        let (k1t, k1w) = f(v_start, sin_theta, omega);
        let sin_at = |d: f64| sin_of_sum(theta, sin_theta, cos_theta, d);
        let (k2t, k2w) = f(v_mid, sin_at(0.5 * dt * k1t), omega + 0.5 * dt * k1w);
        let (k3t, k3w) = f(v_mid, sin_at(0.5 * dt * k2t), omega + 0.5 * dt * k2w);
        let (k4t, k4w) = f(v_end, sin_at(dt * k3t), omega + dt * k3w);
        let new_theta = theta + dt / 6.0 * (k1t + 2.0 * k2t + 2.0 * k3t + k4t);
        let new_omega = omega + dt / 6.0 * (k1w + 2.0 * k2w + 2.0 * k3w + k4w);
        self.state.theta = new_theta;
        // A speed reversal inside the step means friction stopped the rotor: stick.
        self.state.omega = if new_omega * dir <= 0.0 { 0.0 } else { new_omega };
        // For the next sub-step's first stage and for `forces`.
        self.theta_trig = SinCos::of(new_theta);
    }

    /// Forces and moment on the platform in the body frame, eq (2).
    pub fn forces(&self) -> MotorForces {
        let p = &self.params;
        let MotorState { theta, omega } = self.state;
        let centripetal = p.eccentric_mass * p.eccentricity * omega * omega;
        let (sin_phi, _) = self.mount_trig.at(p.mount_angle);
        let (sin_theta, cos_theta) = self.theta_trig.at(theta);
        MotorForces {
            f_x: -centripetal * sin_phi * sin_theta,
            f_z: -p.eccentric_mass * p.gravity - centripetal * cos_theta,
            n_y: -p.eccentric_mass * p.gravity * p.eccentricity * sin_phi * sin_theta,
        }
    }

    /// The time jets of (theta, omega) now, with the voltage's jet `voltage`: theta' = omega and
    /// omega' from eq (6), omega'' its time derivative,
    /// (k_T/R V' - m g r cos(theta) omega - (k_T^2/R + b) omega')/J. A rotor held by static
    /// friction stays held (zero rates) while the drive cannot beat it; at a break-away the
    /// Coulomb term takes the drive's sign (right derivatives).
    pub fn state_jets(&self, voltage: &Jet) -> (Jet, Jet) {
        let p = &self.params;
        let MotorState { theta, omega } = self.state;
        let (sin_theta, cos_theta) = self.theta_trig.at(theta);
        let (gain, weight) = (p.torque_constant / p.resistance, p.eccentric_mass * p.gravity * p.eccentricity);
        let drive = gain * voltage.value - weight * sin_theta;
        let dir = if omega != 0.0 {
            omega.signum()
        } else if drive.abs() > p.coulomb_friction {
            drive.signum()
        } else {
            return (Jet::constant(theta), Jet::constant(0.0));
        };
        let accel = (drive - p.damping() * omega - p.coulomb_friction * dir) / p.inertia;
        let jerk = (gain * voltage.d1 - weight * cos_theta * omega - p.damping() * accel) / p.inertia;
        (Jet::new(theta, omega, accel), Jet::new(omega, accel, jerk))
    }

    /// Eq (2)'s force and moment as time jets, from the rotor's jets (`state_jets`):
    /// f_x = -m r omega^2 sin(phi) sin(theta), f_z = -m g - m r omega^2 cos(theta),
    /// n_y = -m g r sin(phi) sin(theta).
    pub fn force_jets(&self, theta: Jet, omega: Jet) -> [Jet; 3] {
        let p = &self.params;
        let (sin_phi, _) = self.mount_trig.at(p.mount_angle);
        let (sin_theta, cos_theta) = theta.sin_cos();
        let centripetal = (omega * omega).scale(p.eccentric_mass * p.eccentricity);
        [
            (centripetal * sin_theta).scale(-sin_phi),
            (centripetal * cos_theta).scale(-1.0) + -p.eccentric_mass * p.gravity,
            sin_theta.scale(-p.eccentric_mass * p.gravity * p.eccentricity * sin_phi),
        ]
    }

    /// Armature current (V - k_T omega)/R, A: the electrical side of eq (6).
    pub fn current(&self, voltage: f64) -> f64 {
        (voltage - self.params.torque_constant * self.state.omega) / self.params.resistance
    }
}

/// A speed this close to 0 (rad/s) has stopped (Model Exchange: the event that located the
/// stop hands over a speed within its tolerance of 0).
pub const OMEGA_AT_REST: f64 = 1e-6;
/// A drive within this fraction of c breaks away (Model Exchange: the located break-away).
pub const BREAKAWAY_MARGIN: f64 = 1e-9;

/// The rotor's friction mode as a hybrid model (Model Exchange): changed only at an event, so
/// the rates are smooth between events. Co-Simulation's RK4 decides the same thing at every
/// sub-step from the sign of omega (`Motor::sub_step`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub enum RotorMode {
    /// Held by static Coulomb friction (eq 6 with |drive| <= c): theta' = omega' = 0.
    #[default]
    Stuck,
    /// Turning forwards (omega >= 0): the Coulomb torque is -c.
    Forward,
    /// Turning backwards (omega <= 0): the Coulomb torque is +c.
    Backward,
}

impl RotorMode {
    /// The direction of motion, +1 or -1; 0 for a stuck rotor.
    pub fn direction(self) -> f64 {
        match self {
            RotorMode::Stuck => 0.0,
            RotorMode::Forward => 1.0,
            RotorMode::Backward => -1.0,
        }
    }
}

impl Motor {
    /// Eq (6)'s torque from the voltage and the eccentric's weight, everything but friction and
    /// damping: k_T V/R - m g r sin(theta).
    fn drive_torque(&self, voltage: f64) -> f64 {
        let p = &self.params;
        let (sin_theta, _) = self.theta_trig.at(self.state.theta);
        p.torque_constant / p.resistance * voltage - p.eccentric_mass * p.gravity * p.eccentricity * sin_theta
    }

    /// (theta', omega') in `mode` at `voltage`: eq (6), J omega' = k_T V/R - m g r sin(theta)
    /// - (k_T^2/R + b) omega - c dir, and zero rates for a stuck rotor.
    pub fn mode_rates(&self, mode: RotorMode, voltage: f64) -> (f64, f64) {
        if mode == RotorMode::Stuck {
            return (0.0, 0.0);
        }
        let p = &self.params;
        let omega = self.state.omega;
        let accel =
            (self.drive_torque(voltage) - p.damping() * omega - p.coulomb_friction * mode.direction()) / p.inertia;
        (omega, accel)
    }

    /// The event indicator of `mode`: turning, omega dir (reaches zero where friction would
    /// reverse the motion); stuck, c - |drive| (reaches zero where the drive breaks it away).
    pub fn mode_indicator(&self, mode: RotorMode, voltage: f64) -> f64 {
        match mode {
            RotorMode::Stuck => self.params.coulomb_friction - self.drive_torque(voltage).abs(),
            turning => self.state.omega * turning.direction(),
        }
    }

    /// The mode the state calls for, without changing it: the direction of omega, or at
    /// omega = 0 stuck unless the drive beats static friction, when it turns the drive's way
    /// (eq 6, the rule `sub_step` applies at each sub-step).
    pub fn implied_mode(&self, voltage: f64) -> RotorMode {
        let omega = self.state.omega;
        if omega > 0.0 {
            return RotorMode::Forward;
        }
        if omega < 0.0 {
            return RotorMode::Backward;
        }
        let drive = self.drive_torque(voltage);
        if drive.abs() <= self.params.coulomb_friction {
            RotorMode::Stuck
        } else if drive > 0.0 {
            RotorMode::Forward
        } else {
            RotorMode::Backward
        }
    }

    /// The event update of a rotor in `mode`. The importer's solver locates a crossing of
    /// `mode_indicator` to within its tolerance, so the state it hands over may lie just short
    /// of the crossing: a speed within `OMEGA_AT_REST` of 0 counts as stopped, a drive within
    /// a relative `BREAKAWAY_MARGIN` of c as breaking away. A turning rotor keeps its mode while
    /// omega has its direction; stopped, omega is set to exactly 0 and it sticks unless the
    /// drive beats static friction (eq 6, `sub_step`'s rule). Returns the new mode and whether
    /// omega was changed.
    pub fn decide_mode(&mut self, mode: RotorMode, voltage: f64) -> (RotorMode, bool) {
        let omega = self.state.omega;
        if mode != RotorMode::Stuck && omega * mode.direction() > OMEGA_AT_REST {
            return (mode, false);
        }
        if mode == RotorMode::Stuck && omega != 0.0 {
            return (self.implied_mode(voltage), false);
        }
        let zeroed = omega != 0.0;
        self.state.omega = 0.0;
        let drive = self.drive_torque(voltage);
        let mode = if drive.abs() < self.params.coulomb_friction * (1.0 - BREAKAWAY_MARGIN) || drive == 0.0 {
            RotorMode::Stuck
        } else if drive > 0.0 {
            RotorMode::Forward
        } else {
            RotorMode::Backward
        };
        (mode, zeroed)
    }

    /// Overwrites the state (Model Exchange's fmi2SetContinuousStates), with its sin/cos.
    pub fn set_state(&mut self, state: MotorState) {
        self.state = state;
        self.theta_trig = SinCos::of(state.theta);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spin(params: MotorParams, voltage: f64, seconds: f64, dt: f64) -> Vec<(f64, MotorState)> {
        let mut motor = Motor::new(params, MotorState::default());
        let n = (seconds / dt).round() as usize;
        let mut out = Vec::with_capacity(n + 1);
        out.push((0.0, motor.state));
        for i in 1..=n {
            motor.advance(voltage, dt);
            out.push((i as f64 * dt, motor.state));
        }
        out
    }

    #[test]
    fn analytic_figures_match_notes() {
        let p = MotorParams::default();
        assert!((p.no_load_speed(1.2) - 1265.0).abs() < 1.0, "{}", p.no_load_speed(1.2));
        assert!((p.time_constant() - 21.7e-3).abs() < 0.1e-3, "{}", p.time_constant());
    }

    #[test]
    fn no_load_speed_at_1_2_volt_within_half_percent() {
        let p = MotorParams::default();
        let expected = (p.torque_constant * 1.2 / p.resistance - p.coulomb_friction) / p.damping();
        // Spin up for 10 time constants, then average over whole revolutions' worth of time.
        let trace = spin(p.clone(), 1.2, 0.4, 1e-5);
        let tail: Vec<f64> = trace.iter().filter(|(t, _)| *t >= 0.25).map(|(_, s)| s.omega).collect();
        let mean = tail.iter().sum::<f64>() / tail.len() as f64;
        let err = (mean - expected).abs() / expected;
        assert!(err < 0.005, "mean speed {mean} vs analytic {expected}: {:.3} %", err * 100.0);
    }

    #[test]
    fn mechanical_time_constant_within_two_percent() {
        // Without the eccentric the spin-up is exactly first order.
        let p = MotorParams { eccentric_mass: 0.0, ..MotorParams::default() };
        let target = p.no_load_speed(1.2) * (1.0 - (-1.0f64).exp());
        let trace = spin(p.clone(), 1.2, 0.1, 1e-5);
        let i = trace.iter().position(|(_, s)| s.omega >= target).expect("reaches 63.2 %");
        let (t0, s0) = trace[i - 1];
        let (t1, s1) = trace[i];
        let tau = t0 + (target - s0.omega) / (s1.omega - s0.omega) * (t1 - t0);
        let err = (tau - p.time_constant()).abs() / p.time_constant();
        assert!(err < 0.02, "tau {tau} vs {}", p.time_constant());
    }

    #[test]
    fn rotor_stays_exactly_still_below_coulomb_threshold() {
        let p = MotorParams::default();
        let threshold = p.coulomb_friction * p.resistance / p.torque_constant; // 0.15 V
        let trace = spin(p, 0.9 * threshold, 0.05, 1e-5);
        assert!(trace.iter().all(|(_, s)| s.omega == 0.0 && s.theta == 0.0));
    }

    #[test]
    fn rotor_sticks_without_chatter_after_voltage_is_removed() {
        let mut motor = Motor::new(MotorParams::default(), MotorState::default());
        motor.advance(1.2, 0.1);
        assert!(motor.state.omega > 1000.0);
        let mut speeds = Vec::new();
        for _ in 0..20_000 {
            motor.advance(0.0, 1e-5);
            speeds.push(motor.state.omega);
        }
        // Once stopped it stays stopped: no sign flips, no restart.
        let first_zero = speeds.iter().position(|w| *w == 0.0).expect("rotor stops");
        assert!(speeds[first_zero..].iter().all(|w| *w == 0.0));
        assert!(speeds[..first_zero].iter().all(|w| *w > 0.0));
    }

    #[test]
    fn eq2_forces_for_mount_angles() {
        let mut motor = Motor::new(MotorParams::default(), MotorState { theta: 0.3, omega: 1000.0 });
        let d = motor.forces();
        motor.params.mount_angle = -std::f64::consts::FRAC_PI_2;
        let e = motor.forces();
        let p = MotorParams::default();
        let a = p.eccentric_mass * p.eccentricity * 1e6;
        assert!((d.f_x + a * 0.3f64.sin()).abs() < 1e-15);
        assert!((e.f_x - a * 0.3f64.sin()).abs() < 1e-15);
        assert!((d.f_z + p.eccentric_mass * p.gravity + a * 0.3f64.cos()).abs() < 1e-15);
        assert_eq!(d.n_y, -e.n_y);
    }

    #[test]
    fn deserialized_motor_has_its_caches() {
        let mut motor = Motor::new(MotorParams { mount_angle: 0.4, ..MotorParams::default() }, MotorState::default());
        motor.advance(1.0, 1e-3);
        let back: Motor = postcard::from_bytes(&postcard::to_allocvec(&motor).unwrap()).unwrap();
        assert_eq!(back, motor);
        assert_eq!(back.mount_trig.angle.to_bits(), 0.4f64.to_bits());
        assert_eq!(back.theta_trig.angle.to_bits(), motor.state.theta.to_bits());
        assert_eq!(back.forces(), motor.forces());
    }

    #[test]
    fn sin_cos_caches_never_change_results() {
        let mut motor = Motor::new(MotorParams::default(), MotorState { theta: 0.0, omega: 900.0 });
        for _ in 0..1000 {
            motor.advance(0.8, 1e-5);
        }
        // A fresh motor from the same state (no cache hits at first) matches bit for bit.
        let mut fresh = Motor::new(motor.params.clone(), motor.state);
        assert_eq!(fresh, motor);
        assert_eq!(fresh.forces(), motor.forces());
        fresh.advance(0.8, 1e-5);
        motor.advance(0.8, 1e-5);
        assert_eq!(fresh.state, motor.state);
        // State and parameters set directly are seen at once.
        motor.state = MotorState { theta: 0.3, omega: 1000.0 };
        motor.params.mount_angle = -0.7;
        let p = &motor.params;
        let f = motor.forces();
        let centripetal = p.eccentric_mass * p.eccentricity * 1e6;
        assert_eq!(f.f_x, -centripetal * (-0.7f64).sin() * 0.3f64.sin());
        assert_eq!(f.f_z, -p.eccentric_mass * p.gravity - centripetal * 0.3f64.cos());
    }

    #[test]
    fn sin_of_sum_matches_libm() {
        // Knuth's two-sum: theta + d = t + err exactly, with t the rounded sum libm sees.
        let two_sum = |a: f64, b: f64| {
            let t = a + b;
            let bb = t - a;
            (t, (a - (t - bb)) + (b - bb))
        };
        // The full circle twice over, both signs, and far out (the rotor angle is never wrapped).
        let mut thetas = vec![0.0, -0.0];
        for k in 0..=1400 {
            let x = -7.0 + 0.01 * k as f64;
            thetas.extend([x, 1e4 + x, -1e4 + x, 1234.5678 + x]);
        }
        let mut small = vec![0.0, -0.0, SMALL_ANGLE, -SMALL_ANGLE];
        for k in 0..=100 {
            small.push(-SMALL_ANGLE + 0.001 * k as f64);
        }
        for x in [1e-300, 1e-12, 1e-8, 1e-4, 0.006, 0.013, 0.0499999] {
            small.extend([x, -x]);
        }
        let above = f64::from_bits(SMALL_ANGLE.to_bits() + 1);
        let inf = f64::INFINITY;
        let large = [above, -above, 0.06, -0.1, 1.0, -3.0, 100.0, f64::NAN, inf, -inf];
        let (mut worst, mut cases) = (0.0f64, 0);
        for &theta in &thetas {
            let (s, c) = theta.sin_cos();
            for &d in &small {
                let got = sin_of_sum(theta, s, c, d);
                // libm at the rounded angle t, and corrected to the exact theta + d: |err| is up
                // to 0.5 ulp(t), 9e-13 at 1e4 rad, which the angle addition does not suffer.
                let (t, err) = two_sum(theta, d);
                let (sin_t, cos_t) = t.sin_cos();
                let exact = sin_t + cos_t * err;
                // libm's error in sin(theta) and in `exact` (< 1 ulp each) plus the last rounding
                // (0.5 ulp): < 3e-16.
                assert!((got - exact).abs() <= 4e-16, "theta {theta}, d {d}: {got} vs {exact}");
                let plain = (got - sin_t).abs();
                assert!(plain <= 4e-16 + err.abs(), "theta {theta}, d {d}: {got} vs {sin_t}");
                worst = worst.max((got - exact).abs());
                cases += 1;
            }
            for &d in &large {
                let (got, want) = (sin_of_sum(theta, s, c, d), (theta + d).sin());
                let same = got.to_bits() == want.to_bits() || (got.is_nan() && want.is_nan());
                assert!(same, "theta {theta}, d {d}: {got} vs {want}");
            }
        }
        eprintln!("sin_of_sum: {cases} small-angle cases, worst |error| {worst:.2e}");
        // A non-finite angle stays NaN on both branches.
        for theta in [f64::NAN, f64::INFINITY] {
            let (s, c) = theta.sin_cos();
            assert!(sin_of_sum(theta, s, c, 0.01).is_nan() && sin_of_sum(theta, s, c, 1.0).is_nan());
        }
    }

    #[test]
    fn state_and_force_jets_are_the_differences_of_the_motion() {
        // A voltage ramp V(s) = 1 + 300 s - 2e5 s^2/2 from a spinning state, stepped finely.
        let voltage = Jet::new(1.0, 300.0, -2e5);
        let start = Motor::new(MotorParams::default(), MotorState { theta: 0.4, omega: 900.0 });
        let (theta, omega) = start.state_jets(&voltage);
        let jets = start.force_jets(theta, omega);
        let h = 2e-7;
        let mut motor = start.clone();
        let mut samples = vec![(motor.state, motor.forces())];
        for k in 0..2 {
            let v = Jet::new(voltage.at(k as f64 * h), voltage.d1 + k as f64 * h * voltage.d2, voltage.d2);
            motor.advance_polynomial(&v, h);
            samples.push((motor.state, motor.forces()));
        }
        let samples: [(MotorState, MotorForces); 3] = samples.try_into().unwrap();
        let check = |jet: Jet, y: [f64; 3], what: &str| {
            let d1 = (-3.0 * y[0] + 4.0 * y[1] - y[2]) / (2.0 * h);
            let d2 = (y[0] - 2.0 * y[1] + y[2]) / (h * h);
            assert!((jet.d1 - d1).abs() <= 1e-3 * jet.d1.abs(), "{what}': {} vs {d1}", jet.d1);
            assert!(
                (jet.d2 - d2).abs() <= 1e-3 * jet.d2.abs() + 1e-8 * jet.d1.abs() / h,
                "{what}'': {} vs {d2}",
                jet.d2
            );
        };
        check(theta, samples.map(|(s, _)| s.theta), "theta");
        check(omega, samples.map(|(s, _)| s.omega), "omega");
        check(jets[0], samples.map(|(_, f)| f.f_x), "f_x");
        check(jets[1], samples.map(|(_, f)| f.f_z), "f_z");
        check(jets[2], samples.map(|(_, f)| f.n_y), "n_y");
        // Held by static friction below the threshold: no motion, zero rates.
        let held = Motor::new(MotorParams::default(), MotorState::default());
        assert_eq!(held.state_jets(&Jet::constant(0.1)), (Jet::constant(0.0), Jet::constant(0.0)));
    }

    #[test]
    fn validate_names_the_bad_parameter() {
        let bad = MotorParams { inertia: 0.0, ..MotorParams::default() };
        assert!(bad.validate().unwrap_err().contains("J"));
        let bad = MotorParams { resistance: -1.0, ..MotorParams::default() };
        assert!(bad.validate().unwrap_err().contains("R"));
        let bad = MotorParams { eccentric_mass: -1e-3, ..MotorParams::default() };
        assert!(bad.validate().unwrap_err().contains("m"));
        let bad = MotorParams { coulomb_friction: f64::NAN, ..MotorParams::default() };
        assert!(bad.validate().unwrap_err().contains("not a finite"));
        assert!(MotorParams::default().validate().is_ok());
    }
}

//! Motor speed controller: inverse dynamics of eq (6) plus a PI law, eq (10) as corrected in
//! docs/paper-reading.md section 4:
//!
//! V_s = [(k_T^2 + R b) w + R m g r sin(theta) + c R sign(w)] / k_T + d + u,
//! u   = K_P (w_ref - w) + K_I * integral(w_ref - w) dt,
//!
//! saturated to |V_s| <= V_max. `sign(0) = 0`: a rotor at rest gets no Coulomb compensation
//! (at rest eq (6)'s friction is static and its direction unknown); the PI term breaks it away.
//!
//! Anti-windup: conditional integration (clamping). Over a step the error is held, so the
//! integral gains exactly `e h`, unless the unsaturated output is beyond a limit and `e`
//! would push it further out (`V > V_max` with `e > 0`, or `V < -V_max` with `e < 0`); then
//! the integral is frozen for that step. It needs `K_I >= 0`, which `validate` enforces.
//!
//! Co-simulation shape: `output` is a pure function of the held inputs and the integral;
//! `advance` integrates the integral over one communication step.

use crate::motor::MotorParams;
// sign(0) = 0: eq (10)'s Coulomb compensation is off for a rotor at rest.
use crate::switching::{sign, sign_after_event};
use crate::taylor::Jet;
use model_params::{model_params, Params};
use serde::{Deserialize, Serialize};

model_params! {
    /// Gains, limits and the controller's own copy of the motor model (eq 10), declared once
    /// (the SpeedController FMU's parameters are these). The model copy defaults to
    /// `MotorParams::DEFAULT`; change it to study model mismatch. Default gains:
    /// docs/paper-reading.md section 4.
    pub struct SpeedControllerParams {
        k_p as "K_P": "V.s/rad" = 0.0072, non_negative, "Proportional gain K_P of u (eq 10)";
        /// Conditional integration (and plain stability) needs non-negative gains.
        k_i as "K_I": "V/rad" = 0.72, non_negative, "Integral gain K_I of u (eq 10)";
        disturbance as "d": "V" = 0.0, finite, "Disturbance d: a systematic error of the inverse dynamics (eq 10)";
        v_max as "V_max": "V" = 3.0, positive, "Supply limit: |V_s| <= V_max, with anti-windup (conditional integration)";
        torque_constant as "k_T": "N.m/A" = MotorParams::DEFAULT.torque_constant, positive, "Controller's model of the torque constant k_T (eq 10)";
        resistance as "R": "Ohm" = MotorParams::DEFAULT.resistance, positive, "Controller's model of the resistance R (eq 10)";
        viscous_friction as "b": "N.m.s/rad" = MotorParams::DEFAULT.viscous_friction, non_negative, "Controller's model of the viscous friction b (eq 10)";
        coulomb_friction as "c": "N.m" = MotorParams::DEFAULT.coulomb_friction, non_negative, "Controller's model of the Coulomb friction c (eq 10)";
        eccentric_mass as "m": "kg" = MotorParams::DEFAULT.eccentric_mass, non_negative, "Controller's model of the eccentric mass m (eq 10)";
        eccentricity as "r": "m" in "mm" = MotorParams::DEFAULT.eccentricity, non_negative, "Controller's model of the eccentricity r (eq 10)";
        gravity as "g": "m/s2" = MotorParams::DEFAULT.gravity, non_negative, "Acceleration of gravity g";
    }
}

impl SpeedControllerParams {
    /// The default gains and limits with the model copied from `motor`.
    pub fn with_motor_model(motor: &MotorParams) -> Self {
        Self {
            torque_constant: motor.torque_constant,
            resistance: motor.resistance,
            viscous_friction: motor.viscous_friction,
            coulomb_friction: motor.coulomb_friction,
            eccentric_mass: motor.eccentric_mass,
            eccentricity: motor.eccentricity,
            gravity: motor.gravity,
            ..Self::DEFAULT
        }
    }

    /// Rejects parameters the law cannot use; the message names the parameter and why.
    /// Every check is a single parameter's declared range: the law has no check across
    /// parameters.
    pub fn validate(&self) -> Result<(), String> {
        self.check_ranges()
    }

    /// The inverse-dynamics part of eq (10), V: the voltage that holds speed `omega` at
    /// angle `theta` in the controller's model.
    pub fn inverse_dynamics(&self, omega: f64, theta: f64) -> f64 {
        self.inverse_dynamics_at(omega, theta.sin())
    }

    /// `inverse_dynamics` with sin(theta) given.
    fn inverse_dynamics_at(&self, omega: f64, sin_theta: f64) -> f64 {
        let (k_t, r) = (self.torque_constant, self.resistance);
        ((k_t * k_t + r * self.viscous_friction) * omega
            + r * self.eccentric_mass * self.gravity * self.eccentricity * sin_theta
            + self.coulomb_friction * r * sign(omega))
            / k_t
    }
}

/// Inputs, sampled at a communication point and held over the step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SpeedControllerInputs {
    /// w_ref, rad/s (signed).
    pub omega_ref: f64,
    /// w, rad/s: measured rotor speed.
    pub omega: f64,
    /// theta, rad: measured rotor angle from the downward vertical.
    pub theta: f64,
}

/// Outputs; all have direct feedthrough from the inputs.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SpeedControllerOutputs {
    /// V_s, V, after saturation: |voltage| <= V_max.
    pub voltage: f64,
    /// V_s before saturation, V (diagnostic).
    pub voltage_unsaturated: f64,
    /// True when the limit is active.
    pub saturated: bool,
}

/// The controller's internal state.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SpeedControllerState {
    /// integral(w_ref - w) dt, rad. At steady state K_I * integral = -d plus model errors.
    pub integral: f64,
}

/// Model Exchange: how far inside the limit |V_s before saturation| must come back before a
/// frozen integral integrates again, V (`SpeedController::frozen_after_event`).
pub const RELEASE_BAND: f64 = 1e-3;

/// Model Exchange: a switching function this close to 0 at an event has crossed (V or rad/s).
pub const SWITCH_MARGIN: f64 = 1e-9;

/// Model Exchange's discrete state of the speed controller: decided at events, held in between.
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct SpeedControllerModes {
    /// Conditional integration holds the integral.
    pub frozen: bool,
    /// |V_s before saturation| > V_max.
    pub saturated: bool,
    /// The sign of each switching function after the event.
    pub signs: [f64; 5],
}

/// Eq (10) with saturation and conditional-integration anti-windup.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SpeedController {
    pub params: SpeedControllerParams,
    pub state: SpeedControllerState,
}

impl SpeedController {
    /// Validates `params`; the integral starts at 0.
    pub fn new(params: SpeedControllerParams) -> Result<Self, String> {
        params.validate()?;
        Ok(Self { params, state: SpeedControllerState::default() })
    }

    /// The integral that makes `u = 0` the steady state despite `d` (K_I * integral = -d),
    /// for starting a simulation in equilibrium. Zero when K_I = 0.
    pub fn equilibrium_integral(&self) -> f64 {
        if self.params.k_i > 0.0 {
            -self.params.disturbance / self.params.k_i
        } else {
            0.0
        }
    }

    /// V_s from the held inputs and the current integral (eq 10, saturated). No state change.
    pub fn output(&self, inputs: &SpeedControllerInputs) -> SpeedControllerOutputs {
        let p = &self.params;
        let raw = self.unsaturated(inputs, inputs.theta.sin());
        // v_max > 0 is validated, but not in a state from fmi2DeSerializeFMUstate, and clamp
        // panics on min > max or NaN: such a limit makes V_s NaN, which the export layer refuses.
        let voltage = if p.v_max >= 0.0 { raw.clamp(-p.v_max, p.v_max) } else { f64::NAN };
        SpeedControllerOutputs { voltage, voltage_unsaturated: raw, saturated: raw.abs() > p.v_max }
    }

    /// Eq (10) before saturation, with sin(theta) given.
    fn unsaturated(&self, inputs: &SpeedControllerInputs, sin_theta: f64) -> f64 {
        let p = &self.params;
        let error = inputs.omega_ref - inputs.omega;
        let u = p.k_p * error + p.k_i * self.state.integral;
        p.inverse_dynamics_at(inputs.omega, sin_theta) + p.disturbance + u
    }

    /// Integrates the error over [t, t+h] with the inputs held (exactly `e h`), unless that
    /// would drive a saturated output further into saturation (conditional integration).
    pub fn advance(&mut self, inputs: &SpeedControllerInputs, h: f64) {
        if !self.winding_up(inputs) {
            self.state.integral += (inputs.omega_ref - inputs.omega) * h;
        }
    }

    /// Model Exchange's switching functions, each crossing zero where eq (10)'s law switches:
    /// V_s before saturation minus V_max and plus V_max (saturation, and with it conditional
    /// integration), the speed error (conditional integration starts or ends where it reverses),
    /// omega (the Coulomb term c R sign(omega)/k_T jumps), and while the integral is `frozen`
    /// the release of conditional integration, |V_s before saturation| - (V_max -
    /// `RELEASE_BAND`) (1 while integrating). The error's sign only matters while the output is
    /// `saturated` or the integral `frozen`; otherwise that function is held at 1: a loop that
    /// holds its speed has an error of ~1e-11 rad/s around 0, whose every sign change would be
    /// an event that changes nothing (an event storm under a variable-step solver).
    pub fn switching_functions(&self, inputs: &SpeedControllerInputs, frozen: bool, saturated: bool) -> [f64; 5] {
        let raw = self.unsaturated(inputs, inputs.theta.sin());
        let v_max = self.params.v_max;
        let release = if frozen { raw.abs() - (v_max - RELEASE_BAND) } else { 1.0 };
        let error = if frozen || saturated { inputs.omega_ref - inputs.omega } else { 1.0 };
        [raw - v_max, raw + v_max, error, inputs.omega, release]
    }

    /// Model Exchange's event update: the modes after an event at the current inputs and
    /// integral, from the modes `before` (None: the initial event). Saturation is
    /// Co-Simulation's rule; conditional integration freezes where Co-Simulation would
    /// (`winding_up`) and, frozen, stays frozen while the error still pushes outwards and
    /// |V_s before saturation| is within `RELEASE_BAND` of V_max. The band is what makes the
    /// mode well defined: without it the integral would slide along |V| = V_max by switching at
    /// every instant (Co-Simulation does that once per step), which a variable-step solver
    /// cannot follow (docs/assumptions.md). A switching function within `SWITCH_MARGIN` of 0
    /// counts as crossed (`sign_after_event`); the error's sign is read live where its function
    /// was held at 1.
    pub fn modes_after_event(
        &self,
        inputs: &SpeedControllerInputs,
        before: Option<SpeedControllerModes>,
    ) -> SpeedControllerModes {
        let (frozen_before, saturated_before) = before.map_or((false, false), |m| (m.frozen, m.saturated));
        let z = self.switching_functions(inputs, frozen_before, saturated_before);
        let mut s = [0.0; 5];
        for (i, (si, zi)) in s.iter_mut().zip(z).enumerate() {
            *si = sign_after_event(zi, before.map_or(0.0, |m| m.signs[i]), SWITCH_MARGIN);
        }
        if !(frozen_before || saturated_before) {
            s[2] = sign(inputs.omega_ref - inputs.omega);
        }
        let saturated = s[0] > 0.0 || s[1] < 0.0;
        let frozen = if frozen_before {
            let raw = z[0] + self.params.v_max;
            s[4] > 0.0 && ((raw > 0.0 && s[2] > 0.0) || (raw < 0.0 && s[2] < 0.0))
        } else {
            (s[0] > 0.0 && s[2] > 0.0) || (s[1] < 0.0 && s[2] < 0.0)
        };
        let signs = self.switching_functions(inputs, frozen, saturated).map(sign);
        SpeedControllerModes { frozen, saturated, signs }
    }

    /// d integral/dt with conditional integration `frozen` (Model Exchange decides it at events,
    /// by `winding_up`): the speed error, or 0.
    pub fn integral_rate(&self, inputs: &SpeedControllerInputs, frozen: bool) -> f64 {
        if frozen {
            0.0
        } else {
            inputs.omega_ref - inputs.omega
        }
    }

    /// Conditional integration: the output is saturated and the error would push it further.
    pub fn winding_up(&self, inputs: &SpeedControllerInputs) -> bool {
        let error = inputs.omega_ref - inputs.omega;
        let v_max = self.params.v_max;
        let raw = self.unsaturated(inputs, inputs.theta.sin());
        (raw > v_max && error > 0.0) || (raw < -v_max && error < 0.0)
    }

    /// `advance` with the inputs polynomials in time over the step (their jets at its start): the
    /// integral gains the exact integral of the error polynomial, unless conditional integration
    /// (decided at the start, as for held inputs) freezes it.
    pub fn advance_polynomial(&mut self, inputs: &SpeedControllerJets, h: f64) {
        if !self.winding_up(&inputs.values()) {
            self.state.integral += (inputs.omega_ref - inputs.omega).integral(h);
        }
    }

    /// Eq (10) along one direction (time, or one input for a partial derivative): the jets of
    /// (V_s before saturation, V_s) from the inputs' jets and the integral's. The Coulomb term
    /// c R sign(omega)/k_T is constant along the way (it jumps where omega crosses 0); V_s
    /// stays at +-V_max while saturated (a right derivative at the limit).
    pub fn output_jets(&self, inputs: &SpeedControllerJets, integral: Jet) -> (Jet, Jet) {
        let p = &self.params;
        let (k_t, r) = (p.torque_constant, p.resistance);
        let (sin_theta, _) = inputs.theta.sin_cos();
        let coulomb = p.coulomb_friction * r * sign(inputs.omega.value) / k_t;
        let raw = inputs.omega.scale((k_t * k_t + r * p.viscous_friction) / k_t)
            + sin_theta.scale(r * p.eccentric_mass * p.gravity * p.eccentricity / k_t)
            + (inputs.omega_ref - inputs.omega).scale(p.k_p)
            + integral.scale(p.k_i)
            + (coulomb + p.disturbance);
        (raw, raw.clamp(-p.v_max, p.v_max))
    }

    /// The integral's time jet: its rate is the error (eq 10's u), its second derivative the
    /// error's rate; both zero while conditional integration freezes it.
    pub fn integral_jet(&self, inputs: &SpeedControllerJets) -> Jet {
        let i = self.state.integral;
        if self.winding_up(&inputs.values()) {
            return Jet::constant(i);
        }
        let error = inputs.omega_ref - inputs.omega;
        Jet::new(i, error.value, error.d1)
    }
}

/// The inputs as jets along one direction (see `SpeedController::output_jets`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SpeedControllerJets {
    pub omega_ref: Jet,
    pub omega: Jet,
    pub theta: Jet,
}

impl SpeedControllerJets {
    /// The inputs themselves.
    pub fn values(&self) -> SpeedControllerInputs {
        SpeedControllerInputs { omega_ref: self.omega_ref.value, omega: self.omega.value, theta: self.theta.value }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::motor::{Motor, MotorState};

    const H: f64 = 1e-5;

    struct Trace {
        t: Vec<f64>,
        omega: Vec<f64>,
        voltage: Vec<f64>,
        integral: Vec<f64>,
    }

    /// Closed loop with the real motor: output from the current motor state, then both advance.
    fn run(ctrl: &mut SpeedController, motor: &mut Motor, seconds: f64, omega_ref: impl Fn(f64) -> f64) -> Trace {
        let n = (seconds / H).round() as usize;
        let mut tr = Trace { t: vec![], omega: vec![], voltage: vec![], integral: vec![] };
        for i in 0..n {
            let t = i as f64 * H;
            let inputs =
                SpeedControllerInputs { omega_ref: omega_ref(t), omega: motor.state.omega, theta: motor.state.theta };
            let out = ctrl.output(&inputs);
            tr.t.push(t);
            tr.omega.push(motor.state.omega);
            tr.voltage.push(out.voltage);
            tr.integral.push(ctrl.state.integral);
            motor.advance(out.voltage, H);
            ctrl.advance(&inputs, H);
        }
        tr
    }

    /// Last time |omega - target| > band, measured from `t0`: the settling time.
    fn settling_time(tr: &Trace, t0: f64, target: f64, band: f64) -> f64 {
        let last =
            tr.t.iter()
                .zip(&tr.omega)
                .filter(|(t, w)| **t >= t0 && (**w - target).abs() > band)
                .map(|(t, _)| *t)
                .fold(t0, f64::max);
        last + H - t0
    }

    fn mean_error_over(tr: &Trace, from: f64, target: f64) -> f64 {
        let tail: Vec<f64> =
            tr.t.iter().zip(&tr.omega).filter(|(t, _)| **t >= from).map(|(_, w)| *w - target).collect();
        tail.iter().sum::<f64>() / tail.len() as f64
    }

    /// Step 1200 -> 1000 rad/s from steady state: returns (settling 20 rad/s, settling 4 rad/s,
    /// overshoot below 1000 in rad/s).
    fn step_figures(params: SpeedControllerParams) -> (f64, f64, f64, Trace) {
        let mut ctrl = SpeedController::new(params).unwrap();
        let mut motor = Motor::new(MotorParams::default(), MotorState { theta: 0.0, omega: 1200.0 });
        let tr = run(&mut ctrl, &mut motor, 0.1, |_| 1000.0);
        let t20 = settling_time(&tr, 0.0, 1000.0, 20.0);
        let t4 = settling_time(&tr, 0.0, 1000.0, 4.0);
        let overshoot = 1000.0 - tr.omega.iter().cloned().fold(f64::INFINITY, f64::min);
        (t20, t4, overshoot, tr)
    }

    #[test]
    fn holds_steady_state_at_1200() {
        let mut ctrl = SpeedController::new(SpeedControllerParams::default()).unwrap();
        let mut motor = Motor::new(MotorParams::default(), MotorState { theta: 0.0, omega: 1200.0 });
        let tr = run(&mut ctrl, &mut motor, 0.05, |_| 1200.0);
        let worst = tr.omega.iter().map(|w| (w - 1200.0).abs()).fold(0.0, f64::max);
        eprintln!("steady 1200: worst deviation {worst:.4} rad/s");
        assert!(worst < 0.5, "{worst}");
    }

    #[test]
    fn step_1200_to_1000_settles_within_20_ms() {
        let (t20, t4, overshoot, tr) = step_figures(SpeedControllerParams::default());
        let final_err = mean_error_over(&tr, 0.08, 1000.0);
        eprintln!(
            "step 1200->1000, K_P=0.0072 K_I=0.72: settling(+-20 rad/s, 2 % of final) = {:.2} ms, \
             settling(+-4 rad/s, 2 % of step) = {:.2} ms, overshoot = {overshoot:.2} rad/s \
             ({:.1} % of step), mean error 80-100 ms = {final_err:.4} rad/s",
            t20 * 1e3,
            t4 * 1e3,
            overshoot / 2.0
        );
        assert!(t20 <= 0.020, "settling {t20}");
        // Linear theory (double pole at 200 rad/s, zero at 100 rad/s): 15.0 ms, 27 ms, 13.5 %.
        assert!((t20 - 0.0150).abs() < 0.5e-3, "{t20}");
        assert!((t4 - 0.0270).abs() < 0.5e-3, "{t4}");
        assert!((overshoot - 27.07).abs() < 0.5, "{overshoot}");
        assert!(final_err.abs() < 0.1);
    }

    #[test]
    fn proposed_gains_settle_in_2_percent_of_step_within_20_ms() {
        // Same critical damping, poles at 300 rad/s: K_P = 600/a, K_I = 300^2/a, a = k_T/(R J).
        let p = SpeedControllerParams { k_p: 0.0108, k_i: 1.62, ..Default::default() };
        let (t20, t4, overshoot, _) = step_figures(p);
        eprintln!(
            "step 1200->1000, K_P=0.0108 K_I=1.62: settling(20) = {:.2} ms, settling(4) = {:.2} ms, \
             overshoot = {overshoot:.2} rad/s",
            t20 * 1e3,
            t4 * 1e3
        );
        assert!(t4 <= 0.020, "{t4}");
        assert!(t20 <= 0.011, "{t20}");
    }

    #[test]
    fn zero_steady_state_error_with_disturbance() {
        let params = SpeedControllerParams { disturbance: 0.2, ..Default::default() };
        let mut ctrl = SpeedController::new(params).unwrap();
        let mut motor = Motor::new(MotorParams::default(), MotorState { theta: 0.0, omega: 1200.0 });
        let tr = run(&mut ctrl, &mut motor, 0.32, |t| if t < 0.05 { 1200.0 } else { 1000.0 });
        let err = mean_error_over(&tr, 0.30, 1000.0);
        eprintln!(
            "d = 0.2 V: mean error over 300-320 ms = {err:.5} rad/s, K_I*integral = {:.4} V",
            ctrl.params.k_i * ctrl.state.integral
        );
        assert!(err.abs() < 0.5, "{err}");
        // The integral has learned -d.
        assert!((ctrl.params.k_i * ctrl.state.integral + 0.2).abs() < 1e-3);
    }

    #[test]
    fn saturation_and_anti_windup() {
        // 4000 rad/s is out of reach at 3 V (no-load speed at 3 V is 3434 rad/s); 3000 rad/s
        // would not saturate for long (it needs only 2.64 V).
        let p = MotorParams::default();
        assert!(p.no_load_speed(3.0) < 3500.0);
        let mut ctrl = SpeedController::new(SpeedControllerParams::default()).unwrap();
        let mut motor = Motor::new(p, MotorState { theta: 0.0, omega: 1000.0 });
        let tr = run(&mut ctrl, &mut motor, 0.4, |t| if t < 0.2 { 4000.0 } else { 1000.0 });
        let v_max = tr.voltage.iter().map(|v| v.abs()).fold(0.0, f64::max);
        assert!(v_max <= 3.0, "{v_max}");
        // Integral while the reference is out of reach, and over the whole run.
        let i_sat = tr.t.iter().zip(&tr.integral).filter(|(t, _)| **t < 0.2).map(|(_, z)| z.abs()).fold(0.0, f64::max);
        let i_max = tr.integral.iter().map(|z| z.abs()).fold(0.0, f64::max);
        let after: Vec<(f64, f64)> =
            tr.t.iter().cloned().zip(tr.omega.iter().cloned()).filter(|(t, _)| *t >= 0.2).collect();
        let w_min = after.iter().map(|(_, w)| *w).fold(f64::INFINITY, f64::min);
        let w_peak = tr.omega.iter().cloned().fold(0.0, f64::max);
        let settle = settling_time(&tr, 0.2, 1000.0, 20.0);
        eprintln!(
            "anti-windup: peak speed {w_peak:.1} rad/s, max |V| {v_max:.3} V, max |K_I*integral| \
             {:.4} V while saturated, {:.4} V overall, undershoot after return {:.2} rad/s, \
             settling(20) {:.2} ms after return",
            ctrl.params.k_i * i_sat,
            ctrl.params.k_i * i_max,
            1000.0 - w_min,
            settle * 1e3
        );
        // The integral froze on entering saturation (it was 0 there): no windup at all. Without
        // anti-windup it would have gained ~0.2 s * 600 rad/s = 120 rad, i.e. K_I * 120 = 86 V.
        assert!(ctrl.params.k_i * i_sat < 0.05, "{i_sat}");
        // Afterwards it only carries the ordinary linear transient: from e0 = -625 rad/s the
        // integral peaks at e0/(200 e) = -1.15 rad, K_I * 1.15 = 0.83 V.
        assert!(ctrl.params.k_i * i_max < 1.0, "{i_max}");
        // On the way back V = -3 V until w ~ 1625 rad/s, then the loop is linear from an error
        // of ~ -625 rad/s with the integral near 0: linear overshoot 13.5 % * 625 = 84 rad/s.
        // Allow 100 rad/s; a wound-up integral would keep V = +3 V for > 50 ms instead.
        assert!(1000.0 - w_min < 100.0, "undershoot {}", 1000.0 - w_min);
        assert!(settle < 0.040, "{settle}");
    }

    #[test]
    fn start_from_rest_respects_v_max_and_sign_zero() {
        let ctrl = SpeedController::new(SpeedControllerParams::default()).unwrap();
        // sign(0) = 0: at rest only the gravity term and u act.
        let at_rest = ctrl.output(&SpeedControllerInputs { omega_ref: 0.0, omega: 0.0, theta: 0.0 });
        assert_eq!(at_rest.voltage, 0.0);
        let mut ctrl = ctrl;
        let mut motor = Motor::new(MotorParams::default(), MotorState::default());
        let tr = run(&mut ctrl, &mut motor, 0.2, |_| -1050.0);
        assert!(tr.voltage.iter().all(|v| v.abs() <= 3.0));
        let err = mean_error_over(&tr, 0.18, -1050.0);
        assert!(err.abs() < 0.5, "{err}");
    }

    #[test]
    fn model_mismatch_converges() {
        let motor_params = MotorParams::default();
        for (what, params) in [
            ("R +10 %", SpeedControllerParams { resistance: 13.2, ..Default::default() }),
            ("R -10 %", SpeedControllerParams { resistance: 10.8, ..Default::default() }),
            ("k_T +10 %", SpeedControllerParams { torque_constant: 8.8e-4, ..Default::default() }),
        ] {
            let mut ctrl = SpeedController::new(params).unwrap();
            let mut motor = Motor::new(motor_params.clone(), MotorState { theta: 0.0, omega: 1200.0 });
            let tr = run(&mut ctrl, &mut motor, 0.3, |_| 1000.0);
            let err = mean_error_over(&tr, 0.28, 1000.0);
            let t20 = settling_time(&tr, 0.0, 1000.0, 20.0);
            eprintln!("mismatch {what}: mean error 280-300 ms {err:.4} rad/s, settling(20) {:.2} ms", t20 * 1e3);
            assert!(err.abs() < 0.5, "{what}: {err}");
            assert!(t20 < 0.030, "{what}: {t20}");
        }
    }

    #[test]
    fn output_is_pure_and_advance_integrates_held_error() {
        let mut ctrl = SpeedController::new(SpeedControllerParams::default()).unwrap();
        let inputs = SpeedControllerInputs { omega_ref: 1000.0, omega: 990.0, theta: 0.3 };
        let a = ctrl.output(&inputs);
        let b = ctrl.output(&inputs);
        assert_eq!(a, b);
        assert_eq!(ctrl.state.integral, 0.0);
        ctrl.advance(&inputs, 1e-3);
        assert!((ctrl.state.integral - 10.0 * 1e-3).abs() < 1e-15);
        let p = &ctrl.params;
        let expected = p.inverse_dynamics(990.0, 0.3) + p.k_p * 10.0 + p.k_i * 0.01;
        assert!((ctrl.output(&inputs).voltage - expected).abs() < 1e-12);
    }

    #[test]
    fn advance_freezes_the_integral_exactly_when_winding_up() {
        // Near, inside and beyond both limits, moving out and in.
        let mut ctrl = SpeedController::new(SpeedControllerParams::default()).unwrap();
        let (mut frozen, mut near_limit) = (0, 0);
        // Eq (10) reaches 3 V at about 3430 rad/s; its gravity term spans +-0.055 V.
        let speeds = (0..200).map(|j| 3300.0 + 1.3 * j as f64).chain([0.0, 1000.0]);
        for omega in speeds.flat_map(|w| [w, -w]) {
            for e in [-500.0, -5.0, 0.0, 5.0, 500.0] {
                for k in 0..16 {
                    let inputs = SpeedControllerInputs { omega_ref: omega + e, omega, theta: 0.4 * k as f64 };
                    ctrl.state.integral = 0.002 * (k as f64 - 8.0);
                    let raw = ctrl.output(&inputs).voltage_unsaturated;
                    let winding_up = (raw > 3.0 && e > 0.0) || (raw < -3.0 && e < 0.0);
                    frozen += usize::from(winding_up);
                    near_limit += usize::from(!winding_up && (2.9..3.0).contains(&raw.abs()));
                    let expected = ctrl.state.integral + if winding_up { 0.0 } else { e * H };
                    ctrl.advance(&inputs, H);
                    assert_eq!(ctrl.state.integral, expected, "{inputs:?}");
                }
            }
        }
        assert!(frozen > 100 && near_limit > 100, "{frozen} {near_limit}");
    }

    #[test]
    fn the_error_indicator_is_held_at_1_where_its_sign_changes_no_mode() {
        let ctrl = SpeedController::new(SpeedControllerParams::default()).unwrap();
        // A loop holding 1000 rad/s: the error flickers around 0 by 1e-11 rad/s.
        let modes =
            ctrl.modes_after_event(&SpeedControllerInputs { omega_ref: 1000.0, omega: 1000.0, theta: 0.2 }, None);
        assert!(!modes.saturated && !modes.frozen);
        for e in [1e-11, -1e-11, 0.0] {
            let held = SpeedControllerInputs { omega_ref: 1000.0 + e, omega: 1000.0, theta: 0.2 };
            let z = ctrl.switching_functions(&held, modes.frozen, modes.saturated);
            assert_eq!(z[2], 1.0, "{e}");
            assert!(z.iter().all(|z| z.abs() > 1e-3), "{z:?}");
            assert_eq!(ctrl.modes_after_event(&held, Some(modes)), modes);
        }
        // Saturated (4000 rad/s asked at 3400): the error's sign decides conditional integration.
        let out_of_reach = SpeedControllerInputs { omega_ref: 4000.0, omega: 3400.0, theta: 0.0 };
        let saturated = ctrl.modes_after_event(&out_of_reach, None);
        assert!(saturated.saturated && saturated.frozen);
        assert_eq!(ctrl.switching_functions(&out_of_reach, true, true)[2], 600.0);
        // Entering saturation from the held-at-1 state reads the error live.
        let entering = ctrl.modes_after_event(&out_of_reach, Some(modes));
        assert!(entering.saturated && entering.frozen, "{entering:?}");
    }

    #[test]
    fn validate_names_the_bad_parameter() {
        let bad = SpeedControllerParams { v_max: 0.0, ..Default::default() };
        assert!(bad.validate().unwrap_err().contains("V_max"));
        let bad = SpeedControllerParams { k_i: -1.0, ..Default::default() };
        assert!(bad.validate().unwrap_err().contains("K_I"));
        let bad = SpeedControllerParams { resistance: f64::NAN, ..Default::default() };
        assert!(bad.validate().unwrap_err().contains("R"));
        assert!(SpeedController::new(SpeedControllerParams { torque_constant: 0.0, ..Default::default() }).is_err());
        assert!(SpeedControllerParams::default().validate().is_ok());
    }
}

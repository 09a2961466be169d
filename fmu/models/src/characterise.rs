//! Open-loop characterisation of the platform: creep velocity versus motor speed with the
//! motors held at prescribed speeds (no motor dynamics), and the speed range per platform mass.
//! Pure functions; the CLI that writes CSV/PNG calls these.

use crate::motor::{Motor, MotorParams, MotorState};
use crate::platform::{ActuatorLoads, Platform, PlatformParams};
use serde::{Deserialize, Serialize};
use std::f64::consts::{FRAC_PI_2, TAU};

/// Communication step used by the characterisation runs, s. The loads are sampled at the
/// midpoint of each interval (second-order accurate zero-order hold).
pub const CHARACTERISE_STEP: f64 = 5e-6;

/// Two motors spinning at prescribed constant speeds: theta_i(t) = omega_i t + phase_i,
/// forces from eq (2) through `Motor::forces` (D at phi = +90 deg, E at phi = -90 deg).
#[derive(Clone, Debug)]
pub struct PrescribedDrive {
    motor_d: Motor,
    motor_e: Motor,
    pub omega_d: f64,
    pub omega_e: f64,
    pub phase_d: f64,
    pub phase_e: f64,
}

impl PrescribedDrive {
    /// Motors with the default `MotorParams` but the platform's eccentric masses.
    pub fn new(params: &PlatformParams, omega_d: f64, omega_e: f64, phase_d: f64, phase_e: f64) -> Self {
        let base = MotorParams { gravity: params.gravity, ..MotorParams::default() };
        let pd = MotorParams { eccentric_mass: params.eccentric_mass_d, mount_angle: FRAC_PI_2, ..base.clone() };
        let pe = MotorParams { eccentric_mass: params.eccentric_mass_e, mount_angle: -FRAC_PI_2, ..base };
        Self {
            motor_d: Motor::new(pd, MotorState::default()),
            motor_e: Motor::new(pe, MotorState::default()),
            omega_d,
            omega_e,
            phase_d,
            phase_e,
        }
    }

    /// Translation phase (docs/paper-reading.md section 2): omega_e = -omega_d, theta_e = -theta_d.
    pub fn translation(params: &PlatformParams, omega_d: f64) -> Self {
        Self::new(params, omega_d, -omega_d, 0.0, 0.0)
    }

    /// Eq (2) loads at time t.
    pub fn loads(&mut self, t: f64) -> ActuatorLoads {
        self.motor_d.state = MotorState { theta: self.omega_d * t + self.phase_d, omega: self.omega_d };
        self.motor_e.state = MotorState { theta: self.omega_e * t + self.phase_e, omega: self.omega_e };
        ActuatorLoads { d: self.motor_d.forces(), e: self.motor_e.forces() }
    }
}

/// Runs `platform` for `steps` communication steps of `h` from time `t0`, loads sampled at
/// each interval's midpoint. Calls `each(t_end, platform, lifted_this_step)` after every step.
pub fn run_prescribed(
    platform: &mut Platform,
    drive: &mut PrescribedDrive,
    t0: f64,
    h: f64,
    steps: usize,
    mut each: impl FnMut(f64, &Platform, bool),
) {
    for k in 0..steps {
        let t = t0 + k as f64 * h;
        let loads = drive.loads(t + 0.5 * h);
        let report = platform.advance(&loads, h);
        each(t + h, platform, report.lifted_any);
    }
}

/// Steady creep in translation phase at one speed.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct CreepStats {
    /// |omega_d| = |omega_e|, rad/s.
    pub omega: f64,
    /// Mean body velocity, m/s, inertial frame.
    pub v_x: f64,
    pub v_y: f64,
    /// Mean rotation rate, rad/s.
    pub omega_z: f64,
    /// Some leg lifted during the averaging window (the robot hops).
    pub lifted: bool,
}

/// Revolutions discarded as start-up, and revolutions averaged.
const SKIP_REVS: usize = 4;
const AVG_REVS: usize = 16;

/// Steady creep statistics at `omega` in translation phase, `spin` = sign of omega_d
/// (omega_e = -omega_d). Discards `SKIP_REVS` revolutions, then averages (by the net
/// displacement) over `AVG_REVS` whole revolutions.
pub fn creep_stats(params: &PlatformParams, omega: f64, spin: f64) -> CreepStats {
    let omega = omega.abs();
    let mut platform = Platform::new(params.clone()).expect("valid platform parameters");
    let mut drive = PrescribedDrive::translation(params, spin.signum() * omega);
    let period = TAU / omega;
    // An integer number of communication steps per revolution, close to CHARACTERISE_STEP.
    let per_rev = (period / CHARACTERISE_STEP).round().max(8.0) as usize;
    let h = period / per_rev as f64;
    run_prescribed(&mut platform, &mut drive, 0.0, h, SKIP_REVS * per_rev, |_, _, _| {});
    let start = platform.outputs();
    let mut lifted = false;
    let t0 = SKIP_REVS as f64 * period;
    run_prescribed(&mut platform, &mut drive, t0, h, AVG_REVS * per_rev, |_, _, l| lifted |= l);
    let end = platform.outputs();
    let span = AVG_REVS as f64 * period;
    CreepStats {
        omega,
        v_x: (end.x - start.x) / span,
        v_y: (end.y - start.y) / span,
        omega_z: (end.theta - start.theta) / span,
        lifted,
    }
}

/// Mean steady v_x (m/s) in translation phase at `omega`, `spin` = +1 or -1 the sign of
/// omega_d (omega_e = -omega_d).
pub fn creep_velocity(params: &PlatformParams, omega: f64, spin: f64) -> f64 {
    creep_stats(params, omega, spin).v_x
}

//! The physics of the vibration-driven micro-robot (the paper cited in docs/paper-reading.md, read as there)
//! and its controllers, as plain Rust data plus equations. No FFI here: the FMU crates under
//! `fmu/` wrap these types through `fmi-export`.
//!
//! Sign convention (kept everywhere): eq (2) exactly as printed. theta_i is the eccentric's
//! angle from the downward vertical, omega_i = d theta_i / dt, and motor D sits at phi_d = +90 deg,
//! motor E at phi_e = -90 deg. Pure translation needs omega_e = -omega_d.

pub mod characterise;
pub mod closed_loop;
pub mod feedforward;
pub mod motor;
pub mod one_dof;
pub mod phase_control;
pub mod platform;
pub mod position_controller;
pub mod position_laws;
pub mod speed_controller;
pub mod switching;
pub mod taylor;
pub mod trajectory;

/// Standard gravity used throughout, m/s^2 (docs/paper-reading.md section 1).
pub const GRAVITY: f64 = 9.81;

/// Refuses kinetic friction above static friction (the stick-slip law of
/// docs/paper-reading.md section 3 needs mu_k <= mu_s): the block's and the platform's check.
pub(crate) fn kinetic_not_above_static(mu_k: f64, mu_s: f64) -> Result<(), String> {
    if mu_k > mu_s {
        return Err(format!("parameter mu_k = {mu_k} must not exceed mu_s = {mu_s}"));
    }
    Ok(())
}

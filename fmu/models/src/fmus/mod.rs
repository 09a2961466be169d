//! The FMU adapters: each maps one model's physics onto its declared FMI variables. The cdylib
//! crates under `fmu/` export them with `fmi_export::export_fmu!`.

pub mod motor;
pub mod one_dof;
pub mod platform;
pub mod position_controller;
pub mod speed_controller;
pub mod trajectory;

/// Most internal steps one fmi2DoStep may take: beyond it a call would hang the host for
/// minutes, so the step is refused instead (about 0.3 s of work for the Platform).
pub const MAX_SUBSTEPS: f64 = 1e7;

/// Refuses a communication step `h` that needs more than `MAX_SUBSTEPS` steps of `solver_step`.
pub fn check_substeps(h: f64, solver_step: f64) -> Result<(), String> {
    let n = h / solver_step;
    if n > MAX_SUBSTEPS {
        Err(format!(
            "communication step {h} s needs {n:.3e} internal steps of solver_step = {solver_step} s, \
             more than the {MAX_SUBSTEPS:e} one fmi2DoStep may take: use shorter communication steps"
        ))
    } else {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fmi_export::check_declarations;

    #[test]
    fn every_adapter_declares_consistent_variables() {
        check_declarations::<motor::VibrationMotorFmu>().unwrap();
        check_declarations::<speed_controller::SpeedControllerFmu>().unwrap();
        check_declarations::<position_controller::PositionControllerFmu>().unwrap();
        check_declarations::<trajectory::TrajectoryFmu>().unwrap();
        check_declarations::<platform::PlatformFmu>().unwrap();
        check_declarations::<one_dof::OneDofFmu>().unwrap();
    }
}

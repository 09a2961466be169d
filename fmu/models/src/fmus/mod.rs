//! The FMU adapters: each maps one model's physics onto its declared FMI variables. The cdylib
//! crates under `fmu/` export them with `fmi_export::export_fmu!`.

pub mod motor;
pub mod one_dof;
pub mod platform;
pub mod position_controller;
pub mod speed_controller;
pub mod trajectory;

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

//! The VibrationMotor shared library: the FMI 2.0 co-simulation API over the motor model.
fmi_export::export_fmu!(microrobot_fmus::motor::VibrationMotorFmu);

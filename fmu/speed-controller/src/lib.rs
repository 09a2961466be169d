//! The SpeedController shared library: the FMI 2.0 co-simulation API over the model.
fmi_export::export_fmu!(microrobot_fmus::speed_controller::SpeedControllerFmu);

//! The FMU adapters: each maps one model's physics onto its declared FMI variables. The cdylib
//! crates under `fmu/` export them with `fmi_export::export_fmu!`.

pub mod motor;

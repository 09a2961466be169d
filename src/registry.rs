//! Every FMU of the workspace, found by `build.rs` under `fmu/`.

use fmi_model_description::ModelDescription;

pub struct FmuEntry {
    /// Cargo package of the cdylib.
    pub package: &'static str,
    /// Its library name: cargo writes `lib<library>.so`.
    pub library: &'static str,
    /// The crate's folder, relative to the workspace root; its `resources/` is packaged.
    pub crate_dir: &'static str,
    pub model_identifier: fn() -> &'static str,
    pub description: fn() -> ModelDescription,
    pub documentation: fn() -> String,
    pub check: fn() -> Result<(), String>,
}

include!(concat!(env!("OUT_DIR"), "/registry.rs"));

/// The entry whose model identifier is `id`.
pub fn find(id: &str) -> Option<&'static FmuEntry> {
    FMUS.iter().find(|e| (e.model_identifier)() == id)
}

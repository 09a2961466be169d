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
    /// The FMI 3.0 modelDescription.xml, from the same declarations.
    pub description_3: fn() -> fmi_model_description::fmi3::ModelDescription,
    pub documentation: fn() -> String,
    pub check: fn() -> Result<(), String>,
}

include!(concat!(env!("OUT_DIR"), "/registry.rs"));

/// The entry whose model identifier is `id`.
pub fn find(id: &str) -> Option<&'static FmuEntry> {
    FMUS.iter().find(|e| (e.model_identifier)() == id)
}

/// The registry as JSON, for tools outside Rust (tests/python/conftest.py): per FMU its
/// model identifier, Cargo package, crate folder and description.
pub fn json() -> String {
    let fmus: Vec<serde_json::Value> = FMUS
        .iter()
        .map(|e| {
            serde_json::json!({
                "model_identifier": (e.model_identifier)(),
                "package": e.package,
                "crate_dir": e.crate_dir,
                "description": (e.description)().authorship.description,
            })
        })
        .collect();
    serde_json::to_string_pretty(&fmus).expect("plain JSON values")
}

/// The README's table of FMUs (README.md shows exactly this; a test keeps them equal).
pub fn markdown_table() -> String {
    let mut table = String::from(
        "| FMU: FMI 2.0 `out/fmus/<Id>.fmu` and FMI 3.0 `out/fmus/fmi3/<Id>.fmu` | crate | interfaces | what it is |\n|---|---|---|---|\n",
    );
    for e in FMUS {
        let md = (e.description)();
        let interfaces = match (md.model_exchange.is_some(), md.co_simulation.is_some()) {
            (true, true) => "Co-Simulation, Model Exchange",
            (false, true) => "Co-Simulation",
            (true, false) => "Model Exchange",
            (false, false) => "none",
        };
        table.push_str(&format!(
            "| `{}` | `{}/` | {interfaces} | {} |\n",
            (e.model_identifier)(),
            e.crate_dir,
            md.authorship.description.unwrap_or_default().replace('|', "\\|")
        ));
    }
    table
}

//! The open-loop characterisation of the platform (issue: creep speed vs motor speed).

use std::path::Path;

/// Writes the creep map (CSV, PNG) and the speed-range table into `out_dir`.
pub fn write_all(_out_dir: &Path) -> Result<(), String> {
    Err("characterisation is not written yet".into())
}

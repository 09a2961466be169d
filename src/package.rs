//! Builds every FMU's shared library with cargo and zips it with its modelDescription.xml,
//! documentation and resources into `<ModelIdentifier>.fmu`.

use crate::registry::{FmuEntry, FMUS};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::Command;

/// The workspace root (this crate's manifest folder).
pub fn workspace_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Where cargo puts build output: `$CARGO_TARGET_DIR` or `<root>/target`.
pub fn target_dir() -> PathBuf {
    std::env::var_os("CARGO_TARGET_DIR").map(PathBuf::from).unwrap_or_else(|| workspace_root().join("target"))
}

/// The cargo profile the FMU libraries are built with (see the workspace Cargo.toml).
pub const PROFILE: &str = "fmu";

/// Runs `cargo build --profile fmu` for every FMU crate.
pub fn build_libraries() -> Result<(), String> {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let mut cmd = Command::new(cargo);
    cmd.current_dir(workspace_root()).args(["build", "--profile", PROFILE, "--quiet"]);
    for e in FMUS {
        cmd.args(["-p", e.package]);
    }
    let status = cmd.status().map_err(|e| format!("running cargo: {e}"))?;
    if status.success() {
        Ok(())
    } else {
        Err(format!("cargo build of the FMU libraries failed ({status})"))
    }
}

fn zip_error(e: impl std::fmt::Display) -> String {
    format!("writing the FMU archive: {e}")
}

/// Zips one FMU from an already built library into `out_dir`. Written to a temporary file
/// and renamed, so an interrupted run never leaves a half-written `.fmu`.
pub fn package(entry: &FmuEntry, library: &Path, out_dir: &Path) -> Result<PathBuf, String> {
    (entry.check)().map_err(|e| format!("{}: {e}", entry.package))?;
    let id = (entry.model_identifier)();
    let xml = (entry.description)().to_xml()?;
    let so = std::fs::read(library).map_err(|e| format!("{}: {e} (build it first)", library.display()))?;
    std::fs::create_dir_all(out_dir).map_err(|e| format!("{}: {e}", out_dir.display()))?;
    let target = out_dir.join(format!("{id}.fmu"));
    let tmp = crate::atomic::AtomicFile::create(&target).map_err(zip_error)?;
    let mut zip = zip::ZipWriter::new(tmp.reopen().map_err(zip_error)?);
    let options = zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    let mut add = |name: &str, bytes: &[u8]| -> Result<(), String> {
        zip.start_file(name, options).map_err(zip_error)?;
        zip.write_all(bytes).map_err(zip_error)
    };
    add("modelDescription.xml", xml.as_bytes())?;
    add(&format!("binaries/linux64/{id}.so"), &so)?;
    add("documentation/index.html", (entry.documentation)().as_bytes())?;
    let resources = workspace_root().join(entry.crate_dir).join("resources");
    if resources.is_dir() {
        let mut files: Vec<_> = std::fs::read_dir(&resources).map_err(zip_error)?.flatten().map(|e| e.path()).collect();
        files.sort();
        for file in files.iter().filter(|p| p.is_file()) {
            let name = file.file_name().unwrap().to_string_lossy();
            let bytes = std::fs::read(file).map_err(|e| format!("{}: {e}", file.display()))?;
            add(&format!("resources/{name}"), &bytes)?;
        }
    }
    zip.finish().map_err(zip_error)?;
    tmp.commit().map_err(zip_error)?;
    Ok(target)
}

/// Builds and packages every FMU into `out_dir`; returns the `.fmu` paths.
pub fn build_all(out_dir: &Path) -> Result<Vec<PathBuf>, String> {
    build_libraries()?;
    let lib_dir = target_dir().join(PROFILE);
    FMUS.iter()
        .map(|e| package(e, &lib_dir.join(format!("lib{}.so", e.library)), out_dir))
        .collect()
}

//! `microrobot compatibility --out DIR`: the compatibility information the FMI project asks of
//! an exporter, in the layout of its (former) Cross-Check repositories, which FMPy's
//! `fmpy.cross_check.validate_vendor_repo` checks:
//!
//! - `fmus/<fmiVersion>/cs/<platform>/microrobot/<version>/<Id>/`: the `.fmu`, `<Id>_ref.csv`,
//!   `<Id>_in.csv` (where it has inputs), `<Id>_ref.opt` and a `ReadMe.txt` naming the importers
//!   that ran it, one folder per `binaries/` platform the file carries;
//! - `results/<fmiVersion>/cs/<platform>/<importer>/<importer version>/microrobot/<version>/<Id>/`:
//!   `passed`, `<Id>_out.csv` and a `ReadMe.txt`, for each simulation result a test recorded (a
//!   static check, fmutool's, is named in the FMU's `ReadMe.txt` only).
//!
//! The results are those the tests produced: each test that runs an FMU's reference experiment
//! in an importer writes, once its assertions held, a record into [`RECORDS`]
//! (`<importer>_<fmiVersion>_<Id>.json`: importer, version, FMI version, platform, model, what
//! was checked, and the importer's output `<...>_out.csv` at the reference's times). Nothing is
//! filled in here: an importer without a record is listed as not run.

use microrobot::master::importer::FmuPackage;
use std::path::{Path, PathBuf};

/// Where the tests put their records (relative to the workspace root).
pub const RECORDS: &str = "out/compatibility-records";
/// Every importer the compatibility information speaks of, with the test that records it (or
/// where it is run without a per-FMU record).
const IMPORTERS: &[(&str, &str)] = &[
    ("fmi-rs", "tests/fmi_rs.rs (crates.io fmi + fmi-sim, the engine of fmusim)"),
    ("FMPy", "tests/python/test_crosscheck.py (simulate_fmu from the cross-check files)"),
    (
        "microrobot-master",
        "tests/python/test_crosscheck.py (cargo microrobot crosscheck, a fresh run vs the committed files)",
    ),
    ("fmutool", "tests/python/test_compliance.py, test_fmi3_fmutool.py (fmutool -check: static checks, no simulation)"),
    ("libcosim", "tests/python/test_engines.py (scenarios (b), (c) only: no per-FMU reference run)"),
    ("ecos", "tests/python/test_engines.py (scenarios (b), (c) only: no per-FMU reference run)"),
    ("wine", "scripts/test-windows.sh (win64 DLLs, scenarios (b), (c) vs linux64: no per-FMU reference run)"),
];

/// One importer's result for one FMU file, as a test wrote it.
#[derive(serde::Deserialize, Debug, Clone)]
pub struct Record {
    pub importer: String,
    pub version: String,
    pub fmi_version: String,
    pub platform: String,
    pub model: String,
    /// What the test checked, in a sentence (with its measured figure).
    pub checked: String,
    /// File name of the importer's output beside the record, if it simulated.
    pub out_csv: Option<String>,
}

fn io(path: &Path) -> impl Fn(std::io::Error) -> String + '_ {
    move |e| format!("{}: {e}", path.display())
}

fn copy(from: &Path, to: &Path) -> Result<(), String> {
    std::fs::copy(from, to).map(|_| ()).map_err(io(from))
}

/// Every record in `dir` (none if it does not exist).
pub fn records(dir: &Path) -> Result<Vec<Record>, String> {
    let Ok(entries) = std::fs::read_dir(dir) else { return Ok(vec![]) };
    let mut paths: Vec<PathBuf> =
        entries.flatten().map(|e| e.path()).filter(|p| p.extension().is_some_and(|x| x == "json")).collect();
    paths.sort();
    paths
        .iter()
        .map(|p| {
            let text = std::fs::read_to_string(p).map_err(io(p))?;
            serde_json::from_str(&text).map_err(|e| format!("{}: {e}", p.display()))
        })
        .collect()
}

/// The `binaries/` folders of an `.fmu`.
fn platforms(fmu: &Path) -> Result<Vec<String>, String> {
    let archive = zip::ZipArchive::new(std::fs::File::open(fmu).map_err(io(fmu))?).map_err(|e| e.to_string())?;
    let mut folders: Vec<String> = archive
        .file_names()
        .filter_map(|n| n.strip_prefix("binaries/")?.split_once('/').map(|(p, _)| p.to_string()))
        .collect();
    folders.sort();
    folders.dedup();
    Ok(folders)
}

/// Writes the compatibility folder `out` from the `.fmu` files in `fmu_dir` (FMI 2.0) and
/// `fmu_dir/fmi3`, the reference files in `crosscheck/` and the records in `records_dir`.
pub fn write(fmu_dir: &Path, records_dir: &Path, out: &Path) -> Result<Vec<PathBuf>, String> {
    use microrobot::package::{reference_dir, FmiVersion};
    let exporter_version = env!("CARGO_PKG_VERSION");
    let records = records(records_dir)?;
    if out.exists() {
        std::fs::remove_dir_all(out).map_err(io(out))?;
    }
    let mut written = vec![];
    for version in [FmiVersion::Fmi2, FmiVersion::Fmi3] {
        for entry in microrobot::registry::FMUS {
            let id = (entry.model_identifier)();
            let fmu = version.out_dir(fmu_dir).join(format!("{id}.fmu"));
            let package =
                FmuPackage::unpack(&fmu).map_err(|e| format!("{}: {e} (run cargo fmus first)", fmu.display()))?;
            let fmi_version = version.number();
            let ran: Vec<&Record> = records.iter().filter(|r| r.model == id && r.fmi_version == fmi_version).collect();
            for platform in platforms(&fmu)? {
                let dir = out
                    .join("fmus")
                    .join(fmi_version)
                    .join("cs")
                    .join(&platform)
                    .join("microrobot")
                    .join(exporter_version)
                    .join(id);
                std::fs::create_dir_all(&dir).map_err(io(&dir))?;
                copy(&fmu, &dir.join(format!("{id}.fmu")))?;
                for suffix in ["_ref.csv", "_in.csv", "_ref.opt"] {
                    let file = reference_dir(id).join(format!("{id}{suffix}"));
                    if file.is_file() {
                        copy(&file, &dir.join(format!("{id}{suffix}")))?;
                    }
                }
                let mut readme = format!(
                    "{id} {fmi_version} Co-Simulation FMU, binaries/{platform}, exported by microrobot {exporter_version}\n\
                     ({description})\n\n\
                     Reference experiment: {id}_ref.opt with {id}_in.csv (inputs linearly interpolated, a repeated\n\
                     time is a step applying from that communication point on), reference result {id}_ref.csv,\n\
                     made by our master (cargo microrobot crosscheck). The .fmu carries the same files in\n\
                     extra/org.fmi-standard.fmi-ls-ref/ (FMI-LS-REF draft 1.0.0-alpha.1).\n\n\
                     Importers that ran this file (recorded by the tests, on the platform named):\n",
                    description = package.description.authorship.description.clone().unwrap_or_default()
                );
                for (importer, test) in IMPORTERS {
                    let mine: Vec<&&Record> = ran.iter().filter(|r| r.importer == *importer).collect();
                    if mine.is_empty() {
                        readme += &format!("- {importer}: no record for this file; {test}\n");
                    }
                    for r in mine {
                        readme += &format!("- {} {} on {}: passed: {}\n", r.importer, r.version, r.platform, r.checked);
                    }
                }
                if platform.contains("darwin") {
                    readme += "\nThe macOS binaries are built and checked, not run here (no macOS loader).\n";
                }
                std::fs::write(dir.join("ReadMe.txt"), readme).map_err(io(&dir))?;
                written.push(dir);
            }
            // a result folder says `passed` with the importer's output (the validator reads it)
            for r in ran.iter().filter(|r| r.out_csv.is_some()) {
                let dir = out
                    .join("results")
                    .join(fmi_version)
                    .join("cs")
                    .join(&r.platform)
                    .join(&r.importer)
                    .join(&r.version)
                    .join("microrobot")
                    .join(exporter_version)
                    .join(id);
                std::fs::create_dir_all(&dir).map_err(io(&dir))?;
                std::fs::write(dir.join("passed"), "").map_err(io(&dir))?;
                if let Some(csv) = &r.out_csv {
                    copy(&records_dir.join(csv), &dir.join(format!("{id}_out.csv")))?;
                }
                let readme =
                    format!("{} {} ran {id} ({fmi_version}, {}): {}\n", r.importer, r.version, r.platform, r.checked);
                std::fs::write(dir.join("ReadMe.txt"), readme).map_err(io(&dir))?;
                written.push(dir);
            }
        }
    }
    Ok(written)
}

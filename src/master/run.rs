//! Running a scenario end to end (`microrobot run`) and packaging one as `.ssp`
//! (`microrobot ssp`).

use super::api::{Prepared, RunOptions, Simulated};
use super::output::{plot, CsvWriter};
use super::ssd::{Scenario, SSD_NAME};
use super::system::System;
use super::{config, Error};
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What `run_scenario` produced: the run (the type `api::simulate` returns too) and the files
/// it wrote. `run.failure` is set when an FMU failed mid-run: the CSV then holds the rows up to
/// the failure.
pub struct RunReport {
    pub run: Simulated,
    pub csv: PathBuf,
    pub png: Option<PathBuf>,
}

impl RunReport {
    /// `Err` with the FMU failure, if there was one.
    pub fn into_result(self) -> Result<RunReport, Error> {
        match &self.run.failure {
            Some(f) => Err(Error::Fmu(f.clone())),
            None => Ok(self),
        }
    }
}

/// Loads, checks, initializes and runs the scenario at `path` (a `.ssp` or a scenario folder),
/// writing `results.csv` and `plot.png` into `opts.out_dir`. Nothing is written when the
/// description is invalid or initialization fails.
pub fn run_scenario(path: &Path, opts: &RunOptions) -> Result<RunReport, Error> {
    let load_start = Instant::now();
    let scenario = Scenario::open(path, opts.fmu_dir.as_deref())?;
    let mut run = Prepared::new(&scenario, opts, &[])?;
    let load = load_start.elapsed();
    let started = Instant::now();
    run.system.initialize()?;
    std::fs::create_dir_all(&opts.out_dir).map_err(|e| Error::Io(format!("{}: {e}", opts.out_dir.display())))?;
    let csv_path = opts.out_dir.join("results.csv");
    let mut csv = CsvWriter::create(&csv_path, &run.recording.columns)?;
    let (n, every) = (run.total_steps(), run.every);
    let bar = (opts.progress && std::io::stderr().is_terminal() && n >= 20_000).then(|| {
        let b = indicatif::ProgressBar::with_draw_target(Some(n), indicatif::ProgressDrawTarget::stderr());
        b.set_style(
            indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} steps  t = {msg} s  ({eta} left)")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    });
    let failure = run.advance(&mut |row| csv.row(row), &mut |k, system| {
        if let Some(b) = &bar {
            if k % 2000 < every || k == n {
                b.set_message(format!("{:.4}", system.time()));
                b.set_position(k);
            }
        }
    })?;
    let wall = started.elapsed();
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let csv = csv.finish()?;
    let (system, h) = (&run.system, run.step);
    let png = if opts.no_plot || run.recording.rows() < 2 {
        None
    } else {
        // The order the connections passed (not the one asked for), and on how many.
        let uses = system.interpolation_use();
        let top = uses.iter().map(|u| u.order).max().unwrap_or(0);
        let on_top: usize = uses.iter().filter(|u| u.order == top).map(|u| u.connections).sum();
        let all: usize = uses.iter().map(|u| u.connections).sum();
        let title = match (top, on_top == all) {
            (0, _) => format!("{} ({:?}, h = {h} s)", system.name, system.method),
            (k, true) => format!("{} ({:?}, h = {h} s, interpolation {k})", system.name, system.method),
            (k, false) => {
                format!(
                    "{} ({:?}, h = {h} s, interpolation {k} on {on_top} of {all} connections)",
                    system.name, system.method
                )
            }
        };
        match plot(&run.recording, &run.to_plot, &opts.out_dir.join("plot.png"), &title) {
            Ok(p) => Some(p),
            Err(e) => {
                log::warn!("{e}");
                None
            }
        }
    };
    let _ = std::io::stderr().flush();
    Ok(RunReport { run: run.finish(load, wall, failure), csv, png })
}

/// Zips a scenario folder's `SystemStructure.ssd` (plus any `.ssv` files beside it) and every
/// FMU it references (from the folder, else from `fmu_dir`) into an `.ssp` at `out`. The
/// description is fully checked first (the FMUs are unpacked and their descriptions compared,
/// nothing is instantiated); the archive is written to a temp file and renamed.
pub fn package_ssp(scenario_dir: &Path, fmu_dir: &Path, out: &Path) -> Result<PathBuf, Error> {
    let scenario = Scenario::open(scenario_dir, Some(fmu_dir))?;
    if !scenario_dir.is_dir() {
        return config(format!("{}: not a scenario folder", scenario_dir.display()));
    }
    System::check(&scenario.spec)?;
    let dir = out.parent().filter(|p| !p.as_os_str().is_empty()).unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir).map_err(|e| Error::Io(format!("{}: {e}", dir.display())))?;
    let tmp = crate::atomic::AtomicFile::create(out).map_err(|e| Error::Io(format!("{}: {e}", dir.display())))?;
    let zerr = |e: &dyn std::fmt::Display| Error::Io(format!("{}: {e}", out.display()));
    let mut zip = zip::ZipWriter::new(tmp.reopen().map_err(|e| zerr(&e))?);
    let options = zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Deflated);
    // FMUs are zip archives already: stored, not deflated again (faster to unpack).
    let stored = zip::write::SimpleFileOptions::default().compression_method(zip::CompressionMethod::Stored);
    let mut add = |name: &str, file: &Path| -> Result<(), Error> {
        let bytes = std::fs::read(file).map_err(|e| Error::Io(format!("{}: {e}", file.display())))?;
        let o = if name.ends_with(".fmu") { stored } else { options };
        zip.start_file(name, o).map_err(|e| zerr(&e))?;
        zip.write_all(&bytes).map_err(|e| zerr(&e))
    };
    add(SSD_NAME, &scenario_dir.join(SSD_NAME))?;
    let mut extra: Vec<PathBuf> = std::fs::read_dir(scenario_dir)
        .map_err(|e| Error::Io(format!("{}: {e}", scenario_dir.display())))?
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.extension().is_some_and(|x| x == "ssv" || x == "ssm"))
        .collect();
    extra.sort();
    for p in extra {
        add(&p.file_name().unwrap().to_string_lossy(), &p)?;
    }
    let mut done = Vec::new();
    for c in &scenario.spec.components {
        if done.contains(&c.source) {
            continue;
        }
        add(&c.source, &c.fmu)?;
        done.push(c.source.clone());
    }
    zip.finish().map_err(|e| zerr(&e))?;
    tmp.commit().map_err(|e| zerr(&e))?;
    Ok(out.to_path_buf())
}

//! Running a scenario end to end (`microrobot run`) and packaging one as `.ssp`
//! (`microrobot ssp`).

use super::api::Prepared;
use super::output::{plot, CsvWriter, Recording};
use super::ssd::{Method, Scenario, SSD_NAME};
use super::system::System;
use super::{config, Error, FmuError};
use std::io::{IsTerminal, Write};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// An override applied during a run: at the first communication point >= `time`, set the Real
/// variable `signal` (`Component.variable`, an unconnected input or a tunable parameter) to
/// `value`. Meant for what-if experiments and for testing the master's failure handling.
#[derive(Clone, Debug)]
pub struct Perturbation {
    pub time: f64,
    pub signal: String,
    pub value: f64,
}

#[derive(Clone, Debug, Default)]
pub struct RunOptions {
    /// Where FMUs named by a scenario folder's ssd are looked up (not needed for a `.ssp`).
    pub fmu_dir: Option<PathBuf>,
    /// Output folder: gets `results.csv` and `plot.png`.
    pub out_dir: PathBuf,
    pub method: Option<Method>,
    pub step: Option<f64>,
    /// Input interpolation order (0 = hold; default: the ssd annotation, else 0).
    pub interpolation: Option<u32>,
    pub stop: Option<f64>,
    pub output_interval: Option<f64>,
    /// Signals to record; default: every output connector declared in the ssd.
    pub signals: Option<Vec<String>>,
    /// Signals to plot; default: the ssd annotation's `plot`, else the first four recorded.
    pub plot: Option<Vec<String>>,
    /// Skip the PNG.
    pub no_plot: bool,
    /// Show a progress bar (only drawn when stderr is a terminal).
    pub progress: bool,
    pub perturbations: Vec<Perturbation>,
    /// The model-exchange method's relative and absolute tolerances (default 1e-6, 1e-9).
    pub rtol: Option<f64>,
    pub atol: Option<f64>,
}

/// What a run produced. `failure` is set when an FMU failed mid-run: the CSV then holds the
/// rows up to the failure.
pub struct RunReport {
    pub csv: PathBuf,
    pub png: Option<PathBuf>,
    pub recording: Recording,
    pub steps: u64,
    pub step: f64,
    pub method: Method,
    /// The input interpolation order used.
    pub interpolation: u32,
    pub order: Vec<String>,
    pub end_time: f64,
    /// Wall time of reading the description, unpacking and checking the FMUs, loading the
    /// libraries and instantiating.
    pub load: Duration,
    /// Wall time of initialization plus the step loop (no file unpacking, no plotting).
    pub wall: Duration,
    pub warnings: Vec<(String, usize, Vec<String>)>,
    pub failure: Option<FmuError>,
    /// The model-exchange method: the solver's steps, evaluations and events.
    pub solver: Option<String>,
}

impl RunReport {
    /// `Err` with the FMU failure, if there was one.
    pub fn into_result(self) -> Result<RunReport, Error> {
        match &self.failure {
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
    let mut solver = None;
    #[cfg(feature = "model-exchange")]
    if run.system.method == Method::ModelExchange {
        let (failure, stats) = run.advance_model_exchange(&mut |row| csv.row(row))?;
        solver = Some(stats.summary());
        return finish(run, csv, opts, load, started, failure, solver);
    }
    let failure = run.advance(&mut |row| csv.row(row), &mut |k, system| {
        if let Some(b) = &bar {
            if k % 2000 < every || k == n {
                b.set_message(format!("{:.4}", system.time()));
                b.set_position(k);
            }
        }
    })?;
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    finish(run, csv, opts, load, started, failure, solver)
}

/// The CSV closed, the plot drawn and the report.
fn finish(
    run: Prepared,
    csv: CsvWriter,
    opts: &RunOptions,
    load: Duration,
    started: Instant,
    failure: Option<FmuError>,
    solver: Option<String>,
) -> Result<RunReport, Error> {
    let wall = started.elapsed();
    let csv = csv.finish()?;
    let (system, recording, h) = (&run.system, run.recording, run.step);
    let png = if opts.no_plot || recording.rows() < 2 {
        None
    } else {
        let title = match system.interpolation() {
            _ if system.method == Method::ModelExchange => format!("{} (model exchange)", system.name),
            0 => format!("{} ({:?}, h = {h} s)", system.name, system.method),
            k => format!("{} ({:?}, h = {h} s, interpolation {k})", system.name, system.method),
        };
        match plot(&recording, &run.to_plot, &opts.out_dir.join("plot.png"), &title) {
            Ok(p) => Some(p),
            Err(e) => {
                log::warn!("{e}");
                None
            }
        }
    };
    let _ = std::io::stderr().flush();
    Ok(RunReport {
        csv,
        png,
        steps: system.steps(),
        step: h,
        method: system.method,
        interpolation: system.interpolation(),
        order: system.order().into_iter().map(String::from).collect(),
        end_time: system.time(),
        load,
        wall,
        warnings: system.warnings(),
        failure,
        recording,
        solver,
    })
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

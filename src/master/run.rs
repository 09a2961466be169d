//! Running a scenario end to end (`microrobot run`) and packaging one as `.ssp`
//! (`microrobot ssp`).

use super::output::{plot, CsvWriter, Recording};
use super::ssd::{Method, Scenario, SSD_NAME};
use super::system::{steps_between, System};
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
    pub order: Vec<String>,
    pub end_time: f64,
    /// Wall time of reading the description, unpacking and checking the FMUs, loading the
    /// libraries and instantiating.
    pub load: Duration,
    /// Wall time of initialization plus the step loop (no file unpacking, no plotting).
    pub wall: Duration,
    pub warnings: Vec<(String, usize, Vec<String>)>,
    pub failure: Option<FmuError>,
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
    let exp = scenario.spec.experiment.clone();
    let default_recorded: Vec<String> = scenario
        .spec
        .components
        .iter()
        .flat_map(|c| c.connectors.iter().filter(|k| k.kind == "output").map(move |k| format!("{}.{}", c.name, k.name)))
        .collect();
    let mut system = System::load(&scenario)?;
    if let Some(m) = opts.method {
        system.method = m;
    }
    let h = opts.step.or(system.default_step).ok_or_else(|| Error::Config("no communication step size: give --step".into()))?;
    let stop = opts.stop.or(exp.stop).ok_or_else(|| Error::Config("no stop time: give --stop or a DefaultExperiment stopTime".into()))?;
    if !(h > 0.0 && h.is_finite()) {
        return config(format!("communication step {h} must be a finite number > 0"));
    }
    if !(stop >= system.start && stop.is_finite()) {
        return config(format!("stop time {stop} must be finite and >= the start time {}", system.start));
    }
    system.stop = Some(stop);
    let recorded = opts.signals.clone().unwrap_or(default_recorded);
    let mut recording = Recording::new(&system, &recorded)?;
    let to_plot: Vec<String> = opts
        .plot
        .clone()
        .or_else(|| (!exp.plot.is_empty()).then(|| exp.plot.clone()))
        .unwrap_or_else(|| recorded.iter().take(4).cloned().collect());
    for p in to_plot.iter().chain(opts.perturbations.iter().map(|p| &p.signal)) {
        system.signal(p)?;
    }
    for p in &opts.perturbations {
        if system.is_connected_input(&p.signal) {
            return config(format!("cannot override {}: it is a connected input, its connection sets it every step", p.signal));
        }
    }
    for p in &to_plot {
        if !recording.columns.contains(p) {
            return config(format!("plot signal {p} is not recorded"));
        }
    }
    let interval = opts.output_interval.or(exp.output_interval).unwrap_or(h.max((stop - system.start) / 1000.0));
    let every = ((interval / h).round() as u64).max(1);

    let load = load_start.elapsed();
    let started = Instant::now();
    system.initialize()?;
    std::fs::create_dir_all(&opts.out_dir).map_err(|e| Error::Io(format!("{}: {e}", opts.out_dir.display())))?;
    let csv_path = opts.out_dir.join("results.csv");
    let mut csv = CsvWriter::create(&csv_path, &recording.columns)?;
    let mut failure = None;
    match recording.sample(&mut system) {
        Ok(row) => csv.row(row)?,
        Err(e) => failure = Some(e),
    }
    let n = steps_between(system.start, stop, h);
    let bar = (opts.progress && std::io::stderr().is_terminal() && n >= 20_000).then(|| {
        let b = indicatif::ProgressBar::with_draw_target(Some(n), indicatif::ProgressDrawTarget::stderr());
        b.set_style(
            indicatif::ProgressStyle::with_template("{bar:40} {pos}/{len} steps  t = {msg} s  ({eta} left)")
                .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar()),
        );
        b
    });
    let mut pending: Vec<Perturbation> = opts.perturbations.clone();
    pending.sort_by(|a, b| a.time.total_cmp(&b.time));
    let mut pending = pending.into_iter().peekable();
    let t0 = system.start;
    let mut k = 0u64;
    while failure.is_none() && k < n {
        while pending.peek().is_some_and(|p| p.time <= system.time() + 1e-12) {
            let p = pending.next().unwrap();
            system.set_real(&p.signal, p.value)?;
        }
        // Step until the next output point (or the next perturbation).
        let mut chunk_end = ((k / every) + 1) * every;
        chunk_end = chunk_end.min(n);
        if let Some(p) = pending.peek() {
            let at = ((p.time - t0) / h).ceil().max(0.0) as u64;
            if at > k && at < chunk_end {
                chunk_end = at;
            }
        }
        while k < chunk_end {
            k += 1;
            let next = if k == n { stop } else { t0 + k as f64 * h };
            if let Err(e) = system.step(next - system.time()) {
                failure = Some(e);
                break;
            }
        }
        if failure.is_some() {
            break;
        }
        if k.is_multiple_of(every) || k == n {
            match recording.sample(&mut system) {
                Ok(row) => csv.row(row)?,
                Err(e) => failure = Some(e),
            }
        }
        if let Some(b) = &bar {
            if k % 2000 < every || k == n {
                b.set_message(format!("{:.4}", system.time()));
                b.set_position(k);
            }
        }
    }
    let wall = started.elapsed();
    if let Some(b) = bar {
        b.finish_and_clear();
    }
    let csv = csv.finish()?;
    let png = if opts.no_plot || recording.rows() < 2 {
        None
    } else {
        let title = format!("{} ({:?}, h = {h} s)", system.name, system.method);
        match plot(&recording, &to_plot, &opts.out_dir.join("plot.png"), &title) {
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
        order: system.order().into_iter().map(String::from).collect(),
        end_time: system.time(),
        load,
        wall,
        warnings: system.warnings(),
        failure,
        recording,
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

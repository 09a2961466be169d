//! `microrobot`: builds the FMUs, packages and runs the paper's scenarios with the
//! co-simulation master.

use clap::{Parser, Subcommand};
use microrobot::master::{self, Method, RunOptions, RunReport};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(version, about = "Vibration-driven micro-robot as FMI 2.0 co-simulation FMUs")]
struct Cli {
    /// Print the FMUs' log messages at this level and above (off, error, warn, info, debug); failures are reported either way.
    #[arg(long, global = true, default_value = "off")]
    log: String,
    #[command(subcommand)]
    command: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Build every FMU (release) and package it as <ModelIdentifier>.fmu.
    Fmus {
        /// Folder for the .fmu files.
        #[arg(long, default_value = "out/fmus")]
        out: PathBuf,
    },
    /// Package a scenario folder (SystemStructure.ssd) and the FMUs it references as an .ssp.
    Ssp {
        /// Scenario folder holding SystemStructure.ssd.
        scenario: PathBuf,
        /// Where the FMUs (resources/<Id>.fmu in the ssd) are found by file name.
        #[arg(long, default_value = "out/fmus")]
        fmus: PathBuf,
        /// The .ssp to write (default out/<scenario name>.ssp).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Run a scenario (an .ssp, or a scenario folder plus --fmus) with the co-simulation master.
    Run {
        /// An .ssp file or a scenario folder.
        scenario: PathBuf,
        /// Output folder for results.csv and plot.png (default out/<scenario name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// FMU folder for a scenario folder's resources/<Id>.fmu.
        #[arg(long, default_value = "out/fmus")]
        fmus: PathBuf,
        /// Co-simulation algorithm (default: the ssd annotation, else gauss-seidel).
        #[arg(long)]
        method: Option<Method>,
        /// Communication step size in s (default: the ssd annotation, else the FMUs' smallest).
        #[arg(long)]
        step: Option<f64>,
        /// Stop time in s (default: the ssd DefaultExperiment).
        #[arg(long)]
        stop: Option<f64>,
        /// Output interval in s (rounded to a multiple of the step).
        #[arg(long)]
        interval: Option<f64>,
        /// Comma-separated signals to record (Component.variable); default: the ssd's output connectors.
        #[arg(long, value_delimiter = ',')]
        signals: Option<Vec<String>>,
        /// Comma-separated signals to plot.
        #[arg(long, value_delimiter = ',')]
        plot: Option<Vec<String>>,
        /// At time T set Component.variable (an unconnected Real input) to V: T:Component.variable=V.
        #[arg(long = "set-at")]
        set_at: Vec<String>,
    },
    /// Build the FMUs, package scenarios/fig10_closed_loop, run it and summarise (out/paper).
    Paper {
        #[arg(long, default_value = "out/paper")]
        out: PathBuf,
    },
    /// List the FMUs the workspace builds (build.rs's registry): one model identifier a line,
    /// or JSON (for tests/python/conftest.py), or the README's Markdown table.
    ListFmus {
        #[arg(long, conflicts_with = "markdown")]
        json: bool,
        #[arg(long)]
        markdown: bool,
    },
    /// The open-loop characterisation of the platform (creep map, speed range).
    Characterise {
        #[arg(long, default_value = "out/characterise")]
        out: PathBuf,
    },
}

/// A stderr logger for the FMUs' messages (the master forwards them to the `log` crate).
struct StderrLog(log::LevelFilter);

impl log::Log for StderrLog {
    fn enabled(&self, m: &log::Metadata) -> bool {
        m.level() <= self.0
    }
    fn log(&self, r: &log::Record) {
        if self.enabled(r.metadata()) {
            eprintln!("{}: {}", r.level().as_str().to_lowercase(), r.args());
        }
    }
    fn flush(&self) {}
}

fn scenario_name(p: &Path) -> String {
    p.file_stem().map(|s| s.to_string_lossy().into_owned()).unwrap_or_else(|| "scenario".into())
}

fn parse_set_at(s: &str) -> Result<master::run::Perturbation, String> {
    let bad = || format!("--set-at {s:?}: expected T:Component.variable=V");
    let (t, rest) = s.split_once(':').ok_or_else(bad)?;
    let (signal, v) = rest.split_once('=').ok_or_else(bad)?;
    Ok(master::run::Perturbation {
        time: t.trim().parse().map_err(|_| bad())?,
        signal: signal.trim().to_string(),
        value: v.trim().parse().map_err(|_| bad())?,
    })
}

fn print_report(r: &RunReport) {
    println!(
        "{} steps of {} s ({:?}, order {}) to t = {} s: {:.3} s wall (+ {:.3} s loading)",
        r.steps,
        r.step,
        r.method,
        r.order.join(" -> "),
        r.end_time,
        r.wall.as_secs_f64(),
        r.load.as_secs_f64()
    );
    println!("{} rows -> {}", r.recording.rows(), r.csv.display());
    if let Some(p) = &r.png {
        println!("plot -> {}", p.display());
    }
    for (inst, n, first) in &r.warnings {
        eprintln!("warning: {inst} logged {n} warning(s); first: {}", first.join(" | "));
    }
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

fn paper(out: &Path) -> Result<(), String> {
    let fmus = PathBuf::from("out/fmus");
    microrobot::package::build_all(&fmus)?;
    let root = microrobot::package::workspace_root();
    let ssp = PathBuf::from("out/fig10_closed_loop.ssp");
    master::package_ssp(&root.join("scenarios/fig10_closed_loop"), &fmus, &ssp).map_err(|e| e.to_string())?;
    let opts = RunOptions { out_dir: out.to_path_buf(), progress: true, ..Default::default() };
    let report = master::run_scenario(&ssp, &opts).map_err(|e| e.to_string())?;
    print_report(&report);
    let rec = &report.recording;
    let time = rec.column("time").unwrap();
    let col = |n: &str| rec.column(n).ok_or_else(|| format!("{n} is not recorded"));
    let e_x = col("PositionController.e_x")?;
    let theta = col("Platform.theta")?;
    let at = time.iter().position(|&t| t >= 0.9 - 1e-9).unwrap_or(time.len() - 1);
    println!("max |e_x|     = {:.4e} m", max_abs(e_x));
    println!("e_x(0.9 s)    = {:.4e} m (at t = {} s)", e_x[at], time[at]);
    println!("max |theta|   = {:.4e} rad", max_abs(theta));
    println!("wall time     = {:.3} s (initialization + steps; loading {:.3} s)", report.wall.as_secs_f64(), report.load.as_secs_f64());
    report.into_result().map(|_| ()).map_err(|e| e.to_string())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let level = cli.log.parse().unwrap_or(log::LevelFilter::Error);
    let _ = log::set_logger(Box::leak(Box::new(StderrLog(level)))).map(|()| log::set_max_level(level));
    let result: Result<(), String> = match cli.command {
        Cmd::Fmus { out } => microrobot::package::build_all(&out).map(|paths| {
            for p in paths {
                println!("{}", p.display());
            }
        }),
        Cmd::Ssp { scenario, fmus, out } => {
            let out = out.unwrap_or_else(|| PathBuf::from("out").join(format!("{}.ssp", scenario_name(&scenario))));
            master::package_ssp(&scenario, &fmus, &out).map(|p| println!("{}", p.display())).map_err(|e| e.to_string())
        }
        Cmd::Run { scenario, out, fmus, method, step, stop, interval, signals, plot, set_at } => (|| {
            let perturbations = set_at.iter().map(|s| parse_set_at(s)).collect::<Result<Vec<_>, _>>()?;
            let out = out.unwrap_or_else(|| PathBuf::from("out").join(scenario_name(&scenario)));
            let opts = RunOptions {
                fmu_dir: Some(fmus),
                out_dir: out,
                method,
                step,
                stop,
                output_interval: interval,
                signals,
                plot,
                no_plot: false,
                progress: true,
                perturbations,
            };
            let report = master::run_scenario(&scenario, &opts).map_err(|e| e.to_string())?;
            print_report(&report);
            report.into_result().map(|_| ()).map_err(|e| format!("{e}\n(results up to the failure are kept in the CSV)"))
        })(),
        Cmd::Paper { out } => paper(&out),
        Cmd::Characterise { out } => microrobot::characterise::write_all(&out),
        Cmd::ListFmus { json, markdown } => {
            use microrobot::registry;
            match (json, markdown) {
                (true, _) => println!("{}", registry::json()),
                (_, true) => print!("{}", registry::markdown_table()),
                _ => registry::FMUS.iter().for_each(|e| println!("{}", (e.model_identifier)())),
            }
            Ok(())
        }
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

//! `microrobot`: builds the FMUs, packages and runs the paper's scenarios with the
//! co-simulation master.

mod compatibility;
mod crosscheck;

use clap::{Parser, Subcommand};
use microrobot::master::{self, Method, RunOptions, RunReport};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

#[derive(Parser)]
#[command(
    version,
    about = "Vibration-driven micro-robot as FMI 2.0 and 3.0 co-simulation FMUs: packager, master and scenarios"
)]
struct Cli {
    /// Print the FMUs' log messages at this level and above (off, error, warn, info, debug); failures are reported either way.
    #[arg(long, global = true, default_value = "off")]
    log: String,
    #[command(subcommand)]
    command: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Build every FMU and package it as <ModelIdentifier>.fmu (FMI 2.0) and fmi3/<ModelIdentifier>.fmu
    /// (FMI 3.0): linux64, plus win64 when the x86_64-pc-windows-gnu target and MinGW are installed
    /// (docs/windows.md) and aarch64-linux (FMI 3.0 files only) when rustup's aarch64 target and
    /// Debian's aarch64 gcc are (docs/fmi3.md).
    Fmus {
        /// Folder for the .fmu files.
        #[arg(long, default_value = "out/fmus")]
        out: PathBuf,
        /// Platforms to build (linux64, win64, aarch64-linux, comma-separated, or all); an asked
        /// platform's missing toolchain is installed (bash scripts/setup.sh --cross). Default:
        /// every available one.
        #[arg(long, value_delimiter = ',')]
        platform: Vec<String>,
        /// Cargo profile of the FMU libraries (fmu, release, dev, ...).
        #[arg(long, default_value = microrobot::package::PROFILE)]
        profile: String,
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
        /// FMU folder for a scenario folder's resources/<Id>.fmu (out/fmus/fmi3: the FMI 3.0 set; scenarios/README.md).
        #[arg(long, default_value = "out/fmus")]
        fmus: PathBuf,
        /// Co-simulation algorithm, or model-exchange (one solver over every FMU's states; not in
        /// a build with --no-default-features). Default: the ssd annotation, else gauss-seidel.
        #[arg(long)]
        method: Option<Method>,
        /// Communication step size in s (default: the ssd annotation, else the FMUs' smallest); with
        /// model-exchange, the solver's largest step.
        #[arg(long)]
        step: Option<f64>,
        /// Input interpolation: derivative order passed from outputs to inputs, 0 (hold), 1 or 2
        /// (default: the ssd annotation, else 0). With 0 where the ssd says more, the step
        /// defaults to the ssd's hold step (the osp:FixedStepAlgorithm baseStepSize).
        #[arg(long, value_parser = clap::value_parser!(u32).range(0..=2))]
        interpolation: Option<u32>,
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
        /// The model-exchange method's relative tolerance (default 1e-6).
        #[arg(long)]
        rtol: Option<f64>,
        /// The model-exchange method's absolute tolerance (default 1e-11).
        #[arg(long)]
        atol: Option<f64>,
    },
    /// Build the FMUs, package scenarios/fig10_closed_loop, run it and summarise (out/paper).
    Paper {
        #[arg(long, default_value = "out/paper")]
        out: PathBuf,
    },
    /// Accuracy against the converged reference: scenarios (b) and (c) at h = 5e-7 s and
    /// 6.25e-8 s held (Platform internal step = h), then at each step of 1e-5 to 2e-4 s held
    /// and with input interpolation of order 1 and 2 with the scenarios' own parameters; prints
    /// the distance of each run's summary figures from the reference (docs/performance.md).
    Accuracy {
        /// Where the .fmu files are.
        #[arg(long, default_value = "out/fmus")]
        fmus: PathBuf,
        /// Co-simulation algorithm.
        #[arg(long, default_value = "gauss-seidel")]
        method: Method,
        /// Interpolation orders to tabulate (comma-separated).
        #[arg(long, value_delimiter = ',', default_values_t = [0u32, 1, 2])]
        orders: Vec<u32>,
        /// The reference's communication step (held inputs, Platform internal step = h), s;
        /// default: each scenario's converged reference (`Case::reference_step`).
        #[arg(long)]
        reference: Option<f64>,
        /// Measure against the model-exchange method's run instead of the fine step (not in a
        /// build with --no-default-features).
        #[arg(long, conflicts_with = "reference")]
        model_exchange_reference: bool,
        /// The model-exchange reference's relative tolerance (default 1e-8).
        #[arg(long, requires = "model_exchange_reference")]
        rtol: Option<f64>,
        /// The model-exchange reference's absolute tolerance (default 1e-12).
        #[arg(long, requires = "model_exchange_reference")]
        atol: Option<f64>,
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
    /// Compatibility information in the FMI project's layout (fmus/ and results/ folders, see
    /// src/compatibility.rs) from the .fmu files, crosscheck/ and the records the tests wrote.
    Compatibility {
        #[arg(long, default_value = "out/compatibility")]
        out: PathBuf,
        /// Where the .fmu files are.
        #[arg(long, default_value = "out/fmus")]
        fmus: PathBuf,
        /// Where the tests wrote their records.
        #[arg(long, default_value = compatibility::RECORDS)]
        records: PathBuf,
    },
    /// FMI Cross-Check files of every FMU (<Id>/<Id>_ref.csv, _in.csv, _ref.opt); see src/crosscheck.rs.
    Crosscheck {
        /// Folder for the <Id>/ folders (the repository keeps them in crosscheck/).
        #[arg(long, default_value = "crosscheck")]
        out: PathBuf,
        /// Where the .fmu files are.
        #[arg(long, default_value = "out/fmus")]
        fmus: PathBuf,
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

fn parse_set_at(s: &str) -> Result<master::Perturbation, String> {
    let bad = || format!("--set-at {s:?}: expected T:Component.variable=V");
    let (t, rest) = s.split_once(':').ok_or_else(bad)?;
    let (signal, v) = rest.split_once('=').ok_or_else(bad)?;
    Ok(master::Perturbation {
        time: t.trim().parse().map_err(|_| bad())?,
        signal: signal.trim().to_string(),
        value: v.trim().parse().map_err(|_| bad())?,
    })
}

fn print_report(report: &RunReport) {
    let r = &report.run;
    let interpolation = master::system::OrderUse::describe(&r.interpolation_use);
    if r.method == Method::ModelExchange {
        println!(
            "{} solver steps (ModelExchange, order {}) to t = {} s: {:.3} s wall (+ {:.3} s loading)",
            r.steps,
            r.order.join(" -> "),
            r.end_time,
            r.wall.as_secs_f64(),
            r.load.as_secs_f64()
        );
    } else {
        println!(
            "{} steps of {} s ({:?}, {interpolation}, order {}) to t = {} s: {:.3} s wall (+ {:.3} s loading)",
            r.steps,
            r.step,
            r.method,
            r.order.join(" -> "),
            r.end_time,
            r.wall.as_secs_f64(),
            r.load.as_secs_f64()
        );
    }
    if let Some(solver) = &r.solver {
        println!("{solver}");
    }
    println!("{} rows -> {}", r.recording.rows(), report.csv.display());
    if let Some(p) = &report.png {
        println!("plot -> {}", p.display());
    }
    for (inst, n, first) in &r.warnings {
        eprintln!("warning: {inst} logged {n} warning(s); first: {}", first.join(" | "));
    }
}

/// The run's setting: communication step, interpolation order and the Platform's internal
/// integrator (its `event_step` parameter in the scenario: the hybrid RK4 with located events,
/// else the leapfrog at its solver_step).
fn platform_setting(folder: &Path, fmus: &Path, r: &RunReport) -> String {
    let scenario = master::Scenario::open(folder, Some(fmus)).ok();
    let event_step = scenario.as_ref().and_then(|s| {
        let platform = s.spec.components.iter().position(|c| c.name == "Platform")?;
        s.spec.parameters.iter().find(|p| p.component == platform && p.variable == "event_step").and_then(|p| {
            match p.value {
                master::ssd::Value::Real(v) => Some(v),
                _ => None,
            }
        })
    });
    let internal = match event_step {
        Some(dt) if dt > 0.0 => format!("Platform: RK4 between located stick-slip events, internal step <= {dt:e} s"),
        _ => "Platform: leapfrog at its solver_step".to_string(),
    };
    format!("h = {:e} s, interpolation order {}, {internal}", r.run.step, r.run.interpolation)
}

fn max_abs(v: &[f64]) -> f64 {
    v.iter().fold(0.0f64, |m, x| m.max(x.abs()))
}

fn fmus(out: &Path, platforms: &[String], profile: &str) -> Result<(), String> {
    use microrobot::package::{self, Platform};
    let asked = match platforms {
        [all] if all.as_str() == "all" => Platform::ALL.to_vec(),
        _ => platforms.iter().map(|p| Platform::parse(p)).collect::<Result<Vec<_>, _>>()?,
    };
    let built = package::build(out, (!asked.is_empty()).then_some(&asked[..]), profile)?;
    for p in &built.fmus {
        println!("{}", p.display());
    }
    let names: Vec<_> = built.platforms.iter().map(|p| p.folder()).collect();
    eprintln!("built {} FMUs for {} (profile {profile})", built.fmus.len(), names.join(" and "));
    for (p, why) in &built.skipped {
        eprintln!("skipped {}: {why}", p.folder());
    }
    Ok(())
}

fn paper(out: &Path) -> Result<(), String> {
    use microrobot::package::{self, FmiVersion, Platform, CROSS_SETUP};
    let fmus = PathBuf::from("out/fmus");
    // The closed loop runs here, on linux64: the other platforms wait for `cargo fmus --platform all`.
    let built = package::build(&fmus, Some(&[Platform::Linux64]), package::PROFILE)?;
    let root = microrobot::package::workspace_root();
    let ssp = PathBuf::from("out/fig10_closed_loop.ssp");
    master::package_ssp(&root.join("scenarios/fig10_closed_loop"), &fmus, &ssp).map_err(|e| e.to_string())?;
    let opts = RunOptions { out_dir: out.to_path_buf(), progress: true, no_plot: true, ..Default::default() };
    let report = master::run_scenario(&ssp, &opts).map_err(|e| e.to_string())?;
    print_report(&report);
    println!("setting       = {}", platform_setting(&root.join("scenarios/fig10_closed_loop"), &fmus, &report));
    let rec = &report.run.recording;
    let time = rec.column("time").unwrap();
    let col = |n: &str| rec.column(n).ok_or_else(|| format!("{n} is not recorded"));
    let e_x = col("PositionController.e_x")?;
    let theta = col("Platform.theta")?;
    let at = time.iter().position(|&t| t >= 0.9 - 1e-9).unwrap_or(time.len() - 1);
    let x_end = col("Trajectory.x_des")?[at] - e_x[at];
    let hops = col("Platform.hopping")?.iter().filter(|&&h| h != 0.0).count();
    // Fig. 10 as the paper draws it (instead of the master's generic plot); zoom on a few beats.
    if report.run.failure.is_none() {
        let png = out.join("plot.png");
        master::output::plot_fig10(
            rec,
            &png,
            "Fig. 10: closed loop, eq (11) (scenarios/fig10_closed_loop)",
            (0.40, 0.50),
        )
        .map_err(|e| e.to_string())?;
        println!("Fig. 10 plot -> {}", png.display());
    }
    // Ours beside the paper's claims (section VI).
    println!("x(0.9 s)      = {:.2} um (paper: \"approximately 100 um\")", x_end * 1e6);
    println!(
        "max |e_x|     = {:.2} um (paper: \"sub-micrometer positioning accuracy\", no figure for the transient)",
        max_abs(e_x) * 1e6
    );
    println!("e_x(0.9 s)    = {:+.2} um at t = {} s (paper: sub-micrometre, |e_x| < 1 um)", e_x[at] * 1e6, time[at]);
    println!(
        "max |theta|   = {:.1} urad (paper: +-{:.0} urad); docs/angle-bound.md says what limits it",
        max_abs(theta) * 1e6,
        master::output::PAPER_THETA_BOUND * 1e6
    );
    println!("hopping       = {hops} of {} recorded rows (paper: none reported)", time.len());
    println!(
        "wall time     = {:.3} s (initialization + steps; loading {:.3} s)",
        report.run.wall.as_secs_f64(),
        report.run.load.as_secs_f64()
    );
    let folders = |v: FmiVersion| built.platforms.iter().filter_map(|p| p.folder_for(v)).collect::<Vec<_>>().join(", ");
    println!(
        "FMUs          = {} files in {} (FMI 2.0: binaries/{}) and {} (FMI 3.0: binaries/{})",
        built.fmus.len(),
        FmiVersion::Fmi2.out_dir(&fmus).display(),
        folders(FmiVersion::Fmi2),
        FmiVersion::Fmi3.out_dir(&fmus).display(),
        folders(FmiVersion::Fmi3)
    );
    let rest: Vec<_> = Platform::ALL.iter().filter(|p| !built.platforms.contains(p)).map(|p| p.folder()).collect();
    println!("other platforms: `cargo fmus --platform all` adds {} (it runs {CROSS_SETUP} first)", rest.join(", "));
    report.into_result().map(|_| ()).map_err(|e| e.to_string())
}

/// `None` for the fine-step reference, else the model-exchange reference's (rtol, atol).
type ModelExchangeReference = Option<(Option<f64>, Option<f64>)>;

fn accuracy(
    fmus: &Path,
    method: Method,
    reference: Option<f64>,
    model_exchange: ModelExchangeReference,
    orders: &[u32],
) -> Result<(), String> {
    use master::accuracy::{self, Case, Reference};
    let root = microrobot::package::workspace_root();
    for case in Case::ALL {
        let scenario = accuracy::open(&root, case, fmus).map_err(|e| e.to_string())?;
        eprintln!("{} ({method:?}): reference and {} runs", case.title(), orders.len() * accuracy::STEPS.len());
        let against = match model_exchange {
            Some((rtol, atol)) => Reference::ModelExchange {
                rtol: rtol.unwrap_or(accuracy::REFERENCE_RTOL),
                atol: atol.unwrap_or(accuracy::REFERENCE_ATOL),
            },
            None => Reference::Step(reference.unwrap_or(case.reference_step())),
        };
        let (reference, rows) = accuracy::table(case, &scenario, method, against, orders, &mut |r| {
            eprintln!(
                "  h = {:e}, interpolation {}: distance {:.2e}",
                r.setting.step, r.setting.interpolation, r.distance[0]
            );
        })
        .map_err(|e| e.to_string())?;
        println!("{}", accuracy::markdown(case, against, &reference, &rows));
    }
    Ok(())
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let level = cli.log.parse().unwrap_or(log::LevelFilter::Error);
    let _ = log::set_logger(Box::leak(Box::new(StderrLog(level)))).map(|()| log::set_max_level(level));
    let result: Result<(), String> = match cli.command {
        Cmd::Fmus { out, platform, profile } => fmus(&out, &platform, &profile),
        Cmd::Ssp { scenario, fmus, out } => {
            let out = out.unwrap_or_else(|| PathBuf::from("out").join(format!("{}.ssp", scenario_name(&scenario))));
            master::package_ssp(&scenario, &fmus, &out).map(|p| println!("{}", p.display())).map_err(|e| e.to_string())
        }
        Cmd::Run {
            scenario,
            out,
            fmus,
            method,
            step,
            interpolation,
            stop,
            interval,
            signals,
            plot,
            set_at,
            rtol,
            atol,
        } => (|| {
            let perturbations = set_at.iter().map(|s| parse_set_at(s)).collect::<Result<Vec<_>, _>>()?;
            let out = out.unwrap_or_else(|| PathBuf::from("out").join(scenario_name(&scenario)));
            let opts = RunOptions {
                fmu_dir: Some(fmus),
                out_dir: out,
                method,
                step,
                interpolation,
                stop,
                output_interval: interval,
                signals,
                plot,
                no_plot: false,
                progress: true,
                perturbations,
                rtol,
                atol,
            };
            let report = master::run_scenario(&scenario, &opts).map_err(|e| e.to_string())?;
            print_report(&report);
            report
                .into_result()
                .map(|_| ())
                .map_err(|e| format!("{e}\n(results up to the failure are kept in the CSV)"))
        })(),
        Cmd::Paper { out } => paper(&out),
        Cmd::Accuracy { fmus, method, orders, reference, model_exchange_reference, rtol, atol } => {
            let model_exchange = model_exchange_reference.then_some((rtol, atol));
            accuracy(&fmus, method, reference, model_exchange, &orders)
        }
        Cmd::Characterise { out } => microrobot::characterise::write_all(&out),
        Cmd::Compatibility { out, fmus, records } => compatibility::write(&fmus, &records, &out).map(|dirs| {
            eprintln!("{} folders in {}", dirs.len(), out.display());
        }),
        Cmd::Crosscheck { out, fmus } => {
            crosscheck::write_all(&fmus, &out).map(|dirs| dirs.iter().for_each(|d| println!("{}", d.display())))
        }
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

//! Accuracy of a communication step and interpolation order against the converged reference,
//! for scenarios (b) and (c) (issues 13 and 23): each is run at its reference (inputs held, the
//! Platform's hybrid integrator at internal step = h, h = `Case::reference_step`; or the Model
//! Exchange method's run, issue 25) and at the settings asked, and the distance of its three
//! summary figures from the reference's is reported. Behind `microrobot accuracy`, the tables in
//! docs/performance.md and the CI tests tests/interpolation.rs and tests/master_model_exchange.rs.

use super::api::simulate;
use super::api::RunOptions;
use super::ssd::{Method, Scenario, Value};
use super::Error;
use std::path::Path;

/// The steps of the table.
pub const STEPS: [f64; 6] = [1e-5, 2e-5, 4e-5, 5e-5, 1e-4, 2e-4];

/// How far a setting may be from the reference: 1 % of each figure, but e_x(0.9 s) (near zero)
/// within 0.05 um.
pub const RELATIVE_BOUND: f64 = 0.01;
pub const E_X_END_BOUND: f64 = 5e-8;

/// How far the Model Exchange run may be from the converged Co-Simulation reference (issue 25):
/// 0.5 % of each figure, e_x(0.9 s) within `E_X_END_BOUND`.
pub const MODEL_EXCHANGE_BOUND: f64 = 0.005;

/// The Model Exchange run's tolerances as a reference (`microrobot accuracy
/// --model-exchange-reference`): tighter than the method's defaults (1e-6, 1e-11).
pub const REFERENCE_RTOL: f64 = 1e-8;
pub const REFERENCE_ATOL: f64 = 1e-12;

/// What the settings are measured against.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Reference {
    /// Co-Simulation at this communication step, inputs held, the Platform's internal step = h.
    Step(f64),
    /// The Model Exchange method at these tolerances: no coupling error, events located.
    ModelExchange { rtol: f64, atol: f64 },
}

impl Reference {
    fn describe(self) -> String {
        match self {
            Reference::Step(h) => format!("the converged reference (h = {h:e} s held, Platform internal step = h"),
            Reference::ModelExchange { rtol, atol } => {
                format!("the Model Exchange run (CVODE, rtol = {rtol:e}, atol = {atol:e}")
            }
        }
    }
}

/// A communication step and an interpolation order.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Setting {
    pub step: f64,
    pub interpolation: u32,
}

/// A scenario with its three summary figures.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Case {
    /// Scenario (b), fig6_7_async_open_loop: x, y, theta at 0.4 s.
    OpenLoop,
    /// Scenario (c), fig10_closed_loop: max |e_x|, e_x(0.9 s), max |theta| over the run.
    ClosedLoop,
}

impl Case {
    pub const ALL: [Case; 2] = [Case::OpenLoop, Case::ClosedLoop];

    /// The scenario folder under `scenarios/`.
    pub fn folder(self) -> &'static str {
        match self {
            Case::OpenLoop => "fig6_7_async_open_loop",
            Case::ClosedLoop => "fig10_closed_loop",
        }
    }

    pub fn title(self) -> &'static str {
        match self {
            Case::OpenLoop => "scenario (b), fig6_7_async_open_loop, at 0.4 s",
            Case::ClosedLoop => "scenario (c), fig10_closed_loop, to 0.9 s",
        }
    }

    /// The figures' names and units.
    pub fn figure_names(self) -> [&'static str; 3] {
        match self {
            Case::OpenLoop => ["x (m)", "y (m)", "theta (rad)"],
            Case::ClosedLoop => ["max |e_x| (m)", "e_x(0.9 s) (m)", "max |theta| (rad)"],
        }
    }

    /// The converged reference's communication step (inputs held, Platform internal step = h):
    /// halving it again moves (b)'s figures by < 1e-5 and (c)'s by 0.0012 %, 0.0008 um and
    /// 0.073 % (docs/performance.md, "The converged reference").
    pub fn reference_step(self) -> f64 {
        match self {
            Case::OpenLoop => 5e-7,
            Case::ClosedLoop => 6.25e-8,
        }
    }

    /// The figures of the reference at communication step `step` (inputs held, the Platform's
    /// hybrid integrator at internal step `step`).
    pub fn reference(self, scenario: &Scenario, method: Method, step: f64) -> Result<[f64; 3], Error> {
        let internal = [("Platform.event_step".to_string(), Value::Real(step))];
        self.figures_with(scenario, method, Setting { step, interpolation: 0 }, &internal)
    }

    /// The figures of the Model Exchange method's run at the tolerances given.
    pub fn model_exchange(self, scenario: &Scenario, rtol: f64, atol: f64) -> Result<[f64; 3], Error> {
        let opts =
            RunOptions { method: Some(Method::ModelExchange), rtol: Some(rtol), atol: Some(atol), ..self.options() };
        self.run_figures(scenario, &opts, &[])
    }

    /// The figures of `reference`.
    pub fn reference_figures(
        self,
        scenario: &Scenario,
        method: Method,
        reference: Reference,
    ) -> Result<[f64; 3], Error> {
        match reference {
            Reference::Step(h) => self.reference(scenario, method, h),
            Reference::ModelExchange { rtol, atol } => self.model_exchange(scenario, rtol, atol),
        }
    }

    /// The bound per figure around `reference` (`RELATIVE_BOUND`, `E_X_END_BOUND`).
    pub fn bound(self, reference: &[f64; 3]) -> [f64; 3] {
        self.bound_with(RELATIVE_BOUND, reference)
    }

    /// The bound per figure around `reference`: `relative` of each figure, but e_x(0.9 s)
    /// within `E_X_END_BOUND`.
    pub fn bound_with(self, relative: f64, reference: &[f64; 3]) -> [f64; 3] {
        let relative = reference.map(|r| relative * r.abs());
        match self {
            Case::OpenLoop => relative,
            Case::ClosedLoop => [relative[0], E_X_END_BOUND, relative[2]],
        }
    }

    fn stop(self) -> f64 {
        match self {
            Case::OpenLoop => 0.4,
            Case::ClosedLoop => 0.9,
        }
    }

    /// Where the figures are sampled: (c)'s maxima on the grid the scenario records
    /// (outputInterval 1e-4 s, as `microrobot paper` reports them), so that every step is
    /// compared at the same instants (a maximum taken over a finer grid finds a higher peak
    /// of the stick-slip sawtooth of e_x: up to v_des h = 1.5e-8 m at h = 1e-4 s).
    fn output_interval(self) -> f64 {
        match self {
            Case::OpenLoop => self.stop(),
            Case::ClosedLoop => 1e-4,
        }
    }

    fn signals(self) -> &'static [&'static str] {
        match self {
            Case::OpenLoop => &["Platform.x", "Platform.y", "Platform.theta"],
            Case::ClosedLoop => &["PositionController.e_x", "Platform.theta"],
        }
    }

    /// Runs the scenario with `setting` and `method` (every communication point recorded) and
    /// returns its three figures.
    pub fn figures(self, scenario: &Scenario, method: Method, setting: Setting) -> Result<[f64; 3], Error> {
        self.figures_with(scenario, method, setting, &[])
    }

    /// `figures` with parameters set on the components (e.g. `Platform.event_step`).
    pub fn figures_with(
        self,
        scenario: &Scenario,
        method: Method,
        setting: Setting,
        parameters: &[(String, Value)],
    ) -> Result<[f64; 3], Error> {
        let opts = RunOptions {
            method: Some(method),
            step: Some(setting.step),
            interpolation: Some(setting.interpolation),
            output_interval: Some(self.output_interval().max(setting.step)),
            ..self.options()
        };
        self.run_figures(scenario, &opts, parameters)
    }

    /// The stop time, output grid and signals of the figures.
    fn options(self) -> RunOptions {
        RunOptions {
            stop: Some(self.stop()),
            output_interval: Some(self.output_interval()),
            signals: Some(self.signals().iter().map(|s| s.to_string()).collect()),
            ..Default::default()
        }
    }

    fn run_figures(
        self,
        scenario: &Scenario,
        opts: &RunOptions,
        parameters: &[(String, Value)],
    ) -> Result<[f64; 3], Error> {
        let run = simulate(scenario, opts, parameters)?;
        if let Some(f) = run.failure {
            return Err(Error::Fmu(f));
        }
        let column = |name: &str| run.recording.column(name).map(<[f64]>::to_vec).unwrap_or_default();
        let last = |v: &[f64]| v.last().copied().unwrap_or(f64::NAN);
        let max_abs = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        Ok(match self {
            Case::OpenLoop => {
                [last(&column("Platform.x")), last(&column("Platform.y")), last(&column("Platform.theta"))]
            }
            Case::ClosedLoop => {
                let e_x = column("PositionController.e_x");
                [max_abs(&e_x), last(&e_x), max_abs(&column("Platform.theta"))]
            }
        })
    }
}

/// |figures - reference| per figure.
pub fn distance(figures: &[f64; 3], reference: &[f64; 3]) -> [f64; 3] {
    [0, 1, 2].map(|i| (figures[i] - reference[i]).abs())
}

/// Whether `d` is no further than `bar` on every figure.
pub fn within(d: &[f64; 3], bar: &[f64; 3]) -> bool {
    d.iter().zip(bar).all(|(a, b)| a <= b)
}

/// One row of the table.
pub struct Row {
    pub setting: Setting,
    pub figures: [f64; 3],
    pub distance: [f64; 3],
}

/// The reference figures and one row per step and order of `orders`, for `case`, each with
/// the scenario's own parameters.
pub fn table(
    case: Case,
    scenario: &Scenario,
    method: Method,
    reference: Reference,
    orders: &[u32],
    on_row: &mut dyn FnMut(&Row),
) -> Result<([f64; 3], Vec<Row>), Error> {
    let reference = case.reference_figures(scenario, method, reference)?;
    let mut rows = Vec::new();
    for &interpolation in orders {
        for &step in &STEPS {
            let setting = Setting { step, interpolation };
            let figures = case.figures(scenario, method, setting)?;
            let row = Row { setting, figures, distance: distance(&figures, &reference) };
            on_row(&row);
            rows.push(row);
        }
    }
    Ok((reference, rows))
}

/// The Markdown table of `rows` against `reference`, marking each row within the bound
/// (`Case::bound`) on all three figures.
pub fn markdown(case: Case, against: Reference, reference: &[f64; 3], rows: &[Row]) -> String {
    let names = case.figure_names().map(|n| n.replace('|', "\\|"));
    let bound = case.bound(reference);
    let mut s = format!(
        "{}: distance from {}: {} = {:.6e}, {} = {:.6e}, {} = {:.6e})\n\n",
        case.title(),
        against.describe(),
        names[0],
        reference[0],
        names[1],
        reference[1],
        names[2],
        reference[2]
    );
    s += &format!(
        "| h (s) | inputs | {} | {} | {} | within 1 % (e_x(0.9 s): 0.05 um) |\n",
        names[0], names[1], names[2]
    );
    s += "|---|---|---|---|---|---|\n";
    for r in rows {
        let inputs = match r.setting.interpolation {
            0 => "held".to_string(),
            k => format!("order {k}"),
        };
        let verdict = if within(&r.distance, &bound) { "yes" } else { "no" };
        let d = r.distance;
        s += &format!("| {:e} | {inputs} | {:.2e} | {:.2e} | {:.2e} | {verdict} |\n", r.setting.step, d[0], d[1], d[2]);
    }
    s
}

/// Opens `scenarios/<case folder>` under `root` with the FMUs of `fmus`.
pub fn open(root: &Path, case: Case, fmus: &Path) -> Result<Scenario, Error> {
    Scenario::open(&root.join("scenarios").join(case.folder()), Some(fmus))
}

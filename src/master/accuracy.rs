//! Accuracy of a communication step and interpolation order against the fine step, for
//! scenarios (b) and (c) (issue 13): each is run at the reference step (h = 5e-6 s, inputs
//! held) and at the steps asked, and the distance of its three summary figures from the
//! reference's is reported. Behind `microrobot accuracy`, the table in docs/performance.md and
//! the CI test tests/interpolation.rs.

use super::api::simulate;
use super::run::RunOptions;
use super::ssd::{Method, Scenario, Value};
use super::Error;
use std::path::Path;

/// The reference: the fine step with inputs held.
pub const REFERENCE_STEP: f64 = 5e-6;

/// The steps of the table.
pub const STEPS: [f64; 5] = [1e-5, 2e-5, 5e-5, 1e-4, 2e-4];

/// Today's default, whose distance from the reference is the bar: h = 1e-5 s, inputs held.
pub const HOLD_DEFAULT: Setting = Setting { step: 1e-5, interpolation: 0 };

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
            stop: Some(self.stop()),
            output_interval: Some(self.output_interval().max(setting.step)),
            signals: Some(self.signals().iter().map(|s| s.to_string()).collect()),
            ..Default::default()
        };
        let run = simulate(scenario, &opts, parameters)?;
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

/// The reference figures and one row per step and order of `orders`, for `case`.
pub fn table(
    case: Case,
    scenario: &Scenario,
    method: Method,
    reference_step: f64,
    orders: &[u32],
    on_row: &mut dyn FnMut(&Row),
) -> Result<([f64; 3], Vec<Row>), Error> {
    let reference = case.figures(scenario, method, Setting { step: reference_step, interpolation: 0 })?;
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

/// The Markdown table of `rows` against `reference`, marking each row no further than today's
/// default (h = 1e-5 s, held) on all three figures.
pub fn markdown(case: Case, reference_step: f64, reference: &[f64; 3], rows: &[Row]) -> String {
    let names = case.figure_names().map(|n| n.replace('|', "\\|"));
    let bar = rows.iter().find(|r| r.setting == HOLD_DEFAULT).map(|r| r.distance);
    let mut s = format!(
        "{}: distance from the reference (h = {reference_step:e} s, held: {} = {:.6e}, {} = {:.6e}, {} = {:.6e})\n\n",
        case.title(),
        names[0],
        reference[0],
        names[1],
        reference[1],
        names[2],
        reference[2]
    );
    s +=
        &format!("| h (s) | inputs | {} | {} | {} | no further than h = 1e-5 s held |\n", names[0], names[1], names[2]);
    s += "|---|---|---|---|---|---|\n";
    for r in rows {
        let inputs = match r.setting.interpolation {
            0 => "held".to_string(),
            k => format!("order {k}"),
        };
        let verdict = match bar {
            Some(_) if r.setting == HOLD_DEFAULT => "(the bar)",
            Some(b) if within(&r.distance, &b) => "yes",
            Some(_) => "no",
            None => "",
        };
        let d = r.distance;
        s += &format!("| {:e} | {inputs} | {:.2e} | {:.2e} | {:.2e} | {verdict} |\n", r.setting.step, d[0], d[1], d[2]);
    }
    s
}

/// Opens `scenarios/<case folder>` under `root` with the FMUs of `fmus`.
pub fn open(root: &Path, case: Case, fmus: &Path) -> Result<Scenario, Error> {
    Scenario::open(&root.join("scenarios").join(case.folder()), Some(fmus))
}

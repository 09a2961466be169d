//! The solver loop on small hybrid systems with known answers.

use super::*;
use crate::master::FmuError;

/// What differs between the small test systems; [`Toy`] holds their time and states and
/// gives the solver's traits.
trait Model {
    const INDICATORS: usize;
    fn derivatives(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), Error>;
    fn indicators(&mut self, _x: &[f64], _z: &mut [f64]) {}
    /// The event at time `t`, which may reset the states `x`.
    fn handle_event(&mut self, _t: f64, _x: &mut [f64]) -> EventOutcome {
        EventOutcome::default()
    }
    fn next_time_event(&self) -> Option<f64> {
        None
    }
    fn record(&mut self, _t: f64, _x: &[f64]) {}
}

/// A model with the time and states the solver last set.
struct Toy<M> {
    t: f64,
    x: Vec<f64>,
    model: M,
}

impl<M: Model> Toy<M> {
    fn new(x0: &[f64], model: M) -> Self {
        Toy { t: 0.0, x: x0.to_vec(), model }
    }
}

impl<M: Model> Rhs for Toy<M> {
    fn derivatives(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), Error> {
        self.model.derivatives(t, x, dx)
    }
    fn indicators(&mut self, _t: f64, x: &[f64], z: &mut [f64]) -> Result<(), Error> {
        self.model.indicators(x, z);
        Ok(())
    }
}

impl<M: Model> HybridSystem for Toy<M> {
    fn state_count(&self) -> usize {
        self.x.len()
    }
    fn indicator_count(&self) -> usize {
        M::INDICATORS
    }
    fn states(&mut self, x: &mut [f64]) -> Result<(), Error> {
        x.copy_from_slice(&self.x);
        Ok(())
    }
    fn set_continuous(&mut self, t: f64, x: &[f64]) -> Result<(), Error> {
        self.t = t;
        self.x.copy_from_slice(x);
        Ok(())
    }
    fn completed_step(&mut self) -> Result<StepRequest, Error> {
        Ok(StepRequest::default())
    }
    fn handle_event(&mut self) -> Result<EventOutcome, Error> {
        Ok(self.model.handle_event(self.t, &mut self.x))
    }
    fn next_time_event(&self) -> Option<f64> {
        self.model.next_time_event()
    }
    fn record(&mut self, t: f64) -> Result<(), Error> {
        self.model.record(t, &self.x);
        Ok(())
    }
}

/// x'' + 2 zeta w x' + w^2 x = 0 with the base's stiffness (w = 1.6e4 rad/s, zeta = 0.1).
struct Oscillator {
    recorded: Vec<(f64, f64)>,
}

const W: f64 = 1.6e4;
const ZETA: f64 = 0.1;

impl Model for Oscillator {
    const INDICATORS: usize = 0;
    fn derivatives(&mut self, _t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), Error> {
        dx[0] = x[1];
        dx[1] = -2.0 * ZETA * W * x[1] - W * W * x[0];
        Ok(())
    }
    fn record(&mut self, t: f64, x: &[f64]) {
        self.recorded.push((t, x[0]));
    }
}

fn oscillator_exact(t: f64) -> f64 {
    // x(0) = 1, x'(0) = 0.
    let wd = W * (1.0 - ZETA * ZETA).sqrt();
    (-ZETA * W * t).exp() * ((wd * t).cos() + ZETA * W / wd * (wd * t).sin())
}

#[test]
fn the_stiff_base_oscillator_matches_its_closed_form_on_the_output_grid() {
    let mut system = Toy::new(&[1.0, 0.0], Oscillator { recorded: vec![] });
    let options = SolverOptions { rtol: 1e-8, atol: 1e-12, ..SolverOptions::default() };
    let stats = solve(&mut system, 0.0, 2e-3, 1e-4, &options).unwrap();
    assert_eq!(system.model.recorded.len(), 21, "start, 20 output points");
    for (k, &(t, x)) in system.model.recorded.iter().enumerate() {
        assert!((t - k as f64 * 1e-4).abs() < 1e-15, "output time {t} on the grid");
        assert!((x - oscillator_exact(t)).abs() < 1e-6, "x({t}) = {x}, exact {}", oscillator_exact(t));
    }
    assert!(stats.steps > 10 && stats.steps < 5000, "{stats:?}");
    assert_eq!(stats.events(), 0);
}

/// A ball dropped from 1 m bouncing with restitution `e`: one state event per bounce; an
/// optional refusal of the derivatives after `refuse_after` seconds.
struct Ball {
    e: f64,
    bounces: Vec<f64>,
    refuse_after: f64,
}

impl Model for Ball {
    const INDICATORS: usize = 1;
    fn derivatives(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), Error> {
        if t > self.refuse_after {
            return Err(Error::Fmu(FmuError {
                instance: "Ball".into(),
                call: "fmi2GetDerivatives",
                time: t,
                status: Some(3),
                messages: vec!["refused on purpose".into()],
            }));
        }
        dx[0] = x[1];
        dx[1] = -9.81;
        Ok(())
    }
    fn indicators(&mut self, x: &[f64], z: &mut [f64]) {
        z[0] = x[0];
    }
    fn handle_event(&mut self, t: f64, x: &mut [f64]) -> EventOutcome {
        if x[1] < 0.0 {
            x.copy_from_slice(&[0.0, -self.e * x[1]]);
            self.bounces.push(t);
        }
        EventOutcome { passes: 1, ..EventOutcome::default() }
    }
}

#[test]
fn state_events_are_located_where_the_ball_meets_the_floor() {
    let mut ball = Toy::new(&[1.0, 0.0], Ball { e: 0.8, bounces: vec![], refuse_after: f64::INFINITY });
    let options = SolverOptions { rtol: 1e-10, atol: 1e-12, ..SolverOptions::default() };
    let stats = solve(&mut ball, 0.0, 3.0, 0.01, &options).unwrap();
    // First impact at sqrt(2 h / g); each flight after it lasts 2 v / g with v shrinking by e.
    let t1 = (2.0 / 9.81f64).sqrt();
    let v1 = 9.81 * t1;
    let mut expected = vec![t1];
    let mut v = v1;
    while expected.len() < 4 {
        v *= 0.8;
        expected.push(expected.last().unwrap() + 2.0 * v / 9.81);
    }
    assert!(ball.model.bounces.len() >= 4, "{:?}", ball.model.bounces);
    for (found, exact) in ball.model.bounces.iter().zip(&expected) {
        assert!((found - exact).abs() < 1e-7, "bounce at {found}, exact {exact}");
    }
    assert_eq!(stats.state_events as usize, ball.model.bounces.len());
}

#[test]
fn a_refused_call_during_the_integration_ends_the_run_naming_instance_call_and_time() {
    let mut ball = Toy::new(&[1.0, 0.0], Ball { e: 0.8, bounces: vec![], refuse_after: 0.3 });
    let err = solve(&mut ball, 0.0, 1.0, 0.01, &SolverOptions::default()).unwrap_err();
    let text = err.to_string();
    let prefix = "FMU instance Ball failed: fmi2GetDerivatives returned fmi2Error at t = ";
    assert!(text.starts_with(prefix), "{text}");
    let time: f64 = text[prefix.len()..].split(';').next().unwrap().parse().unwrap();
    assert!(time > 0.3 && time <= 1.0, "the time of the refused call, {time}");
    assert!(text.contains("refused on purpose"), "{text}");
}

/// A switch whose time events come ever closer: the chattering bound must stop it.
struct Clock {
    next: f64,
    gap: f64,
    events: Vec<f64>,
}

impl Model for Clock {
    const INDICATORS: usize = 0;
    fn derivatives(&mut self, _t: f64, _x: &[f64], dx: &mut [f64]) -> Result<(), Error> {
        dx[0] = 1.0;
        Ok(())
    }
    fn handle_event(&mut self, t: f64, _x: &mut [f64]) -> EventOutcome {
        self.events.push(t);
        self.next = t + self.gap;
        EventOutcome { next_time_event: Some(self.next), passes: 1, terminate: false }
    }
    fn next_time_event(&self) -> Option<f64> {
        Some(self.next)
    }
}

#[test]
fn time_events_stop_the_solver_exactly() {
    let mut clock = Toy::new(&[0.0], Clock { next: 0.25, gap: 0.25, events: vec![] });
    let stats = solve(&mut clock, 0.0, 1.0, 0.1, &SolverOptions::default()).unwrap();
    assert_eq!(clock.model.events, vec![0.25, 0.5, 0.75], "each time event hit exactly");
    assert_eq!((stats.time_events, stats.state_events), (3, 0));
    assert_eq!(stats.end_time, 1.0);
}

#[test]
fn chattering_events_stop_the_run_with_a_message_instead_of_hanging() {
    let mut clock = Toy::new(&[0.0], Clock { next: 0.1, gap: 1e-9, events: vec![] });
    let options = SolverOptions { chatter_events: 100, chatter_window: 1e-6, ..SolverOptions::default() };
    let err = solve(&mut clock, 0.0, 1.0, 0.1, &options).unwrap_err();
    assert!(err.to_string().contains("chattering: 101 events within 0.000001 s"), "{err}");
    assert_eq!(clock.model.events.len(), 100, "stopped at the bound, not later");
}

/// A stuck leg's friction indicator under a steadily turning motor: the one state (the motor's
/// angle) grows linearly, so the error control allows any step, while the indicator
/// 0.9 - cos(angle) dips below zero for 0.75 ms of every 5.2 ms period.
struct TurningMotor {
    events: Vec<f64>,
}

const MOTOR_SPEED: f64 = 1200.0;

impl Model for TurningMotor {
    const INDICATORS: usize = 1;
    fn derivatives(&mut self, _t: f64, _x: &[f64], dx: &mut [f64]) -> Result<(), Error> {
        dx[0] = MOTOR_SPEED;
        Ok(())
    }
    fn indicators(&mut self, x: &[f64], z: &mut [f64]) {
        z[0] = 0.9 - x[0].cos();
    }
    fn handle_event(&mut self, _t: f64, x: &mut [f64]) -> EventOutcome {
        self.events.push(x[0]);
        EventOutcome::default()
    }
}

#[test]
fn a_largest_step_lets_the_root_finder_see_an_indicator_the_error_control_does_not() {
    // Crossings of cos(angle) = 0.9 for angle in (0, 120]: 20 rising at acos(0.9) + 2 pi k,
    // 19 falling at 2 pi k - acos(0.9).
    let crossings = 39;
    let run = |max_step| {
        let mut motor = Toy::new(&[0.0], TurningMotor { events: vec![] });
        let options = SolverOptions { max_step, ..SolverOptions::default() };
        solve(&mut motor, 0.0, 0.1, 0.1, &options).unwrap();
        motor.model.events
    };
    let bounded = run(Some(1e-4));
    assert_eq!(bounded.len(), crossings, "{bounded:?}");
    let first = 0.9f64.acos();
    assert!((bounded[0] - first).abs() < 1e-6 && (bounded[1] - (std::f64::consts::TAU - first)).abs() < 1e-6);
    let unbounded = run(None);
    assert!(unbounded.len() < crossings / 2, "without a largest step CVODE steps over most dips: {unbounded:?}");
}

//! The Model Exchange method: every instance's continuous states stacked into one vector and
//! advanced by one variable-step stiff solver (CVODE's BDF, [`cvode`]), the outputs passed to
//! the inputs at every right-hand-side evaluation, the event indicators of all instances
//! watched together, state events located by the solver's root finding and time events hit
//! exactly by its stop time, each followed by the event iteration and a restart.
//!
//! [`solve`] drives any [`HybridSystem`]; the FMU system implements it over its Model Exchange
//! instances. Why CVODE: the base's contact is stiff (about 1.6e4 rad/s at a damping ratio of
//! 0.1, docs/model-exchange-master.md), which an explicit method could only follow with steps below
//! 1e-4 s everywhere, and scenario (b) has about 1e3 events per second, so the solver must
//! locate roots and restart cheaply; CVODE's BDF with a dense Newton solver and its root finder
//! do both and are the solver FMPy and fmusim use for Model Exchange.

pub mod capability;
pub mod cvode;

use crate::master::Error;
use cvode::{Counters, Cvode, Rhs, StepEnd};

/// A hybrid ODE: continuous states, their derivatives, event indicators and the event
/// iteration. All calls for one time are made after [`HybridSystem::set_continuous`] for it.
pub trait HybridSystem: Rhs {
    fn state_count(&self) -> usize;
    fn indicator_count(&self) -> usize;
    /// The continuous states after initialization or an event.
    fn states(&mut self, x: &mut [f64]) -> Result<(), Error>;
    /// Time and states into the system (and the outputs on to the inputs).
    fn set_continuous(&mut self, t: f64, x: &[f64]) -> Result<(), Error>;
    /// After an accepted step at the time and states last set: whether an instance asks for
    /// event mode (fmi2CompletedIntegratorStep / fmi3CompletedIntegratorStep), or to terminate.
    fn completed_step(&mut self) -> Result<StepRequest, Error>;
    /// The event iteration at the time and states last set: event mode on every instance,
    /// discrete states updated with outputs and inputs propagated until no instance needs
    /// another pass, then continuous-time mode again.
    fn handle_event(&mut self) -> Result<EventOutcome, Error>;
    /// The next time event once initialization is over.
    fn next_time_event(&self) -> Option<f64>;
    /// Records the outputs at the time and states last set.
    fn record(&mut self, t: f64) -> Result<(), Error>;
}

/// What an instance asked for after an accepted step.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct StepRequest {
    pub enter_event_mode: bool,
    pub terminate: bool,
}

/// What the event iteration ended with.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EventOutcome {
    /// The next time event of any instance.
    pub next_time_event: Option<f64>,
    /// An instance asked to end the simulation.
    pub terminate: bool,
    /// Passes of the iteration (1 where no instance needed another).
    pub passes: u32,
}

/// The solver's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SolverOptions {
    pub rtol: f64,
    pub atol: f64,
    /// The largest step (none: the solver chooses).
    pub max_step: Option<f64>,
    /// More than `events` events within `window` seconds of simulated time is chattering.
    pub chatter_events: usize,
    pub chatter_window: f64,
}

impl Default for SolverOptions {
    fn default() -> Self {
        // Scenario (b) has about 1e3 events per second; 1e3 events within 1 ms is a rate
        // a thousand times that, which only a Zeno or chattering system reaches. atol: a hundredth
        // of the Platform's stop thresholds (1e-9 m/s), so that the error control does not decide
        // whether a leg stops (docs/model-exchange-master.md, "Tolerances").
        SolverOptions { rtol: 1e-6, atol: 1e-11, max_step: None, chatter_events: 1000, chatter_window: 1e-3 }
    }
}

/// What a run did, for the speed report.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct SolveStats {
    pub end_time: f64,
    pub steps: u64,
    pub rhs_evaluations: u64,
    pub jacobian_rhs_evaluations: u64,
    pub jacobians: u64,
    pub indicator_evaluations: u64,
    pub state_events: u64,
    pub time_events: u64,
    pub step_events: u64,
    pub restarts: u64,
    pub terminated_early: bool,
}

impl SolveStats {
    fn add(&mut self, c: Counters) {
        self.steps += c.steps;
        self.rhs_evaluations += c.rhs_evaluations;
        self.jacobian_rhs_evaluations += c.jacobian_rhs_evaluations;
        self.jacobians += c.jacobians;
        self.indicator_evaluations += c.indicator_evaluations;
    }

    pub fn events(&self) -> u64 {
        self.state_events + self.time_events + self.step_events
    }

    /// One line for the run's report.
    pub fn summary(&self) -> String {
        format!(
            "CVODE (BDF): {} steps, {} right-hand-side ({} of them for {} Jacobians) and {} indicator evaluations, {} events ({} state, {} time, {} step), {} restarts",
            self.steps,
            self.rhs_evaluations,
            self.jacobian_rhs_evaluations,
            self.jacobians,
            self.indicator_evaluations,
            self.events(),
            self.state_events,
            self.time_events,
            self.step_events,
            self.restarts
        )
    }
}

/// Integrates `system` from `start` (initialized) to `stop`, recording at `start` and every
/// `output_interval`, and at `stop`.
pub fn solve(
    system: &mut dyn HybridSystem,
    start: f64,
    stop: f64,
    output_interval: f64,
    options: &SolverOptions,
) -> Result<SolveStats, Error> {
    let mut x = vec![0.0; system.state_count()];
    system.states(&mut x)?;
    system.set_continuous(start, &x)?;
    system.record(start)?;
    let mut stats = SolveStats::default();
    let mut solver = Cvode::new(start, &x, system.indicator_count(), options.rtol, options.atol)?;
    if let Some(h) = options.max_step {
        solver.set_max_step(h)?;
    }
    let mut next_time_event = system.next_time_event();
    let mut outputs = OutputGrid { start, interval: output_interval, index: 1, stop };
    let mut recent_events = std::collections::VecDeque::with_capacity(options.chatter_events + 1);
    let mut t = start;
    let mut x_out = x.clone();
    while t < stop {
        let t_stop = next_time_event.filter(|&te| te < stop).unwrap_or(stop);
        solver.set_stop_time(t_stop)?;
        let (end, t_reached) = solver.step(system, t_stop, &mut x)?;
        // Output points passed in this step, from the solver's interpolation.
        while let Some(t_out) = outputs.next_before(t_reached) {
            solver.states_at(t_out, &mut x_out)?;
            system.set_continuous(t_out, &x_out)?;
            system.record(t_out)?;
            outputs.index += 1;
        }
        t = t_reached;
        system.set_continuous(t, &x)?;
        let request = system.completed_step()?;
        if request.terminate {
            stats.terminated_early = true;
            break;
        }
        let time_event = end == StepEnd::StopTime && t < stop;
        if end != StepEnd::Root && !time_event && !request.enter_event_mode {
            continue;
        }
        match end {
            StepEnd::Root => stats.state_events += 1,
            _ if time_event => stats.time_events += 1,
            _ => stats.step_events += 1,
        }
        check_chattering(&mut recent_events, t, options)?;
        let outcome = system.handle_event()?;
        if outcome.terminate {
            stats.terminated_early = true;
            break;
        }
        next_time_event = outcome.next_time_event;
        system.states(&mut x)?;
        stats.add(solver.counters());
        stats.restarts += 1;
        solver.reinit(t, &x)?;
    }
    if t >= stop && outputs.last_recorded() < stop {
        system.set_continuous(t, &x)?;
        system.record(t)?;
    }
    stats.add(solver.counters());
    stats.end_time = t;
    Ok(stats)
}

/// Stops a run whose events come faster than the bound allows.
fn check_chattering(
    recent: &mut std::collections::VecDeque<f64>,
    t: f64,
    options: &SolverOptions,
) -> Result<(), Error> {
    recent.push_back(t);
    while recent.front().is_some_and(|&first| first < t - options.chatter_window) {
        recent.pop_front();
    }
    if recent.len() > options.chatter_events {
        return Err(Error::Simulation(format!(
            "chattering: {} events within {} s up to t = {t} (the bound is {} events; a Zeno or chattering \
             system cannot be integrated past it: check the model's switching or raise the bound)",
            recent.len(),
            options.chatter_window,
            options.chatter_events
        )));
    }
    Ok(())
}

/// The output times `start + k * interval`, k = 1, 2, ... up to `stop`.
struct OutputGrid {
    start: f64,
    interval: f64,
    index: u64,
    stop: f64,
}

impl OutputGrid {
    fn time(&self, k: u64) -> f64 {
        (self.start + k as f64 * self.interval).min(self.stop)
    }

    /// The next output time not after `t`, if any.
    fn next_before(&self, t: f64) -> Option<f64> {
        let due = self.time(self.index);
        (due <= t && self.time(self.index - 1) < self.stop).then_some(due)
    }

    fn last_recorded(&self) -> f64 {
        self.time(self.index - 1)
    }
}

#[cfg(test)]
mod tests;

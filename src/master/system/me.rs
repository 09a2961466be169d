//! The FMU system as one hybrid ODE for the Model Exchange method ([`crate::master::model_exchange`]):
//! the instances' continuous states stacked in ssd order, their event indicators likewise;
//! at every evaluation time and states go to every instance, then outputs to inputs in the
//! plan's execution order (the algebraic-loop check of the plan holds here too), then the
//! derivatives or indicators are read.

use super::Perturbation;
use super::System;
use crate::master::importer::me::{check_model_exchange_exports, DiscreteUpdate};
use crate::master::model_exchange::cvode::Rhs;
use crate::master::model_exchange::{EventOutcome, HybridSystem, StepRequest};
use crate::master::{Error, FmuError};
use std::ops::Range;

/// Passes of one event iteration beyond which the system is taken to loop.
const MAX_EVENT_PASSES: u32 = 100;

/// The system, with each instance's slice of the stacked states and indicators.
pub(crate) struct HybridFmus<'a> {
    pub system: &'a mut System,
    states: Vec<Range<usize>>,
    indicators: Vec<Range<usize>>,
    n_states: usize,
    n_indicators: usize,
    next_time_event: Option<f64>,
    /// The time and states last set, to skip setting them again for the same point.
    last: Option<(f64, Vec<f64>)>,
    /// The instances with an output connected to an instance earlier in the execution order.
    feeds_back: Vec<usize>,
    /// `--set-at` values not yet applied, by time: each is a time event of the system.
    pending: std::collections::VecDeque<Perturbation>,
    /// Called with each recorded row.
    pub on_record: &'a mut dyn FnMut(&mut System) -> Result<(), Error>,
}

impl<'a> HybridFmus<'a> {
    /// `dimensions[i]`: instance i's continuous states and event indicators (from its
    /// modelDescription.xml). The system must be initialized; this applies the perturbations
    /// due at the start, finishes the initialization's event iteration and enters
    /// continuous-time mode.
    pub fn new(
        system: &'a mut System,
        dimensions: &[(usize, usize)],
        mut perturbations: Vec<Perturbation>,
        on_record: &'a mut dyn FnMut(&mut System) -> Result<(), Error>,
    ) -> Result<HybridFmus<'a>, Error> {
        for node in &system.nodes {
            check_model_exchange_exports(&node.instance.library)?;
        }
        let ranges = |pick: fn(&(usize, usize)) -> usize| {
            let mut start = 0;
            let ranges: Vec<Range<usize>> = dimensions
                .iter()
                .map(|d| {
                    let r = start..start + pick(d);
                    start = r.end;
                    r
                })
                .collect();
            (ranges, start)
        };
        let position: Vec<usize> = {
            let mut p = vec![0; system.order.len()];
            system.order.iter().enumerate().for_each(|(k, &i)| p[i] = k);
            p
        };
        let feeds_back = (0..system.nodes.len())
            .filter(|&j| {
                system.nodes.iter().enumerate().any(|(i, n)| position[i] < position[j] && n.in_src_node.contains(&j))
            })
            .collect();
        let (states, n_states) = ranges(|d| d.0);
        let (indicators, n_indicators) = ranges(|d| d.1);
        let mut fmus = HybridFmus {
            system,
            states,
            indicators,
            n_states,
            n_indicators,
            next_time_event: None,
            last: None,
            feeds_back,
            pending: {
                perturbations.sort_by(|a, b| a.time.total_cmp(&b.time));
                perturbations.into()
            },
            on_record,
        };
        // FMI 2.0 3.2.3 / FMI 3.0 3.1: after initialization each instance is in event mode.
        fmus.apply_due_perturbations()?;
        let outcome = fmus.event_iteration()?;
        fmus.next_time_event = outcome.next_time_event;
        Ok(fmus)
    }

    /// Sets the `--set-at` values due by the current time (in event mode, where an
    /// instance takes a discontinuous change of an input or parameter).
    fn apply_due_perturbations(&mut self) -> Result<(), Error> {
        // Within a rounding of the time, as Co-Simulation applies them at communication points.
        let now = self.system.time + 1e-12;
        while self.pending.front().is_some_and(|p| p.time <= now) {
            let p = self.pending.pop_front().expect("checked above");
            self.system.set_real(&p.signal, p.value)?;
        }
        Ok(())
    }

    /// Outputs to inputs in execution order, after reading the outputs of every instance that
    /// feeds one earlier in the order: such a connection's output does not depend on its
    /// instance's inputs (the plan puts the source of every direct-feedthrough connection
    /// first), so its value read at the new time and states is already the final one, and no
    /// input is left a right-hand-side evaluation behind.
    fn propagate(&mut self) -> Result<(), FmuError> {
        let system = &mut *self.system;
        for &i in &self.feeds_back {
            system.nodes[i].get_outputs(&mut system.values)?;
        }
        for &i in &system.order {
            let node = &mut system.nodes[i];
            node.set_inputs(&system.values)?;
            node.get_outputs(&mut system.values)?;
        }
        Ok(())
    }

    /// Discrete-state updates on every instance with outputs propagated, until none asks
    /// for another pass and the outputs stop changing; then continuous-time mode.
    fn event_iteration(&mut self) -> Result<EventOutcome, Error> {
        let mut outcome = EventOutcome::default();
        loop {
            outcome.passes += 1;
            if outcome.passes > MAX_EVENT_PASSES {
                return Err(Error::Simulation(format!(
                    "the event iteration at t = {} did not settle in {MAX_EVENT_PASSES} passes",
                    self.system.time
                )));
            }
            self.propagate()?;
            let before = self.system.values.clone();
            let mut again = false;
            let mut next: Option<f64> = None;
            for k in 0..self.system.order.len() {
                let i = self.system.order[k];
                let update: DiscreteUpdate = self.system.nodes[i].instance.update_discrete_states()?;
                again |= update.again;
                outcome.terminate |= update.terminate;
                if let Some(te) = update.next_event_time {
                    next = Some(next.map_or(te, |n: f64| n.min(te)));
                }
            }
            self.propagate()?;
            again |= self.system.values != before;
            outcome.next_time_event = next;
            if !again || outcome.terminate {
                break;
            }
        }
        for node in &mut self.system.nodes {
            node.instance.enter_continuous_time_mode()?;
        }
        self.last = None;
        Ok(outcome)
    }

    /// Time and states to every instance and outputs to inputs, unless they are already set.
    fn set_point(&mut self, t: f64, x: &[f64]) -> Result<(), Error> {
        if self.last.as_ref().is_some_and(|(lt, lx)| *lt == t && lx.as_slice() == x) {
            return Ok(());
        }
        self.system.time = t;
        for (node, range) in self.system.nodes.iter_mut().zip(&self.states) {
            node.instance.set_time(t)?;
            if !range.is_empty() {
                node.instance.set_continuous_states(&x[range.clone()])?;
            }
        }
        self.propagate()?;
        match &mut self.last {
            Some((lt, lx)) => {
                *lt = t;
                lx.copy_from_slice(x);
            }
            None => self.last = Some((t, x.to_vec())),
        }
        Ok(())
    }
}

impl Rhs for HybridFmus<'_> {
    fn derivatives(&mut self, t: f64, x: &[f64], dx: &mut [f64]) -> Result<(), Error> {
        self.set_point(t, &x[..self.n_states])?;
        for (node, range) in self.system.nodes.iter_mut().zip(&self.states) {
            if !range.is_empty() {
                node.instance.get_derivatives(&mut dx[range.clone()])?;
            }
        }
        // The solver's placeholder state of a system without states stays put.
        dx[self.n_states..].fill(0.0);
        Ok(())
    }

    fn indicators(&mut self, t: f64, x: &[f64], z: &mut [f64]) -> Result<(), Error> {
        self.set_point(t, &x[..self.n_states])?;
        for (node, range) in self.system.nodes.iter_mut().zip(&self.indicators) {
            if !range.is_empty() {
                node.instance.get_event_indicators(&mut z[range.clone()])?;
            }
        }
        Ok(())
    }
}

impl HybridSystem for HybridFmus<'_> {
    fn state_count(&self) -> usize {
        self.n_states
    }

    fn indicator_count(&self) -> usize {
        self.n_indicators
    }

    fn states(&mut self, x: &mut [f64]) -> Result<(), Error> {
        for (node, range) in self.system.nodes.iter_mut().zip(&self.states) {
            if !range.is_empty() {
                node.instance.get_continuous_states(&mut x[range.clone()])?;
            }
        }
        Ok(())
    }

    fn set_continuous(&mut self, t: f64, x: &[f64]) -> Result<(), Error> {
        self.set_point(t, x)
    }

    fn completed_step(&mut self) -> Result<StepRequest, Error> {
        let mut request = StepRequest::default();
        for node in &mut self.system.nodes {
            let (event, terminate) = node.instance.completed_integrator_step()?;
            request.enter_event_mode |= event;
            request.terminate |= terminate;
        }
        self.system.steps += 1;
        Ok(request)
    }

    fn handle_event(&mut self) -> Result<EventOutcome, Error> {
        for node in &mut self.system.nodes {
            node.instance.enter_event_mode()?;
        }
        self.apply_due_perturbations()?;
        let mut outcome = self.event_iteration()?;
        self.next_time_event = outcome.next_time_event;
        outcome.next_time_event = self.next_time_event();
        Ok(outcome)
    }

    /// The instances' next time event or the next `--set-at` time, whichever comes first.
    fn next_time_event(&self) -> Option<f64> {
        let perturbation = self.pending.front().map(|p| p.time);
        match (self.next_time_event, perturbation) {
            (Some(a), Some(b)) => Some(a.min(b)),
            (a, b) => a.or(b),
        }
    }

    fn record(&mut self, t: f64) -> Result<(), Error> {
        self.system.time = t;
        (self.on_record)(self.system)
    }
}

/// Each component's Model Exchange dimensions, before anything is instantiated: a component
/// whose FMU does not offer Model Exchange is refused by name.
pub(crate) fn model_exchange_dimensions(
    spec: &crate::master::ssd::SystemSpec,
    packages: &[std::sync::Arc<crate::master::importer::FmuPackage>],
) -> Result<Vec<(usize, usize)>, Error> {
    spec.components
        .iter()
        .zip(packages)
        .map(|(component, package)| {
            let xml = crate::master::archive::read_xml_file(&package.dir().join("modelDescription.xml"))
                .map_err(|e| Error::Config(format!("component {}: {e}", component.name)))?;
            match crate::master::model_exchange::capability::dimensions(&xml) {
                Ok(Some(d)) => Ok(d),
                Ok(None) => Err(Error::Config(format!(
                    "component {} ({}) does not offer Model Exchange (no <ModelExchange> in its \
                     modelDescription.xml): the model-exchange method needs every component to; use \
                     gauss-seidel or jacobi",
                    component.name,
                    package.path.display()
                ))),
                Err(e) => Err(Error::Config(format!("component {}: modelDescription.xml: {e}", component.name))),
            }
        })
        .collect()
}

/// Runs the initialized system from its start to `stop` with the Model Exchange method,
/// calling `on_record` at the start, every `interval` and at the end; each perturbation is
/// a time event at its time.
pub(crate) fn run(
    system: &mut System,
    stop: f64,
    interval: f64,
    options: &crate::master::model_exchange::SolverOptions,
    perturbations: Vec<Perturbation>,
    on_record: &mut dyn FnMut(&mut System) -> Result<(), Error>,
) -> Result<crate::master::model_exchange::SolveStats, Error> {
    let dimensions = system.model_exchange.clone();
    let start = system.start;
    let mut fmus = HybridFmus::new(system, &dimensions, perturbations, on_record)?;
    crate::master::model_exchange::solve(&mut fmus, start, stop, interval, options)
}

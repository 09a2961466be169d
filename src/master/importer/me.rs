//! The Model Exchange calls of an instance, FMI 2.0 and 3.0 behind one interface: time,
//! continuous states, derivatives, event indicators, event mode with the discrete-state
//! update, continuous-time mode and the completed integrator step. Each call's status goes
//! through [`Instance::check`], so a refusal names instance, call and time as in
//! Co-Simulation. The functions are checked when the library is loaded for Model Exchange
//! ([`check_model_exchange_exports`]), since the bindings panic on a missing symbol.

use super::{Api, FmuError, Handle, Instance, Library};
use crate::master::Error;

/// The Model Exchange functions of each version that the master calls.
const FMI2_FUNCTIONS: &[&str] = &[
    "fmi2SetTime",
    "fmi2SetContinuousStates",
    "fmi2GetContinuousStates",
    "fmi2GetDerivatives",
    "fmi2GetEventIndicators",
    "fmi2EnterEventMode",
    "fmi2NewDiscreteStates",
    "fmi2EnterContinuousTimeMode",
    "fmi2CompletedIntegratorStep",
];
const FMI3_FUNCTIONS: &[&str] = &[
    "fmi3InstantiateModelExchange",
    "fmi3SetTime",
    "fmi3SetContinuousStates",
    "fmi3GetContinuousStates",
    "fmi3GetContinuousStateDerivatives",
    "fmi3GetEventIndicators",
    "fmi3EnterEventMode",
    "fmi3UpdateDiscreteStates",
    "fmi3EnterContinuousTimeMode",
    "fmi3CompletedIntegratorStep",
];

/// Refuses a library that lacks any Model Exchange function the master calls.
pub fn check_model_exchange_exports(library: &Library) -> Result<(), Error> {
    let (required, present): (&[&str], Vec<bool>) = match &library.api {
        Api::Fmi2(api) => {
            let b = &api.binding;
            (
                FMI2_FUNCTIONS,
                vec![
                    b.fmi2SetTime.is_ok(),
                    b.fmi2SetContinuousStates.is_ok(),
                    b.fmi2GetContinuousStates.is_ok(),
                    b.fmi2GetDerivatives.is_ok(),
                    b.fmi2GetEventIndicators.is_ok(),
                    b.fmi2EnterEventMode.is_ok(),
                    b.fmi2NewDiscreteStates.is_ok(),
                    b.fmi2EnterContinuousTimeMode.is_ok(),
                    b.fmi2CompletedIntegratorStep.is_ok(),
                ],
            )
        }
        Api::Fmi3(api) => {
            let b = &api.binding;
            (
                FMI3_FUNCTIONS,
                vec![
                    b.fmi3InstantiateModelExchange.is_ok(),
                    b.fmi3SetTime.is_ok(),
                    b.fmi3SetContinuousStates.is_ok(),
                    b.fmi3GetContinuousStates.is_ok(),
                    b.fmi3GetContinuousStateDerivatives.is_ok(),
                    b.fmi3GetEventIndicators.is_ok(),
                    b.fmi3EnterEventMode.is_ok(),
                    b.fmi3UpdateDiscreteStates.is_ok(),
                    b.fmi3EnterContinuousTimeMode.is_ok(),
                    b.fmi3CompletedIntegratorStep.is_ok(),
                ],
            )
        }
    };
    let package = &library.package;
    super::check_exports(required, &present, &package.library_path(), &package.path)
}

/// What one discrete-state update reported (fmi2NewDiscreteStates' event info,
/// fmi3UpdateDiscreteStates' flags).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct DiscreteUpdate {
    /// Another pass of the event iteration is needed.
    pub again: bool,
    pub terminate: bool,
    pub states_changed: bool,
    pub next_event_time: Option<f64>,
}

/// Runs `$call2` on an FMI 2 instance's (binding, component) or `$call3` on an FMI 3
/// instance's (binding, instance), as an i32 status.
macro_rules! me_call {
    ($self:expr, ($b2:ident, $c2:ident) => $call2:expr, ($b3:ident, $c3:ident) => $call3:expr) => {
        match &$self.handle {
            Handle::Fmi2(h) => {
                let ($b2, $c2) = (&h.api.binding, h.component);
                // SAFETY: a live instance of a library checked by `check_model_exchange_exports`;
                // the slices passed have the lengths given.
                (unsafe { $call2 }) as i32
            }
            Handle::Fmi3(h) => {
                let ($b3, $c3) = (&h.api.binding, h.instance);
                // SAFETY: as above.
                (unsafe { $call3 }) as i32
            }
        }
    };
}

impl Instance {
    pub fn set_time(&mut self, t: f64) -> Result<(), FmuError> {
        self.time = t;
        let s = me_call!(self, (b, c) => b.fmi2SetTime(c, t), (b, i) => b.fmi3SetTime(i, t));
        self.check(s, self.call_name("fmi2SetTime", "fmi3SetTime"), usize::MAX)
    }

    pub fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), FmuError> {
        let s = me_call!(self,
            (b, c) => b.fmi2SetContinuousStates(c, x.as_ptr(), x.len()),
            (b, i) => b.fmi3SetContinuousStates(i, x.as_ptr(), x.len()));
        self.check(s, self.call_name("fmi2SetContinuousStates", "fmi3SetContinuousStates"), usize::MAX)
    }

    pub fn get_continuous_states(&mut self, x: &mut [f64]) -> Result<(), FmuError> {
        let s = me_call!(self,
            (b, c) => b.fmi2GetContinuousStates(c, x.as_mut_ptr(), x.len()),
            (b, i) => b.fmi3GetContinuousStates(i, x.as_mut_ptr(), x.len()));
        self.check(s, self.call_name("fmi2GetContinuousStates", "fmi3GetContinuousStates"), usize::MAX)
    }

    pub fn get_derivatives(&mut self, dx: &mut [f64]) -> Result<(), FmuError> {
        let s = me_call!(self,
            (b, c) => b.fmi2GetDerivatives(c, dx.as_mut_ptr(), dx.len()),
            (b, i) => b.fmi3GetContinuousStateDerivatives(i, dx.as_mut_ptr(), dx.len()));
        self.check(s, self.call_name("fmi2GetDerivatives", "fmi3GetContinuousStateDerivatives"), usize::MAX)
    }

    pub fn get_event_indicators(&mut self, z: &mut [f64]) -> Result<(), FmuError> {
        let s = me_call!(self,
            (b, c) => b.fmi2GetEventIndicators(c, z.as_mut_ptr(), z.len()),
            (b, i) => b.fmi3GetEventIndicators(i, z.as_mut_ptr(), z.len()));
        self.check(s, self.call_name("fmi2GetEventIndicators", "fmi3GetEventIndicators"), usize::MAX)
    }

    pub fn enter_event_mode(&mut self) -> Result<(), FmuError> {
        let m = self.mark();
        let s = me_call!(self, (b, c) => b.fmi2EnterEventMode(c), (b, i) => b.fmi3EnterEventMode(i));
        self.check(s, self.call_name("fmi2EnterEventMode", "fmi3EnterEventMode"), m)
    }

    pub fn enter_continuous_time_mode(&mut self) -> Result<(), FmuError> {
        let m = self.mark();
        let s = me_call!(self, (b, c) => b.fmi2EnterContinuousTimeMode(c), (b, i) => b.fmi3EnterContinuousTimeMode(i));
        self.check(s, self.call_name("fmi2EnterContinuousTimeMode", "fmi3EnterContinuousTimeMode"), m)
    }

    /// One pass of the event iteration on this instance.
    pub fn update_discrete_states(&mut self) -> Result<DiscreteUpdate, FmuError> {
        let m = self.mark();
        let mut info2 = fmi_sys::fmi2::fmi2EventInfo {
            newDiscreteStatesNeeded: 0,
            terminateSimulation: 0,
            nominalsOfContinuousStatesChanged: 0,
            valuesOfContinuousStatesChanged: 0,
            nextEventTimeDefined: 0,
            nextEventTime: 0.0,
        };
        let mut flags3 = [false; 5];
        let mut next3 = 0.0;
        let s = me_call!(self,
        (b, c) => b.fmi2NewDiscreteStates(c, &mut info2),
        (b, i) => {
            let [again, terminate, nominals, values, defined] = &mut flags3;
            b.fmi3UpdateDiscreteStates(i, again, terminate, nominals, values, defined, &mut next3)
        });
        self.check(s, self.call_name("fmi2NewDiscreteStates", "fmi3UpdateDiscreteStates"), m)?;
        Ok(match self.handle {
            Handle::Fmi2(_) => DiscreteUpdate {
                again: info2.newDiscreteStatesNeeded != 0,
                terminate: info2.terminateSimulation != 0,
                states_changed: info2.valuesOfContinuousStatesChanged != 0,
                next_event_time: (info2.nextEventTimeDefined != 0).then_some(info2.nextEventTime),
            },
            Handle::Fmi3(_) => DiscreteUpdate {
                again: flags3[0],
                terminate: flags3[1],
                states_changed: flags3[3],
                next_event_time: flags3[4].then_some(next3),
            },
        })
    }

    /// fmiXCompletedIntegratorStep (the master never sets an FMU state back): whether the
    /// instance asks for event mode, and whether it asks to terminate.
    pub fn completed_integrator_step(&mut self) -> Result<(bool, bool), FmuError> {
        let (mut event2, mut terminate2) = (0, 0);
        let (mut event3, mut terminate3) = (false, false);
        let s = me_call!(self,
            (b, c) => b.fmi2CompletedIntegratorStep(c, 1, &mut event2, &mut terminate2),
            (b, i) => b.fmi3CompletedIntegratorStep(i, true, &mut event3, &mut terminate3));
        self.check(s, self.call_name("fmi2CompletedIntegratorStep", "fmi3CompletedIntegratorStep"), usize::MAX)?;
        Ok((event2 != 0 || event3, terminate2 != 0 || terminate3))
    }
}

//! The Model Exchange calls of an instance, FMI 2.0 and 3.0 behind one interface: time,
//! continuous states, derivatives, event indicators, event mode with the discrete-state
//! update, continuous-time mode and the completed integrator step. Each call's status goes
//! through [`Instance::check`], so a refusal names instance, call and time as in
//! Co-Simulation. The functions are checked when the library is loaded for Model Exchange
//! ([`check_model_exchange_exports`]), since the bindings panic on a missing symbol.

use super::{Api, FmuError, Handle, Instance, Library};
use crate::master::Error;

/// The names of the Model Exchange functions the master calls and whether `$binding`
/// exports each.
macro_rules! exports_of {
    ($binding:expr, $($function:ident),* $(,)?) => {
        (&[$(stringify!($function)),*] as &[&str], vec![$($binding.$function.is_ok()),*])
    };
}

/// Refuses a library that lacks any Model Exchange function the master calls.
pub fn check_model_exchange_exports(library: &Library) -> Result<(), Error> {
    let (required, present) = match &library.api {
        Api::Fmi2(api) => exports_of!(
            api.binding,
            fmi2SetTime,
            fmi2SetContinuousStates,
            fmi2GetContinuousStates,
            fmi2GetDerivatives,
            fmi2GetEventIndicators,
            fmi2EnterEventMode,
            fmi2NewDiscreteStates,
            fmi2EnterContinuousTimeMode,
            fmi2CompletedIntegratorStep,
        ),
        Api::Fmi3(api) => exports_of!(
            api.binding,
            fmi3InstantiateModelExchange,
            fmi3SetTime,
            fmi3SetContinuousStates,
            fmi3GetContinuousStates,
            fmi3GetContinuousStateDerivatives,
            fmi3GetEventIndicators,
            fmi3EnterEventMode,
            fmi3UpdateDiscreteStates,
            fmi3EnterContinuousTimeMode,
            fmi3CompletedIntegratorStep,
        ),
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

/// Calls `$fmi2` with an FMI 2 instance's component or `$fmi3` with an FMI 3 instance, the
/// rest of the arguments as given, and checks the status under the name of the function
/// called, with the log messages since `$since`.
macro_rules! me_call {
    ($self:expr, $since:expr, $fmi2:ident($($arg2:expr),*), $fmi3:ident($($arg3:expr),*)) => {{
        let status = match &$self.handle {
            // SAFETY: a live instance of a library checked by `check_model_exchange_exports`;
            // the slices passed have the lengths given.
            Handle::Fmi2(h) => (unsafe { h.api.binding.$fmi2(h.component, $($arg2),*) }) as i32,
            // SAFETY: as above.
            Handle::Fmi3(h) => (unsafe { h.api.binding.$fmi3(h.instance, $($arg3),*) }) as i32,
        };
        $self.check(status, $self.call_name(stringify!($fmi2), stringify!($fmi3)), $since)
    }};
}

impl Instance {
    pub fn set_time(&mut self, t: f64) -> Result<(), FmuError> {
        self.time = t;
        me_call!(self, usize::MAX, fmi2SetTime(t), fmi3SetTime(t))
    }

    pub fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), FmuError> {
        let (p, n) = (x.as_ptr(), x.len());
        me_call!(self, usize::MAX, fmi2SetContinuousStates(p, n), fmi3SetContinuousStates(p, n))
    }

    pub fn get_continuous_states(&mut self, x: &mut [f64]) -> Result<(), FmuError> {
        let (p, n) = (x.as_mut_ptr(), x.len());
        me_call!(self, usize::MAX, fmi2GetContinuousStates(p, n), fmi3GetContinuousStates(p, n))
    }

    pub fn get_derivatives(&mut self, dx: &mut [f64]) -> Result<(), FmuError> {
        let (p, n) = (dx.as_mut_ptr(), dx.len());
        me_call!(self, usize::MAX, fmi2GetDerivatives(p, n), fmi3GetContinuousStateDerivatives(p, n))
    }

    pub fn get_event_indicators(&mut self, z: &mut [f64]) -> Result<(), FmuError> {
        let (p, n) = (z.as_mut_ptr(), z.len());
        me_call!(self, usize::MAX, fmi2GetEventIndicators(p, n), fmi3GetEventIndicators(p, n))
    }

    pub fn enter_event_mode(&mut self) -> Result<(), FmuError> {
        let m = self.mark();
        me_call!(self, m, fmi2EnterEventMode(), fmi3EnterEventMode())
    }

    pub fn enter_continuous_time_mode(&mut self) -> Result<(), FmuError> {
        let m = self.mark();
        me_call!(self, m, fmi2EnterContinuousTimeMode(), fmi3EnterContinuousTimeMode())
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
        let [mut again, mut terminate, mut nominals, mut values, mut defined] = [false; 5];
        let mut next3 = 0.0;
        me_call!(
            self,
            m,
            fmi2NewDiscreteStates(&mut info2),
            fmi3UpdateDiscreteStates(&mut again, &mut terminate, &mut nominals, &mut values, &mut defined, &mut next3)
        )?;
        Ok(match self.handle {
            Handle::Fmi2(_) => DiscreteUpdate {
                again: info2.newDiscreteStatesNeeded != 0,
                terminate: info2.terminateSimulation != 0,
                states_changed: info2.valuesOfContinuousStatesChanged != 0,
                next_event_time: (info2.nextEventTimeDefined != 0).then_some(info2.nextEventTime),
            },
            Handle::Fmi3(_) => {
                DiscreteUpdate { again, terminate, states_changed: values, next_event_time: defined.then_some(next3) }
            }
        })
    }

    /// fmiXCompletedIntegratorStep (the master never sets an FMU state back): whether the
    /// instance asks for event mode, and whether it asks to terminate.
    pub fn completed_integrator_step(&mut self) -> Result<(bool, bool), FmuError> {
        let (mut event2, mut terminate2) = (0, 0);
        let (mut event3, mut terminate3) = (false, false);
        me_call!(
            self,
            usize::MAX,
            fmi2CompletedIntegratorStep(1, &mut event2, &mut terminate2),
            fmi3CompletedIntegratorStep(true, &mut event3, &mut terminate3)
        )?;
        Ok((event2 != 0 || event3, terminate2 != 0 || terminate3))
    }
}

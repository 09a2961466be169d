//! The Model Exchange calls over the model's safe Model Exchange part (`FmuModel::CONTINUOUS_STATES`,
//! `event_indicators`, `update_discrete_states`, ...): time, continuous states, derivatives,
//! event indicators, nominals, and the moves between Event Mode and Continuous-Time Mode. One
//! body per function for FMI 2.0 and 3.0 (each takes its `Call`); the versions differ only in
//! how the event update's flags are handed back, which their exports write.

use super::instance::{slice_mut, with_instance, Instance};
use super::states::{Call, Machine};
use super::types::{fmi2Component, fmi2Status, ERROR, OK};
use crate::{Causality, EventUpdate, FmuModel, Messages, Variables};

/// The value reference of the declared variable `name` (u32::MAX, which reads as NaN, if none:
/// `check_declarations` refuses such a model).
pub(crate) fn reference<M: FmuModel>(name: &str) -> u32 {
    M::Vars::declarations().iter().find(|d| d.name == name).map_or(u32::MAX, |d| d.value_reference)
}

/// The value references of each continuous state and of its derivative, in the order of x.
pub(crate) fn state_references<M: FmuModel>() -> Vec<(u32, u32)> {
    M::CONTINUOUS_STATES.iter().map(|s| (reference::<M>(s.state), reference::<M>(s.derivative))).collect()
}

/// The value references of the event indicators.
pub(crate) fn indicator_references<M: FmuModel>() -> Vec<u32> {
    M::EVENT_INDICATORS.iter().map(|name| reference::<M>(name)).collect()
}

impl<M: FmuModel> Instance<M> {
    #[cold]
    #[inline(never)]
    fn wrong_length(&self, call: &str, what: &str, n: usize, expected: usize) -> fmi2Status {
        self.error(&format!("{call}: {what} {n}, but this FMU has {expected}"))
    }

    /// The checks every array call makes: its row, the length the model declares, the pointer.
    fn me_array<'a, T>(
        &self,
        call: Call,
        what: &str,
        n: usize,
        expected: usize,
        p: *mut T,
    ) -> Result<&'a mut [T], fmi2Status> {
        self.require(call.name, call.allowed)?;
        if n != expected {
            return Err(self.wrong_length(call.name, what, n, expected));
        }
        unsafe { slice_mut(p, n) }.ok_or_else(|| self.error(&format!("{}: the array is NULL with n = {n}", call.name)))
    }

    /// Reads the variables `vrs` into `out` with the outputs brought up to date; a
    /// non-finite value is a failure of the model.
    fn read_model(&mut self, call: &str, out: &mut [f64], vrs: impl Iterator<Item = u32>) -> fmi2Status {
        if let Err(s) = self.refresh_outputs(call) {
            return s;
        }
        let vars = self.live.model.vars();
        for (slot, vr) in out.iter_mut().zip(vrs) {
            *slot = vars.get_real(vr).unwrap_or(f64::NAN);
        }
        match out.iter().position(|v| !v.is_finite()) {
            None => OK,
            Some(i) => self.not_finite(call, i),
        }
    }

    #[cold]
    #[inline(never)]
    fn not_finite(&mut self, call: &str, i: usize) -> fmi2Status {
        self.fail(&format!("{call}: value {i} of the result is not finite at t = {}", self.live.time))
    }

    fn read_states(&mut self, call: &str, out: &mut [f64], derivative: bool) -> fmi2Status {
        let refs = std::mem::take(&mut self.state_refs);
        let status = self.read_model(call, out, refs.iter().map(|&(x, dx)| if derivative { dx } else { x }));
        self.state_refs = refs;
        status
    }
}

pub unsafe fn set_time_in<M: FmuModel>(call: Call, c: fmi2Component, time: f64) -> fmi2Status {
    with_instance::<M>(c, call.name, |inst| {
        if let Err(s) = inst.require(call.name, call.allowed) {
            return s;
        }
        if !time.is_finite() {
            return inst.error(&format!("{}: time {time} is not finite", call.name));
        }
        inst.live.time = time;
        inst.live.model.set_time(time);
        inst.live.outputs_stale = true;
        OK
    })
}

pub unsafe fn set_continuous_states_in<M: FmuModel>(
    call: Call,
    c: fmi2Component,
    x: *const f64,
    n: usize,
) -> fmi2Status {
    with_instance::<M>(c, call.name, |inst| {
        let x = match inst.me_array(call, "nx", n, M::CONTINUOUS_STATES.len(), x as *mut f64) {
            Ok(x) => &*x,
            Err(s) => return s,
        };
        if let Some(i) = x.iter().position(|v| !v.is_finite()) {
            let name = M::CONTINUOUS_STATES[i].state;
            return inst.error(&format!("{}: {name} = {} is not finite", call.name, x[i]));
        }
        inst.live.model.set_continuous_states(x);
        inst.live.outputs_stale = true;
        OK
    })
}

pub unsafe fn get_continuous_states_in<M: FmuModel>(call: Call, c: fmi2Component, x: *mut f64, n: usize) -> fmi2Status {
    with_instance::<M>(c, call.name, |inst| match inst.me_array(call, "nx", n, M::CONTINUOUS_STATES.len(), x) {
        Ok(x) => inst.read_states(call.name, x, false),
        Err(s) => s,
    })
}

pub unsafe fn get_derivatives_in<M: FmuModel>(call: Call, c: fmi2Component, dx: *mut f64, n: usize) -> fmi2Status {
    with_instance::<M>(c, call.name, |inst| match inst.me_array(call, "nx", n, M::CONTINUOUS_STATES.len(), dx) {
        Ok(dx) => inst.read_states(call.name, dx, true),
        Err(s) => s,
    })
}

pub unsafe fn get_nominals_in<M: FmuModel>(call: Call, c: fmi2Component, nominal: *mut f64, n: usize) -> fmi2Status {
    with_instance::<M>(c, call.name, |inst| match inst.me_array(call, "nx", n, M::CONTINUOUS_STATES.len(), nominal) {
        Ok(out) => {
            for (slot, s) in out.iter_mut().zip(M::CONTINUOUS_STATES) {
                *slot = s.nominal;
            }
            OK
        }
        Err(s) => s,
    })
}

pub unsafe fn get_event_indicators_in<M: FmuModel>(call: Call, c: fmi2Component, z: *mut f64, n: usize) -> fmi2Status {
    with_instance::<M>(c, call.name, |inst| match inst.me_array(call, "ni", n, M::EVENT_INDICATORS.len(), z) {
        Ok(z) => inst.read_model(call.name, z, M::EVENT_INDICATORS.iter().map(|name| reference::<M>(name))),
        Err(s) => s,
    })
}

/// fmi3GetNumberOfContinuousStates / fmi3GetNumberOfEventIndicators: `count` of the model.
pub unsafe fn get_count_in<M: FmuModel>(call: Call, c: fmi2Component, n: *mut usize, count: usize) -> fmi2Status {
    with_instance::<M>(c, call.name, |inst| {
        if let Err(s) = inst.require(call.name, call.allowed) {
            return s;
        }
        if n.is_null() {
            return inst.error(&format!("{}: the out-argument is NULL", call.name));
        }
        unsafe { *n = count };
        OK
    })
}

/// Moves to `to` (fmi2EnterEventMode, fmi2EnterContinuousTimeMode and their fmi3 twins).
pub unsafe fn enter_mode_in<M: FmuModel>(call: Call, c: fmi2Component, to: Machine) -> fmi2Status {
    with_instance::<M>(c, call.name, |inst| {
        if let Err(s) = inst.require(call.name, call.allowed) {
            return s;
        }
        inst.live.machine = to;
        OK
    })
}

/// fmi2CompletedIntegratorStep / fmi3CompletedIntegratorStep: the models need no step events,
/// so (enterEventMode, terminateSimulation) are (false, false); `out` writes them.
pub unsafe fn completed_integrator_step_in<M: FmuModel>(
    call: Call,
    c: fmi2Component,
    out: impl FnOnce(bool, bool) -> bool,
) -> fmi2Status {
    with_instance::<M>(c, call.name, |inst| {
        if let Err(s) = inst.require(call.name, call.allowed) {
            return s;
        }
        if !out(false, false) {
            return inst.error(&format!("{}: an out-argument is NULL", call.name));
        }
        OK
    })
}

/// The event update (fmi2NewDiscreteStates, fmi3UpdateDiscreteStates): the model re-decides its
/// discrete state at the current time; `out` writes the flags (false: an out-argument is NULL,
/// the call is refused and nothing changed).
pub unsafe fn update_discrete_states_in<M: FmuModel>(
    call: Call,
    c: fmi2Component,
    out: impl FnOnce(&EventUpdate) -> bool,
    out_ok: impl Fn() -> bool,
) -> fmi2Status {
    with_instance::<M>(c, call.name, |inst| {
        if let Err(s) = inst.require(call.name, call.allowed) {
            return s;
        }
        if !out_ok() {
            return inst.error(&format!("{}: an out-argument is NULL", call.name));
        }
        if let Some(name) = inst.live.model.vars().first_non_finite(Causality::Input) {
            return inst.fail(&format!("{}: input {name} is NaN or infinite at t = {}", call.name, inst.live.time));
        }
        let mut messages = Messages::default();
        let result = inst.live.model.update_discrete_states(inst.live.time, &mut messages);
        let status = inst.pass_on(messages);
        inst.live.outputs_stale = true;
        match result {
            Ok(update) => {
                if !out(&update) {
                    return ERROR;
                }
                if let Err(s) = inst.refresh_outputs(call.name) {
                    return s;
                }
                status
            }
            Err(e) => inst.fail(&format!("{} at t = {}: {e}", call.name, inst.live.time)),
        }
    })
}

/// The FMI 2.0 event info of an update.
pub(crate) fn event_info(update: &EventUpdate) -> super::types::f::fmi2EventInfo {
    super::types::f::fmi2EventInfo {
        newDiscreteStatesNeeded: 0,
        terminateSimulation: update.terminate_simulation as i32,
        nominalsOfContinuousStatesChanged: update.nominals_changed as i32,
        valuesOfContinuousStatesChanged: update.values_of_continuous_states_changed as i32,
        nextEventTimeDefined: update.next_event_time.is_some() as i32,
        nextEventTime: update.next_event_time.unwrap_or(0.0),
    }
}

/// fmi2NewDiscreteStates.
pub unsafe fn new_discrete_states<M: FmuModel>(
    c: fmi2Component,
    info: *mut super::types::f::fmi2EventInfo,
) -> fmi2Status {
    let call = super::states::call::fmi2NewDiscreteStates;
    unsafe {
        update_discrete_states_in::<M>(
            call,
            c,
            |u| {
                *info = event_info(u);
                true
            },
            || !info.is_null(),
        )
    }
}

/// fmi2CompletedIntegratorStep.
pub unsafe fn completed_integrator_step<M: FmuModel>(
    c: fmi2Component,
    _no_set_prior: i32,
    enter_event_mode: *mut i32,
    terminate: *mut i32,
) -> fmi2Status {
    let call = super::states::call::fmi2CompletedIntegratorStep;
    unsafe {
        completed_integrator_step_in::<M>(call, c, |event, term| {
            if enter_event_mode.is_null() || terminate.is_null() {
                return false;
            }
            *enter_event_mode = event as i32;
            *terminate = term as i32;
            true
        })
    }
}

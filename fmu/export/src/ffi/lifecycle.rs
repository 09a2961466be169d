//! The calls that move an instance through the state machine: fmi2Instantiate and
//! fmi2FreeInstance, fmi2SetDebugLogging, fmi2SetupExperiment, Enter/ExitInitializationMode,
//! fmi2DoStep, fmi2Terminate, fmi2Reset, and the answer of the functions not provided.

use super::fmu_state;
use super::instance::{c_str, instance, slice, with_instance, Instance, Snapshot, COOKIE};
use super::logging::{install_panic_hook, Cat, Logger};
use super::resource_uri::resource_dir;
use super::states::{allowed, Machine};
use super::types::{
    f, fmi2Boolean, fmi2CallbackFunctions, fmi2Component, fmi2Real, fmi2Status, fmi2String, fmi2Type, ERROR, OK,
    WARNING,
};
use super::values::feedthrough_inputs;
use crate::{Causality, FmuModel, InstanceContext, Messages, Variables};
use std::any::TypeId;
use std::collections::HashSet;
use std::ffi::CString;
use std::panic::{catch_unwind, AssertUnwindSafe};

pub fn get_types_platform() -> fmi2String {
    c"default".as_ptr()
}

pub fn get_version() -> fmi2String {
    c"2.0".as_ptr()
}

/// fmi2Instantiate: NULL, with a log line where a logger was given, on any bad argument.
pub unsafe fn instantiate<M: FmuModel>(
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    guid: fmi2String,
    resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    _visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    install_panic_hook();
    let result = catch_unwind(AssertUnwindSafe(|| {
        if functions.is_null() {
            return std::ptr::null_mut();
        }
        let functions = unsafe { &*functions };
        let Some(logger) = functions.logger else { return std::ptr::null_mut() };
        let name = unsafe { c_str(instance_name) }.unwrap_or("");
        let say = |message: &str| {
            let name = CString::new(name).unwrap_or_default();
            let message = CString::new(message).unwrap_or_default();
            unsafe {
                logger(
                    functions.componentEnvironment,
                    name.as_ptr(),
                    ERROR,
                    c"logStatusError".as_ptr(),
                    c"%s".as_ptr(),
                    message.as_ptr(),
                )
            };
            std::ptr::null_mut()
        };
        let id = M::info().model_identifier;
        if name.is_empty() {
            return say(&format!("fmi2Instantiate: {id}: the instance name is missing or empty"));
        }
        if fmu_type != f::fmi2Type_fmi2CoSimulation {
            return say(&format!("fmi2Instantiate: {id} is a co-simulation FMU; model exchange is not supported"));
        }
        let expected = crate::description::guid::<M>();
        match unsafe { c_str(guid) } {
            Some(g) if g == expected => {}
            g => {
                return say(&format!(
                    "fmi2Instantiate: GUID {g:?} does not match this {id} binary's {expected}: \
                     the modelDescription.xml belongs to another build"
                ))
            }
        }
        let mut warnings = Vec::new();
        let resource_dir = match unsafe { c_str(resource_location) } {
            None if resource_location.is_null() => None,
            None => {
                warnings.push("fmuResourceLocation is not valid UTF-8; resources are unavailable".to_string());
                None
            }
            Some(loc) => match resource_dir(loc) {
                Ok(p) => Some(p),
                Err(e) => {
                    warnings.push(format!("{e}; resources are unavailable"));
                    None
                }
            },
        };
        let context = InstanceContext { instance_name: name.to_string(), resource_dir };
        let model = M::new(&context);
        let inst = Box::new(Instance::<M> {
            cookie: COOKIE,
            model_type: TypeId::of::<M>(),
            logger: Logger {
                name: CString::new(name).unwrap_or_default(),
                callback: functions.logger,
                environment: functions.componentEnvironment,
                enabled: Logger::at_instantiate(logging_on != 0),
            },
            context,
            live: Snapshot::start(model),
            strings: Vec::new(),
            states: HashSet::new(),
            feedthrough_inputs: feedthrough_inputs::<M>(),
        });
        for w in &warnings {
            inst.log(WARNING, Cat::Warning, w);
        }
        Box::into_raw(inst) as fmi2Component
    }));
    result.unwrap_or(std::ptr::null_mut())
}

pub unsafe fn free_instance<M: FmuModel>(c: fmi2Component) {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        let Some(inst) = (unsafe { instance::<M>(c) }) else { return };
        inst.trace("fmi2FreeInstance");
        inst.cookie = 0;
        fmu_state::free_all(inst);
        drop(unsafe { Box::from_raw(inst as *mut Instance<M>) });
    }));
}

pub unsafe fn set_debug_logging<M: FmuModel>(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    n: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    with_instance::<M>(c, "fmi2SetDebugLogging", |inst| {
        if let Err(s) = inst.require("fmi2SetDebugLogging", allowed::fmi2SetDebugLogging) {
            return s;
        }
        let Some(names) = (unsafe { slice(categories, n) }) else {
            return inst.error("fmi2SetDebugLogging: categories is NULL but nCategories > 0");
        };
        let names: Vec<Option<&str>> = names.iter().map(|&p| unsafe { c_str(p) }).collect();
        if let Err(e) = inst.logger.switch(logging_on != 0, &names) {
            return inst.error(&e);
        }
        OK
    })
}

pub unsafe fn setup_experiment<M: FmuModel>(
    c: fmi2Component,
    _tolerance_defined: fmi2Boolean,
    _tolerance: fmi2Real,
    start_time: fmi2Real,
    stop_time_defined: fmi2Boolean,
    stop_time: fmi2Real,
) -> fmi2Status {
    with_instance::<M>(c, "fmi2SetupExperiment", |inst| {
        if let Err(s) = inst.require("fmi2SetupExperiment", allowed::fmi2SetupExperiment) {
            return s;
        }
        if !start_time.is_finite() {
            return inst.error(&format!("fmi2SetupExperiment: startTime {start_time} is not finite"));
        }
        let stop = (stop_time_defined != 0).then_some(stop_time);
        if let Some(stop) = stop {
            if stop.is_nan() || stop < start_time {
                return inst.error(&format!("fmi2SetupExperiment: stopTime {stop} is before startTime {start_time}"));
            }
        }
        inst.live.time = start_time;
        inst.live.stop_time = stop;
        OK
    })
}

pub unsafe fn enter_initialization_mode<M: FmuModel>(c: fmi2Component) -> fmi2Status {
    with_instance::<M>(c, "fmi2EnterInitializationMode", |inst| {
        if let Err(s) = inst.require("fmi2EnterInitializationMode", allowed::fmi2EnterInitializationMode) {
            return s;
        }
        inst.live.machine = Machine::InitializationMode;
        inst.live.outputs_stale = true;
        OK
    })
}

pub unsafe fn exit_initialization_mode<M: FmuModel>(c: fmi2Component) -> fmi2Status {
    with_instance::<M>(c, "fmi2ExitInitializationMode", |inst| {
        if let Err(s) = inst.require("fmi2ExitInitializationMode", allowed::fmi2ExitInitializationMode) {
            return s;
        }
        if let Some((kind, name)) = inst.non_finite_known() {
            return inst.fail(&format!("fmi2ExitInitializationMode: {kind} {name} is NaN or infinite"));
        }
        let mut messages = Messages::default();
        if let Err(e) = inst.live.model.initialize_checked(inst.live.time, &mut messages) {
            inst.pass_on(messages);
            return inst.fail(&format!("fmi2ExitInitializationMode: {e}"));
        }
        inst.live.model.calculate_outputs();
        inst.live.outputs_stale = false;
        if let Err(s) = inst.check_outputs_finite("fmi2ExitInitializationMode") {
            return s;
        }
        inst.live.machine = Machine::StepComplete;
        inst.pass_on(messages)
    })
}

pub unsafe fn terminate<M: FmuModel>(c: fmi2Component) -> fmi2Status {
    with_instance::<M>(c, "fmi2Terminate", |inst| {
        if let Err(s) = inst.require("fmi2Terminate", allowed::fmi2Terminate) {
            return s;
        }
        inst.live.machine = Machine::Terminated;
        OK
    })
}

pub unsafe fn reset<M: FmuModel>(c: fmi2Component) -> fmi2Status {
    with_instance::<M>(c, "fmi2Reset", |inst| {
        if let Err(s) = inst.require("fmi2Reset", allowed::fmi2Reset) {
            return s;
        }
        inst.live = Snapshot::start(M::new(&inst.context));
        OK
    })
}

/// For the functions this FMU does not provide: the standard's answer is fmi2Error, said why.
pub unsafe fn unsupported<M: FmuModel>(c: fmi2Component, call: &'static str, why: &'static str) -> fmi2Status {
    with_instance::<M>(c, call, |inst| {
        inst.trace(call);
        inst.error(&format!("{call} is not supported: {why}"))
    })
}

/// How far currentCommunicationPoint may be from the FMU's time (rounding of the host's sums).
#[inline(always)]
fn step_tolerance(time: f64, h: f64) -> f64 {
    (1e-9 * time.abs().max(1.0)).min(1e-3 * h)
}

impl<M: FmuModel> Instance<M> {
    #[cold]
    #[inline(never)]
    fn step_refused(&self, t: f64, h: f64) -> fmi2Status {
        let time = self.live.time;
        if !(h > 0.0 && h.is_finite()) {
            return self.error(&format!("fmi2DoStep: communicationStepSize {h} must be a finite number > 0"));
        }
        let on_time = (t - time).abs() <= step_tolerance(time, h); // false for NaN
        if !on_time {
            return self
                .error(&format!("fmi2DoStep: currentCommunicationPoint {t} does not match the FMU's time {time}"));
        }
        let stop = self.live.stop_time.unwrap_or(f64::NAN);
        self.error(&format!("fmi2DoStep: step to {} goes past stopTime {stop}", t + h))
    }

    #[cold]
    #[inline(never)]
    fn step_not_allowed(&self, why: String) -> fmi2Status {
        self.error(&format!("fmi2DoStep: {why}"))
    }

    #[cold]
    #[inline(never)]
    fn step_failed(&mut self, t: f64, why: Result<&str, String>) -> fmi2Status {
        match why {
            Ok(input) => self.fail(&format!("fmi2DoStep: input {input} is NaN or infinite at t = {t}")),
            Err(e) => self.fail(&format!("fmi2DoStep at t = {t}: {e}")),
        }
    }
}

pub unsafe fn do_step<M: FmuModel>(
    c: fmi2Component,
    t: fmi2Real,
    h: fmi2Real,
    _no_set_prior: fmi2Boolean,
) -> fmi2Status {
    with_instance::<M>(c, "fmi2DoStep", |inst| {
        if let Err(s) = inst.require("fmi2DoStep", allowed::fmi2DoStep) {
            return s;
        }
        let time = inst.live.time;
        let tolerance = step_tolerance(time, h);
        let stop = inst.live.stop_time.unwrap_or(f64::INFINITY);
        // All in one test (NaN fails every comparison); the out-of-line path says which failed.
        if !(h > 0.0 && h <= f64::MAX && (t - time).abs() <= tolerance && t + h <= stop + tolerance) {
            return inst.step_refused(t, h);
        }
        if let Err(e) = inst.live.model.check_step(h) {
            return inst.step_not_allowed(e);
        }
        if let Some(name) = inst.live.model.vars().first_non_finite(Causality::Input) {
            return inst.step_failed(t, Ok(name));
        }
        // Empty Messages allocate nothing; `pass_on` returns at once when nothing was said.
        let mut messages = Messages::default();
        let result = inst.live.model.do_step(t, h, &mut messages);
        let status = inst.pass_on(messages);
        if let Err(e) = result {
            return inst.step_failed(t, Err(e));
        }
        inst.live.time = t + h;
        inst.live.outputs_stale = false;
        if let Err(s) = inst.check_outputs_finite("fmi2DoStep") {
            return s;
        }
        status
    })
}

pub unsafe fn cancel_step<M: FmuModel>(c: fmi2Component) -> fmi2Status {
    unsafe { unsupported::<M>(c, "fmi2CancelStep", "doStep is synchronous (canRunAsynchronuously=false)") }
}

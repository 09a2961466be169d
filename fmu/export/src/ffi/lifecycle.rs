//! The calls that move an instance through the state machine: fmi2Instantiate and
//! fmi2FreeInstance, fmi2SetDebugLogging, fmi2SetupExperiment, Enter/ExitInitializationMode,
//! fmi2DoStep, fmi2Terminate, fmi2Reset, and the answer of the functions not provided. The
//! bodies that take a `Call` are FMI 3.0's too (`ffi3`).

use super::fmu_state;
use super::instance::{
    c_str, instance, register, slice, unregister, with_allowed, with_instance, wrong_api, Instance, Snapshot,
};
use super::logging::{install_panic_hook, Cat, Logger, Sink};
use super::model_exchange::state_references;
use super::resource_uri::resource_dir;
use super::states::Interface;
use super::states::{call, Api, Call, Machine};
use super::types::{
    f, fmi2Boolean, fmi2CallbackFunctions, fmi2Component, fmi2Real, fmi2Status, fmi2String, fmi2Type, ERROR, OK,
    WARNING,
};
use super::values::feedthrough_inputs;
use crate::{Causality, FmuModel, InstanceContext, Messages, Variables};
use std::collections::HashSet;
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
        let logger = Logger::new(name, Some(Sink::Fmi2(logger)), functions.componentEnvironment, logging_on != 0);
        let call = "fmi2Instantiate";
        let interface = match fmu_type {
            f::fmi2Type_fmi2CoSimulation => Interface::CoSimulation,
            f::fmi2Type_fmi2ModelExchange => Interface::ModelExchange,
            other => {
                return refuse_instance(
                    &logger,
                    &format!("{call}: fmuType {other} is neither fmi2ModelExchange nor fmi2CoSimulation"),
                )
            }
        };
        unsafe { create::<M>(Api::Fmi2, interface, call, logger, "GUID", guid, resource_location) }
    }));
    result.unwrap_or(std::ptr::null_mut())
}

/// The answer of an instantiate function to bad arguments: a message, and no instance.
pub(crate) fn refuse_instance(logger: &Logger, message: &str) -> fmi2Component {
    logger.log(ERROR, Cat::Error, message);
    std::ptr::null_mut()
}

/// What both instantiate functions do once the version's own arguments are checked: the
/// instance name, the GUID / instantiationToken (`token_name`), the resources folder.
pub(crate) unsafe fn create<M: FmuModel>(
    api: Api,
    interface: Interface,
    call: &str,
    logger: Logger,
    token_name: &str,
    token: fmi2String,
    resource_location: fmi2String,
) -> fmi2Component {
    let id = M::info().model_identifier;
    if interface == Interface::ModelExchange && !M::MODEL_EXCHANGE {
        return refuse_instance(
            &logger,
            &format!("{call}: {id} is a co-simulation FMU; model exchange is not supported"),
        );
    }
    let name = logger.name.to_str().unwrap_or("").to_string();
    // FMI 3.0: "must have at least one character that is not a white space"; FMI 2.0: non-empty.
    if name.is_empty() || (api == Api::Fmi3 && name.trim().is_empty()) {
        return refuse_instance(&logger, &format!("{call}: {id}: the instance name is missing, empty or blank"));
    }
    let expected = crate::description::guid::<M>();
    match unsafe { c_str(token) } {
        Some(g) if g == expected => {}
        g => {
            return refuse_instance(
                &logger,
                &format!(
                    "{call}: {token_name} {g:?} does not match this {id} binary's {expected}: \
                     the modelDescription.xml belongs to another build"
                ),
            )
        }
    }
    let mut warnings = Vec::new();
    let resource_dir = match unsafe { c_str(resource_location) } {
        None if resource_location.is_null() => None,
        None => {
            warnings.push("the resource location is not valid UTF-8; resources are unavailable".to_string());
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
    let context = InstanceContext { instance_name: name, resource_dir };
    let model = M::new(&context);
    let inst = Box::new(Instance::<M> {
        api,
        interface,
        logger,
        context,
        live: Snapshot::start(model),
        strings: Vec::new(),
        states: HashSet::new(),
        feedthrough_inputs: feedthrough_inputs::<M>(),
        state_refs: state_references::<M>(),
    });
    for w in &warnings {
        inst.log(WARNING, Cat::Warning, w);
    }
    register(inst)
}

pub unsafe fn free_instance<M: FmuModel>(c: fmi2Component) {
    unsafe { free_instance_in::<M>(call::fmi2FreeInstance, c) }
}

pub unsafe fn free_instance_in<M: FmuModel>(call: Call, c: fmi2Component) {
    let _ = catch_unwind(AssertUnwindSafe(|| {
        let Some(inst) = (unsafe { instance::<M>(c) }) else { return };
        if inst.api != Api::of(call.name) {
            wrong_api(inst, call.name);
            return;
        }
        inst.trace(call.name);
        if let Some(mut inst) = unsafe { unregister::<M>(c) } {
            fmu_state::free_all(&mut inst);
        }
    }));
}

pub unsafe fn set_debug_logging<M: FmuModel>(
    c: fmi2Component,
    logging_on: fmi2Boolean,
    n: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    unsafe { set_debug_logging_in::<M>(call::fmi2SetDebugLogging, c, logging_on != 0, n, categories) }
}

pub unsafe fn set_debug_logging_in<M: FmuModel>(
    call: Call,
    c: fmi2Component,
    logging_on: bool,
    n: usize,
    categories: *const fmi2String,
) -> fmi2Status {
    with_allowed::<M>(c, call, |inst| {
        let Some(names) = (unsafe { slice(categories, n) }) else {
            return inst.error(&format!("{}: categories is NULL but nCategories > 0", call.name));
        };
        let names: Vec<Option<&str>> = names.iter().map(|&p| unsafe { c_str(p) }).collect();
        if let Err(e) = inst.logger.switch(call.name, logging_on, &names) {
            return inst.error(&e);
        }
        OK
    })
}

impl<M: FmuModel> Instance<M> {
    /// The experiment's start and stop time (fmi2SetupExperiment, fmi3EnterInitializationMode).
    pub(crate) fn set_experiment(&mut self, call: &str, start_time: f64, stop_time: Option<f64>) -> fmi2Status {
        if !start_time.is_finite() {
            return self.error(&format!("{call}: startTime {start_time} is not finite"));
        }
        if let Some(stop) = stop_time {
            if stop.is_nan() || stop < start_time {
                return self.error(&format!("{call}: stopTime {stop} is before startTime {start_time}"));
            }
        }
        self.live.time = start_time;
        self.live.stop_time = stop_time;
        OK
    }

    /// Instantiated -> Initialization Mode.
    pub(crate) fn enter_initialization(&mut self) -> fmi2Status {
        self.live.machine = Machine::InitializationMode;
        self.live.outputs_stale = true;
        OK
    }
}

/// fmi2SetupExperiment, its stop time where defined (`export.rs` passes the C arguments on; the
/// tolerance is not used: the models have no error control of their own).
pub unsafe fn setup_experiment<M: FmuModel>(c: fmi2Component, start_time: f64, stop_time: Option<f64>) -> fmi2Status {
    let call = call::fmi2SetupExperiment;
    with_allowed::<M>(c, call, |inst| inst.set_experiment(call.name, start_time, stop_time))
}

pub unsafe fn enter_initialization_mode<M: FmuModel>(c: fmi2Component) -> fmi2Status {
    let call = call::fmi2EnterInitializationMode;
    with_allowed::<M>(c, call, |inst| inst.enter_initialization())
}

pub unsafe fn exit_initialization_mode<M: FmuModel>(c: fmi2Component) -> fmi2Status {
    unsafe { exit_initialization_mode_in::<M>(call::fmi2ExitInitializationMode, c) }
}

pub unsafe fn exit_initialization_mode_in<M: FmuModel>(call: Call, c: fmi2Component) -> fmi2Status {
    let name = call.name;
    with_instance::<M>(c, name, |inst| {
        if let Err(s) = inst.require(name, call.allowed) {
            return s;
        }
        if let Some((kind, var)) = inst.non_finite_known() {
            return inst.fail(&format!("{name}: {kind} {var} is NaN or infinite"));
        }
        let mut messages = Messages::default();
        if let Err(e) = inst.live.model.initialize_checked(inst.live.time, &mut messages) {
            inst.pass_on(messages);
            return inst.fail(&format!("{name}: {e}"));
        }
        if inst.interface == Interface::ModelExchange {
            inst.live.model.start_model_exchange();
        }
        inst.live.model.calculate_outputs();
        inst.live.outputs_stale = false;
        if let Err(s) = inst.check_outputs_finite(name) {
            return s;
        }
        // Co-Simulation: Step Mode; Model Exchange: Event Mode, for the initial event update.
        inst.live.machine = match inst.interface {
            Interface::CoSimulation => Machine::StepComplete,
            Interface::ModelExchange => Machine::EventMode,
        };
        inst.pass_on(messages)
    })
}

pub unsafe fn terminate_in<M: FmuModel>(call: Call, c: fmi2Component) -> fmi2Status {
    with_allowed::<M>(c, call, |inst| {
        inst.live.machine = Machine::Terminated;
        OK
    })
}

pub unsafe fn reset_in<M: FmuModel>(call: Call, c: fmi2Component) -> fmi2Status {
    with_allowed::<M>(c, call, |inst| {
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
    fn step_refused(&self, call: &str, t: f64, h: f64) -> fmi2Status {
        let time = self.live.time;
        if !(h > 0.0 && h.is_finite()) {
            return self.error(&format!("{call}: communicationStepSize {h} must be a finite number > 0"));
        }
        let on_time = (t - time).abs() <= step_tolerance(time, h); // false for NaN
        if !on_time {
            return self.error(&format!("{call}: currentCommunicationPoint {t} does not match the FMU's time {time}"));
        }
        let stop = self.live.stop_time.unwrap_or(f64::NAN);
        self.error(&format!("{call}: step to {} goes past stopTime {stop}", t + h))
    }

    #[cold]
    #[inline(never)]
    fn step_not_allowed(&self, call: &str, why: String) -> fmi2Status {
        self.error(&format!("{call}: {why}"))
    }

    #[cold]
    #[inline(never)]
    fn step_failed(&mut self, call: &str, t: f64, why: Result<&str, String>) -> fmi2Status {
        match why {
            Ok(input) => self.fail(&format!("{call}: input {input} is NaN or infinite at t = {t}")),
            Err(e) => self.fail(&format!("{call} at t = {t}: {e}")),
        }
    }

    /// One communication step from `t` to `t + h` (fmi2DoStep, fmi3DoStep), in the state the
    /// call's row allows.
    #[inline(always)]
    pub(crate) fn step(&mut self, call: Call, t: f64, h: f64) -> fmi2Status {
        if let Err(s) = self.require(call.name, call.allowed) {
            return s;
        }
        let time = self.live.time;
        let tolerance = step_tolerance(time, h);
        let stop = self.live.stop_time.unwrap_or(f64::INFINITY);
        // All in one test (NaN fails every comparison); the out-of-line path says which failed.
        if !(h > 0.0 && h <= f64::MAX && (t - time).abs() <= tolerance && t + h <= stop + tolerance) {
            return self.step_refused(call.name, t, h);
        }
        if let Err(e) = self.live.model.check_step(h) {
            return self.step_not_allowed(call.name, e);
        }
        if let Some(name) = self.live.model.vars().first_non_finite(Causality::Input) {
            return self.step_failed(call.name, t, Ok(name));
        }
        // Empty Messages allocate nothing; `pass_on` returns at once when nothing was said.
        let mut messages = Messages::default();
        let result = self.live.model.do_step(t, h, &mut messages);
        let status = self.pass_on(messages);
        if let Err(e) = result {
            return self.step_failed(call.name, t, Err(e));
        }
        self.live.time = t + h;
        self.live.outputs_stale = false;
        if let Err(s) = self.check_outputs_finite(call.name) {
            return s;
        }
        status
    }
}

pub unsafe fn do_step<M: FmuModel>(
    c: fmi2Component,
    t: fmi2Real,
    h: fmi2Real,
    _no_set_prior: fmi2Boolean,
) -> fmi2Status {
    with_instance::<M>(c, "fmi2DoStep", |inst| inst.step(call::fmi2DoStep, t, h))
}

pub unsafe fn cancel_step<M: FmuModel>(c: fmi2Component) -> fmi2Status {
    unsafe { unsupported::<M>(c, "fmi2CancelStep", "doStep is synchronous (canRunAsynchronuously=false)") }
}

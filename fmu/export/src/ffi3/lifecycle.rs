//! The FMI 3.0 calls whose arguments differ from FMI 2.0's: the three instantiate functions,
//! fmi3EnterInitializationMode (with the experiment), fmi3DoStep and fmi3UpdateDiscreteStates
//! (with their out-arguments), and the answer of the refused functions. The rest of the life cycle is `ffi`'s bodies, called
//! with the rows of `call3`.

use super::states::{call3, Support, FUNCTIONS_FMI3};
use super::types::{
    fmi3Float64, fmi3Instance, fmi3IntermediateUpdateCallback, fmi3LogMessageCallback, fmi3Status, fmi3String, Bool,
};
use crate::ffi::instance::{c_str, with_allowed, with_instance};
use crate::ffi::lifecycle::{create, refuse_instance, unsupported};
use crate::ffi::logging::{install_panic_hook, Logger, Sink};
use crate::ffi::states::{Api, Interface};
use crate::ffi::types::OK;
use crate::FmuModel;
use std::ffi::c_void;
use std::panic::{catch_unwind, AssertUnwindSafe};

pub fn get_version() -> fmi3String {
    c"3.0".as_ptr()
}

/// The logger an instantiate function was given (`logMessage` may be NULL: then nothing is said).
fn logger_of(name: fmi3String, environment: *mut c_void, log: fmi3LogMessageCallback, logging_on: Bool) -> Logger {
    let name = unsafe { c_str(name) }.unwrap_or("");
    Logger::new(name, log.map(Sink::Fmi3), environment, logging_on != 0)
}

/// fmi3InstantiateCoSimulation: NULL, with a message where a logger was given, on a bad argument.
#[allow(clippy::too_many_arguments)] // the standard's signature
pub unsafe fn instantiate_co_simulation<M: FmuModel>(
    instance_name: fmi3String,
    instantiation_token: fmi3String,
    resource_path: fmi3String,
    _visible: Bool,
    logging_on: Bool,
    event_mode_used: Bool,
    _early_return_allowed: Bool,
    required_intermediate: *const u32,
    n_required_intermediate: usize,
    environment: *mut c_void,
    log: fmi3LogMessageCallback,
    _intermediate_update: fmi3IntermediateUpdateCallback,
) -> fmi3Instance {
    install_panic_hook();
    let result = catch_unwind(AssertUnwindSafe(|| {
        const CALL: &str = "fmi3InstantiateCoSimulation";
        let logger = logger_of(instance_name, environment, log, logging_on);
        if event_mode_used != 0 {
            return refuse_instance(
                &logger,
                &format!("{CALL}: eventModeUsed = true, but this FMU has hasEventMode=false"),
            );
        }
        if n_required_intermediate > 0 && required_intermediate.is_null() {
            return refuse_instance(&logger, &format!("{CALL}: requiredIntermediateVariables is NULL with n > 0"));
        }
        // providesIntermediateUpdate=false: intermediateUpdate is never called, so the
        // required intermediate variables (and earlyReturnAllowed) change nothing.
        unsafe { create3::<M>(Interface::CoSimulation, CALL, logger, instantiation_token, resource_path) }
    }));
    result.unwrap_or(std::ptr::null_mut())
}

/// The shared instantiation once the interface's own arguments are checked.
unsafe fn create3<M: FmuModel>(
    interface: Interface,
    call: &str,
    logger: Logger,
    token: fmi3String,
    resource_path: fmi3String,
) -> fmi3Instance {
    unsafe { create::<M>(Api::Fmi3, interface, call, logger, "instantiationToken", token, resource_path) }
}

/// fmi3InstantiateModelExchange: NULL, with a message where a logger was given, on a bad
/// argument (or for a model without Model Exchange).
pub unsafe fn instantiate_model_exchange<M: FmuModel>(
    instance_name: fmi3String,
    instantiation_token: fmi3String,
    resource_path: fmi3String,
    _visible: Bool,
    logging_on: Bool,
    environment: *mut c_void,
    log: fmi3LogMessageCallback,
) -> fmi3Instance {
    install_panic_hook();
    let result = catch_unwind(AssertUnwindSafe(|| {
        let logger = logger_of(instance_name, environment, log, logging_on);
        unsafe {
            create3::<M>(
                Interface::ModelExchange,
                "fmi3InstantiateModelExchange",
                logger,
                instantiation_token,
                resource_path,
            )
        }
    }));
    result.unwrap_or(std::ptr::null_mut())
}

/// fmi3InstantiateScheduledExecution: NULL, and why.
pub unsafe fn instantiate_other<M: FmuModel>(
    call: &'static str,
    instance_name: fmi3String,
    environment: *mut c_void,
    log: fmi3LogMessageCallback,
    logging_on: Bool,
) -> fmi3Instance {
    install_panic_hook();
    let result = catch_unwind(AssertUnwindSafe(|| {
        let logger = logger_of(instance_name, environment, log, logging_on);
        let why = INSTANTIATE_REFUSAL.iter().find(|(n, _)| *n == call).map_or("not supported", |(_, w)| *w);
        refuse_instance(&logger, &format!("{call}: {}: {why}", M::info().model_identifier))
    }));
    result.unwrap_or(std::ptr::null_mut())
}

const INSTANTIATE_REFUSAL: [(&str, &str); 1] = {
    let se = super::states::INSTANTIATE_FMI3[2];
    let Support::Refused(se_why) = se.1 else { panic!("refused") };
    [(se.0, se_why)]
};

/// The functions the table refuses: fmi3Error and the table's reason.
pub unsafe fn refuse<M: FmuModel>(c: fmi3Instance, call: &'static str) -> fmi3Status {
    let why = match FUNCTIONS_FMI3.iter().find(|(n, _, _)| *n == call) {
        Some((_, _, Support::Refused(why))) => why,
        _ => "not provided by this FMU",
    };
    unsafe { unsupported::<M>(c, call, why) }
}

/// fmi3EnterInitializationMode, its stop time where defined (`export.rs` passes the C arguments
/// on; the tolerance is not used, as in FMI 2.0's fmi2SetupExperiment).
pub unsafe fn enter_initialization_mode<M: FmuModel>(
    c: fmi3Instance,
    start_time: f64,
    stop_time: Option<f64>,
) -> fmi3Status {
    let call = call3::fmi3EnterInitializationMode;
    with_allowed::<M>(c, call, |inst| {
        let status = inst.set_experiment(call.name, start_time, stop_time);
        if status != OK {
            return status;
        }
        inst.enter_initialization()
    })
}

/// fmi3DoStep: the step of `ffi`, then the out-arguments (this FMU never asks for event
/// handling, never ends the simulation and never returns early).
#[allow(clippy::too_many_arguments)] // the standard's signature
pub unsafe fn do_step<M: FmuModel>(
    c: fmi3Instance,
    t: fmi3Float64,
    h: fmi3Float64,
    _no_set_prior: Bool,
    event_handling_needed: *mut Bool,
    terminate_simulation: *mut Bool,
    early_return: *mut Bool,
    last_successful_time: *mut fmi3Float64,
) -> fmi3Status {
    let call = call3::fmi3DoStep;
    with_instance::<M>(c, call.name, |inst| {
        if event_handling_needed.is_null()
            || terminate_simulation.is_null()
            || early_return.is_null()
            || last_successful_time.is_null()
        {
            // Out of Step Mode the refusal says "illegal call sequence".
            if let Err(s) = inst.require(call.name, call.allowed) {
                return s;
            }
            return inst.error(&format!(
                "{}: eventHandlingNeeded, terminateSimulation, earlyReturn or lastSuccessfulTime is NULL",
                call.name
            ));
        }
        let status = inst.step(call, t, h);
        unsafe {
            *event_handling_needed = 0;
            *terminate_simulation = 0;
            *early_return = 0;
            *last_successful_time = inst.live.time;
        }
        status
    })
}

/// fmi3UpdateDiscreteStates: the shared event update, its flags written to the out-arguments
/// (discreteStatesNeedUpdate is always false: the update reaches its fixed point itself).
#[allow(clippy::too_many_arguments)] // the standard's signature
pub unsafe fn update_discrete_states<M: FmuModel>(
    c: fmi3Instance,
    discrete_states_need_update: *mut Bool,
    terminate_simulation: *mut Bool,
    nominals_changed: *mut Bool,
    values_changed: *mut Bool,
    next_event_time_defined: *mut Bool,
    next_event_time: *mut fmi3Float64,
) -> fmi3Status {
    let outs =
        [discrete_states_need_update, terminate_simulation, nominals_changed, values_changed, next_event_time_defined];
    unsafe {
        crate::ffi::update_discrete_states_in::<M>(
            call3::fmi3UpdateDiscreteStates,
            c,
            |u| {
                *discrete_states_need_update = 0;
                *terminate_simulation = u.terminate_simulation as Bool;
                *nominals_changed = u.nominals_changed as Bool;
                *values_changed = u.values_of_continuous_states_changed as Bool;
                *next_event_time_defined = u.next_event_time.is_some() as Bool;
                *next_event_time = u.next_event_time.unwrap_or(0.0);
                true
            },
            || outs.iter().all(|p| !p.is_null()) && !next_event_time.is_null(),
        )
    }
}

/// fmi3CompletedIntegratorStep: enterEventMode and terminateSimulation written.
pub unsafe fn completed_integrator_step<M: FmuModel>(
    c: fmi3Instance,
    _no_set_prior: Bool,
    enter_event_mode: *mut Bool,
    terminate_simulation: *mut Bool,
) -> fmi3Status {
    unsafe {
        crate::ffi::completed_integrator_step_in::<M>(call3::fmi3CompletedIntegratorStep, c, |event, term| {
            if enter_event_mode.is_null() || terminate_simulation.is_null() {
                return false;
            }
            *enter_event_mode = event as Bool;
            *terminate_simulation = term as Bool;
            true
        })
    }
}

//! The FMI 2.0 co-simulation C API over a safe `FmuModel`. All of the FMUs' `unsafe` code lives
//! here (the models only carry the `unsafe impl Variables` that `fmu_variables!` writes). Every
//! export checks its pointers before use, runs under `catch_unwind` (a panic becomes
//! fmi2Fatal plus a log line), and enforces the FMI 2.0 CS state machine.
//!
//! Error policy: a call that is rejected (illegal call sequence, null or invalid argument,
//! unknown value reference, variable not settable now, unsupported function) returns fmi2Error
//! and changes nothing. A failure of the model itself (parameters refused when leaving
//! Initialization Mode, a NaN input at doStep, a non-finite output) returns fmi2Error and moves
//! the instance to the Error state, from which fmi2Reset, fmi2SetFMUstate or fmi2FreeInstance
//! lead on, as the standard says.
//!
//! One file per concern; each uses only the ones listed before it:
//! * `types`: the C types of the API and the status codes;
//! * `states`: the state machine's states and the table of the states each call is allowed in;
//! * `resource_uri`: fmuResourceLocation as a folder;
//! * `logging`: the logger callback, log categories, the panic hook;
//! * `instance`: an instance, the handle and state checks, C pointers to slices;
//! * `values`: get/set of values; `fmu_state`: FMU states and their encoding;
//!   `status`: the status queries;
//! * `lifecycle`: instantiate, initialise, step, terminate, reset, free;
//! * `model_exchange`: time, continuous states, derivatives, event indicators, event update;
//! * `derivatives`: output and input derivatives and the directional derivative, over the
//!   model's (or "not supported");
//! * `export`: the `export_fmu!` macro that exports all of the above for one model (and, through
//!   `export_fmi3!`, the FMI 3.0 API of `ffi3` from the same library).
//!
//! The bodies that take a `Call` (a function's name and its row of a state table) are shared
//! with the FMI 3.0 layer, `ffi3`.
//!
//! # Safety
//! The `pub unsafe fn`s are the bodies of the exported fmi2 functions; each has the contract the
//! FMI 2.0 standard gives that function (pointers valid for the sizes passed), which is all a C
//! caller can promise. Everything that can be checked (null pointers, foreign or freed
//! instances, states this instance did not make) is checked.
#![allow(clippy::missing_safety_doc)]

pub(crate) mod derivatives;
pub(crate) mod export;
pub(crate) mod fmu_state;
pub(crate) mod instance;
pub(crate) mod lifecycle;
pub(crate) mod logging;
pub(crate) mod model_exchange;
pub(crate) mod resource_uri;
pub(crate) mod states;
pub(crate) mod status;
pub(crate) mod types;
pub(crate) mod values;

pub use derivatives::{get_directional_derivative_in, get_output_derivatives_in, set_real_input_derivatives};
pub use fmi_sys::fmi2::fmi2EventInfo;
pub use fmu_state::{
    deserialize_fmu_state, deserialize_fmu_state_in, free_fmu_state, free_fmu_state_in, get_fmu_state,
    get_fmu_state_in, serialize_fmu_state, serialize_fmu_state_in, serialized_fmu_state_size,
    serialized_fmu_state_size_in, set_fmu_state, set_fmu_state_in,
};
pub use instance::Instance;
pub use lifecycle::{
    cancel_step, do_step, enter_initialization_mode, exit_initialization_mode, exit_initialization_mode_in,
    free_instance, free_instance_in, get_types_platform, get_version, instantiate, reset_in, set_debug_logging,
    set_debug_logging_in, setup_experiment, terminate_in, unsupported,
};
pub use model_exchange::{
    completed_integrator_step, completed_integrator_step_in, enter_mode_in, get_continuous_states_in, get_count_in,
    get_derivatives_in, get_event_indicators_in, get_nominals_in, new_discrete_states, set_continuous_states_in,
    set_time_in, update_discrete_states_in,
};
pub use resource_uri::resource_dir;
pub use states::{allowed, call, Api, Call, Interface, Machine, States, ALLOWED_STATES};
pub use status::{get_boolean_status, get_integer_status, get_real_status, get_status, get_string_status};
pub use types::{
    fmi2Boolean, fmi2Byte, fmi2CallbackFunctions, fmi2Component, fmi2FMUstate, fmi2Integer, fmi2Real, fmi2Status,
    fmi2StatusKind, fmi2String, fmi2Type, fmi2ValueReference,
};
pub use values::{get_boolean, get_integer, get_real, get_string, set_boolean, set_integer, set_real, set_string};

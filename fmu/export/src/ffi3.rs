//! The FMI 3.0 C API (Co-Simulation and Model Exchange) over the same safe `FmuModel`, beside the FMI 2.0 one
//! (`ffi`), sharing with it everything that is not version-specific: the instance and its
//! handle checks, catch_unwind, the logging policy and categories, the value checks and the
//! Reals' hot path, the FMU state and its versioned encoding, the resource folder, the step.
//! What differs lives here: the C types, the state table's FMI 3.0 rows, the instantiate
//! functions, fmi3EnterInitializationMode (which takes the experiment), fmi3DoStep's
//! out-arguments, the typed get/set functions with their nValues, and the answers of the
//! functions these FMUs do not support (each row of the table says why, and that text is the
//! message).
//!
//! The error policy is FMI 2.0's (see `ffi`) but for the state after an fmi3Error: a rejected
//! call changes nothing else, and every fmi3Error (a rejected call or a failure of the model)
//! moves the instance to the error state, FMI 3.0's Terminated ("If any function called in
//! super state FMU State Settable returns fmi3Error, the FMU enters state Terminated"), from
//! which fmi3Reset, fmi3SetFMUState or fmi3FreeInstance lead on; a panic is fmi3Fatal.
//! A handle made by fmi2Instantiate is refused by every fmi3 function and vice versa.
//!
//! One file per concern, each using only the ones before it: `types`, `states` (the table),
//! `values`, `lifecycle`, `export` (the `export_fmi3!` macro).
//!
//! # Safety
//! As for `ffi`: each `pub unsafe fn` has the contract the FMI 3.0 standard gives the function
//! it implements, and everything that can be checked is checked.
#![allow(clippy::missing_safety_doc)]

mod export;
mod lifecycle;
mod states;
mod types;
mod values;

pub use lifecycle::{
    completed_integrator_step, do_step, enter_initialization_mode, get_version, instantiate_co_simulation,
    instantiate_model_exchange, instantiate_other, refuse, update_discrete_states,
};
pub use states::{call3, functions_markdown, Support, ALLOWED_STATES_FMI3, FUNCTIONS_FMI3, INSTANTIATE_FMI3};
pub use types::*;
pub use values::{
    absent_values, binary_values, get_boolean, get_directional_derivative, get_float64, get_int32,
    get_output_derivatives, get_string, set_boolean, set_float64, set_int32, set_string,
};

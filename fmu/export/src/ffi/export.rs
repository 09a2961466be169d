//! `export_fmu!`: the `#[no_mangle]` fmi2 functions of one model, each a one-line call of its
//! body in `ffi`.

/// Exports the complete FMI 2.0 C API (Co-Simulation and Model Exchange) for one model type, and the FMI 3.0 one
/// beside it (`export_fmi3!`): one library serves both .fmu files. Use once, in the model's
/// cdylib crate: `fmi_export::export_fmu!(path::to::Model);`
// One line per function, as a table: kept out of rustfmt.
#[rustfmt::skip]
#[macro_export]
macro_rules! export_fmu {
    ($model:ty) => {
        mod __fmi2_exports {
            #![allow(non_snake_case, clippy::missing_safety_doc)]
            use super::*;
            use $crate::ffi::{self, *};
            use std::ffi::c_void;
            type M = $model;

            #[no_mangle] pub extern "C" fn fmi2GetTypesPlatform() -> fmi2String { ffi::get_types_platform() }
            #[no_mangle] pub extern "C" fn fmi2GetVersion() -> fmi2String { ffi::get_version() }
            #[no_mangle] pub unsafe extern "C" fn fmi2SetDebugLogging(c: fmi2Component, on: fmi2Boolean, n: usize, cats: *const fmi2String) -> fmi2Status { unsafe { ffi::set_debug_logging::<M>(c, on, n, cats) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2Instantiate(name: fmi2String, ty: fmi2Type, guid: fmi2String, res: fmi2String, functions: *const fmi2CallbackFunctions, visible: fmi2Boolean, logging: fmi2Boolean) -> fmi2Component { unsafe { ffi::instantiate::<M>(name, ty, guid, res, functions, visible, logging) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2FreeInstance(c: fmi2Component) { unsafe { ffi::free_instance::<M>(c) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2SetupExperiment(c: fmi2Component, _tol_def: fmi2Boolean, _tol: fmi2Real, start: fmi2Real, stop_def: fmi2Boolean, stop: fmi2Real) -> fmi2Status { unsafe { ffi::setup_experiment::<M>(c, start, (stop_def != 0).then_some(stop)) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2EnterInitializationMode(c: fmi2Component) -> fmi2Status { unsafe { ffi::enter_initialization_mode::<M>(c) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2ExitInitializationMode(c: fmi2Component) -> fmi2Status { unsafe { ffi::exit_initialization_mode::<M>(c) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2Terminate(c: fmi2Component) -> fmi2Status { unsafe { ffi::terminate_in::<M>(call::fmi2Terminate, c) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2Reset(c: fmi2Component) -> fmi2Status { unsafe { ffi::reset_in::<M>(call::fmi2Reset, c) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2GetReal(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2Real) -> fmi2Status { unsafe { ffi::get_real::<M>(c, vr, n, v) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2GetInteger(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2Integer) -> fmi2Status { unsafe { ffi::get_integer::<M>(c, vr, n, v) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2GetBoolean(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2Boolean) -> fmi2Status { unsafe { ffi::get_boolean::<M>(c, vr, n, v) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2GetString(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *mut fmi2String) -> fmi2Status { unsafe { ffi::get_string::<M>(c, vr, n, v) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2SetReal(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2Real) -> fmi2Status { unsafe { ffi::set_real::<M>(c, vr, n, v) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2SetInteger(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2Integer) -> fmi2Status { unsafe { ffi::set_integer::<M>(c, vr, n, v) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2SetBoolean(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2Boolean) -> fmi2Status { unsafe { ffi::set_boolean::<M>(c, vr, n, v) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2SetString(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, v: *const fmi2String) -> fmi2Status { unsafe { ffi::set_string::<M>(c, vr, n, v) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2GetFMUstate(c: fmi2Component, s: *mut fmi2FMUstate) -> fmi2Status { unsafe { ffi::get_fmu_state::<M>(c, s) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2SetFMUstate(c: fmi2Component, s: fmi2FMUstate) -> fmi2Status { unsafe { ffi::set_fmu_state::<M>(c, s) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2FreeFMUstate(c: fmi2Component, s: *mut fmi2FMUstate) -> fmi2Status { unsafe { ffi::free_fmu_state::<M>(c, s) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2SerializedFMUstateSize(c: fmi2Component, s: fmi2FMUstate, size: *mut usize) -> fmi2Status { unsafe { ffi::serialized_fmu_state_size::<M>(c, s, size) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2SerializeFMUstate(c: fmi2Component, s: fmi2FMUstate, bytes: *mut fmi2Byte, size: usize) -> fmi2Status { unsafe { ffi::serialize_fmu_state::<M>(c, s, bytes, size) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2DeSerializeFMUstate(c: fmi2Component, bytes: *const fmi2Byte, size: usize, s: *mut fmi2FMUstate) -> fmi2Status { unsafe { ffi::deserialize_fmu_state::<M>(c, bytes, size, s) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2GetDirectionalDerivative(c: fmi2Component, z: *const fmi2ValueReference, nz: usize, v: *const fmi2ValueReference, nv: usize, dv: *const fmi2Real, dz: *mut fmi2Real) -> fmi2Status { unsafe { ffi::get_directional_derivative_in::<M>(call::fmi2GetDirectionalDerivative, c, z, nz, v, nv, dv, dz) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2SetRealInputDerivatives(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, order: *const fmi2Integer, v: *const fmi2Real) -> fmi2Status { unsafe { ffi::set_real_input_derivatives::<M>(c, vr, n, order, v) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(c: fmi2Component, vr: *const fmi2ValueReference, n: usize, order: *const fmi2Integer, v: *mut fmi2Real) -> fmi2Status { unsafe { ffi::get_output_derivatives_in::<M>(call::fmi2GetRealOutputDerivatives, c, vr, n, order, v) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2DoStep(c: fmi2Component, t: fmi2Real, h: fmi2Real, no_prior: fmi2Boolean) -> fmi2Status { unsafe { ffi::do_step::<M>(c, t, h, no_prior) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2CancelStep(c: fmi2Component) -> fmi2Status { unsafe { ffi::cancel_step::<M>(c) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2GetStatus(c: fmi2Component, k: fmi2StatusKind, v: *mut fmi2Status) -> fmi2Status { unsafe { ffi::get_status::<M>(c, k, v) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2GetRealStatus(c: fmi2Component, k: fmi2StatusKind, v: *mut fmi2Real) -> fmi2Status { unsafe { ffi::get_real_status::<M>(c, k, v) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2GetIntegerStatus(c: fmi2Component, k: fmi2StatusKind, v: *mut fmi2Integer) -> fmi2Status { unsafe { ffi::get_integer_status::<M>(c, k, v) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2GetBooleanStatus(c: fmi2Component, k: fmi2StatusKind, v: *mut fmi2Boolean) -> fmi2Status { unsafe { ffi::get_boolean_status::<M>(c, k, v) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2GetStringStatus(c: fmi2Component, k: fmi2StatusKind, v: *mut fmi2String) -> fmi2Status { unsafe { ffi::get_string_status::<M>(c, k, v) } }

            // Model Exchange (FMI 2.0 chapter 3).
            #[no_mangle] pub unsafe extern "C" fn fmi2EnterEventMode(c: fmi2Component) -> fmi2Status { unsafe { ffi::enter_mode_in::<M>(call::fmi2EnterEventMode, c, Machine::EventMode) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2NewDiscreteStates(c: fmi2Component, info: *mut fmi2EventInfo) -> fmi2Status { unsafe { ffi::new_discrete_states::<M>(c, info) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2EnterContinuousTimeMode(c: fmi2Component) -> fmi2Status { unsafe { ffi::enter_mode_in::<M>(call::fmi2EnterContinuousTimeMode, c, Machine::ContinuousTimeMode) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2CompletedIntegratorStep(c: fmi2Component, no_prior: fmi2Boolean, event: *mut fmi2Boolean, term: *mut fmi2Boolean) -> fmi2Status { unsafe { ffi::completed_integrator_step::<M>(c, no_prior, event, term) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2SetTime(c: fmi2Component, t: fmi2Real) -> fmi2Status { unsafe { ffi::set_time_in::<M>(call::fmi2SetTime, c, t) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2SetContinuousStates(c: fmi2Component, x: *const fmi2Real, n: usize) -> fmi2Status { unsafe { ffi::set_continuous_states_in::<M>(call::fmi2SetContinuousStates, c, x, n) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2GetDerivatives(c: fmi2Component, dx: *mut fmi2Real, n: usize) -> fmi2Status { unsafe { ffi::get_derivatives_in::<M>(call::fmi2GetDerivatives, c, dx, n) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2GetEventIndicators(c: fmi2Component, z: *mut fmi2Real, n: usize) -> fmi2Status { unsafe { ffi::get_event_indicators_in::<M>(call::fmi2GetEventIndicators, c, z, n) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2GetContinuousStates(c: fmi2Component, x: *mut fmi2Real, n: usize) -> fmi2Status { unsafe { ffi::get_continuous_states_in::<M>(call::fmi2GetContinuousStates, c, x, n) } }
            #[no_mangle] pub unsafe extern "C" fn fmi2GetNominalsOfContinuousStates(c: fmi2Component, x: *mut fmi2Real, n: usize) -> fmi2Status { unsafe { ffi::get_nominals_in::<M>(call::fmi2GetNominalsOfContinuousStates, c, x, n) } }

            #[allow(dead_code)]
            fn _unused(_: *mut c_void) {}
        }
        $crate::export_fmi3!($model);
    };
}

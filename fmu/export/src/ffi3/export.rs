//! `export_fmi3!`: the `#[no_mangle]` fmi3 functions of one model, each a one-line call of its
//! body in `ffi3` or, where FMI 3.0 only renames the call, in `ffi` with its `call3` row.

/// Exports the complete FMI 3.0 C API (all 75 functions) for one model type. `export_fmu!`
/// calls it, so every FMU library exports fmi2 and fmi3 symbols side by side.
// One line per function, as a table: kept out of rustfmt.
#[rustfmt::skip]
#[macro_export]
macro_rules! export_fmi3 {
    ($model:ty) => {
        mod __fmi3_exports {
            #![allow(non_snake_case, clippy::missing_safety_doc, clippy::too_many_arguments)]
            use super::*;
            use $crate::ffi;
            use $crate::ffi3::{self, *};
            type M = $model;

            #[no_mangle] pub extern "C" fn fmi3GetVersion() -> fmi3String { ffi3::get_version() }
            #[no_mangle] pub unsafe extern "C" fn fmi3SetDebugLogging(c: fmi3Instance, on: Bool, n: usize, cats: *const fmi3String) -> fmi3Status { unsafe { ffi::set_debug_logging_in::<M>(call3::fmi3SetDebugLogging, c, on != 0, n, cats) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3InstantiateModelExchange(name: fmi3String, token: fmi3String, res: fmi3String, visible: Bool, logging: Bool, env: fmi3InstanceEnvironment, log: fmi3LogMessageCallback) -> fmi3Instance { unsafe { ffi3::instantiate_model_exchange::<M>(name, token, res, visible, logging, env, log) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3InstantiateCoSimulation(name: fmi3String, token: fmi3String, res: fmi3String, visible: Bool, logging: Bool, event_mode: Bool, early_return: Bool, required: *const fmi3ValueReference, n_required: usize, env: fmi3InstanceEnvironment, log: fmi3LogMessageCallback, update: fmi3IntermediateUpdateCallback) -> fmi3Instance { unsafe { ffi3::instantiate_co_simulation::<M>(name, token, res, visible, logging, event_mode, early_return, required, n_required, env, log, update) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(name: fmi3String, _token: fmi3String, _res: fmi3String, _visible: Bool, logging: Bool, env: fmi3InstanceEnvironment, log: fmi3LogMessageCallback, _clock: fmi3ClockUpdateCallback, _lock: fmi3LockPreemptionCallback, _unlock: fmi3UnlockPreemptionCallback) -> fmi3Instance { unsafe { ffi3::instantiate_other::<M>("fmi3InstantiateScheduledExecution", name, env, log, logging) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3FreeInstance(c: fmi3Instance) { unsafe { ffi::free_instance_in::<M>(call3::fmi3FreeInstance, c) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3EnterInitializationMode(c: fmi3Instance, _tol_def: Bool, _tol: fmi3Float64, start: fmi3Float64, stop_def: Bool, stop: fmi3Float64) -> fmi3Status { unsafe { ffi3::enter_initialization_mode::<M>(c, start, (stop_def != 0).then_some(stop)) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3ExitInitializationMode(c: fmi3Instance) -> fmi3Status { unsafe { ffi::exit_initialization_mode_in::<M>(call3::fmi3ExitInitializationMode, c) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3EnterEventMode(c: fmi3Instance) -> fmi3Status { unsafe { ffi::enter_mode_in::<M>(call3::fmi3EnterEventMode, c, ffi::Machine::EventMode) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3Terminate(c: fmi3Instance) -> fmi3Status { unsafe { ffi::terminate_in::<M>(call3::fmi3Terminate, c) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3Reset(c: fmi3Instance) -> fmi3Status { unsafe { ffi::reset_in::<M>(call3::fmi3Reset, c) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3GetFloat32(c: fmi3Instance, vr: *const fmi3ValueReference, n: usize, v: *mut fmi3Float32, nv: usize) -> fmi3Status { unsafe { ffi3::absent_values::<M, _>(call3::fmi3GetFloat32, c, vr, n, v, nv) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3GetFloat64(c: fmi3Instance, vr: *const fmi3ValueReference, n: usize, v: *mut fmi3Float64, nv: usize) -> fmi3Status { unsafe { ffi3::get_float64::<M>(c, vr, n, v, nv) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3GetInt8(c: fmi3Instance, vr: *const fmi3ValueReference, n: usize, v: *mut fmi3Int8, nv: usize) -> fmi3Status { unsafe { ffi3::absent_values::<M, _>(call3::fmi3GetInt8, c, vr, n, v, nv) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3GetUInt8(c: fmi3Instance, vr: *const fmi3ValueReference, n: usize, v: *mut fmi3UInt8, nv: usize) -> fmi3Status { unsafe { ffi3::absent_values::<M, _>(call3::fmi3GetUInt8, c, vr, n, v, nv) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3GetInt16(c: fmi3Instance, vr: *const fmi3ValueReference, n: usize, v: *mut fmi3Int16, nv: usize) -> fmi3Status { unsafe { ffi3::absent_values::<M, _>(call3::fmi3GetInt16, c, vr, n, v, nv) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3GetUInt16(c: fmi3Instance, vr: *const fmi3ValueReference, n: usize, v: *mut fmi3UInt16, nv: usize) -> fmi3Status { unsafe { ffi3::absent_values::<M, _>(call3::fmi3GetUInt16, c, vr, n, v, nv) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3GetInt32(c: fmi3Instance, vr: *const fmi3ValueReference, n: usize, v: *mut fmi3Int32, nv: usize) -> fmi3Status { unsafe { ffi3::get_int32::<M>(c, vr, n, v, nv) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3GetUInt32(c: fmi3Instance, vr: *const fmi3ValueReference, n: usize, v: *mut fmi3UInt32, nv: usize) -> fmi3Status { unsafe { ffi3::absent_values::<M, _>(call3::fmi3GetUInt32, c, vr, n, v, nv) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3GetInt64(c: fmi3Instance, vr: *const fmi3ValueReference, n: usize, v: *mut fmi3Int64, nv: usize) -> fmi3Status { unsafe { ffi3::absent_values::<M, _>(call3::fmi3GetInt64, c, vr, n, v, nv) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3GetUInt64(c: fmi3Instance, vr: *const fmi3ValueReference, n: usize, v: *mut fmi3UInt64, nv: usize) -> fmi3Status { unsafe { ffi3::absent_values::<M, _>(call3::fmi3GetUInt64, c, vr, n, v, nv) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3GetBoolean(c: fmi3Instance, vr: *const fmi3ValueReference, n: usize, v: *mut Bool, nv: usize) -> fmi3Status { unsafe { ffi3::get_boolean::<M>(c, vr, n, v, nv) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3GetString(c: fmi3Instance, vr: *const fmi3ValueReference, n: usize, v: *mut fmi3String, nv: usize) -> fmi3Status { unsafe { ffi3::get_string::<M>(c, vr, n, v, nv) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3GetBinary(c: fmi3Instance, vr: *const fmi3ValueReference, n: usize, sizes: *mut usize, v: *mut fmi3Binary, nv: usize) -> fmi3Status { unsafe { ffi3::binary_values::<M>(call3::fmi3GetBinary, c, vr, n, sizes, v, nv) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3GetClock(c: fmi3Instance, _vr: *const fmi3ValueReference, _n: usize, _v: *mut Bool) -> fmi3Status { unsafe { ffi3::refuse::<M>(c, "fmi3GetClock") } }
            #[no_mangle] pub unsafe extern "C" fn fmi3SetFloat32(c: fmi3Instance, vr: *const fmi3ValueReference, n: usize, v: *const fmi3Float32, nv: usize) -> fmi3Status { unsafe { ffi3::absent_values::<M, _>(call3::fmi3SetFloat32, c, vr, n, v, nv) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3SetFloat64(c: fmi3Instance, vr: *const fmi3ValueReference, n: usize, v: *const fmi3Float64, nv: usize) -> fmi3Status { unsafe { ffi3::set_float64::<M>(c, vr, n, v, nv) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3SetInt8(c: fmi3Instance, vr: *const fmi3ValueReference, n: usize, v: *const fmi3Int8, nv: usize) -> fmi3Status { unsafe { ffi3::absent_values::<M, _>(call3::fmi3SetInt8, c, vr, n, v, nv) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3SetUInt8(c: fmi3Instance, vr: *const fmi3ValueReference, n: usize, v: *const fmi3UInt8, nv: usize) -> fmi3Status { unsafe { ffi3::absent_values::<M, _>(call3::fmi3SetUInt8, c, vr, n, v, nv) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3SetInt16(c: fmi3Instance, vr: *const fmi3ValueReference, n: usize, v: *const fmi3Int16, nv: usize) -> fmi3Status { unsafe { ffi3::absent_values::<M, _>(call3::fmi3SetInt16, c, vr, n, v, nv) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3SetUInt16(c: fmi3Instance, vr: *const fmi3ValueReference, n: usize, v: *const fmi3UInt16, nv: usize) -> fmi3Status { unsafe { ffi3::absent_values::<M, _>(call3::fmi3SetUInt16, c, vr, n, v, nv) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3SetInt32(c: fmi3Instance, vr: *const fmi3ValueReference, n: usize, v: *const fmi3Int32, nv: usize) -> fmi3Status { unsafe { ffi3::set_int32::<M>(c, vr, n, v, nv) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3SetUInt32(c: fmi3Instance, vr: *const fmi3ValueReference, n: usize, v: *const fmi3UInt32, nv: usize) -> fmi3Status { unsafe { ffi3::absent_values::<M, _>(call3::fmi3SetUInt32, c, vr, n, v, nv) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3SetInt64(c: fmi3Instance, vr: *const fmi3ValueReference, n: usize, v: *const fmi3Int64, nv: usize) -> fmi3Status { unsafe { ffi3::absent_values::<M, _>(call3::fmi3SetInt64, c, vr, n, v, nv) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3SetUInt64(c: fmi3Instance, vr: *const fmi3ValueReference, n: usize, v: *const fmi3UInt64, nv: usize) -> fmi3Status { unsafe { ffi3::absent_values::<M, _>(call3::fmi3SetUInt64, c, vr, n, v, nv) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3SetBoolean(c: fmi3Instance, vr: *const fmi3ValueReference, n: usize, v: *const Bool, nv: usize) -> fmi3Status { unsafe { ffi3::set_boolean::<M>(c, vr, n, v, nv) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3SetString(c: fmi3Instance, vr: *const fmi3ValueReference, n: usize, v: *const fmi3String, nv: usize) -> fmi3Status { unsafe { ffi3::set_string::<M>(c, vr, n, v, nv) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3SetBinary(c: fmi3Instance, vr: *const fmi3ValueReference, n: usize, sizes: *const usize, v: *const fmi3Binary, nv: usize) -> fmi3Status { unsafe { ffi3::binary_values::<M>(call3::fmi3SetBinary, c, vr, n, sizes, v, nv) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3SetClock(c: fmi3Instance, _vr: *const fmi3ValueReference, _n: usize, _v: *const Bool) -> fmi3Status { unsafe { ffi3::refuse::<M>(c, "fmi3SetClock") } }
            #[no_mangle] pub unsafe extern "C" fn fmi3GetNumberOfVariableDependencies(c: fmi3Instance, _vr: fmi3ValueReference, _n: *mut usize) -> fmi3Status { unsafe { ffi3::refuse::<M>(c, "fmi3GetNumberOfVariableDependencies") } }
            #[no_mangle] pub unsafe extern "C" fn fmi3GetVariableDependencies(c: fmi3Instance, _dependent: fmi3ValueReference, _ei: *mut usize, _independents: *mut fmi3ValueReference, _eii: *mut usize, _kinds: *mut fmi3DependencyKind, _n: usize) -> fmi3Status { unsafe { ffi3::refuse::<M>(c, "fmi3GetVariableDependencies") } }
            #[no_mangle] pub unsafe extern "C" fn fmi3GetFMUState(c: fmi3Instance, s: *mut fmi3FMUState) -> fmi3Status { unsafe { ffi::get_fmu_state_in::<M>(call3::fmi3GetFMUState, c, s) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3SetFMUState(c: fmi3Instance, s: fmi3FMUState) -> fmi3Status { unsafe { ffi::set_fmu_state_in::<M>(call3::fmi3SetFMUState, c, s) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3FreeFMUState(c: fmi3Instance, s: *mut fmi3FMUState) -> fmi3Status { unsafe { ffi::free_fmu_state_in::<M>(call3::fmi3FreeFMUState, c, s) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3SerializedFMUStateSize(c: fmi3Instance, s: fmi3FMUState, size: *mut usize) -> fmi3Status { unsafe { ffi::serialized_fmu_state_size_in::<M>(call3::fmi3SerializedFMUStateSize, c, s, size) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3SerializeFMUState(c: fmi3Instance, s: fmi3FMUState, bytes: *mut fmi3Byte, size: usize) -> fmi3Status { unsafe { ffi::serialize_fmu_state_in::<M>(call3::fmi3SerializeFMUState, c, s, bytes.cast(), size) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3DeserializeFMUState(c: fmi3Instance, bytes: *const fmi3Byte, size: usize, s: *mut fmi3FMUState) -> fmi3Status { unsafe { ffi::deserialize_fmu_state_in::<M>(call3::fmi3DeserializeFMUState, c, bytes.cast(), size, s) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3GetDirectionalDerivative(c: fmi3Instance, z: *const fmi3ValueReference, nz: usize, v: *const fmi3ValueReference, nv: usize, seed: *const fmi3Float64, ns: usize, sens: *mut fmi3Float64, nsens: usize) -> fmi3Status { unsafe { ffi3::get_directional_derivative::<M>(c, z, nz, v, nv, seed, ns, sens, nsens) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3GetAdjointDerivative(c: fmi3Instance, _u: *const fmi3ValueReference, _nu: usize, _k: *const fmi3ValueReference, _nk: usize, _seed: *const fmi3Float64, _ns: usize, _sens: *mut fmi3Float64, _nsens: usize) -> fmi3Status { unsafe { ffi3::refuse::<M>(c, "fmi3GetAdjointDerivative") } }
            #[no_mangle] pub unsafe extern "C" fn fmi3EnterConfigurationMode(c: fmi3Instance) -> fmi3Status { unsafe { ffi3::refuse::<M>(c, "fmi3EnterConfigurationMode") } }
            #[no_mangle] pub unsafe extern "C" fn fmi3ExitConfigurationMode(c: fmi3Instance) -> fmi3Status { unsafe { ffi3::refuse::<M>(c, "fmi3ExitConfigurationMode") } }
            #[no_mangle] pub unsafe extern "C" fn fmi3GetIntervalDecimal(c: fmi3Instance, _vr: *const fmi3ValueReference, _n: usize, _i: *mut fmi3Float64, _q: *mut fmi3IntervalQualifier) -> fmi3Status { unsafe { ffi3::refuse::<M>(c, "fmi3GetIntervalDecimal") } }
            #[no_mangle] pub unsafe extern "C" fn fmi3GetIntervalFraction(c: fmi3Instance, _vr: *const fmi3ValueReference, _n: usize, _k: *mut fmi3UInt64, _r: *mut fmi3UInt64, _q: *mut fmi3IntervalQualifier) -> fmi3Status { unsafe { ffi3::refuse::<M>(c, "fmi3GetIntervalFraction") } }
            #[no_mangle] pub unsafe extern "C" fn fmi3GetShiftDecimal(c: fmi3Instance, _vr: *const fmi3ValueReference, _n: usize, _s: *mut fmi3Float64) -> fmi3Status { unsafe { ffi3::refuse::<M>(c, "fmi3GetShiftDecimal") } }
            #[no_mangle] pub unsafe extern "C" fn fmi3GetShiftFraction(c: fmi3Instance, _vr: *const fmi3ValueReference, _n: usize, _k: *mut fmi3UInt64, _r: *mut fmi3UInt64) -> fmi3Status { unsafe { ffi3::refuse::<M>(c, "fmi3GetShiftFraction") } }
            #[no_mangle] pub unsafe extern "C" fn fmi3SetIntervalDecimal(c: fmi3Instance, _vr: *const fmi3ValueReference, _n: usize, _i: *const fmi3Float64) -> fmi3Status { unsafe { ffi3::refuse::<M>(c, "fmi3SetIntervalDecimal") } }
            #[no_mangle] pub unsafe extern "C" fn fmi3SetIntervalFraction(c: fmi3Instance, _vr: *const fmi3ValueReference, _n: usize, _k: *const fmi3UInt64, _r: *const fmi3UInt64) -> fmi3Status { unsafe { ffi3::refuse::<M>(c, "fmi3SetIntervalFraction") } }
            #[no_mangle] pub unsafe extern "C" fn fmi3SetShiftDecimal(c: fmi3Instance, _vr: *const fmi3ValueReference, _n: usize, _s: *const fmi3Float64) -> fmi3Status { unsafe { ffi3::refuse::<M>(c, "fmi3SetShiftDecimal") } }
            #[no_mangle] pub unsafe extern "C" fn fmi3SetShiftFraction(c: fmi3Instance, _vr: *const fmi3ValueReference, _n: usize, _k: *const fmi3UInt64, _r: *const fmi3UInt64) -> fmi3Status { unsafe { ffi3::refuse::<M>(c, "fmi3SetShiftFraction") } }
            #[no_mangle] pub unsafe extern "C" fn fmi3EvaluateDiscreteStates(c: fmi3Instance) -> fmi3Status { unsafe { ffi3::refuse::<M>(c, "fmi3EvaluateDiscreteStates") } }
            #[no_mangle] pub unsafe extern "C" fn fmi3UpdateDiscreteStates(c: fmi3Instance, update: *mut Bool, terminate: *mut Bool, nominals: *mut Bool, values: *mut Bool, next_defined: *mut Bool, next: *mut fmi3Float64) -> fmi3Status { unsafe { ffi3::update_discrete_states::<M>(c, update, terminate, nominals, values, next_defined, next) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3EnterContinuousTimeMode(c: fmi3Instance) -> fmi3Status { unsafe { ffi::enter_mode_in::<M>(call3::fmi3EnterContinuousTimeMode, c, ffi::Machine::ContinuousTimeMode) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3CompletedIntegratorStep(c: fmi3Instance, no_prior: Bool, event: *mut Bool, term: *mut Bool) -> fmi3Status { unsafe { ffi3::completed_integrator_step::<M>(c, no_prior, event, term) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3SetTime(c: fmi3Instance, t: fmi3Float64) -> fmi3Status { unsafe { ffi::set_time_in::<M>(call3::fmi3SetTime, c, t) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3SetContinuousStates(c: fmi3Instance, x: *const fmi3Float64, n: usize) -> fmi3Status { unsafe { ffi::set_continuous_states_in::<M>(call3::fmi3SetContinuousStates, c, x, n) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3GetContinuousStateDerivatives(c: fmi3Instance, dx: *mut fmi3Float64, n: usize) -> fmi3Status { unsafe { ffi::get_derivatives_in::<M>(call3::fmi3GetContinuousStateDerivatives, c, dx, n) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3GetEventIndicators(c: fmi3Instance, z: *mut fmi3Float64, n: usize) -> fmi3Status { unsafe { ffi::get_event_indicators_in::<M>(call3::fmi3GetEventIndicators, c, z, n) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3GetContinuousStates(c: fmi3Instance, x: *mut fmi3Float64, n: usize) -> fmi3Status { unsafe { ffi::get_continuous_states_in::<M>(call3::fmi3GetContinuousStates, c, x, n) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3GetNominalsOfContinuousStates(c: fmi3Instance, x: *mut fmi3Float64, n: usize) -> fmi3Status { unsafe { ffi::get_nominals_in::<M>(call3::fmi3GetNominalsOfContinuousStates, c, x, n) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3GetNumberOfEventIndicators(c: fmi3Instance, n: *mut usize) -> fmi3Status { unsafe { ffi::get_count_in::<M>(call3::fmi3GetNumberOfEventIndicators, c, n, <M as $crate::FmuModel>::EVENT_INDICATORS.len()) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3GetNumberOfContinuousStates(c: fmi3Instance, n: *mut usize) -> fmi3Status { unsafe { ffi::get_count_in::<M>(call3::fmi3GetNumberOfContinuousStates, c, n, <M as $crate::FmuModel>::CONTINUOUS_STATES.len()) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3EnterStepMode(c: fmi3Instance) -> fmi3Status { unsafe { ffi3::refuse::<M>(c, "fmi3EnterStepMode") } }
            #[no_mangle] pub unsafe extern "C" fn fmi3GetOutputDerivatives(c: fmi3Instance, vr: *const fmi3ValueReference, n: usize, orders: *const fmi3Int32, v: *mut fmi3Float64, nv: usize) -> fmi3Status { unsafe { ffi3::get_output_derivatives::<M>(c, vr, n, orders, v, nv) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3DoStep(c: fmi3Instance, t: fmi3Float64, h: fmi3Float64, no_prior: Bool, event: *mut Bool, term: *mut Bool, early: *mut Bool, last: *mut fmi3Float64) -> fmi3Status { unsafe { ffi3::do_step::<M>(c, t, h, no_prior, event, term, early, last) } }
            #[no_mangle] pub unsafe extern "C" fn fmi3ActivateModelPartition(c: fmi3Instance, _clock: fmi3ValueReference, _t: fmi3Float64) -> fmi3Status { unsafe { ffi3::refuse::<M>(c, "fmi3ActivateModelPartition") } }
        }
    };
}

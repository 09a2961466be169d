//! FMI 3.0's half of `model_exchange.rs`: the ME calls through fmi3Functions.h, every function
//! of the version's list by name, and the FMI 3.0 ME rules (chapter 3; section 3.3's state
//! machine) where they are the version's own.

use super::fmi3::{Fmu3, CLOCKS, VALUE_TYPES};
use super::model_exchange::{
    answered, common_rule, continuous_by_name, fmu_state_by_name, MeCall, MeInstance, MeState, Rule, Update,
};
use super::OK;
use std::ffi::c_void;
use std::ptr::{null, null_mut};

pub fn me_call(fmu: &Fmu3, c: *mut c_void, call: MeCall<'_>) -> u32 {
    let l = &fmu.lib;
    unsafe {
        match call {
            MeCall::EnterInit(t) => l.fmi3EnterInitializationMode(c, false, 0.0, t, false, 0.0),
            MeCall::ExitInit => l.fmi3ExitInitializationMode(c),
            MeCall::EnterEvent => l.fmi3EnterEventMode(c),
            MeCall::Update(None) => {
                l.fmi3UpdateDiscreteStates(c, null_mut(), null_mut(), null_mut(), null_mut(), null_mut(), null_mut())
            }
            MeCall::Update(Some(u)) => {
                let (mut a, mut b, mut n, mut v, mut d, mut t) = (false, false, false, false, false, 0.0);
                let s = l.fmi3UpdateDiscreteStates(c, &mut a, &mut b, &mut n, &mut v, &mut d, &mut t);
                *u = Update {
                    new_discrete_states_needed: a,
                    terminate: b,
                    nominals_changed: n,
                    values_changed: v,
                    next_event_time: d.then_some(t),
                };
                s
            }
            MeCall::EnterCont => l.fmi3EnterContinuousTimeMode(c),
            MeCall::Completed(None) => l.fmi3CompletedIntegratorStep(c, true, null_mut(), null_mut()),
            MeCall::Completed(Some(out)) => {
                let (mut e, mut t) = (false, false);
                let s = l.fmi3CompletedIntegratorStep(c, true, &mut e, &mut t);
                *out = (e, t);
                s
            }
            MeCall::SetTime(t) => l.fmi3SetTime(c, t),
            MeCall::SetX(x, n) => l.fmi3SetContinuousStates(c, x, n),
            MeCall::GetX(x, n) => l.fmi3GetContinuousStates(c, x, n),
            MeCall::GetDx(x, n) => l.fmi3GetContinuousStateDerivatives(c, x, n),
            MeCall::GetZ(x, n) => l.fmi3GetEventIndicators(c, x, n),
            MeCall::GetNominals(x, n) => l.fmi3GetNominalsOfContinuousStates(c, x, n),
            MeCall::GetReal(vrs, v) => l.fmi3GetFloat64(c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr(), v.len()),
            MeCall::SetReal(vrs, v) => l.fmi3SetFloat64(c, vrs.as_ptr(), vrs.len(), v.as_ptr(), v.len()),
            MeCall::Terminate => l.fmi3Terminate(c),
            MeCall::Reset => l.fmi3Reset(c),
            MeCall::GetState(s) => l.fmi3GetFMUState(c, s),
            MeCall::SetState(s) => l.fmi3SetFMUState(c, s),
            MeCall::FreeState(s) => l.fmi3FreeFMUState(c, s),
            MeCall::SerializedSize(s, n) => l.fmi3SerializedFMUStateSize(c, s, n),
            MeCall::Serialize(s, b) => l.fmi3SerializeFMUState(c, s, b.as_mut_ptr(), b.len()),
            MeCall::Deserialize(b, s) => l.fmi3DeserializeFMUState(c, b.as_ptr(), b.len(), s),
        }
    }
}

/// Get/Set of one value type with no variable.
fn typed(fmu: &Fmu3, c: *mut c_void, func: &str) -> Option<u32> {
    let l = &fmu.lib;
    let (get, t) =
        if let Some(t) = func.strip_prefix("fmi3Get") { (true, t) } else { (false, func.strip_prefix("fmi3Set")?) };
    if !VALUE_TYPES.contains(&t) {
        return None;
    }
    let vr = [0u32; 1];
    let v = vr.as_ptr();
    macro_rules! both {
        ($get:ident, $set:ident, $ty:ty) => {{
            let mut buf = [<$ty>::default(); 1];
            if get {
                l.$get(c, v, 0, buf.as_mut_ptr(), 0)
            } else {
                l.$set(c, v, 0, buf.as_ptr(), 0)
            }
        }};
    }
    Some(unsafe {
        match t {
            "Float32" => both!(fmi3GetFloat32, fmi3SetFloat32, f32),
            "Float64" => both!(fmi3GetFloat64, fmi3SetFloat64, f64),
            "Int8" => both!(fmi3GetInt8, fmi3SetInt8, i8),
            "UInt8" => both!(fmi3GetUInt8, fmi3SetUInt8, u8),
            "Int16" => both!(fmi3GetInt16, fmi3SetInt16, i16),
            "UInt16" => both!(fmi3GetUInt16, fmi3SetUInt16, u16),
            "Int32" => both!(fmi3GetInt32, fmi3SetInt32, i32),
            "UInt32" => both!(fmi3GetUInt32, fmi3SetUInt32, u32),
            "Int64" => both!(fmi3GetInt64, fmi3SetInt64, i64),
            "UInt64" => both!(fmi3GetUInt64, fmi3SetUInt64, u64),
            "Boolean" => both!(fmi3GetBoolean, fmi3SetBoolean, bool),
            "String" => {
                let mut s = [null(); 1];
                if get {
                    l.fmi3GetString(c, v, 0, s.as_mut_ptr(), 0)
                } else {
                    l.fmi3SetString(c, v, 0, s.as_ptr(), 0)
                }
            }
            _ => {
                let (mut sizes, mut bins) = ([0usize; 1], [null(); 1]);
                if get {
                    l.fmi3GetBinary(c, v, 0, sizes.as_mut_ptr(), bins.as_mut_ptr(), 0)
                } else {
                    l.fmi3SetBinary(c, v, 0, sizes.as_ptr(), bins.as_ptr(), 0)
                }
            }
        }
    })
}

pub fn call_by_name(inst: &mut MeInstance<'_, Fmu3>, func: &str) -> u32 {
    let (fmu, c) = (inst.fmu, inst.c);
    let l = &fmu.lib;
    if let Some(s) = typed(fmu, c, func) {
        return s;
    }
    let vr = [0u32; 1];
    let (v, mut f, mut u, mut n) = (vr.as_ptr(), [0.0f64; 1], [0u64; 1], 0usize);
    let mut q = [0 as fmi_sys::fmi3::fmi3IntervalQualifier; 1];
    let (mut b1, mut b2, mut b3, mut t) = (false, false, false, 0.0);
    unsafe {
        match func {
            "fmi3GetVersion" => answered(l.fmi3GetVersion()),
            "fmi3SetDebugLogging" => l.fmi3SetDebugLogging(c, false, 0, null()),
            "fmi3FreeInstance" => {
                l.fmi3FreeInstance(c);
                inst.c = null_mut();
                OK
            }
            "fmi3EnterInitializationMode" => l.fmi3EnterInitializationMode(c, false, 0.0, 0.0, false, 0.0),
            "fmi3ExitInitializationMode" => l.fmi3ExitInitializationMode(c),
            "fmi3EnterEventMode" => l.fmi3EnterEventMode(c),
            "fmi3Terminate" => l.fmi3Terminate(c),
            "fmi3Reset" => l.fmi3Reset(c),
            "fmi3GetNumberOfVariableDependencies" => l.fmi3GetNumberOfVariableDependencies(c, 0, &mut n),
            "fmi3GetVariableDependencies" => {
                let (mut e1, mut e2, mut ind) = ([0usize; 1], [0usize; 1], [0u32; 1]);
                let mut kinds = [0 as fmi_sys::fmi3::fmi3DependencyKind; 1];
                l.fmi3GetVariableDependencies(
                    c,
                    0,
                    e1.as_mut_ptr(),
                    ind.as_mut_ptr(),
                    e2.as_mut_ptr(),
                    kinds.as_mut_ptr(),
                    0,
                )
            }
            "fmi3GetDirectionalDerivative" => {
                l.fmi3GetDirectionalDerivative(c, v, 0, v, 0, f.as_ptr(), 0, f.as_mut_ptr(), 0)
            }
            "fmi3GetAdjointDerivative" => l.fmi3GetAdjointDerivative(c, v, 0, v, 0, f.as_ptr(), 0, f.as_mut_ptr(), 0),
            "fmi3EnterConfigurationMode" => l.fmi3EnterConfigurationMode(c),
            "fmi3ExitConfigurationMode" => l.fmi3ExitConfigurationMode(c),
            "fmi3EvaluateDiscreteStates" => l.fmi3EvaluateDiscreteStates(c),
            "fmi3UpdateDiscreteStates" => inst.update().0,
            "fmi3EnterStepMode" => l.fmi3EnterStepMode(c),
            "fmi3GetOutputDerivatives" => l.fmi3GetOutputDerivatives(c, v, 0, [1].as_ptr(), f.as_mut_ptr(), 0),
            "fmi3DoStep" => l.fmi3DoStep(c, 0.0, 1e-5, true, &mut b1, &mut b2, &mut b3, &mut t),
            "fmi3GetClock" => l.fmi3GetClock(c, v, 0, [false].as_mut_ptr()),
            "fmi3SetClock" => l.fmi3SetClock(c, v, 0, [false].as_ptr()),
            "fmi3GetIntervalDecimal" => l.fmi3GetIntervalDecimal(c, v, 0, f.as_mut_ptr(), q.as_mut_ptr()),
            "fmi3GetIntervalFraction" => {
                l.fmi3GetIntervalFraction(c, v, 0, u.as_mut_ptr(), [0u64].as_mut_ptr(), q.as_mut_ptr())
            }
            "fmi3GetShiftDecimal" => l.fmi3GetShiftDecimal(c, v, 0, f.as_mut_ptr()),
            "fmi3GetShiftFraction" => l.fmi3GetShiftFraction(c, v, 0, u.as_mut_ptr(), [0u64].as_mut_ptr()),
            "fmi3SetIntervalDecimal" => l.fmi3SetIntervalDecimal(c, v, 0, f.as_ptr()),
            "fmi3SetIntervalFraction" => l.fmi3SetIntervalFraction(c, v, 0, u.as_ptr(), u.as_ptr()),
            "fmi3SetShiftDecimal" => l.fmi3SetShiftDecimal(c, v, 0, f.as_ptr()),
            "fmi3SetShiftFraction" => l.fmi3SetShiftFraction(c, v, 0, u.as_ptr(), u.as_ptr()),
            "fmi3GetNumberOfEventIndicators" => l.fmi3GetNumberOfEventIndicators(c, &mut n),
            "fmi3GetNumberOfContinuousStates" => l.fmi3GetNumberOfContinuousStates(c, &mut n),
            "fmi3ActivateModelPartition" => l.fmi3ActivateModelPartition(c, 0, 0.0),
            name => {
                let name = name.strip_prefix("fmi3").unwrap_or(name);
                let call = continuous_by_name(inst, name).or_else(|| fmu_state_by_name(inst, name));
                call.unwrap_or_else(|| panic!("no ME case for {func}"))
            }
        }
    }
}

/// FMI 3.0's rules. Its Error is Terminated ("If any function ... returns fmi3Error, the FMU
/// enters state Terminated", section 3.3).
pub fn rule(func: &str, state: MeState) -> Rule {
    let state = if state == MeState::Error { MeState::Terminated } else { state };
    let name = func.strip_prefix("fmi3").unwrap_or(func);
    if let Some(r) = common_rule(name, state) {
        return r;
    }
    match name {
        // "can be called in all states after instantiation" of a Model Exchange instance.
        "GetNumberOfContinuousStates" | "GetNumberOfEventIndicators" => Rule::Allowed,
        // Co-Simulation's and Scheduled Execution's own.
        "DoStep" | "EnterStepMode" | "GetOutputDerivatives" | "ActivateModelPartition" => Rule::Refused,
        // Without structural parameters, Clocks or the capability flags these need, either
        // "not supported" or a refusal of the sequence.
        "EnterConfigurationMode"
        | "ExitConfigurationMode"
        | "EvaluateDiscreteStates"
        | "GetAdjointDerivative"
        | "GetNumberOfVariableDependencies"
        | "GetVariableDependencies" => Rule::Either,
        n if CLOCKS.iter().any(|c| c[4..] == *n) => Rule::Either,
        _ => panic!("no FMI 3.0 ME rule for {func}"),
    }
}

//! The status queries (fmi2GetStatus and its typed variants): doStep is synchronous, so only
//! fmi2LastSuccessfulTime and fmi2Terminated have answers; the other kinds are fmi2Discard.

use super::instance::{with_instance, Instance};
use super::states::{allowed, States};
use super::types::{
    f, fmi2Boolean, fmi2Component, fmi2Integer, fmi2Real, fmi2Status, fmi2StatusKind, fmi2String, DISCARD, OK,
};
use crate::FmuModel;

/// The common body of the status queries: `answer` is None where the kind is not available.
unsafe fn status_query<M: FmuModel, T>(
    c: fmi2Component,
    call: &'static str,
    allowed: States,
    value: *mut T,
    answer: impl FnOnce(&Instance<M>) -> Option<T>,
) -> fmi2Status {
    with_instance::<M>(c, call, |inst| {
        if let Err(s) = inst.require(call, allowed) {
            return s;
        }
        if value.is_null() {
            return inst.error(&format!("{call}: value is NULL"));
        }
        match answer(inst) {
            Some(v) => {
                unsafe { *value = v };
                OK
            }
            // The standard's answer when a status kind is not available.
            None => DISCARD,
        }
    })
}

pub unsafe fn get_status<M: FmuModel>(c: fmi2Component, _kind: fmi2StatusKind, value: *mut fmi2Status) -> fmi2Status {
    unsafe { status_query::<M, fmi2Status>(c, "fmi2GetStatus", allowed::fmi2GetStatus, value, |_| None) }
}

pub unsafe fn get_real_status<M: FmuModel>(c: fmi2Component, kind: fmi2StatusKind, value: *mut fmi2Real) -> fmi2Status {
    unsafe {
        status_query::<M, fmi2Real>(c, "fmi2GetRealStatus", allowed::fmi2GetRealStatus, value, |inst| {
            (kind == f::fmi2StatusKind_fmi2LastSuccessfulTime).then_some(inst.live.time)
        })
    }
}

pub unsafe fn get_integer_status<M: FmuModel>(
    c: fmi2Component,
    _kind: fmi2StatusKind,
    value: *mut fmi2Integer,
) -> fmi2Status {
    unsafe { status_query::<M, fmi2Integer>(c, "fmi2GetIntegerStatus", allowed::fmi2GetIntegerStatus, value, |_| None) }
}

pub unsafe fn get_boolean_status<M: FmuModel>(
    c: fmi2Component,
    kind: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    unsafe {
        status_query::<M, fmi2Boolean>(c, "fmi2GetBooleanStatus", allowed::fmi2GetBooleanStatus, value, |_| {
            // The slave never asks to end the simulation early.
            (kind == f::fmi2StatusKind_fmi2Terminated).then_some(0)
        })
    }
}

pub unsafe fn get_string_status<M: FmuModel>(
    c: fmi2Component,
    _kind: fmi2StatusKind,
    value: *mut fmi2String,
) -> fmi2Status {
    unsafe { status_query::<M, fmi2String>(c, "fmi2GetStringStatus", allowed::fmi2GetStringStatus, value, |_| None) }
}

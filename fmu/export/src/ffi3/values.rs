//! fmi3Get/Set of every variable type. Float64, Int32, Boolean and String are FMI 2.0's bodies
//! (Real, Integer, Boolean, String) with the fmi3 rows; the types these FMUs have no variables
//! of answer as the standard says for a value reference that is not one: fmi3Error, unless
//! there is none. nValues must equal nValueReferences: every variable is a scalar.

use super::states::call3;
use super::types::{
    fmi3Binary, fmi3Float64, fmi3Instance, fmi3Int32, fmi3Status, fmi3String, fmi3ValueReference, Bool,
};
use crate::ffi::instance::{slice, with_allowed};
use crate::ffi::states::{Api, Call};
use crate::ffi::types::OK;
use crate::ffi::values::{
    get_boolean_in, get_integer_in, get_real_in, get_string_in, not_declared, scalar_values, set_boolean_in,
    set_integer_in, set_real_in, set_string_in, ValuesCall,
};
use crate::ffi::{get_directional_derivative_in, get_output_derivatives_in};
use crate::FmuModel;

/// Refuses the call if nValues is not nValueReferences (where the state allows the call: else
/// the refusal says "illegal call sequence").
#[inline(always)]
unsafe fn scalars<M: FmuModel>(c: fmi3Instance, call: Call, n: usize, n_values: usize) -> Result<(), fmi3Status> {
    if n == n_values {
        return Ok(());
    }
    Err(with_allowed::<M>(c, call, |inst| {
        inst.error(&format!(
            "{}: nValues = {n_values} but nValueReferences = {n}: every variable of this FMU is a scalar",
            call.name
        ))
    }))
}

macro_rules! checked {
    ($c:expr, $call:expr, $n:expr, $nv:expr, $body:expr) => {
        match unsafe { scalars::<M>($c, $call, $n, $nv) } {
            #[allow(unused_unsafe)]
            Ok(()) => unsafe { $body },
            Err(s) => s,
        }
    };
}

/// The fmi3 functions of `scalar_values!` (the types these FMUs have): FMI 2.0's bodies after
/// the check of nValues.
macro_rules! fmi3_values {
    ($($body:path: $fmi2:ident($fmi2_row:ident, $fmi2_values:ty), $function:ident($row:ident, $values:ty);)*) => {$(
        pub unsafe fn $function<M: FmuModel>(
            c: fmi3Instance,
            vr: *const fmi3ValueReference,
            n: usize,
            v: $values,
            n_values: usize,
        ) -> fmi3Status {
            let call = call3::$row;
            checked!(c, call, n, n_values, $body(ValuesCall::new(call, c, vr, n, v)))
        }
    )*};
}

scalar_values!(fmi3_values);

/// A type this FMU has no variables of (`type_name` as the standard spells it): the state, the
/// arrays and nValues are checked as for the others, then any value reference is refused.
#[inline(never)]
unsafe fn absent<M: FmuModel>(
    call: Call,
    type_name: &str,
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n: usize,
    values_present: bool,
    n_values: usize,
) -> fmi3Status {
    checked!(
        c,
        call,
        n,
        n_values,
        with_allowed::<M>(c, call, |inst| {
            let Some(vrs) = (unsafe { slice(vr, n) }).filter(|_| n == 0 || values_present) else {
                return inst.error(&format!("{}: vr or value is NULL with nvr = {n}", call.name));
            };
            match vrs.first() {
                Some(&r) => inst.error(&format!("{}: {}", call.name, not_declared::<M>(Api::Fmi3, r, type_name))),
                None => OK,
            }
        })
    )
}

/// The type name of an fmi3Get/Set function: "fmi3GetUInt16" -> "UInt16".
fn type_of(call: &Call) -> &'static str {
    &call.name[7..]
}

/// fmi3Get and fmi3Set of Float32, Int8, UInt8, Int16, UInt16, UInt32, Int64 and UInt64 (a
/// Get's `*mut` values coerce to the `*const` here: only their presence is checked).
pub unsafe fn absent_values<M: FmuModel, T>(
    call: Call,
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n: usize,
    values: *const T,
    n_values: usize,
) -> fmi3Status {
    unsafe { absent::<M>(call, type_of(&call), c, vr, n, !values.is_null(), n_values) }
}

/// fmi3GetBinary and fmi3SetBinary (a Get's `*mut` arrays coerce to the `*const` here).
pub unsafe fn binary_values<M: FmuModel>(
    call: Call,
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n: usize,
    sizes: *const usize,
    values: *const fmi3Binary,
    n_values: usize,
) -> fmi3Status {
    let present = !sizes.is_null() && !values.is_null();
    unsafe { absent::<M>(call, "Binary", c, vr, n, present, n_values) }
}

pub unsafe fn get_output_derivatives<M: FmuModel>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    n: usize,
    orders: *const fmi3Int32,
    values: *mut fmi3Float64,
    n_values: usize,
) -> fmi3Status {
    let call = call3::fmi3GetOutputDerivatives;
    checked!(c, call, n, n_values, get_output_derivatives_in::<M>(call, c, vr, n, orders, values))
}

/// fmi3GetDirectionalDerivative: FMI 2.0's body; nSeed must be nKnowns and nSensitivity
/// nUnknowns (every variable is a scalar).
#[allow(clippy::too_many_arguments)] // the standard's signature
pub unsafe fn get_directional_derivative<M: FmuModel>(
    c: fmi3Instance,
    unknowns: *const fmi3ValueReference,
    n_unknowns: usize,
    knowns: *const fmi3ValueReference,
    n_knowns: usize,
    seed: *const fmi3Float64,
    n_seed: usize,
    sensitivity: *mut fmi3Float64,
    n_sensitivity: usize,
) -> fmi3Status {
    let call = call3::fmi3GetDirectionalDerivative;
    checked!(
        c,
        call,
        n_knowns,
        n_seed,
        checked!(
            c,
            call,
            n_unknowns,
            n_sensitivity,
            get_directional_derivative_in::<M>(call, c, unknowns, n_unknowns, knowns, n_knowns, seed, sensitivity)
        )
    )
}

//! fmi2Get/Set of Real, Integer, Boolean and String values: type and settability checks (the
//! footnotes of the setters' rows), outputs brought up to date before a read, and the Reals'
//! hot path through the field offsets.

use super::instance::{c_str, slice, slice_mut, with_allowed, Instance};
use super::states::{call, Api, Call, Interface, Machine, States, SETTABLE_FIXED, SETTABLE_INPUT, SETTABLE_TUNABLE};
use super::types::{fmi2Boolean, fmi2Component, fmi2Integer, fmi2Real, fmi2Status, fmi2String, fmi2ValueReference, OK};
use crate::description3::time_value_reference;
use crate::real_fields::{read_real, write_real};
use crate::variables::NOT_REAL;
use crate::{Causality, FmuModel, Messages, VarType, Variability, VariableDecl, Variables};
use std::ffi::CString;

/// The Real inputs that at least one output lists in its dependencies.
pub(crate) fn feedthrough_inputs<M: FmuModel>() -> Vec<u32> {
    let decls = M::Vars::declarations();
    decls
        .iter()
        .filter(|d| d.causality == Causality::Input && d.var_type == VarType::Real)
        .filter(|d| decls.iter().any(|o| o.depends_on.contains(&d.name)))
        .map(|d| d.value_reference)
        .collect()
}

/// The declaration behind `vr`, if it exists and has type `ty`.
#[inline(always)]
fn declared<M: FmuModel>(vr: u32, ty: VarType) -> Option<&'static VariableDecl> {
    M::Vars::declaration(vr).filter(|d| d.var_type == ty)
}

/// Why `vr` is not a variable of the type the API calls `wanted`.
#[cold]
#[inline(never)]
pub(crate) fn not_declared<M: FmuModel>(api: Api, vr: u32, wanted: &str) -> String {
    match M::Vars::declaration(vr) {
        Some(d) => format!("value reference {vr} ({}) is a {}, not a {wanted}", d.name, api.type_name(d.var_type)),
        None if api == Api::Fmi3 && vr == time_value_reference::<M>() => match wanted {
            "Float64" => format!("value reference {vr} (time) is the independent variable: it cannot be set"),
            _ => format!("value reference {vr} (time) is a Float64, not a {wanted}"),
        },
        None => format!("unknown value reference {vr}"),
    }
}

/// The states in which the variable may be set (the footnotes of the setters' rows).
#[inline(always)]
fn settable_in(d: &VariableDecl) -> States {
    match (d.causality, d.variability) {
        (Causality::Input, _) => SETTABLE_INPUT,
        (Causality::Parameter, Variability::Tunable) => SETTABLE_TUNABLE,
        (Causality::Parameter, _) => SETTABLE_FIXED,
        _ => States::of(&[]),
    }
}

/// Whether the variable may be set in the instance's current state.
#[inline(always)]
fn may_set(d: &VariableDecl, interface: Interface, machine: Machine) -> bool {
    settable_in(d).contains_in(interface, machine)
}

/// Why the variable may not be set in the instance's current state.
#[cold]
#[inline(never)]
fn not_settable(api: Api, d: &VariableDecl, machine: Machine) -> String {
    match (machine, d.causality) {
        (Machine::StepComplete | Machine::EventMode | Machine::ContinuousTimeMode, Causality::Parameter)
            if d.variability != Variability::Tunable =>
        {
            format!("{} is a fixed parameter: set it before {}ExitInitializationMode", d.name, api.prefix())
        }
        (_, Causality::Parameter | Causality::Input) => {
            format!("{} cannot be set in state {}", d.name, api.state_name(machine))
        }
        (_, c) => format!("{} is an {c:?} and cannot be set", d.name),
    }
}

/// The Real offset of `vr`, if `vr` is a Real.
#[inline(always)]
fn real_offset<M: FmuModel>(vr: u32) -> Option<u32> {
    M::Vars::real_offsets().get(vr as usize).copied().filter(|&o| o != NOT_REAL)
}

impl<M: FmuModel> Instance<M> {
    // Error paths of the hot calls, kept out of line so the calls themselves stay small.
    #[cold]
    #[inline(never)]
    fn null_arrays(&self, call: &str, n: usize) -> fmi2Status {
        self.error(&format!("{call}: vr or value is NULL with nvr = {n}"))
    }

    #[cold]
    #[inline(never)]
    fn bad_reference(&self, call: &str, vr: u32, ty: VarType) -> fmi2Status {
        self.error(&format!("{call}: {}", not_declared::<M>(self.api, vr, self.api.type_name(ty))))
    }

    /// A Real read of a value reference without a Real field: FMI 3.0's `time`, else refused.
    #[cold]
    #[inline(never)]
    fn read_other_real(&self, call: &str, vr: u32) -> Result<f64, fmi2Status> {
        if self.api == Api::Fmi3 && vr == time_value_reference::<M>() {
            Ok(self.live.time)
        } else {
            Err(self.bad_reference(call, vr, VarType::Real))
        }
    }

    /// Why fmi2SetReal refused `vr`: not a Real, or not settable in this state.
    #[cold]
    #[inline(never)]
    fn set_refused(&self, call: &str, vr: u32) -> fmi2Status {
        match M::Vars::declaration(vr) {
            Some(d) if d.var_type == VarType::Real => self.not_settable_now(call, vr),
            _ => self.bad_reference(call, vr, VarType::Real),
        }
    }

    #[cold]
    #[inline(never)]
    fn not_settable_now(&self, call: &str, vr: u32) -> fmi2Status {
        let d = &M::Vars::declarations()[vr as usize];
        self.error(&format!("{call}: {}", not_settable(self.api, d, self.live.machine)))
    }

    /// The first parameter, or input that an output depends on directly, that is NaN or
    /// infinite, by its FMI name. Inputs without feedthrough are checked at doStep.
    pub(crate) fn non_finite_known(&self) -> Option<(&'static str, &'static str)> {
        let vars = self.live.model.vars();
        let parameter = vars.first_non_finite(Causality::Parameter).map(|name| ("parameter", name));
        parameter.or_else(|| {
            self.feedthrough_inputs
                .iter()
                .find(|&&vr| !vars.get_real(vr).is_none_or(f64::is_finite))
                .and_then(|&vr| M::Vars::declaration(vr))
                .map(|d| ("input", d.name))
        })
    }

    /// Brings outputs up to date with the inputs and parameters before they are read. A NaN
    /// or infinite input refuses the read (its outputs cannot be computed); the state is kept.
    #[inline(always)]
    pub(crate) fn refresh_outputs(&mut self, call: &str) -> Result<(), fmi2Status> {
        if !self.live.outputs_stale
            || !matches!(
                self.live.machine,
                Machine::InitializationMode | Machine::StepComplete | Machine::EventMode | Machine::ContinuousTimeMode
            )
        {
            return Ok(());
        }
        self.recompute_outputs(call)
    }

    #[inline(never)]
    fn recompute_outputs(&mut self, call: &str) -> Result<(), fmi2Status> {
        if let Some((kind, name)) = self.non_finite_known() {
            return Err(
                self.error(&format!("{call}: {kind} {name} is NaN or infinite, so the outputs cannot be computed"))
            );
        }
        if self.live.machine == Machine::InitializationMode {
            let mut messages = Messages::default();
            if let Err(e) = self.live.model.initialize_checked(self.live.time, &mut messages) {
                return Err(self.error(&format!("{call}: outputs cannot be computed: {e}")));
            }
        }
        self.live.model.calculate_outputs();
        self.live.outputs_stale = false;
        self.check_outputs_finite(call)
    }

    #[inline(always)]
    pub(crate) fn check_outputs_finite(&mut self, call: &str) -> Result<(), fmi2Status> {
        match self.live.model.vars().first_non_finite(Causality::Output) {
            None => Ok(()),
            Some(name) => Err(self.output_not_finite(call, name)),
        }
    }

    #[cold]
    #[inline(never)]
    fn output_not_finite(&mut self, call: &str, name: &str) -> fmi2Status {
        self.fail(&format!("{call}: output {name} is not finite at t = {}; the model cannot continue", self.live.time))
    }
}

/// The arguments of one Get or Set of scalar values (either version), as the C caller passed
/// them, with the call's row of the state table.
#[derive(Clone, Copy)]
pub(crate) struct ValuesCall<V> {
    call: Call,
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    values: V,
}

impl<V> ValuesCall<V> {
    /// # Safety
    /// `vr` and `values` are NULL or point to `n` elements each, valid while the call runs (and
    /// a string value is NULL or a NUL-terminated string).
    pub(crate) unsafe fn new(call: Call, c: fmi2Component, vr: *const fmi2ValueReference, n: usize, values: V) -> Self {
        ValuesCall { call, c, vr, n, values }
    }
}

impl<T> ValuesCall<*mut T> {
    /// A Get's prelude: `body` runs with the value references and the values to fill where the
    /// state allows the call and neither array is NULL (for n > 0).
    #[inline(always)]
    fn with_arrays<M: FmuModel>(
        self,
        body: impl FnOnce(&mut Instance<M>, &[u32], &mut [T]) -> fmi2Status,
    ) -> fmi2Status {
        with_allowed::<M>(self.c, self.call, |inst| {
            // SAFETY: the arrays are NULL or hold n elements, as `new`'s caller promised.
            match unsafe { (slice(self.vr, self.n), slice_mut(self.values, self.n)) } {
                (Some(vrs), Some(out)) => body(inst, vrs, out),
                _ => inst.null_arrays(self.call.name, self.n),
            }
        })
    }
}

impl<T> ValuesCall<*const T> {
    /// A Set's prelude, as a Get's.
    #[inline(always)]
    fn with_arrays<M: FmuModel>(self, body: impl FnOnce(&mut Instance<M>, &[u32], &[T]) -> fmi2Status) -> fmi2Status {
        with_allowed::<M>(self.c, self.call, |inst| {
            // SAFETY: as for a Get.
            match unsafe { (slice(self.vr, self.n), slice(self.values, self.n)) } {
                (Some(vrs), Some(vals)) => body(inst, vrs, vals),
                _ => inst.null_arrays(self.call.name, self.n),
            }
        })
    }
}

/// Reads `n` values of type `ty` through `read` after refreshing outputs.
fn get_values<M: FmuModel, T>(
    args: ValuesCall<*mut T>,
    ty: VarType,
    read: impl Fn(&mut Instance<M>, u32, &mut T),
) -> fmi2Status {
    let name = args.call.name;
    args.with_arrays::<M>(|inst, vrs, out| {
        if let Some(&r) = vrs.iter().find(|&&r| declared::<M>(r, ty).is_none()) {
            return inst.bad_reference(name, r, ty);
        }
        if let Err(s) = inst.refresh_outputs(name) {
            return s;
        }
        for (&r, slot) in vrs.iter().zip(out.iter_mut()) {
            read(inst, r, slot);
        }
        OK
    })
}

/// Checks every value first, then writes them all: a refused call changes nothing.
fn set_values<M: FmuModel, T: Copy>(
    args: ValuesCall<*const T>,
    ty: VarType,
    check: impl Fn(T) -> Result<(), String>,
    write: impl Fn(&mut M::Vars, u32, T) -> bool,
) -> fmi2Status {
    let name = args.call.name;
    args.with_arrays::<M>(|inst, vrs, vals| {
        let machine = inst.live.machine;
        for (&r, &v) in vrs.iter().zip(vals) {
            let problem = match declared::<M>(r, ty) {
                None => Some(not_declared::<M>(inst.api, r, inst.api.type_name(ty))),
                Some(d) if !may_set(d, inst.interface, machine) => Some(not_settable(inst.api, d, machine)),
                Some(_) => check(v).err(),
            };
            if let Some(e) = problem {
                return inst.error(&format!("{name}: {e}"));
            }
        }
        let vars = inst.live.model.vars_mut();
        for (&r, &v) in vrs.iter().zip(vals) {
            write(vars, r, v);
        }
        inst.live.outputs_stale = true;
        OK
    })
}

// The hot path of a co-simulation (every connection, every step): Reals go through the field
// offsets, without a per-variable dispatch, and every error path is out of line.
#[inline(always)]
pub fn get_real_in<M: FmuModel>(args: ValuesCall<*mut fmi2Real>) -> fmi2Status {
    let name = args.call.name;
    args.with_arrays::<M>(|inst, vrs, out| {
        if inst.live.outputs_stale {
            // Refreshing may fail or initialize: only for a call that is valid.
            if let Some(&r) = vrs.iter().find(|&&r| real_offset::<M>(r).is_none()) {
                if let Err(s) = inst.read_other_real(name, r) {
                    return s;
                }
            }
            if let Err(s) = inst.refresh_outputs(name) {
                return s;
            }
        }
        // One pass: on a bad reference the values are unspecified, as the standard allows.
        let vars = inst.live.model.vars();
        for (&r, slot) in vrs.iter().zip(out.iter_mut()) {
            match real_offset::<M>(r) {
                // SAFETY: `real_offset` returns only Real offsets.
                Some(o) => *slot = unsafe { read_real(vars, o) },
                None => match inst.read_other_real(name, r) {
                    Ok(x) => *slot = x,
                    Err(s) => return s,
                },
            }
        }
        OK
    })
}

/// fmi2GetInteger and fmi3GetInt32.
pub(crate) fn get_integer_in<M: FmuModel>(args: ValuesCall<*mut fmi2Integer>) -> fmi2Status {
    let read = |i: &mut Instance<M>, r, slot: &mut fmi2Integer| *slot = i.live.model.vars().get_integer(r).unwrap_or(0);
    get_values::<M, fmi2Integer>(args, VarType::Integer, read)
}

/// fmi2GetBoolean and fmi3GetBoolean (an `int` in 2.0, a `bool` byte in 3.0).
pub(crate) fn get_boolean_in<M: FmuModel, B: From<bool>>(args: ValuesCall<*mut B>) -> fmi2Status {
    let read =
        |i: &mut Instance<M>, r, slot: &mut B| *slot = B::from(i.live.model.vars().get_boolean(r).unwrap_or(false));
    get_values::<M, B>(args, VarType::Boolean, read)
}

pub fn get_string_in<M: FmuModel>(args: ValuesCall<*mut fmi2String>) -> fmi2Status {
    let name = args.call.name;
    args.with_arrays::<M>(|inst, vrs, out| {
        if let Some(&r) = vrs.iter().find(|&&r| declared::<M>(r, VarType::String).is_none()) {
            return inst.bad_reference(name, r, VarType::String);
        }
        // Pointers stay valid until the next fmi2GetString on this instance.
        let vars = inst.live.model.vars();
        inst.strings = vrs
            .iter()
            .map(|&r| CString::new(vars.get_string(r).unwrap_or("").replace('\0', " ")).unwrap_or_default())
            .collect();
        for (slot, s) in out.iter_mut().zip(&inst.strings) {
            *slot = s.as_ptr();
        }
        OK
    })
}

#[inline(always)]
pub fn set_real_in<M: FmuModel>(args: ValuesCall<*const fmi2Real>) -> fmi2Status {
    // NaN is accepted here and refused at the next doStep, where its effect would begin.
    let name = args.call.name;
    args.with_arrays::<M>(|inst, vrs, vals| {
        // Everything is checked before anything is written: a refused call changes nothing.
        let machine = inst.live.machine;
        if machine == Machine::StepComplete {
            // The co-simulation hot path: one table says both "is a Real" and "settable now".
            let step_inputs = M::Vars::step_input_offsets();
            let settable = |r: u32| step_inputs.get(r as usize).is_some_and(|&o| o != NOT_REAL);
            if let Some(&r) = vrs.iter().find(|&&r| !settable(r)) {
                return inst.set_refused(name, r);
            }
            let vars = inst.live.model.vars_mut();
            for (&r, &x) in vrs.iter().zip(vals) {
                // SAFETY: every r was checked above to have a Real offset in this table.
                unsafe { write_real(vars, step_inputs[r as usize], x) };
            }
            inst.live.outputs_stale = true;
            return OK;
        }
        let decls = M::Vars::declarations();
        for &r in vrs {
            if real_offset::<M>(r).is_none() {
                return inst.bad_reference(name, r, VarType::Real);
            }
            if !may_set(&decls[r as usize], inst.interface, machine) {
                return inst.not_settable_now(name, r);
            }
        }
        let (vars, offsets) = (inst.live.model.vars_mut(), M::Vars::real_offsets());
        for (&r, &x) in vrs.iter().zip(vals) {
            // SAFETY: every r was checked above to be a Real.
            unsafe { write_real(vars, offsets[r as usize], x) };
        }
        inst.live.outputs_stale = true;
        OK
    })
}

/// fmi2SetInteger and fmi3SetInt32.
pub(crate) fn set_integer_in<M: FmuModel>(args: ValuesCall<*const fmi2Integer>) -> fmi2Status {
    let write = |vars: &mut M::Vars, r, x| vars.set_integer(r, x);
    set_values::<M, fmi2Integer>(args, VarType::Integer, |_| Ok(()), write)
}

/// fmi2SetBoolean and fmi3SetBoolean: any value but 0 is true.
pub(crate) fn set_boolean_in<M: FmuModel, B: Copy + Default + PartialEq>(args: ValuesCall<*const B>) -> fmi2Status {
    let write = |vars: &mut M::Vars, r, x: B| vars.set_boolean(r, x != B::default());
    set_values::<M, B>(args, VarType::Boolean, |_| Ok(()), write)
}

/// fmi2SetString and fmi3SetString.
pub(crate) fn set_string_in<M: FmuModel>(args: ValuesCall<*const fmi2String>) -> fmi2Status {
    // SAFETY: each value is NULL or a C string, as `ValuesCall::new`'s caller promised.
    let check = |p| unsafe { c_str(p) }.map(|_| ()).ok_or_else(|| "a value is NULL or not UTF-8".to_string());
    let write = |vars: &mut M::Vars, r, p| vars.set_string(r, unsafe { c_str(p) }.unwrap_or(""));
    set_values::<M, fmi2String>(args, VarType::String, check, write)
}

/// The scalar Get and Set functions of both versions, a row each: the body both share, the FMI
/// 2.0 function (its row of the state table, its C values) and the FMI 3.0 one. `$write!`
/// writes one version's functions from the rows: `fmi2_values!` below, `fmi3_values!` in ffi3.
macro_rules! scalar_values {
    ($write:ident) => {
        $write! {
            get_real_in::<M>: get_real(fmi2GetReal, *mut fmi2Real), get_float64(fmi3GetFloat64, *mut fmi3Float64);
            set_real_in::<M>: set_real(fmi2SetReal, *const fmi2Real), set_float64(fmi3SetFloat64, *const fmi3Float64);
            get_integer_in::<M>: get_integer(fmi2GetInteger, *mut fmi2Integer), get_int32(fmi3GetInt32, *mut fmi3Int32);
            set_integer_in::<M>: set_integer(fmi2SetInteger, *const fmi2Integer), set_int32(fmi3SetInt32, *const fmi3Int32);
            get_boolean_in::<M, _>: get_boolean(fmi2GetBoolean, *mut fmi2Boolean), get_boolean(fmi3GetBoolean, *mut Bool);
            set_boolean_in::<M, _>: set_boolean(fmi2SetBoolean, *const fmi2Boolean), set_boolean(fmi3SetBoolean, *const Bool);
            get_string_in::<M>: get_string(fmi2GetString, *mut fmi2String), get_string(fmi3GetString, *mut fmi3String);
            set_string_in::<M>: set_string(fmi2SetString, *const fmi2String), set_string(fmi3SetString, *const fmi3String);
        }
    };
}
pub(crate) use scalar_values;

/// The fmi2 functions of `scalar_values!`.
macro_rules! fmi2_values {
    ($($body:path: $function:ident($row:ident, $values:ty), $fmi3:ident($fmi3_row:ident, $fmi3_values:ty);)*) => {$(
        pub unsafe fn $function<M: FmuModel>(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            n: usize,
            v: $values,
        ) -> fmi2Status {
            $body(unsafe { ValuesCall::new(call::$row, c, vr, n, v) })
        }
    )*};
}

scalar_values!(fmi2_values);

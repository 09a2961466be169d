//! fmi2Get/Set of Real, Integer, Boolean and String values: type and settability checks (the
//! footnotes of the setters' rows), outputs brought up to date before a read, and the Reals'
//! hot path through the field offsets.

use super::instance::{c_str, slice, slice_mut, with_instance, Instance};
use super::states::{call, Api, Call, Machine, States, SETTABLE_FIXED, SETTABLE_TUNABLE_OR_INPUT};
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
        (Causality::Input, _) | (Causality::Parameter, Variability::Tunable) => SETTABLE_TUNABLE_OR_INPUT,
        (Causality::Parameter, _) => SETTABLE_FIXED,
        _ => States::of(&[]),
    }
}

/// Whether the variable may be set in the instance's current state.
#[inline(always)]
fn may_set(d: &VariableDecl, machine: Machine) -> bool {
    settable_in(d).contains(machine)
}

/// Why the variable may not be set in the instance's current state.
#[cold]
#[inline(never)]
fn not_settable(api: Api, d: &VariableDecl, machine: Machine) -> String {
    match (machine, d.causality) {
        (Machine::StepComplete, Causality::Parameter) => {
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
        if !self.live.outputs_stale || !matches!(self.live.machine, Machine::InitializationMode | Machine::StepComplete)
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

/// Reads `n` values of type `ty` through `read` after refreshing outputs.
#[allow(clippy::too_many_arguments)] // the C signature's four plus what differs per type
pub(crate) unsafe fn get_values<M: FmuModel, T>(
    c: fmi2Component,
    call: &'static str,
    allowed: States,
    ty: VarType,
    vr: *const fmi2ValueReference,
    n: usize,
    values: *mut T,
    read: impl Fn(&mut Instance<M>, u32, &mut T),
) -> fmi2Status {
    with_instance::<M>(c, call, |inst| {
        if let Err(s) = inst.require(call, allowed) {
            return s;
        }
        let (Some(vrs), Some(out)) = (unsafe { slice(vr, n) }, unsafe { slice_mut(values, n) }) else {
            return inst.error(&format!("{call}: vr or value is NULL with nvr = {n}"));
        };
        if let Some(&r) = vrs.iter().find(|&&r| declared::<M>(r, ty).is_none()) {
            return inst.bad_reference(call, r, ty);
        }
        if let Err(s) = inst.refresh_outputs(call) {
            return s;
        }
        for (&r, slot) in vrs.iter().zip(out.iter_mut()) {
            read(inst, r, slot);
        }
        OK
    })
}

/// Checks every value first, then writes them all: a refused call changes nothing.
#[allow(clippy::too_many_arguments)] // the C signature's four plus what differs per type
pub(crate) unsafe fn set_values<M: FmuModel, T: Copy>(
    c: fmi2Component,
    call: &'static str,
    allowed: States,
    ty: VarType,
    vr: *const fmi2ValueReference,
    n: usize,
    values: *const T,
    check: impl Fn(T) -> Result<(), String>,
    write: impl Fn(&mut M::Vars, u32, T) -> bool,
) -> fmi2Status {
    with_instance::<M>(c, call, |inst| {
        if let Err(s) = inst.require(call, allowed) {
            return s;
        }
        let (Some(vrs), Some(vals)) = (unsafe { slice(vr, n) }, unsafe { slice(values, n) }) else {
            return inst.error(&format!("{call}: vr or value is NULL with nvr = {n}"));
        };
        let machine = inst.live.machine;
        for (&r, &v) in vrs.iter().zip(vals) {
            let problem = match declared::<M>(r, ty) {
                None => Some(not_declared::<M>(inst.api, r, inst.api.type_name(ty))),
                Some(d) if !may_set(d, machine) => Some(not_settable(inst.api, d, machine)),
                Some(_) => check(v).err(),
            };
            if let Some(e) = problem {
                return inst.error(&format!("{call}: {e}"));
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
pub unsafe fn get_real<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    v: *mut fmi2Real,
) -> fmi2Status {
    unsafe { get_real_in::<M>(call::fmi2GetReal, c, vr, n, v) }
}

#[inline(always)]
pub unsafe fn get_real_in<M: FmuModel>(
    call: Call,
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    v: *mut fmi2Real,
) -> fmi2Status {
    let name = call.name;
    with_instance::<M>(c, name, |inst| {
        if let Err(s) = inst.require(name, call.allowed) {
            return s;
        }
        let (Some(vrs), Some(out)) = (unsafe { slice(vr, n) }, unsafe { slice_mut(v, n) }) else {
            return inst.null_arrays(name, n);
        };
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

/// An fmi2Get{Type} of a type without a hot path: `get_values` with the type's read.
macro_rules! getter {
    ($name:ident, $c_type:ty, $call:ident, $var_type:ident, $read:expr) => {
        pub unsafe fn $name<M: FmuModel>(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            n: usize,
            v: *mut $c_type,
        ) -> fmi2Status {
            let allowed = call::$call.allowed;
            unsafe { get_values::<M, $c_type>(c, stringify!($call), allowed, VarType::$var_type, vr, n, v, $read) }
        }
    };
}

getter!(get_integer, fmi2Integer, fmi2GetInteger, Integer, |i, r, slot| *slot =
    i.live.model.vars().get_integer(r).unwrap_or(0));
getter!(get_boolean, fmi2Boolean, fmi2GetBoolean, Boolean, |i, r, slot| *slot =
    i.live.model.vars().get_boolean(r).unwrap_or(false) as fmi2Boolean);

pub unsafe fn get_string<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    v: *mut fmi2String,
) -> fmi2Status {
    unsafe { get_string_in::<M>(call::fmi2GetString, c, vr, n, v) }
}

pub unsafe fn get_string_in<M: FmuModel>(
    call: Call,
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    v: *mut fmi2String,
) -> fmi2Status {
    let name = call.name;
    with_instance::<M>(c, name, |inst| {
        if let Err(s) = inst.require(name, call.allowed) {
            return s;
        }
        let (Some(vrs), Some(out)) = (unsafe { slice(vr, n) }, unsafe { slice_mut(v, n) }) else {
            return inst.null_arrays(name, n);
        };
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

pub unsafe fn set_real<M: FmuModel>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    v: *const fmi2Real,
) -> fmi2Status {
    unsafe { set_real_in::<M>(call::fmi2SetReal, c, vr, n, v) }
}

#[inline(always)]
pub unsafe fn set_real_in<M: FmuModel>(
    call: Call,
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    n: usize,
    v: *const fmi2Real,
) -> fmi2Status {
    // NaN is accepted here and refused at the next doStep, where its effect would begin.
    let name = call.name;
    with_instance::<M>(c, name, |inst| {
        if let Err(s) = inst.require(name, call.allowed) {
            return s;
        }
        let (Some(vrs), Some(vals)) = (unsafe { slice(vr, n) }, unsafe { slice(v, n) }) else {
            return inst.null_arrays(name, n);
        };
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
            if !may_set(&decls[r as usize], machine) {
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

/// An fmi2Set{Type} of a type without a hot path: `set_values` with the type's check of a
/// value and its write.
macro_rules! setter {
    ($name:ident, $c_type:ty, $call:ident, $var_type:ident, $check:expr, $write:expr) => {
        pub unsafe fn $name<M: FmuModel>(
            c: fmi2Component,
            vr: *const fmi2ValueReference,
            n: usize,
            v: *const $c_type,
        ) -> fmi2Status {
            let allowed = call::$call.allowed;
            unsafe {
                set_values::<M, $c_type>(c, stringify!($call), allowed, VarType::$var_type, vr, n, v, $check, $write)
            }
        }
    };
}

setter!(set_integer, fmi2Integer, fmi2SetInteger, Integer, |_| Ok(()), |vars, r, x| vars.set_integer(r, x));
setter!(set_boolean, fmi2Boolean, fmi2SetBoolean, Boolean, |_| Ok(()), |vars, r, x| vars.set_boolean(r, x != 0));
setter!(
    set_string,
    fmi2String,
    fmi2SetString,
    String,
    |p| c_str(p).map(|_| ()).ok_or_else(|| "a value is NULL or not UTF-8".to_string()),
    |vars, r, p| vars.set_string(r, c_str(p).unwrap_or(""))
);

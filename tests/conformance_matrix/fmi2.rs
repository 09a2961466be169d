//! The FMI 2.0 cases of the state x function matrix (`conformance_matrix.rs`): the policy of
//! `fmu/export/src/ffi.rs` (the table: `fmu/export/src/ffi/states.rs`):
//! - not allowed in the state: fmi2Error ("illegal call sequence"), nothing changes;
//! - allowed, but a NULL or invalid argument: fmi2Error, nothing changes;
//! - allowed and valid: fmi2OK (fmi2Discard for a status kind that is not available) and the
//!   state transition of the standard's state machine (section 4.2.4).

use super::common::random::garbage_state;
use super::common::*;
use super::{always, with_state, Case, Expect, Matrix};
use fmi_export::ALLOWED_STATES;
use std::ffi::c_char;
use std::ptr::{null, null_mut};
use State::*;

const VALID: Expect<State> = Expect::VALID;
const REFUSED: Expect<State> = Expect::REFUSED;
const UNSUPPORTED: Expect<State> = Expect::UNSUPPORTED;
const UNAVAILABLE: Expect<State> = Expect { status: DISCARD, ..VALID };
const fn to(s: State) -> Expect<State> {
    Expect::to(s)
}
const fn valid_in(states: &'static [State]) -> Expect<State> {
    Expect::valid_in(states)
}
/// Derivatives are refused at a NaN input, which is how `drive` reaches Error in an FMU with
/// inputs (one without reaches it by a NaN parameter and answers there).
const FINITE_INPUTS: Expect<State> = Expect { refused_at_nan_input: true, ..VALID };

const DANGLING: usize = 0x10;

fn dangling<T>() -> *mut T {
    DANGLING as *mut T
}

/// The first Real variable `which` picks.
fn first(fmu: &Fmu, which: fn(&Var) -> bool) -> Option<u32> {
    fmu.vars.iter().find(|v| which(v) && v.ty == Ty::Real).map(|v| v.vr)
}
/// The Real inputs' value references.
fn input_vrs(fmu: &Fmu) -> Vec<u32> {
    fmu.inputs().iter().filter(|v| v.ty == Ty::Real).map(|v| v.vr).collect()
}
fn start_of(fmu: &Fmu, vr: u32) -> f64 {
    fmu.by_vr(vr, Ty::Real).unwrap().start_real().unwrap_or(0.0)
}

fn set_debug(i: &Instance, on: bool, cats: &[*const c_char]) -> fmi2Status {
    unsafe {
        i.fmu.lib.fmi2SetDebugLogging(i.c, on as i32, cats.len(), if cats.is_empty() { null() } else { cats.as_ptr() })
    }
}

fn fmi2_cases() -> Vec<Case<Fmu>> {
    macro_rules! case {
        ($f:ident, $what:expr, $e:expr, $call:expr) => {
            Case { func: concat!("fmi2", stringify!($f)), what: $what, expect: $e, call: $call, applies: always }
        };
        ($f:ident, $what:expr, $e:expr, $call:expr, $applies:expr) => {
            Case { func: concat!("fmi2", stringify!($f)), what: $what, expect: $e, call: $call, applies: $applies }
        };
    }
    // fmi2SetReal on the first Real variable `$which` accepts, to `$value(fmu, vr)`; only
    // where the FMU has one.
    macro_rules! set_first {
        ($which:path, $what:expr, $e:expr, $value:expr) => {
            case!(
                SetReal,
                $what,
                $e,
                |i, _| {
                    let vr = first(i.fmu, $which).unwrap();
                    i.set_real(&[vr], &[($value)(i.fmu, vr)])
                },
                |f| first(f, $which).is_some()
            )
        };
    }
    vec![
        // fmi2SetDebugLogging
        case!(SetDebugLogging, "all categories on", VALID, |i, _| set_debug(i, true, &[])),
        case!(SetDebugLogging, "known categories", VALID, |i, _| set_debug(
            i,
            true,
            &[c"logEvents".as_ptr(), c"logStatusError".as_ptr()]
        )),
        case!(SetDebugLogging, "all off", VALID, |i, _| set_debug(i, false, &[])),
        case!(SetDebugLogging, "n = 0, dangling pointer", VALID, |i, _| unsafe {
            i.fmu.lib.fmi2SetDebugLogging(i.c, 1, 0, dangling())
        }),
        case!(SetDebugLogging, "unknown category", REFUSED, |i, _| set_debug(i, true, &[c"logBogus".as_ptr()])),
        case!(SetDebugLogging, "categories NULL, n = 3", REFUSED, |i, _| unsafe {
            i.fmu.lib.fmi2SetDebugLogging(i.c, 1, 3, null())
        }),
        case!(SetDebugLogging, "a NULL category", REFUSED, |i, _| set_debug(i, true, &[c"logAll".as_ptr(), null()])),
        case!(SetDebugLogging, "invalid UTF-8 category", REFUSED, |i, _| set_debug(i, true, &[c"\xff\xfe".as_ptr()])),
        // Mode changes (and conformance_matrix.rs: mode_cases)
        case!(EnterInitializationMode, "", to(InitializationMode), |i, _| i.enter_init()),
        // fmi2GetReal
        case!(GetReal, "n = 0, NULL arrays", VALID, |i, _| unsafe {
            i.fmu.lib.fmi2GetReal(i.c, null(), 0, null_mut())
        }),
        case!(GetReal, "n = 0, dangling arrays", VALID, |i, _| unsafe {
            i.fmu.lib.fmi2GetReal(i.c, dangling(), 0, dangling())
        }),
        case!(GetReal, "n = 100000, valid buffers", VALID, |i, _| {
            let vrs = vec![i.fmu.output_vrs()[0]; 100_000];
            i.get_real(&vrs).0
        }),
        case!(GetReal, "vr NULL", REFUSED, |i, _| unsafe { i.fmu.lib.fmi2GetReal(i.c, null(), 1, [0.0].as_mut_ptr()) }),
        case!(GetReal, "value NULL", REFUSED, |i, _| unsafe {
            i.fmu.lib.fmi2GetReal(i.c, [0u32].as_ptr(), 1, null_mut())
        }),
        case!(GetReal, "unknown vr", REFUSED, |i, _| i.get_real(&[i.fmu.unknown_vr()]).0),
        case!(GetReal, "vr u32::MAX", REFUSED, |i, _| i.get_real(&[u32::MAX]).0),
        case!(GetReal, "n = 100000 unknown vrs", REFUSED, |i, _| i.get_real(&vec![u32::MAX - 1; 100_000]).0),
        // fmi2GetInteger / Boolean / String
        case!(GetInteger, "n = 0", VALID, |i, _| unsafe { i.fmu.lib.fmi2GetInteger(i.c, null(), 0, null_mut()) }),
        case!(GetInteger, "a Real's vr", REFUSED, |i, _| unsafe {
            i.fmu.lib.fmi2GetInteger(i.c, [i.fmu.real_vrs()[0]].as_ptr(), 1, [0].as_mut_ptr())
        }),
        case!(GetInteger, "unknown vr", REFUSED, |i, _| unsafe {
            i.fmu.lib.fmi2GetInteger(i.c, [u32::MAX].as_ptr(), 1, [0].as_mut_ptr())
        }),
        case!(GetInteger, "value NULL", REFUSED, |i, _| unsafe {
            i.fmu.lib.fmi2GetInteger(i.c, [0].as_ptr(), 1, null_mut())
        }),
        case!(GetBoolean, "n = 0", VALID, |i, _| unsafe { i.fmu.lib.fmi2GetBoolean(i.c, null(), 0, null_mut()) }),
        case!(GetBoolean, "a Real's vr", REFUSED, |i, _| unsafe {
            i.fmu.lib.fmi2GetBoolean(i.c, [i.fmu.real_vrs()[0]].as_ptr(), 1, [0].as_mut_ptr())
        }),
        case!(GetBoolean, "vr NULL", REFUSED, |i, _| unsafe {
            i.fmu.lib.fmi2GetBoolean(i.c, null(), 1, [0].as_mut_ptr())
        }),
        case!(GetString, "n = 0", VALID, |i, _| unsafe { i.fmu.lib.fmi2GetString(i.c, null(), 0, null_mut()) }),
        case!(GetString, "a Real's vr", REFUSED, |i, _| unsafe {
            i.fmu.lib.fmi2GetString(i.c, [i.fmu.real_vrs()[0]].as_ptr(), 1, [null()].as_mut_ptr())
        }),
        case!(GetString, "value NULL", REFUSED, |i, _| unsafe {
            i.fmu.lib.fmi2GetString(i.c, [0].as_ptr(), 1, null_mut())
        }),
        // fmi2SetReal, per causality (table footnotes)
        set_first!(Var::is_input, "input = start", VALID, start_of),
        set_first!(Var::is_input, "input = NaN (refused at the next doStep)", VALID, |_, _| f64::NAN),
        set_first!(Var::is_input, "input = +Inf", VALID, |_, _| f64::INFINITY),
        set_first!(
            Var::is_fixed_parameter,
            "fixed parameter = start",
            valid_in(&[Instantiated, InitializationMode]),
            start_of
        ),
        set_first!(Var::is_tunable_parameter, "tunable parameter = start", VALID, start_of),
        case!(SetReal, "output", REFUSED, |i, _| i.set_real(&[i.fmu.output_vrs()[0]], &[0.0])),
        case!(SetReal, "n = 0, dangling arrays", VALID, |i, _| unsafe {
            i.fmu.lib.fmi2SetReal(i.c, dangling(), 0, dangling())
        }),
        case!(SetReal, "unknown vr", REFUSED, |i, _| i.set_real(&[i.fmu.unknown_vr()], &[1.0])),
        case!(SetReal, "vr NULL", REFUSED, |i, _| unsafe {
            i.fmu.lib.fmi2SetReal(i.c, null(), 2, [1.0, 2.0].as_ptr())
        }),
        case!(SetReal, "value NULL", REFUSED, |i, _| unsafe { i.fmu.lib.fmi2SetReal(i.c, [0].as_ptr(), 1, null()) }),
        case!(SetInteger, "n = 0", VALID, |i, _| unsafe { i.fmu.lib.fmi2SetInteger(i.c, null(), 0, null()) }),
        case!(SetInteger, "a Real's vr", REFUSED, |i, _| unsafe {
            i.fmu.lib.fmi2SetInteger(i.c, [i.fmu.real_vrs()[0]].as_ptr(), 1, [1].as_ptr())
        }),
        case!(SetInteger, "value NULL", REFUSED, |i, _| unsafe {
            i.fmu.lib.fmi2SetInteger(i.c, [0].as_ptr(), 1, null())
        }),
        case!(SetBoolean, "n = 0", VALID, |i, _| unsafe { i.fmu.lib.fmi2SetBoolean(i.c, null(), 0, null()) }),
        case!(SetBoolean, "unknown vr", REFUSED, |i, _| unsafe {
            i.fmu.lib.fmi2SetBoolean(i.c, [u32::MAX].as_ptr(), 1, [1].as_ptr())
        }),
        case!(SetString, "n = 0", VALID, |i, _| unsafe { i.fmu.lib.fmi2SetString(i.c, null(), 0, null()) }),
        case!(SetString, "a NULL string", REFUSED, |i, _| unsafe {
            i.fmu.lib.fmi2SetString(i.c, [0].as_ptr(), 1, [null()].as_ptr())
        }),
        case!(SetString, "a Real's vr", REFUSED, |i, _| unsafe {
            i.fmu.lib.fmi2SetString(i.c, [i.fmu.real_vrs()[0]].as_ptr(), 1, [c"x".as_ptr()].as_ptr())
        }),
        // FMU state
        case!(GetFMUstate, "state pointer NULL", REFUSED, |i, _| unsafe { i.fmu.lib.fmi2GetFMUstate(i.c, null_mut()) }),
        case!(FreeFMUstate, "state pointer NULL", REFUSED, |i, _| unsafe {
            i.fmu.lib.fmi2FreeFMUstate(i.c, null_mut())
        }),
        case!(SerializedFMUstateSize, "size NULL", REFUSED, |i, _| with_state(i, |i, s| unsafe {
            i.fmu.lib.fmi2SerializedFMUstateSize(i.c, s, null_mut())
        })),
        case!(SerializeFMUstate, "larger buffer", VALID, |i, _| with_state(i, |i, s| {
            let mut buf = vec![0 as c_char; 1 << 16];
            unsafe { i.fmu.lib.fmi2SerializeFMUstate(i.c, s, buf.as_mut_ptr(), buf.len()) }
        })),
        case!(SerializeFMUstate, "buffer one byte short", REFUSED, |i, _| with_state(i, |i, s| {
            let (_, n) = i.serialized_size(s);
            let mut buf = vec![0 as c_char; n];
            unsafe { i.fmu.lib.fmi2SerializeFMUstate(i.c, s, buf.as_mut_ptr(), n - 1) }
        })),
        case!(SerializeFMUstate, "size 0, dangling buffer", REFUSED, |i, _| with_state(i, |i, s| unsafe {
            i.fmu.lib.fmi2SerializeFMUstate(i.c, s, dangling(), 0)
        })),
        case!(SerializeFMUstate, "buffer NULL", REFUSED, |i, _| with_state(i, |i, s| unsafe {
            i.fmu.lib.fmi2SerializeFMUstate(i.c, s, null_mut(), usize::MAX)
        })),
        case!(SerializeFMUstate, "not issued", REFUSED, |i, _| {
            let mut buf = vec![0 as c_char; 1 << 16];
            unsafe { i.fmu.lib.fmi2SerializeFMUstate(i.c, garbage_state(), buf.as_mut_ptr(), buf.len()) }
        }),
        case!(DeSerializeFMUstate, "size 0, dangling bytes", REFUSED, |i, _| unsafe {
            i.fmu.lib.fmi2DeSerializeFMUstate(i.c, dangling(), 0, &mut null_mut())
        }),
        case!(DeSerializeFMUstate, "bytes NULL", REFUSED, |i, _| unsafe {
            i.fmu.lib.fmi2DeSerializeFMUstate(i.c, null(), 64, &mut null_mut())
        }),
        case!(DeSerializeFMUstate, "state pointer NULL", REFUSED, |i, ctx| unsafe {
            let b = &ctx.step_mode_bytes;
            i.fmu.lib.fmi2DeSerializeFMUstate(i.c, b.as_ptr() as *const c_char, b.len(), null_mut())
        }),
        case!(DeSerializeFMUstate, "*state not issued", REFUSED, |i, ctx| i
            .deserialize(&ctx.step_mode_bytes, &mut garbage_state())),
        // Derivatives: where a capability flag is false, refused as not supported in every state.
        case!(GetDirectionalDerivative, "every output by every input", FINITE_INPUTS, |i, _| {
            let inputs = input_vrs(i.fmu);
            let (s, dz) = i.directional(&i.fmu.output_vrs(), &inputs, &vec![1.0; inputs.len()]);
            if s == OK {
                assert!(dz.iter().all(|x| x.is_finite()), "{}: {dz:?}", i.fmu.id);
            }
            s
        }),
        case!(GetDirectionalDerivative, "no knowns", FINITE_INPUTS, |i, _| unsafe {
            let mut dz = [f64::NAN];
            let s = i.fmu.lib.fmi2GetDirectionalDerivative(
                i.c,
                [i.fmu.output_vrs()[0]].as_ptr(),
                1,
                null(),
                0,
                null(),
                dz.as_mut_ptr(),
            );
            if s == OK {
                assert_eq!(dz[0], 0.0, "{}", i.fmu.id);
            }
            s
        }),
        case!(GetDirectionalDerivative, "NULL arrays", REFUSED, |i, _| unsafe {
            i.fmu.lib.fmi2GetDirectionalDerivative(i.c, null(), 3, null(), 3, null(), null_mut())
        }),
        case!(GetDirectionalDerivative, "unknown vr as the unknown", REFUSED, |i, _| unsafe {
            i.fmu.lib.fmi2GetDirectionalDerivative(
                i.c,
                [i.fmu.unknown_vr()].as_ptr(),
                1,
                null(),
                0,
                null(),
                [0.0].as_mut_ptr(),
            )
        }),
        case!(GetDirectionalDerivative, "an output as the known", REFUSED, |i, _| {
            let vr = [i.fmu.output_vrs()[0]];
            i.directional(&vr, &vr, &[1.0]).0
        }),
        case!(
            SetRealInputDerivatives,
            "first input, orders 1 and 2",
            VALID,
            |i, _| unsafe {
                let vr = input_vrs(i.fmu)[0];
                i.fmu.lib.fmi2SetRealInputDerivatives(i.c, [vr, vr].as_ptr(), 2, [1, 2].as_ptr(), [0.5, -2.0].as_ptr())
            },
            |f| !input_vrs(f).is_empty()
        ),
        case!(
            SetRealInputDerivatives,
            "order 3",
            REFUSED,
            |i, _| unsafe {
                let vr = input_vrs(i.fmu)[0];
                i.fmu.lib.fmi2SetRealInputDerivatives(i.c, [vr].as_ptr(), 1, [3].as_ptr(), [1.0].as_ptr())
            },
            |f| !input_vrs(f).is_empty()
        ),
        case!(
            SetRealInputDerivatives,
            "derivative NaN",
            REFUSED,
            |i, _| unsafe {
                let vr = input_vrs(i.fmu)[0];
                i.fmu.lib.fmi2SetRealInputDerivatives(i.c, [vr].as_ptr(), 1, [1].as_ptr(), [f64::NAN].as_ptr())
            },
            |f| !input_vrs(f).is_empty()
        ),
        case!(SetRealInputDerivatives, "an output's vr", REFUSED, |i, _| unsafe {
            let vr = i.fmu.output_vrs()[0];
            i.fmu.lib.fmi2SetRealInputDerivatives(i.c, [vr].as_ptr(), 1, [1].as_ptr(), [1.0].as_ptr())
        }),
        case!(SetRealInputDerivatives, "NULL arrays", REFUSED, |i, _| unsafe {
            i.fmu.lib.fmi2SetRealInputDerivatives(i.c, null(), 5, null(), null())
        }),
        case!(GetRealOutputDerivatives, "unknown value reference, order 1", REFUSED, |i, _| unsafe {
            i.fmu.lib.fmi2GetRealOutputDerivatives(
                i.c,
                [i.fmu.unknown_vr()].as_ptr(),
                1,
                [1].as_ptr(),
                [0.0].as_mut_ptr(),
            )
        }),
        case!(GetRealOutputDerivatives, "NULL arrays", REFUSED, |i, _| unsafe {
            i.fmu.lib.fmi2GetRealOutputDerivatives(i.c, null(), 5, null(), null_mut())
        }),
        // Where maxOutputDerivativeOrder > 0 (else refused as not supported, like the above).
        case!(GetRealOutputDerivatives, "first output, order 1", FINITE_INPUTS, |i, _| unsafe {
            let mut v = [f64::NAN];
            let s = i.fmu.lib.fmi2GetRealOutputDerivatives(
                i.c,
                [i.fmu.output_vrs()[0]].as_ptr(),
                1,
                [1].as_ptr(),
                v.as_mut_ptr(),
            );
            if s == OK {
                assert!(v[0].is_finite(), "{}: {v:?}", i.fmu.id);
            }
            s
        }),
        case!(GetRealOutputDerivatives, "order above maxOutputDerivativeOrder", REFUSED, |i, _| unsafe {
            let max = i.fmu.md.co_simulation.as_ref().and_then(|c| c.max_output_derivative_order).unwrap_or(0) as i32;
            i.fmu.lib.fmi2GetRealOutputDerivatives(
                i.c,
                [i.fmu.output_vrs()[0]].as_ptr(),
                1,
                [max + 1].as_ptr(),
                [0.0].as_mut_ptr(),
            )
        }),
        case!(GetRealOutputDerivatives, "order 0", REFUSED, |i, _| unsafe {
            i.fmu.lib.fmi2GetRealOutputDerivatives(
                i.c,
                [i.fmu.output_vrs()[0]].as_ptr(),
                1,
                [0].as_ptr(),
                [0.0].as_mut_ptr(),
            )
        }),
        case!(GetRealOutputDerivatives, "first output, order 1, value NULL", REFUSED, |i, _| unsafe {
            i.fmu.lib.fmi2GetRealOutputDerivatives(i.c, [i.fmu.output_vrs()[0]].as_ptr(), 1, [1].as_ptr(), null_mut())
        }),
        case!(CancelStep, "", UNSUPPORTED, |i, _| unsafe { i.fmu.lib.fmi2CancelStep(i.c) }),
        // fmi2DoStep
        case!(DoStep, "valid", VALID, |i, _| {
            let (t, h) = (i.t, i.fmu.step_size());
            let s = i.do_step(t, h);
            if s == OK {
                let (g, v) = i.get_real(&i.fmu.output_vrs());
                assert_eq!(g, OK);
                assert!(v.iter().all(|x| x.is_finite()), "{}: {v:?}", i.fmu.id);
            }
            s
        }),
        case!(DoStep, "h = 0", REFUSED, |i, _| {
            let t = i.t;
            i.do_step(t, 0.0)
        }),
        case!(DoStep, "h = -1", REFUSED, |i, _| {
            let t = i.t;
            i.do_step(t, -1.0)
        }),
        case!(DoStep, "h = NaN", REFUSED, |i, _| {
            let t = i.t;
            i.do_step(t, f64::NAN)
        }),
        case!(DoStep, "h = +Inf", REFUSED, |i, _| {
            let t = i.t;
            i.do_step(t, f64::INFINITY)
        }),
        case!(DoStep, "t ahead of the FMU", REFUSED, |i, _| {
            let t = i.t + 1.0;
            i.do_step(t, 1e-4)
        }),
        case!(DoStep, "t = NaN", REFUSED, |i, _| i.do_step(f64::NAN, 1e-4)),
        case!(DoStep, "t = -Inf", REFUSED, |i, _| i.do_step(f64::NEG_INFINITY, 1e-4)),
        // Status queries
        case!(GetStatus, "fmi2DoStepStatus", UNAVAILABLE, |i, _| unsafe {
            i.fmu.lib.fmi2GetStatus(i.c, DO_STEP_STATUS, &mut 0)
        }),
        case!(GetStatus, "unknown kind 12345", UNAVAILABLE, |i, _| unsafe {
            i.fmu.lib.fmi2GetStatus(i.c, 12345, &mut 0)
        }),
        case!(GetStatus, "value NULL", REFUSED, |i, _| unsafe {
            i.fmu.lib.fmi2GetStatus(i.c, DO_STEP_STATUS, null_mut())
        }),
        case!(GetRealStatus, "fmi2LastSuccessfulTime", VALID, |i, _| {
            let (s, t) = i.real_status(LAST_SUCCESSFUL_TIME);
            if s == OK {
                assert_eq!(t, i.t, "{}: fmi2LastSuccessfulTime", i.fmu.id);
            }
            s
        }),
        case!(GetRealStatus, "fmi2Terminated (not a Real)", UNAVAILABLE, |i, _| i.real_status(TERMINATED).0),
        case!(GetRealStatus, "unknown kind u32::MAX", UNAVAILABLE, |i, _| i.real_status(u32::MAX as _).0),
        case!(GetRealStatus, "value NULL", REFUSED, |i, _| unsafe {
            i.fmu.lib.fmi2GetRealStatus(i.c, LAST_SUCCESSFUL_TIME, null_mut())
        }),
        case!(GetIntegerStatus, "fmi2DoStepStatus", UNAVAILABLE, |i, _| unsafe {
            i.fmu.lib.fmi2GetIntegerStatus(i.c, DO_STEP_STATUS, &mut 0)
        }),
        case!(GetIntegerStatus, "value NULL", REFUSED, |i, _| unsafe {
            i.fmu.lib.fmi2GetIntegerStatus(i.c, DO_STEP_STATUS, null_mut())
        }),
        case!(GetBooleanStatus, "fmi2Terminated", VALID, |i, _| {
            let (s, v) = i.boolean_status(TERMINATED);
            if s == OK {
                assert_eq!(v, 0, "{}: fmi2Terminated", i.fmu.id);
            }
            s
        }),
        case!(GetBooleanStatus, "fmi2LastSuccessfulTime (not a Boolean)", UNAVAILABLE, |i, _| i
            .boolean_status(LAST_SUCCESSFUL_TIME)
            .0),
        case!(GetBooleanStatus, "value NULL", REFUSED, |i, _| unsafe {
            i.fmu.lib.fmi2GetBooleanStatus(i.c, TERMINATED, null_mut())
        }),
        case!(GetStringStatus, "fmi2PendingStatus", UNAVAILABLE, |i, _| unsafe {
            i.fmu.lib.fmi2GetStringStatus(i.c, PENDING_STATUS, &mut null())
        }),
        case!(GetStringStatus, "value NULL", REFUSED, |i, _| unsafe {
            i.fmu.lib.fmi2GetStringStatus(i.c, PENDING_STATUS, null_mut())
        }),
        // Model Exchange's functions on a Co-Simulation instance: their rows have no
        // Co-Simulation state, so each is refused in every state and changes nothing.
        case!(EnterEventMode, "co-simulation instance", VALID, |i, _| unsafe { i.fmu.lib.fmi2EnterEventMode(i.c) }),
        case!(NewDiscreteStates, "co-simulation instance", VALID, |i, _| unsafe {
            let mut info = std::mem::zeroed();
            i.fmu.lib.fmi2NewDiscreteStates(i.c, &mut info)
        }),
        case!(EnterContinuousTimeMode, "co-simulation instance", VALID, |i, _| unsafe {
            i.fmu.lib.fmi2EnterContinuousTimeMode(i.c)
        }),
        case!(CompletedIntegratorStep, "co-simulation instance", VALID, |i, _| unsafe {
            i.fmu.lib.fmi2CompletedIntegratorStep(i.c, 1, &mut 0, &mut 0)
        }),
        case!(SetTime, "co-simulation instance", VALID, |i, _| unsafe { i.fmu.lib.fmi2SetTime(i.c, 0.0) }),
        case!(SetContinuousStates, "co-simulation instance", VALID, |i, _| unsafe {
            i.fmu.lib.fmi2SetContinuousStates(i.c, [0.0].as_ptr(), 0)
        }),
        case!(GetEventIndicators, "co-simulation instance", VALID, |i, _| unsafe {
            i.fmu.lib.fmi2GetEventIndicators(i.c, [0.0].as_mut_ptr(), 0)
        }),
        case!(GetContinuousStates, "co-simulation instance", VALID, |i, _| unsafe {
            i.fmu.lib.fmi2GetContinuousStates(i.c, [0.0].as_mut_ptr(), 0)
        }),
        case!(GetDerivatives, "co-simulation instance", VALID, |i, _| unsafe {
            i.fmu.lib.fmi2GetDerivatives(i.c, [0.0].as_mut_ptr(), 0)
        }),
        case!(GetNominalsOfContinuousStates, "co-simulation instance", VALID, |i, _| unsafe {
            i.fmu.lib.fmi2GetNominalsOfContinuousStates(i.c, [0.0].as_mut_ptr(), 0)
        }),
    ]
}

impl Matrix for Fmu {
    type Row = State;
    fn rows(_: &Fmu) -> Vec<State> {
        REACHABLE.to_vec()
    }
    fn state_of(row: State) -> State {
        row
    }
    fn drive_row(inst: &mut Instance, row: State) {
        drive(inst, row)
    }
    fn machine(row: State) -> String {
        format!("{row:?}")
    }
    fn table() -> &'static [(&'static str, fmi_export::ffi::States)] {
        ALLOWED_STATES
    }
    fn capability_allows(fmu: &Fmu, func: &str) -> bool {
        match func.strip_prefix("fmi2").unwrap_or(func) {
            "GetDirectionalDerivative" => fmu.cap(|c| c.provides_directional_derivative),
            "SetRealInputDerivatives" => fmu.cap(|c| c.can_interpolate_inputs),
            "GetRealOutputDerivatives" => {
                fmu.md.co_simulation.as_ref().and_then(|c| c.max_output_derivative_order).unwrap_or(0) > 0
            }
            "GetFMUstate" | "SetFMUstate" | "FreeFMUstate" => fmu.cap(|c| c.can_get_and_set_fmu_state),
            "SerializedFMUstateSize" | "SerializeFMUstate" | "DeSerializeFMUstate" => {
                fmu.cap(|c| c.can_serialize_fmu_state)
            }
            _ => true,
        }
    }
    fn cases() -> Vec<Case<Fmu>> {
        fmi2_cases()
    }
    const WITHOUT_CASES: &'static [&'static str] = &["fmi2FreeInstance", "fmi2GetTypesPlatform", "fmi2GetVersion"];
    fn nan_input_row(fmu: &Fmu, row: State) -> bool {
        row == Error && !input_vrs(fmu).is_empty()
    }
    type Reference = ();
    fn reference(_: &Fmu, _: State) {}
    /// The serialized FMU state: a refused call changes nothing.
    type Before = Vec<u8>;
    fn before(inst: &Instance) -> Vec<u8> {
        inst.snapshot_bytes()
    }
    fn unchanged(inst: &Instance, _: State, _: &(), before: &Vec<u8>) -> Result<(), String> {
        if inst.snapshot_bytes() == *before {
            Ok(())
        } else {
            Err("the FMU state".into())
        }
    }
    fn every_state_cases(fmu: &Fmu, inst: Instance) -> usize {
        let p = unsafe { std::ffi::CStr::from_ptr(fmu.lib.fmi2GetTypesPlatform()) };
        let v = unsafe { std::ffi::CStr::from_ptr(fmu.lib.fmi2GetVersion()) };
        assert_eq!((p.to_str().unwrap(), v.to_str().unwrap()), ("default", "2.0"));
        inst.free();
        3
    }
    fn instantiate_cases(fmu: &Fmu, failures: &mut Vec<String>) -> usize {
        let mut n = 0;
        // fmi2Instantiate in start/end, with each kind of argument.
        for (what, name, kind, guid_ok, with_logger, ok) in [
            ("valid", c"m".as_ptr(), CO_SIMULATION, true, true, true),
            ("model exchange", c"m".as_ptr(), MODEL_EXCHANGE, true, true, fmu.md.model_exchange.is_some()),
            ("model exchange, wrong GUID", c"m".as_ptr(), MODEL_EXCHANGE, false, true, false),
            ("unknown fmuType 7", c"m".as_ptr(), 7, true, true, false),
            ("wrong GUID", c"m".as_ptr(), CO_SIMULATION, false, true, false),
            ("empty name", c"".as_ptr(), CO_SIMULATION, true, true, false),
            ("NULL name", null(), CO_SIMULATION, true, true, false),
            ("no logger", c"m".as_ptr(), CO_SIMULATION, true, false, false),
        ] {
            let sink = Box::new(LogSink::default());
            let mut cb = callbacks(&*sink);
            if !with_logger {
                cb.logger = None;
            }
            let guid = if guid_ok { fmu.guid.as_ptr() } else { c"{wrong}".as_ptr() };
            let c = unsafe { fmu.lib.fmi2Instantiate(name, kind, guid, null(), &*cb, 0, 0) };
            if c.is_null() == ok {
                failures.push(format!("{}: fmi2Instantiate({what}) returned {c:?}", fmu.id));
            }
            if !c.is_null() {
                unsafe { fmu.lib.fmi2FreeInstance(c) };
            }
            n += 1;
        }
        let c =
            unsafe { fmu.lib.fmi2Instantiate(c"m".as_ptr(), CO_SIMULATION, fmu.guid.as_ptr(), null(), null(), 0, 0) };
        assert!(c.is_null(), "{}: fmi2Instantiate without callbacks", fmu.id);
        n + 1
    }
}

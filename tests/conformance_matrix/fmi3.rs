//! The FMI 3.0 cases of the state x function matrix (`conformance_matrix.rs`). After every
//! fmi3Error the instance must behave as in Terminated, and a refused call must change nothing
//! else: every value reads as on a twin refused by a call that touches nothing.

use super::common::fmi3::*;
use super::common::random::garbage_state;
use super::common::*;
use super::{always, with_state, Case, Expect, Matrix};
use std::ptr::{null, null_mut};
use State3::*;

const VALID: Expect<State3> = Expect::VALID;
const REFUSED: Expect<State3> = Expect::REFUSED;
const UNSUPPORTED: Expect<State3> = Expect::UNSUPPORTED;
const fn to(s: State3) -> Expect<State3> {
    Expect::to(s)
}
const fn valid_in(states: &'static [State3]) -> Expect<State3> {
    Expect::valid_in(states)
}

fn dangling<T>() -> *mut T {
    std::ptr::NonNull::dangling().as_ptr()
}

/// The first variable of type `ty` that `which` picks.
fn first(fmu: &Fmu3, ty: &str, which: fn(&Var) -> bool) -> Option<u32> {
    fmu.vars.iter().find(|v| which(v) && v.type_name == ty).map(|v| v.vr)
}
fn input(fmu: &Fmu3) -> Option<u32> {
    first(fmu, "Float64", Var::is_input)
}
fn float64(fmu: &Fmu3) -> u32 {
    fmu.output_vrs()[0]
}
fn start_of(fmu: &Fmu3, vr: u32) -> f64 {
    fmu.by_vr(vr, Ty::Real).unwrap().start_real().unwrap_or(0.0)
}
fn is_output(v: &Var) -> bool {
    v.causality == Causality::Output
}
fn is_independent(v: &Var) -> bool {
    v.causality == Causality::Independent
}

fn do_step(i: &mut Instance3, t: f64, h: f64) -> fmi3Status {
    i.do_step(t, h).status
}

/// Cases of a value type the FMUs have no variables of: n = 0 is fine, any value reference
/// (here a Float64's) is not.
macro_rules! absent_type {
    ($get:ident, $set:ident, $zero:expr) => {
        [
            Case::<Fmu3> {
                func: stringify!($get),
                what: "n = 0",
                expect: VALID,
                call: |i, _| unsafe { i.lib().$get(i.c, null(), 0, null_mut(), 0) },
                applies: always,
            },
            Case::<Fmu3> {
                func: stringify!($get),
                what: "a Float64's vr",
                expect: REFUSED,
                call: |i, _| unsafe { i.lib().$get(i.c, [float64(i.fmu)].as_ptr(), 1, [$zero].as_mut_ptr(), 1) },
                applies: always,
            },
            Case::<Fmu3> {
                func: stringify!($set),
                what: "n = 0",
                expect: VALID,
                call: |i, _| unsafe { i.lib().$set(i.c, null(), 0, null(), 0) },
                applies: always,
            },
            Case::<Fmu3> {
                func: stringify!($set),
                what: "a Float64's vr",
                expect: REFUSED,
                call: |i, _| unsafe { i.lib().$set(i.c, [float64(i.fmu)].as_ptr(), 1, [$zero].as_ptr(), 1) },
                applies: always,
            },
        ]
    };
}

/// Cases of a function our FMUs refuse in every state, called with plausible arguments.
macro_rules! refused {
    ($vr:ident; $($func:ident($($arg:expr),*);)*) => {
        vec![$(Case::<Fmu3> {
            func: stringify!($func),
            what: "refused in every state",
            expect: UNSUPPORTED,
            call: |i, _| unsafe {
                let $vr = [float64(i.fmu)];
                let _ = $vr;
                i.lib().$func(i.c $(, $arg)*)
            },
            applies: always,
        }),*]
    };
}

fn fmi3_cases() -> Vec<Case<Fmu3>> {
    macro_rules! case {
        ($f:ident, $what:expr, $e:expr, $call:expr) => {
            Case::<Fmu3> { func: stringify!($f), what: $what, expect: $e, call: $call, applies: always }
        };
        ($f:ident, $what:expr, $e:expr, $call:expr, $applies:expr) => {
            Case::<Fmu3> { func: stringify!($f), what: $what, expect: $e, call: $call, applies: $applies }
        };
    }
    let mut cases = vec![
        // fmi3SetDebugLogging
        case!(fmi3SetDebugLogging, "all categories on", VALID, |i, _| i.set_debug_logging(true, &[])),
        case!(fmi3SetDebugLogging, "known categories", VALID, |i, _| {
            let cats: Vec<&str> = i.fmu.md.log_categories.iter().take(2).map(String::as_str).collect();
            i.set_debug_logging(true, &cats)
        }),
        case!(fmi3SetDebugLogging, "all off", VALID, |i, _| i.set_debug_logging(false, &[])),
        case!(fmi3SetDebugLogging, "unknown category", REFUSED, |i, _| i.set_debug_logging(true, &["logBogus"])),
        case!(fmi3SetDebugLogging, "categories NULL, n = 3", REFUSED, |i, _| unsafe {
            i.lib().fmi3SetDebugLogging(i.c, true, 3, null())
        }),
        case!(fmi3SetDebugLogging, "a NULL category", REFUSED, |i, _| unsafe {
            i.lib().fmi3SetDebugLogging(i.c, true, 2, [c"logAll".as_ptr(), null()].as_ptr())
        }),
        case!(fmi3SetDebugLogging, "invalid UTF-8 category", REFUSED, |i, _| unsafe {
            i.lib().fmi3SetDebugLogging(i.c, true, 1, [c"\xff\xfe".as_ptr()].as_ptr())
        }),
        // Mode changes
        // Without eventModeUsed: "This function must not be called, if fmi3InstantiateCoSimulation
        // signaled eventModeUsed = fmi3False".
        case!(fmi3EnterEventMode, "eventModeUsed = false", UNSUPPORTED, |i, _| i.enter_event_mode()),
        case!(fmi3EnterStepMode, "", to(StepMode), |i, _| i.enter_step_mode()),
        case!(fmi3UpdateDiscreteStates, "", VALID, |i, _| unsafe {
            let mut f = [true; 5];
            let [a, b, c, d, e] = &mut f;
            i.lib().fmi3UpdateDiscreteStates(i.c, a, b, c, d, e, &mut 0.0)
        }),
        // fmi3GetFloat64
        case!(fmi3GetFloat64, "the independent variable", VALID, |i, _| {
            let vr = first(i.fmu, "Float64", is_independent).expect("an independent variable");
            let (s, v) = i.get_f64(&[vr]);
            if s == OK {
                assert_eq!(v[0], i.t, "{}: time", i.fmu.id);
            }
            s
        }),
        case!(fmi3GetFloat64, "n = 0, NULL arrays", VALID, |i, _| unsafe {
            i.lib().fmi3GetFloat64(i.c, null(), 0, null_mut(), 0)
        }),
        case!(fmi3GetFloat64, "n = 0, dangling arrays", VALID, |i, _| unsafe {
            i.lib().fmi3GetFloat64(i.c, dangling(), 0, dangling(), 0)
        }),
        case!(fmi3GetFloat64, "n = 100000, valid buffers", VALID, |i, _| {
            let vrs = vec![float64(i.fmu); 100_000];
            i.get_f64(&vrs).0
        }),
        case!(fmi3GetFloat64, "vr NULL", REFUSED, |i, _| unsafe {
            i.lib().fmi3GetFloat64(i.c, null(), 1, [0.0].as_mut_ptr(), 1)
        }),
        case!(fmi3GetFloat64, "values NULL", REFUSED, |i, _| unsafe {
            i.lib().fmi3GetFloat64(i.c, [float64(i.fmu)].as_ptr(), 1, null_mut(), 1)
        }),
        case!(fmi3GetFloat64, "nValues 0 for 1 vr", REFUSED, |i, _| unsafe {
            i.lib().fmi3GetFloat64(i.c, [float64(i.fmu)].as_ptr(), 1, [0.0].as_mut_ptr(), 0)
        }),
        case!(fmi3GetFloat64, "nValues 2 for 1 vr", REFUSED, |i, _| unsafe {
            i.lib().fmi3GetFloat64(i.c, [float64(i.fmu)].as_ptr(), 1, [0.0; 2].as_mut_ptr(), 2)
        }),
        case!(fmi3GetFloat64, "unknown vr", REFUSED, |i, _| i.get_f64(&[i.fmu.unknown_vr()]).0),
        case!(fmi3GetFloat64, "vr u32::MAX", REFUSED, |i, _| i.get_f64(&[u32::MAX]).0),
        case!(
            fmi3GetFloat64,
            "a Boolean's vr",
            REFUSED,
            |i, _| i.get_f64(&[first(i.fmu, "Boolean", always_var).unwrap()]).0,
            |f| first(f, "Boolean", always_var).is_some()
        ),
        case!(fmi3GetFloat64, "n = 100000 unknown vrs", REFUSED, |i, _| i.get_f64(&vec![u32::MAX - 1; 100_000]).0),
        // fmi3SetFloat64, per causality and variability
        case!(
            fmi3SetFloat64,
            "input = start",
            VALID,
            |i, _| {
                let vr = input(i.fmu).unwrap();
                i.set_f64(&[vr], &[start_of(i.fmu, vr)])
            },
            |f| input(f).is_some()
        ),
        case!(
            fmi3SetFloat64,
            "input = NaN (refused at the next doStep)",
            VALID,
            |i, _| i.set_f64(&[input(i.fmu).unwrap()], &[f64::NAN]),
            |f| input(f).is_some()
        ),
        case!(
            fmi3SetFloat64,
            "input = +Inf",
            VALID,
            |i, _| i.set_f64(&[input(i.fmu).unwrap()], &[f64::INFINITY]),
            |f| input(f).is_some()
        ),
        case!(
            fmi3SetFloat64,
            "fixed parameter = start",
            valid_in(&[Instantiated, InitializationMode]),
            |i, _| {
                let vr = first(i.fmu, "Float64", Var::is_fixed_parameter).unwrap();
                i.set_f64(&[vr], &[start_of(i.fmu, vr)])
            },
            |f| first(f, "Float64", Var::is_fixed_parameter).is_some()
        ),
        case!(
            fmi3SetFloat64,
            "tunable parameter = start",
            VALID,
            |i, _| {
                let vr = first(i.fmu, "Float64", Var::is_tunable_parameter).unwrap();
                i.set_f64(&[vr], &[start_of(i.fmu, vr)])
            },
            |f| first(f, "Float64", Var::is_tunable_parameter).is_some()
        ),
        case!(fmi3SetFloat64, "output", REFUSED, |i, _| i.set_f64(&[float64(i.fmu)], &[0.0])),
        case!(fmi3SetFloat64, "the independent variable", REFUSED, |i, _| i
            .set_f64(&[first(i.fmu, "Float64", is_independent).unwrap()], &[0.0])),
        case!(fmi3SetFloat64, "n = 0, dangling arrays", VALID, |i, _| unsafe {
            i.lib().fmi3SetFloat64(i.c, dangling(), 0, dangling(), 0)
        }),
        case!(fmi3SetFloat64, "unknown vr", REFUSED, |i, _| i.set_f64(&[i.fmu.unknown_vr()], &[1.0])),
        case!(fmi3SetFloat64, "vr NULL", REFUSED, |i, _| unsafe {
            i.lib().fmi3SetFloat64(i.c, null(), 2, [1.0, 2.0].as_ptr(), 2)
        }),
        case!(fmi3SetFloat64, "values NULL", REFUSED, |i, _| unsafe {
            i.lib().fmi3SetFloat64(i.c, [float64(i.fmu)].as_ptr(), 1, null(), 1)
        }),
        case!(
            fmi3SetFloat64,
            "nValues 2 for 1 input",
            REFUSED,
            |i, _| unsafe {
                let vr = input(i.fmu).unwrap();
                i.lib().fmi3SetFloat64(i.c, [vr].as_ptr(), 1, [start_of(i.fmu, vr); 2].as_ptr(), 2)
            },
            |f| input(f).is_some()
        ),
        case!(
            fmi3SetFloat64,
            "an input and an unknown vr",
            REFUSED,
            |i, _| {
                let vr = input(i.fmu).unwrap();
                i.set_f64(&[vr, i.fmu.unknown_vr()], &[start_of(i.fmu, vr) + 1.0, 0.0])
            },
            |f| input(f).is_some()
        ),
        // Boolean and String variables (Boolean outputs, a String parameter)
        case!(
            fmi3GetBoolean,
            "a Boolean output",
            VALID,
            |i, _| unsafe {
                let vr = first(i.fmu, "Boolean", is_output).unwrap();
                i.lib().fmi3GetBoolean(i.c, [vr].as_ptr(), 1, [false].as_mut_ptr(), 1)
            },
            |f| first(f, "Boolean", is_output).is_some()
        ),
        case!(
            fmi3SetBoolean,
            "a Boolean output",
            REFUSED,
            |i, _| unsafe {
                let vr = first(i.fmu, "Boolean", is_output).unwrap();
                i.lib().fmi3SetBoolean(i.c, [vr].as_ptr(), 1, [true].as_ptr(), 1)
            },
            |f| first(f, "Boolean", is_output).is_some()
        ),
        case!(fmi3GetBoolean, "values NULL", REFUSED, |i, _| unsafe {
            i.lib().fmi3GetBoolean(i.c, [0].as_ptr(), 1, null_mut(), 1)
        }),
        case!(
            fmi3GetString,
            "a String parameter",
            VALID,
            |i, _| unsafe {
                let vr = first(i.fmu, "String", Var::is_parameter).unwrap();
                let mut v = [null()];
                let s = i.lib().fmi3GetString(i.c, [vr].as_ptr(), 1, v.as_mut_ptr(), 1);
                if s == OK {
                    let text = std::ffi::CStr::from_ptr(v[0]).to_str().unwrap();
                    let start = i.fmu.vars.iter().find(|x| x.vr == vr).unwrap().start.clone();
                    assert_eq!(Some(text.to_string()), start, "{}", i.fmu.id);
                }
                s
            },
            |f| first(f, "String", Var::is_parameter).is_some()
        ),
        case!(
            fmi3SetString,
            "a String parameter = start",
            valid_in(&[Instantiated, InitializationMode]),
            |i, _| unsafe {
                let v = i.fmu.vars.iter().find(|v| v.type_name == "String" && v.is_parameter()).unwrap();
                let text = std::ffi::CString::new(v.start.clone().unwrap()).unwrap();
                i.lib().fmi3SetString(i.c, [v.vr].as_ptr(), 1, [text.as_ptr()].as_ptr(), 1)
            },
            |f| first(f, "String", Var::is_parameter).is_some()
        ),
        case!(fmi3SetString, "a NULL string", REFUSED, |i, _| unsafe {
            i.lib().fmi3SetString(i.c, [0].as_ptr(), 1, [null()].as_ptr(), 1)
        }),
        case!(fmi3GetString, "a Float64's vr", REFUSED, |i, _| unsafe {
            i.lib().fmi3GetString(i.c, [float64(i.fmu)].as_ptr(), 1, [null()].as_mut_ptr(), 1)
        }),
        case!(fmi3GetInt32, "n = 0", VALID, |i, _| unsafe { i.lib().fmi3GetInt32(i.c, null(), 0, null_mut(), 0) }),
        case!(fmi3GetInt32, "a Float64's vr", REFUSED, |i, _| unsafe {
            i.lib().fmi3GetInt32(i.c, [float64(i.fmu)].as_ptr(), 1, [0].as_mut_ptr(), 1)
        }),
        case!(fmi3SetInt32, "unknown vr", REFUSED, |i, _| unsafe {
            i.lib().fmi3SetInt32(i.c, [u32::MAX].as_ptr(), 1, [1].as_ptr(), 1)
        }),
        case!(fmi3GetBinary, "n = 0", VALID, |i, _| unsafe {
            i.lib().fmi3GetBinary(i.c, null(), 0, null_mut(), null_mut(), 0)
        }),
        case!(fmi3GetBinary, "a Float64's vr", REFUSED, |i, _| unsafe {
            i.lib().fmi3GetBinary(i.c, [float64(i.fmu)].as_ptr(), 1, [0].as_mut_ptr(), [null()].as_mut_ptr(), 1)
        }),
        case!(fmi3SetBinary, "n = 0", VALID, |i, _| unsafe {
            i.lib().fmi3SetBinary(i.c, null(), 0, null(), null(), 0)
        }),
        case!(fmi3SetBinary, "a Float64's vr", REFUSED, |i, _| unsafe {
            i.lib().fmi3SetBinary(i.c, [float64(i.fmu)].as_ptr(), 1, [1].as_ptr(), [[7u8].as_ptr()].as_ptr(), 1)
        }),
        // FMU state
        case!(fmi3GetFMUState, "state pointer NULL", REFUSED, |i, _| unsafe {
            i.lib().fmi3GetFMUState(i.c, null_mut())
        }),
        case!(fmi3FreeFMUState, "state pointer NULL", REFUSED, |i, _| unsafe {
            i.lib().fmi3FreeFMUState(i.c, null_mut())
        }),
        case!(fmi3SerializedFMUStateSize, "size NULL", REFUSED, |i, _| with_state(i, |i, s| unsafe {
            i.lib().fmi3SerializedFMUStateSize(i.c, s, null_mut())
        })),
        case!(fmi3SerializeFMUState, "buffer one byte short", REFUSED, |i, _| with_state(i, |i, s| {
            let (_, n) = i.serialized_size(s);
            let mut buf = vec![0u8; n];
            unsafe { i.lib().fmi3SerializeFMUState(i.c, s, buf.as_mut_ptr(), n - 1) }
        })),
        case!(fmi3SerializeFMUState, "buffer NULL", REFUSED, |i, _| with_state(i, |i, s| unsafe {
            i.lib().fmi3SerializeFMUState(i.c, s, null_mut(), usize::MAX)
        })),
        case!(fmi3SerializeFMUState, "not issued", REFUSED, |i, _| {
            let mut buf = vec![0u8; 1 << 16];
            unsafe { i.lib().fmi3SerializeFMUState(i.c, garbage_state(), buf.as_mut_ptr(), buf.len()) }
        }),
        case!(fmi3DeserializeFMUState, "bytes NULL", REFUSED, |i, _| unsafe {
            i.lib().fmi3DeserializeFMUState(i.c, null(), 64, &mut null_mut())
        }),
        case!(fmi3DeserializeFMUState, "state pointer NULL", REFUSED, |i, ctx| unsafe {
            let b = &ctx.step_mode_bytes;
            i.lib().fmi3DeserializeFMUState(i.c, b.as_ptr(), b.len(), null_mut())
        }),
        // fmi3GetOutputDerivatives: where maxOutputDerivativeOrder > 0 (else "not supported")
        case!(fmi3GetOutputDerivatives, "first output, order 1", VALID, |i, _| unsafe {
            let mut v = [f64::NAN];
            let s =
                i.lib().fmi3GetOutputDerivatives(i.c, [float64(i.fmu)].as_ptr(), 1, [1].as_ptr(), v.as_mut_ptr(), 1);
            if s == OK {
                assert!(v[0].is_finite(), "{}: {v:?}", i.fmu.id);
            }
            s
        }),
        case!(fmi3GetOutputDerivatives, "order above maxOutputDerivativeOrder", REFUSED, |i, _| unsafe {
            let max = i.fmu.max_output_derivative_order() as i32;
            i.lib().fmi3GetOutputDerivatives(
                i.c,
                [float64(i.fmu)].as_ptr(),
                1,
                [max + 1].as_ptr(),
                [0.0].as_mut_ptr(),
                1,
            )
        }),
        case!(fmi3GetOutputDerivatives, "order 0", REFUSED, |i, _| unsafe {
            i.lib().fmi3GetOutputDerivatives(i.c, [float64(i.fmu)].as_ptr(), 1, [0].as_ptr(), [0.0].as_mut_ptr(), 1)
        }),
        case!(fmi3GetOutputDerivatives, "values NULL", REFUSED, |i, _| unsafe {
            i.lib().fmi3GetOutputDerivatives(i.c, [float64(i.fmu)].as_ptr(), 1, [1].as_ptr(), null_mut(), 1)
        }),
        case!(fmi3GetOutputDerivatives, "nValues 2 for 1 vr", REFUSED, |i, _| unsafe {
            i.lib().fmi3GetOutputDerivatives(i.c, [float64(i.fmu)].as_ptr(), 1, [1].as_ptr(), [0.0; 2].as_mut_ptr(), 2)
        }),
        // fmi3GetDirectionalDerivative: where providesDirectionalDerivatives (else "not supported")
        case!(
            fmi3GetDirectionalDerivative,
            "d output / d input",
            VALID,
            |i, _| unsafe {
                let (u, k) = ([float64(i.fmu)], [input(i.fmu).unwrap()]);
                let mut v = [f64::NAN];
                let s = i.lib().fmi3GetDirectionalDerivative(
                    i.c,
                    u.as_ptr(),
                    1,
                    k.as_ptr(),
                    1,
                    [1.0].as_ptr(),
                    1,
                    v.as_mut_ptr(),
                    1,
                );
                if s == OK {
                    assert!(v[0].is_finite(), "{}: {v:?}", i.fmu.id);
                }
                s
            },
            |f| input(f).is_some()
        ),
        case!(
            fmi3GetDirectionalDerivative,
            "nSeed 2 for 1 known",
            REFUSED,
            |i, _| unsafe {
                let (u, k) = ([float64(i.fmu)], [input(i.fmu).unwrap()]);
                i.lib().fmi3GetDirectionalDerivative(
                    i.c,
                    u.as_ptr(),
                    1,
                    k.as_ptr(),
                    1,
                    [1.0; 2].as_ptr(),
                    2,
                    [0.0].as_mut_ptr(),
                    1,
                )
            },
            |f| input(f).is_some()
        ),
        case!(fmi3GetDirectionalDerivative, "unknown vr", REFUSED, |i, _| unsafe {
            let u = [i.fmu.unknown_vr()];
            i.lib().fmi3GetDirectionalDerivative(
                i.c,
                u.as_ptr(),
                1,
                u.as_ptr(),
                1,
                [1.0].as_ptr(),
                1,
                [0.0].as_mut_ptr(),
                1,
            )
        }),
        case!(fmi3GetDirectionalDerivative, "NULL arrays", REFUSED, |i, _| unsafe {
            i.lib().fmi3GetDirectionalDerivative(i.c, null(), 3, null(), 3, null(), 3, null_mut(), 3)
        }),
        // fmi3DoStep
        case!(fmi3DoStep, "valid", VALID, |i, _| {
            let (t, h) = (i.t, i.fmu.step_size());
            let out = i.do_step(t, h);
            if out.status == OK {
                assert_eq!(out.last_successful_time, t + h, "{}: lastSuccessfulTime", i.fmu.id);
                let flags = (out.event_handling_needed, out.terminate_simulation, out.early_return);
                assert_eq!(flags, (false, false, false), "{}: {out:?}", i.fmu.id);
                let v = i.f64s(&i.fmu.output_vrs());
                assert!(v.iter().all(|x| x.is_finite()), "{}: {v:?}", i.fmu.id);
            }
            out.status
        }),
        case!(fmi3DoStep, "h = 0", REFUSED, |i, _| do_step(i, i.t, 0.0)),
        case!(fmi3DoStep, "h = -1", REFUSED, |i, _| do_step(i, i.t, -1.0)),
        case!(fmi3DoStep, "h = NaN", REFUSED, |i, _| do_step(i, i.t, f64::NAN)),
        case!(fmi3DoStep, "h = +Inf", REFUSED, |i, _| do_step(i, i.t, f64::INFINITY)),
        case!(fmi3DoStep, "t ahead of the FMU", REFUSED, |i, _| do_step(i, i.t + 1.0, 1e-4)),
        case!(fmi3DoStep, "t = NaN", REFUSED, |i, _| do_step(i, f64::NAN, 1e-4)),
        case!(fmi3DoStep, "t = -Inf", REFUSED, |i, _| do_step(i, f64::NEG_INFINITY, 1e-4)),
        case!(fmi3DoStep, "out-arguments NULL", REFUSED, |i, _| unsafe {
            i.lib().fmi3DoStep(i.c, i.t, i.fmu.step_size(), true, null_mut(), null_mut(), null_mut(), null_mut())
        }),
    ];
    cases.extend(absent_type!(fmi3GetFloat32, fmi3SetFloat32, 0.0f32));
    cases.extend(absent_type!(fmi3GetInt8, fmi3SetInt8, 0i8));
    cases.extend(absent_type!(fmi3GetUInt8, fmi3SetUInt8, 0u8));
    cases.extend(absent_type!(fmi3GetInt16, fmi3SetInt16, 0i16));
    cases.extend(absent_type!(fmi3GetUInt16, fmi3SetUInt16, 0u16));
    cases.extend(absent_type!(fmi3GetUInt32, fmi3SetUInt32, 0u32));
    cases.extend(absent_type!(fmi3GetInt64, fmi3SetInt64, 0i64));
    cases.extend(absent_type!(fmi3GetUInt64, fmi3SetUInt64, 0u64));
    cases.extend(refused! {
        vr;
        fmi3GetClock(vr.as_ptr(), 1, [false].as_mut_ptr());
        fmi3SetClock(vr.as_ptr(), 1, [true].as_ptr());
        fmi3GetIntervalDecimal(vr.as_ptr(), 1, [0.0].as_mut_ptr(), [0].as_mut_ptr());
        fmi3GetIntervalFraction(vr.as_ptr(), 1, [0].as_mut_ptr(), [0].as_mut_ptr(), [0].as_mut_ptr());
        fmi3GetShiftDecimal(vr.as_ptr(), 1, [0.0].as_mut_ptr());
        fmi3GetShiftFraction(vr.as_ptr(), 1, [0].as_mut_ptr(), [0].as_mut_ptr());
        fmi3SetIntervalDecimal(vr.as_ptr(), 1, [1.0].as_ptr());
        fmi3SetIntervalFraction(vr.as_ptr(), 1, [1].as_ptr(), [1].as_ptr());
        fmi3SetShiftDecimal(vr.as_ptr(), 1, [0.0].as_ptr());
        fmi3SetShiftFraction(vr.as_ptr(), 1, [0].as_ptr(), [1].as_ptr());
        fmi3GetNumberOfVariableDependencies(vr[0], &mut 0);
        fmi3GetVariableDependencies(vr[0], [0].as_mut_ptr(), [0].as_mut_ptr(), [0].as_mut_ptr(), [0].as_mut_ptr(), 1);
        fmi3GetAdjointDerivative(vr.as_ptr(), 1, vr.as_ptr(), 1, [1.0].as_ptr(), 1, [0.0].as_mut_ptr(), 1);
        fmi3EnterConfigurationMode();
        fmi3ExitConfigurationMode();
        fmi3EvaluateDiscreteStates();
        fmi3EnterContinuousTimeMode();
        fmi3CompletedIntegratorStep(true, &mut false, &mut false);
        fmi3SetTime(0.0);
        fmi3SetContinuousStates([0.0].as_ptr(), 1);
        fmi3GetContinuousStateDerivatives([0.0].as_mut_ptr(), 1);
        fmi3GetEventIndicators([0.0].as_mut_ptr(), 1);
        fmi3GetContinuousStates([0.0].as_mut_ptr(), 1);
        fmi3GetNominalsOfContinuousStates([0.0].as_mut_ptr(), 1);
        fmi3GetNumberOfEventIndicators(&mut 0);
        fmi3GetNumberOfContinuousStates(&mut 0);
        fmi3ActivateModelPartition(vr[0], 0.0);
    });
    cases
}

fn always_var(_: &Var) -> bool {
    true
}

/// Whether the FMU declares what `func` needs (a capability flag), else "not supported".
fn capability_allows(fmu: &Fmu3, func: &str) -> bool {
    match func {
        "fmi3GetOutputDerivatives" => fmu.max_output_derivative_order() > 0,
        "fmi3EnterEventMode" | "fmi3EnterStepMode" | "fmi3UpdateDiscreteStates" => fmu.cap("hasEventMode"),
        "fmi3GetDirectionalDerivative" => fmu.cap("providesDirectionalDerivatives"),
        "fmi3GetFMUState" | "fmi3SetFMUState" | "fmi3FreeFMUState" => fmu.cap("canGetAndSetFMUState"),
        "fmi3SerializedFMUStateSize" | "fmi3SerializeFMUState" | "fmi3DeserializeFMUState" => {
            fmu.cap("canSerializeFMUState")
        }
        _ => true,
    }
}

/// What an instance shows after a refusal (it is then Terminated, where every variable is
/// readable): the bits of every Float64 (time included) and Boolean. Refused in Initialization
/// Mode, where outputs are computed on demand ("Getting variables might trigger computations"),
/// a call may have brought them up to date: there only what they are computed from counts.
fn observable(inst: &Instance3, from: State3) -> Result<Vec<u64>, String> {
    let fmu = inst.fmu;
    let vrs: Vec<u32> =
        fmu.reals().iter().filter(|v| from != InitializationMode || !is_output(v)).map(|v| v.vr).collect();
    let (s, mut bits) = inst.get_f64(&vrs);
    let booleans: Vec<u32> = fmu
        .vars
        .iter()
        .filter(|v| v.type_name == "Boolean" && (from != InitializationMode || !is_output(v)))
        .map(|v| v.vr)
        .collect();
    let mut b = vec![false; booleans.len()];
    let sb = unsafe { inst.lib().fmi3GetBoolean(inst.c, booleans.as_ptr(), booleans.len(), b.as_mut_ptr(), b.len()) };
    if (s, sb) != (OK, OK) {
        return Err(format!("values not readable: {}, {}: {}", status_name3(s), status_name3(sb), inst.messages()));
    }
    bits.extend(b.iter().map(|&x| x as u8 as f64));
    Ok(bits.iter().map(|x| x.to_bits()).collect())
}

/// The fmi3Instantiate* functions with each kind of argument; returns the number of cases.
fn instantiate_cases(fmu: &Fmu3, failures: &mut Vec<String>) -> usize {
    let token = fmu.token.as_ptr();
    let res = fmu.resource_path.as_ptr();
    let cases: [(&str, *const i8, *const i8, bool, bool, bool); 8] = [
        ("valid", c"m".as_ptr(), token, false, true, true),
        // "Each of these pointers can be NULL to indicate missing support for the respective functionality."
        ("no logMessage", c"m".as_ptr(), token, false, false, true),
        ("wrong instantiationToken", c"m".as_ptr(), c"{wrong}".as_ptr(), false, true, false),
        ("instantiationToken NULL", c"m".as_ptr(), null(), false, true, false),
        ("empty name", c"".as_ptr(), token, false, true, false),
        // "must have at least one character that is not a white space"
        ("blank name", c" \t".as_ptr(), token, false, true, false),
        ("NULL name", null(), token, false, true, false),
        // "The flag may only be fmi3True, if hasEventMode == true, otherwise the FMU must raise an error."
        ("eventModeUsed without hasEventMode", c"m".as_ptr(), token, true, true, fmu.cap("hasEventMode")),
    ];
    for (what, name, token, event_mode, with_logger, ok) in cases {
        let sink = Box::new(LogSink::new("instantiate"));
        let env = &*sink as *const LogSink as *mut std::ffi::c_void;
        let logger = if with_logger { logger3() } else { None };
        let c = unsafe {
            fmu.lib.fmi3InstantiateCoSimulation(
                name,
                token,
                res,
                false,
                false,
                event_mode,
                false,
                null(),
                0,
                env,
                logger,
                None,
            )
        };
        if c.is_null() == ok {
            failures.push(format!("{}: fmi3InstantiateCoSimulation({what}) returned {c:?}", fmu.id));
        }
        if c.is_null() && with_logger && !sink.entries.lock().unwrap().iter().any(|e| e.status == ERROR) {
            failures.push(format!("{}: fmi3InstantiateCoSimulation({what}) refused without a message", fmu.id));
        }
        if !c.is_null() {
            unsafe { fmu.lib.fmi3FreeInstance(c) };
        }
    }
    // No <ModelExchange> or <ScheduledExecution> element: those instantiate functions refuse.
    let me = unsafe { fmu.lib.fmi3InstantiateModelExchange(c"m".as_ptr(), token, res, false, false, null_mut(), None) };
    let se = unsafe {
        fmu.lib.fmi3InstantiateScheduledExecution(
            c"m".as_ptr(),
            token,
            res,
            false,
            false,
            null_mut(),
            None,
            None,
            None,
            None,
        )
    };
    for (what, c) in [("ModelExchange", me), ("ScheduledExecution", se)] {
        if !c.is_null() {
            failures.push(format!("{}: fmi3Instantiate{what} returned an instance", fmu.id));
        }
    }
    // A NULL instance: ignored by fmi3FreeInstance, refused by the others.
    unsafe { fmu.lib.fmi3FreeInstance(null_mut()) };
    if unsafe { fmu.lib.fmi3Terminate(null_mut()) } != ERROR {
        failures.push(format!("{}: fmi3Terminate(NULL) is not fmi3Error", fmu.id));
    }
    cases.len() + 4
}

impl Matrix for Fmu3 {
    /// Terminated twice: by fmi3Terminate and by a failed call.
    type Row = (State3, Way);
    fn rows(fmu: &Fmu3) -> Vec<(State3, Way)> {
        reachable3(fmu).into_iter().map(|s| (s, Way::Legal)).chain([(Terminated, Way::ByError)]).collect()
    }
    fn state_of(row: (State3, Way)) -> State3 {
        row.0
    }
    fn drive_row(inst: &mut Instance3, (state, way): (State3, Way)) {
        inst.drive(state, way)
    }
    fn machine((state, way): (State3, Way)) -> String {
        layer_machine(state, way).to_string()
    }
    fn table() -> &'static [(&'static str, fmi_export::ffi::States)] {
        fmi_export::ffi3::ALLOWED_STATES_FMI3
    }
    fn capability_allows(fmu: &Fmu3, func: &str) -> bool {
        capability_allows(fmu, func)
    }
    fn cases() -> Vec<Case<Fmu3>> {
        fmi3_cases()
    }
    const WITHOUT_CASES: &'static [&'static str] = &["fmi3FreeInstance", "fmi3GetVersion"];
    fn check_fmu(fmu: &Fmu3) {
        assert!(!fmu.cap("hasEventMode"), "{}: update the matrix for Event Mode", fmu.id);
    }
    /// The values of a twin refused by a call that touches nothing.
    type Reference = Result<Vec<u64>, String>;
    fn reference(fmu: &Fmu3, (state, way): (State3, Way)) -> Self::Reference {
        let mut twin = Instance3::new(fmu, "matrix");
        twin.drive(state, way);
        assert_eq!(unsafe { fmu.lib.fmi3EnterConfigurationMode(twin.c) }, ERROR);
        observable(&twin, state)
    }
    type Before = ();
    fn before(_: &Instance3) {}
    fn unchanged(
        inst: &Instance3,
        (state, _): (State3, Way),
        reference: &Self::Reference,
        _: &(),
    ) -> Result<(), String> {
        let now = observable(inst, state);
        if now == *reference {
            Ok(())
        } else {
            Err(format!("the values: {now:?}, a twin refused by a no-op has {reference:?}"))
        }
    }
    fn every_state_cases(fmu: &Fmu3, inst: Instance3) -> usize {
        let v = unsafe { std::ffi::CStr::from_ptr(fmu.lib.fmi3GetVersion()) };
        assert_eq!(v.to_str().unwrap(), "3.0");
        inst.free();
        2
    }
    fn instantiate_cases(fmu: &Fmu3, failures: &mut Vec<String>) -> usize {
        instantiate_cases(fmu, failures)
    }
}

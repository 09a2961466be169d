//! FMI 3.0 conformance 1: state x function matrix. Every FMU of the registry, through its FMI
//! 3.0 API, is driven into each reachable co-simulation state (Terminated both by fmi3Terminate
//! and by a failed call) and every fmi3 function is called there with valid, NULL and garbage
//! arguments. Where the export layer's table (`fmi_export::ffi3::ALLOWED_STATES_FMI3`) allows
//! the function, the case's defined answer is expected; elsewhere fmi3Error with a message
//! that says "illegal call sequence" or "not supported". After every fmi3Error the instance
//! must behave as in Terminated: FMI 3.0.2 section 3.3, "If any function called in super
//! state FMU State Settable returns fmi3Error, the FMU enters state Terminated", and a refused
//! call must change nothing else (every value reads as on a twin refused by a call that
//! touches nothing).

mod common;

use common::fmi3::*;
use common::random::garbage_state;
use common::*;
use std::ptr::{null, null_mut};
use State3::*;

#[derive(Clone, Copy)]
enum Next {
    Same,
    To(State3),
}

/// What a case expects where the layer's table allows the function.
#[derive(Clone, Copy)]
struct Expect {
    status: fmi3Status,
    next: Next,
    /// Narrows the table for this case (per-variable rules).
    only_in: Option<&'static [State3]>,
}

const VALID: Expect = Expect { status: OK, next: Next::Same, only_in: None };
const REFUSED: Expect = Expect { status: ERROR, next: Next::To(Terminated), only_in: None };
const fn to(s: State3) -> Expect {
    Expect { status: OK, next: Next::To(s), only_in: None }
}
const fn valid_in(states: &'static [State3]) -> Expect {
    Expect { status: OK, next: Next::Same, only_in: Some(states) }
}

/// Per-FMU material the cases use.
struct Ctx {
    /// Serialized state of another instance of this FMU in Step Mode.
    step_mode_bytes: Vec<u8>,
    /// Serialized states of the other FMUs.
    foreign_bytes: Vec<Vec<u8>>,
}

type CallFn = fn(&mut Instance3, &Ctx) -> fmi3Status;

struct Case {
    func: &'static str,
    what: &'static str,
    expect: Expect,
    call: CallFn,
    /// Only where the FMU has what the case needs (e.g. a tunable parameter).
    applies: fn(&Fmu3) -> bool,
}

fn always(_: &Fmu3) -> bool {
    true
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

fn with_state(i: &mut Instance3, body: impl FnOnce(&mut Instance3, fmi3FMUState) -> fmi3Status) -> fmi3Status {
    let mut s = null_mut();
    assert_eq!(i.get_fmu_state(&mut s), OK, "{}: preparing a state: {}", i.fmu.id, i.messages());
    i.clear_log();
    let status = body(i, s);
    let mut s2 = s;
    let _ = i.free_fmu_state(&mut s2);
    status
}

fn do_step(i: &mut Instance3, t: f64, h: f64) -> fmi3Status {
    i.do_step(t, h).status
}

/// Cases of a value type the FMUs have no variables of: n = 0 is fine, any value reference
/// (here a Float64's) is not.
macro_rules! absent_type {
    ($get:ident, $set:ident, $zero:expr) => {
        [
            Case {
                func: stringify!($get),
                what: "n = 0",
                expect: VALID,
                call: |i, _| unsafe { i.lib().$get(i.c, null(), 0, null_mut(), 0) },
                applies: always,
            },
            Case {
                func: stringify!($get),
                what: "a Float64's vr",
                expect: REFUSED,
                call: |i, _| unsafe { i.lib().$get(i.c, [float64(i.fmu)].as_ptr(), 1, [$zero].as_mut_ptr(), 1) },
                applies: always,
            },
            Case {
                func: stringify!($set),
                what: "n = 0",
                expect: VALID,
                call: |i, _| unsafe { i.lib().$set(i.c, null(), 0, null(), 0) },
                applies: always,
            },
            Case {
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
        vec![$(Case {
            func: stringify!($func),
            what: "refused in every state",
            expect: Expect { status: ERROR, next: Next::To(Terminated), only_in: Some(&[]) },
            call: |i, _| unsafe {
                let $vr = [float64(i.fmu)];
                let _ = $vr;
                i.lib().$func(i.c $(, $arg)*)
            },
            applies: always,
        }),*]
    };
}

fn cases() -> Vec<Case> {
    macro_rules! case {
        ($f:ident, $what:expr, $e:expr, $call:expr) => {
            Case { func: stringify!($f), what: $what, expect: $e, call: $call, applies: always }
        };
        ($f:ident, $what:expr, $e:expr, $call:expr, $applies:expr) => {
            Case { func: stringify!($f), what: $what, expect: $e, call: $call, applies: $applies }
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
        case!(fmi3EnterInitializationMode, "start 0", to(InitializationMode), |i, _| i.enter_init(0.0, None)),
        case!(fmi3EnterInitializationMode, "start 0, stop 10", to(InitializationMode), |i, _| i
            .enter_init(0.0, Some(10.0))),
        case!(fmi3EnterInitializationMode, "start NaN", REFUSED, |i, _| i.enter_init(f64::NAN, None)),
        case!(fmi3EnterInitializationMode, "start -Inf", REFUSED, |i, _| i.enter_init(f64::NEG_INFINITY, None)),
        case!(fmi3EnterInitializationMode, "stop < start", REFUSED, |i, _| i.enter_init(1.0, Some(0.0))),
        case!(fmi3EnterInitializationMode, "stop NaN", REFUSED, |i, _| i.enter_init(0.0, Some(f64::NAN))),
        case!(fmi3ExitInitializationMode, "", to(StepMode), |i, _| i.exit_init()),
        case!(fmi3Terminate, "", to(Terminated), |i, _| i.terminate()),
        case!(fmi3Reset, "", to(Instantiated), |i, _| i.reset()),
        // Without eventModeUsed: "This function must not be called, if fmi3InstantiateCoSimulation
        // signaled eventModeUsed = fmi3False".
        case!(
            fmi3EnterEventMode,
            "eventModeUsed = false",
            Expect { status: ERROR, next: Next::To(Terminated), only_in: Some(&[]) },
            |i, _| i.enter_event_mode()
        ),
        case!(fmi3EnterStepMode, "", to(StepMode), |i, _| i.enter_step_mode()),
        case!(fmi3UpdateDiscreteStates, "", VALID, |i, _| unsafe {
            let mut f = [true; 5];
            let [a, b, c, d, e] = &mut f;
            i.lib().fmi3UpdateDiscreteStates(i.c, a, b, c, d, e, &mut 0.0)
        }),
        // fmi3GetFloat64
        case!(fmi3GetFloat64, "every Float64", VALID, |i, _| {
            let vrs = i.fmu.real_vrs();
            let (s, v) = i.get_f64(&vrs);
            if s == OK {
                for (x, vr) in v.iter().zip(&vrs) {
                    let var = i.fmu.by_vr(*vr, Ty::Real).unwrap();
                    assert!(!is_output(var) || x.is_finite(), "{}: output {} = {x} with fmi3OK", i.fmu.id, var.name);
                }
            }
            s
        }),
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
        case!(fmi3GetFMUState, "into NULL *state", VALID, |i, _| {
            let mut s = null_mut();
            let st = i.get_fmu_state(&mut s);
            if st == OK {
                assert!(!s.is_null());
                assert_eq!(i.free_fmu_state(&mut s), OK);
            }
            st
        }),
        case!(fmi3GetFMUState, "reusing *state", VALID, |i, _| with_state(i, |i, s| {
            let mut s2 = s;
            let st = i.get_fmu_state(&mut s2);
            assert_eq!(s2, s, "state not reused");
            st
        })),
        case!(fmi3GetFMUState, "state pointer NULL", REFUSED, |i, _| unsafe {
            i.lib().fmi3GetFMUState(i.c, null_mut())
        }),
        case!(fmi3GetFMUState, "*state not issued", REFUSED, |i, _| i.get_fmu_state(&mut garbage_state())),
        case!(fmi3SetFMUState, "its own state", VALID, |i, _| with_state(i, |i, s| i.set_fmu_state(s))),
        case!(fmi3SetFMUState, "a deserialized Step Mode state", to(StepMode), |i, ctx| {
            let mut s = null_mut();
            assert_eq!(i.deserialize(&ctx.step_mode_bytes, &mut s), OK, "{}: {}", i.fmu.id, i.messages());
            let st = i.set_fmu_state(s);
            assert_eq!(i.free_fmu_state(&mut s), OK);
            st
        }),
        case!(fmi3SetFMUState, "NULL", REFUSED, |i, _| i.set_fmu_state(null_mut())),
        case!(fmi3SetFMUState, "not issued", REFUSED, |i, _| i.set_fmu_state(garbage_state())),
        case!(fmi3SetFMUState, "freed", REFUSED, |i, _| {
            let mut s = null_mut();
            assert_eq!(i.get_fmu_state(&mut s), OK);
            let kept = s;
            assert_eq!(i.free_fmu_state(&mut s), OK);
            i.clear_log();
            i.set_fmu_state(kept)
        }),
        case!(fmi3FreeFMUState, "an issued state", VALID, |i, _| {
            let mut s = null_mut();
            assert_eq!(i.get_fmu_state(&mut s), OK);
            let st = i.free_fmu_state(&mut s);
            assert!(st != OK || s.is_null());
            st
        }),
        case!(fmi3FreeFMUState, "*state NULL", VALID, |i, _| i.free_fmu_state(&mut null_mut())),
        case!(fmi3FreeFMUState, "state pointer NULL", REFUSED, |i, _| unsafe {
            i.lib().fmi3FreeFMUState(i.c, null_mut())
        }),
        case!(fmi3FreeFMUState, "not issued", REFUSED, |i, _| i.free_fmu_state(&mut garbage_state())),
        case!(fmi3SerializedFMUStateSize, "issued", VALID, |i, _| with_state(i, |i, s| i.serialized_size(s).0)),
        case!(fmi3SerializedFMUStateSize, "state NULL", REFUSED, |i, _| i.serialized_size(null_mut()).0),
        case!(fmi3SerializedFMUStateSize, "not issued", REFUSED, |i, _| i.serialized_size(garbage_state()).0),
        case!(fmi3SerializedFMUStateSize, "size NULL", REFUSED, |i, _| with_state(i, |i, s| unsafe {
            i.lib().fmi3SerializedFMUStateSize(i.c, s, null_mut())
        })),
        case!(fmi3SerializeFMUState, "exact buffer", VALID, |i, _| with_state(i, |i, s| i
            .serialize(s)
            .err()
            .unwrap_or(OK))),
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
        case!(fmi3DeserializeFMUState, "its own bytes", VALID, |i, _| {
            let bytes = i.snapshot_bytes();
            let mut s = null_mut();
            let st = i.deserialize(&bytes, &mut s);
            if st == OK {
                assert_eq!(i.free_fmu_state(&mut s), OK);
            }
            st
        }),
        case!(fmi3DeserializeFMUState, "Step Mode bytes into an issued state", VALID, |i, ctx| with_state(
            i,
            |i, s| {
                let mut s2 = s;
                let st = i.deserialize(&ctx.step_mode_bytes, &mut s2);
                assert_eq!(s2, s);
                st
            }
        )),
        case!(fmi3DeserializeFMUState, "truncated", REFUSED, |i, ctx| {
            let b = &ctx.step_mode_bytes;
            i.deserialize(&b[..b.len() - 3], &mut null_mut())
        }),
        case!(fmi3DeserializeFMUState, "trailing byte", REFUSED, |i, ctx| {
            let b = [ctx.step_mode_bytes.as_slice(), &[7]].concat();
            i.deserialize(&b, &mut null_mut())
        }),
        case!(fmi3DeserializeFMUState, "bad magic", REFUSED, |i, ctx| {
            let mut b = ctx.step_mode_bytes.clone();
            b[3] ^= 0x55;
            i.deserialize(&b, &mut null_mut())
        }),
        case!(fmi3DeserializeFMUState, "another FMU's bytes", REFUSED, |i, ctx| {
            // The first refusal ends the case (the instance is then Terminated).
            ctx.foreign_bytes.iter().map(|b| i.deserialize(b, &mut null_mut())).find(|&s| s != ERROR).unwrap_or(ERROR)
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
        "fmi3GetDirectionalDerivative" => fmu.cap("providesDirectionalDerivatives"),
        "fmi3GetFMUState" | "fmi3SetFMUState" | "fmi3FreeFMUState" => fmu.cap("canGetAndSetFMUState"),
        "fmi3SerializedFMUStateSize" | "fmi3SerializeFMUState" | "fmi3DeserializeFMUState" => {
            fmu.cap("canSerializeFMUState")
        }
        _ => true,
    }
}

/// One (state, case) cell: the failures it found.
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

fn run_case(
    fmu: &Fmu3,
    state: State3,
    way: Way,
    case: &Case,
    ctx: &Ctx,
    reference: &Result<Vec<u64>, String>,
) -> Vec<String> {
    let mut failures = Vec::new();
    let machine = layer_machine(state, way);
    let row = layer_row(case.func).unwrap_or_else(|| panic!("{} has no row in the layer's table", case.func));
    let state_ok = row.iter().any(|m| m == machine);
    let in_table =
        state_ok && case.expect.only_in.is_none_or(|o| o.contains(&state)) && capability_allows(fmu, case.func);
    let (want, next) = if in_table {
        let next = match case.expect.next {
            Next::Same => state,
            Next::To(s) => s,
        };
        (case.expect.status, next)
    } else {
        (ERROR, Terminated)
    };
    let mut inst = Instance3::new(fmu, "matrix");
    inst.drive(state, way);
    let got = (case.call)(&mut inst, ctx);
    let log = inst.take_log();
    let label = format!("{}: {}({}) in {state:?} ({machine})", fmu.id, case.func, case.what);
    if got != want {
        failures.push(format!(
            "{label}: returned {}, the table says {}; log: {log:?}",
            status_name3(got),
            status_name3(want)
        ));
        return failures;
    }
    if want == ERROR {
        if !log.iter().any(|e| e.status == ERROR && !e.message.is_empty()) {
            failures.push(format!("{label}: fmi3Error without a message"));
        }
        let says_why =
            |e: &LogEntry| e.message.contains("illegal call sequence") || e.message.contains("not supported");
        if !state_ok && !log.iter().any(says_why) {
            failures.push(format!("{label}: refused without saying 'illegal call sequence': {log:?}"));
        }
        let now = observable(&inst, state);
        if &now != reference {
            failures.push(format!(
                "{label}: the refused call changed the values: {now:?}, a twin refused by a no-op has {reference:?}"
            ));
        }
    }
    if let Err(e) = inst.verify_state(next) {
        failures.push(format!("{label}: expected {next:?} after the call: {e}"));
    }
    failures
}

#[test]
fn fmi3_state_function_matrix() {
    let _t = Timer::start("FMI 3.0 state x function matrix");
    let fmus = Fmu3::all();
    let cases = cases();
    // Every function of the layer's table has a case, and every case a row.
    for (name, _) in fmi_export::ffi3::ALLOWED_STATES_FMI3 {
        assert!(
            cases.iter().any(|c| c.func == *name) || matches!(*name, "fmi3FreeInstance" | "fmi3GetVersion"),
            "no case for {name}"
        );
    }
    let mut total = 0usize;
    let mut failures = Vec::new();
    for fmu in &fmus {
        assert!(!fmu.cap("hasEventMode"), "{}: update the matrix for Event Mode", fmu.id);
        let mut other = Instance3::new(fmu, "stepMode");
        other.drive(StepMode, Way::Legal);
        let step_mode_bytes = other.snapshot_bytes();
        drop(other);
        let foreign_bytes = fmus
            .iter()
            .filter(|o| o.id != fmu.id)
            .map(|o| {
                let mut i = Instance3::new(o, "foreign");
                i.drive(StepMode, Way::Legal);
                i.snapshot_bytes()
            })
            .collect();
        let ctx = Ctx { step_mode_bytes, foreign_bytes };
        let mut n = 0;
        let states = reachable3(fmu).into_iter().map(|s| (s, Way::Legal)).chain([(Terminated, Way::ByError)]);
        for (state, way) in states {
            // A twin refused by a call that touches nothing: what every refused call must leave.
            let mut twin = Instance3::new(fmu, "matrix");
            twin.drive(state, way);
            assert_eq!(unsafe { fmu.lib.fmi3EnterConfigurationMode(twin.c) }, ERROR);
            let reference = observable(&twin, state);
            drop(twin);
            for case in cases.iter().filter(|c| (c.applies)(fmu)) {
                failures.extend(run_case(fmu, state, way, case, &ctx, &reference));
                n += 1;
            }
            // fmi3GetVersion answers in every state; fmi3FreeInstance ends every state.
            let mut inst = Instance3::new(fmu, "matrix");
            inst.drive(state, way);
            let v = unsafe { std::ffi::CStr::from_ptr(fmu.lib.fmi3GetVersion()) };
            assert_eq!(v.to_str().unwrap(), "3.0");
            inst.free();
            n += 2;
        }
        n += instantiate_cases(fmu, &mut failures);
        println!("{}: {n} matrix cases", fmu.id);
        total += n;
    }
    println!("FMI 3.0 state x function matrix: {total} cases over {} FMUs, {} failures", fmus.len(), failures.len());
    assert!(failures.is_empty(), "{} of {total} matrix cases failed:\n{}", failures.len(), failures.join("\n"));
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
        let sink = Box::new(LogSink3 { name: "instantiate".into(), entries: Default::default() });
        let env = &*sink as *const LogSink3 as *mut std::ffi::c_void;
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
    // No <ScheduledExecution> element: that instantiate function refuses; Model Exchange's
    // answers as modelDescription.xml says.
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
    for (what, c, offered) in [("ModelExchange", me, fmu.offers_model_exchange()), ("ScheduledExecution", se, false)] {
        if c.is_null() == offered {
            failures.push(format!("{}: fmi3Instantiate{what} returned {c:?}", fmu.id));
        }
        if !c.is_null() {
            unsafe { fmu.lib.fmi3FreeInstance(c) };
        }
    }
    // A NULL instance: ignored by fmi3FreeInstance, refused by the others.
    unsafe { fmu.lib.fmi3FreeInstance(null_mut()) };
    if unsafe { fmu.lib.fmi3Terminate(null_mut()) } != ERROR {
        failures.push(format!("{}: fmi3Terminate(NULL) is not fmi3Error", fmu.id));
    }
    cases.len() + 4
}

#[test]
fn every_fmi3_function_is_exported() {
    for fmu in Fmu3::all() {
        let l = &fmu.lib;
        let missing: Vec<&str> = fmi_export::ffi3::ALLOWED_STATES_FMI3
            .iter()
            .map(|(n, _)| *n)
            .chain(["fmi3InstantiateModelExchange", "fmi3InstantiateCoSimulation", "fmi3InstantiateScheduledExecution"])
            .filter(|n| {
                unsafe { libloading::Library::new(&fmu.so_path).unwrap().get::<*const ()>(n.as_bytes()) }.is_err()
            })
            .collect();
        assert!(missing.is_empty(), "{}: not exported: {missing:?}", fmu.id);
        assert!(l.fmi3GetVersion.is_ok() && l.fmi3ActivateModelPartition.is_ok());
        assert_eq!(fmi_export::ffi3::ALLOWED_STATES_FMI3.len() + 3, 75, "FMI 3.0 has 75 functions");
    }
}

//! Conformance 1: state x function matrix, through the FMI 2.0 and the FMI 3.0 API
//! (`for_each_version!`). Every FMU of the registry is driven into each reachable
//! co-simulation state (FMI 3.0: Terminated both by fmi3Terminate and by a failed call) and
//! every exported function is called there with valid, NULL and garbage arguments. Where the
//! export layer's table (`fmi_export::ALLOWED_STATES`, `fmi_export::ffi3::ALLOWED_STATES_FMI3`)
//! allows the function, the case's defined answer is expected, else Error with a message that
//! says "illegal call sequence" (or "not supported", for what the FMU does not provide). A
//! refused call changes nothing but what the version's rule says: FMI 2.0 (our policy) leaves
//! the state; FMI 3.0.2 section 3.3, "If any function called in super state FMU State Settable
//! returns fmi3Error, the FMU enters state Terminated". The cases of each version are in
//! `conformance_matrix/`; the driver and the FMU-state cases both versions share are here.

mod common;

#[path = "conformance_matrix/fmi2.rs"]
mod cases2;
#[path = "conformance_matrix/fmi3.rs"]
mod cases3;

use common::random::garbage_state;
use common::*;
use std::ffi::c_void;
use std::ptr::null_mut;

#[derive(Clone, Copy)]
enum Next<S> {
    Same,
    To(S),
    /// Where the version's rule puts a refused call (`Version::after_refusal`).
    AfterRefusal,
}

/// What a case expects where the table allows the function (elsewhere: Error, and the state a
/// refusal leads to).
#[derive(Clone, Copy)]
struct Expect<S: 'static> {
    status: u32,
    next: Next<S>,
    /// Narrows the table for this case (per-variable rules, capability flags); `Some(&[])`: a
    /// function our FMUs do not support in any state.
    only_in: Option<&'static [S]>,
    /// Refused (Error) in the FMI 2.0 Error state of an FMU with inputs: see `cases2::FINITE_INPUTS`.
    refused_at_nan_input: bool,
}

impl<S: Copy + 'static> Expect<S> {
    const VALID: Self = Expect { status: OK, next: Next::Same, only_in: None, refused_at_nan_input: false };
    const REFUSED: Self = Expect { status: ERROR, next: Next::AfterRefusal, ..Self::VALID };
    const UNSUPPORTED: Self = Expect { only_in: Some(&[]), ..Self::REFUSED };
    const fn to(s: S) -> Self {
        Expect { next: Next::To(s), ..Self::VALID }
    }
    const fn valid_in(states: &'static [S]) -> Self {
        Expect { only_in: Some(states), ..Self::VALID }
    }
}

/// Per-FMU material the cases use.
struct Ctx {
    /// Serialized state of another instance of this FMU in Step Mode (FMI 2.0 stepComplete).
    step_mode_bytes: Vec<u8>,
    /// Serialized states of the other FMUs.
    foreign_bytes: Vec<Vec<u8>>,
}

struct Case<V: Matrix> {
    func: &'static str,
    what: &'static str,
    expect: Expect<V::State>,
    call: fn(&mut V::Inst<'_>, &Ctx) -> u32,
    /// Only where the FMU has what the case needs (e.g. a tunable parameter).
    applies: fn(&V) -> bool,
}

fn always<V>(_: &V) -> bool {
    true
}

/// What the matrix asks of one version beyond [`Version`].
trait Matrix: Version {
    /// A row of the matrix: a state and how it was reached.
    type Row: Copy + std::fmt::Debug;
    /// The rows for `fmu`.
    fn rows(fmu: &Self) -> Vec<Self::Row>;
    fn state_of(row: Self::Row) -> Self::State;
    fn drive_row(inst: &mut Self::Inst<'_>, row: Self::Row);
    /// The export layer's machine state (by name) an instance of the row is in.
    fn machine(row: Self::Row) -> String;
    /// The export layer's table: a row per function, the states it is allowed in.
    fn table() -> &'static [(&'static str, fmi_export::ffi::States)];
    /// Whether the FMU declares what `func` needs (a capability flag), else "not supported".
    fn capability_allows(fmu: &Self, func: &str) -> bool;
    /// The version's own cases (the FMU-state ones both versions share come from `fmu_state_cases`).
    fn cases() -> Vec<Case<Self>>;
    /// The functions the matrix covers without cases (fmi2GetVersion, fmi2FreeInstance, ...).
    const WITHOUT_CASES: &'static [&'static str];
    /// Checks before the FMU's rows (e.g. that it has no mode the matrix does not drive).
    fn check_fmu(_: &Self) {}
    /// Where an FMI 2.0 derivative is refused at the NaN input that brought the row there.
    fn nan_input_row(_: &Self, _: Self::Row) -> bool {
        false
    }
    /// What a refused call in `row` must leave as it was, taken on a twin before the row's cases.
    type Reference;
    fn reference(fmu: &Self, row: Self::Row) -> Self::Reference;
    /// What the instance shows before the call, for `unchanged`.
    type Before;
    fn before(inst: &Self::Inst<'_>) -> Self::Before;
    /// Whether a refused call left what it must (`Err`: what changed).
    fn unchanged(inst: &Self::Inst<'_>, row: Self::Row, r: &Self::Reference, b: &Self::Before) -> Result<(), String>;
    /// The functions that answer in every state and FreeInstance, on an instance in `row`;
    /// returns the number of cases.
    fn every_state_cases(fmu: &Self, inst: Self::Inst<'_>) -> usize;
    /// The instantiate functions with each kind of argument; returns the number of cases.
    fn instantiate_cases(fmu: &Self, failures: &mut Vec<String>) -> usize;
}

/// `body(instance, a state it issued)`, the state freed after.
fn with_state<I: Sim>(i: &mut I, body: impl FnOnce(&mut I, *mut c_void) -> u32) -> u32 {
    let mut s = null_mut();
    assert_eq!(i.get_fmu_state(&mut s), OK, "{}: preparing a state: {}", i.fmu().id(), i.messages());
    i.clear_log();
    let status = body(i, s);
    let mut s2 = s;
    let _ = i.free_fmu_state(&mut s2);
    status
}

fn case<V: Matrix>(
    func: &'static str,
    what: &'static str,
    expect: Expect<V::State>,
    call: fn(&mut V::Inst<'_>, &Ctx) -> u32,
) -> Case<V> {
    Case { func, what, expect, call, applies: always::<V> }
}

/// The function `name` of the version (`fmi2` or `fmi3` before it).
fn function<V: Version>(name: &str) -> &'static str {
    Box::leak(format!("{}{name}", V::PREFIX).into_boxed_str())
}

/// The cases of the mode changes both versions have, and of reading every Float64, through the
/// version-neutral calls.
fn mode_cases<V: Matrix>() -> Vec<Case<V>> {
    let next = V::EXPERIMENT_LEADS_TO.map_or(Next::Same, Next::To);
    let (start, refused) = (Expect { next, ..Expect::VALID }, Expect::REFUSED);
    let experiment = V::EXPERIMENT;
    vec![
        case(experiment, "start 0", start, |i, _| V::start_experiment(i, 0.0, None)),
        case(experiment, "start 0, stop 10", start, |i, _| V::start_experiment(i, 0.0, Some(10.0))),
        case(experiment, "start NaN", refused, |i, _| V::start_experiment(i, f64::NAN, None)),
        case(experiment, "start -Inf", refused, |i, _| V::start_experiment(i, f64::NEG_INFINITY, None)),
        case(experiment, "stop < start", refused, |i, _| V::start_experiment(i, 1.0, Some(0.0))),
        case(experiment, "stop NaN", refused, |i, _| V::start_experiment(i, 0.0, Some(f64::NAN))),
        case(function::<V>(&format!("Get{}", V::REAL)), "every variable", Expect::VALID, |i, _| {
            let vrs = i.fmu().real_vrs();
            let (s, v) = i.get_real(&vrs);
            for (x, vr) in v.iter().zip(&vrs).filter(|_| s == OK) {
                let var = i.fmu().by_vr(*vr, Ty::Real).unwrap();
                let ok = V::status_name(s);
                assert!(var.causality != Causality::Output || x.is_finite(), "output {} = {x} with {ok}", var.name);
            }
            s
        }),
        case(function::<V>("ExitInitializationMode"), "", Expect::to(V::STEP_MODE), |i, _| i.exit_init()),
        case(function::<V>("Terminate"), "", Expect::to(V::TERMINATED), |i, _| i.terminate()),
        case(function::<V>("Reset"), "", Expect::to(V::INSTANTIATED), |i, _| i.reset()),
    ]
}

/// The FMU-state cases both versions answer alike, through the version-neutral calls.
fn fmu_state_cases<V: Matrix>() -> Vec<Case<V>> {
    let [get, set, free, size, serialize, deserialize] = V::FMU_STATE_FUNCTIONS;
    let (valid, refused) = (Expect::VALID, Expect::REFUSED);
    vec![
        case(get, "into NULL *state", valid, |i, _| {
            let mut s = null_mut();
            let st = i.get_fmu_state(&mut s);
            if st == OK {
                assert!(!s.is_null());
                assert_eq!(i.free_fmu_state(&mut s), OK);
            }
            st
        }),
        case(get, "reusing *state", valid, |i, _| {
            with_state(i, |i, s| {
                let mut s2 = s;
                let st = i.get_fmu_state(&mut s2);
                assert_eq!(s2, s, "state not reused");
                st
            })
        }),
        case(get, "*state not issued", refused, |i, _| i.get_fmu_state(&mut garbage_state())),
        case(set, "its own state", valid, |i, _| with_state(i, |i, s| i.set_fmu_state(s))),
        case(set, "a deserialized Step Mode state", Expect::to(V::STEP_MODE), |i, ctx| {
            let mut s = null_mut();
            assert_eq!(i.deserialize(&ctx.step_mode_bytes, &mut s), OK, "{}: {}", i.fmu().id(), i.messages());
            let st = i.set_fmu_state(s);
            assert_eq!(i.free_fmu_state(&mut s), OK);
            st
        }),
        case(set, "NULL", refused, |i, _| i.set_fmu_state(null_mut())),
        case(set, "not issued", refused, |i, _| i.set_fmu_state(garbage_state())),
        case(set, "freed", refused, |i, _| {
            let mut s = null_mut();
            assert_eq!(i.get_fmu_state(&mut s), OK);
            let kept = s;
            assert_eq!(i.free_fmu_state(&mut s), OK);
            i.clear_log();
            i.set_fmu_state(kept)
        }),
        case(free, "an issued state", valid, |i, _| {
            let mut s = null_mut();
            assert_eq!(i.get_fmu_state(&mut s), OK);
            let st = i.free_fmu_state(&mut s);
            assert!(st != OK || s.is_null());
            st
        }),
        case(free, "*state NULL", valid, |i, _| i.free_fmu_state(&mut null_mut())),
        case(free, "not issued", refused, |i, _| i.free_fmu_state(&mut garbage_state())),
        case(size, "issued", valid, |i, _| with_state(i, |i, s| i.serialized_size(s).0)),
        case(size, "state NULL", refused, |i, _| i.serialized_size(null_mut()).0),
        case(size, "not issued", refused, |i, _| i.serialized_size(garbage_state()).0),
        case(serialize, "exact buffer", valid, |i, _| with_state(i, |i, s| i.serialize(s).err().unwrap_or(OK))),
        case(deserialize, "its own bytes", valid, |i, _| {
            let bytes = i.snapshot_bytes();
            let mut s = null_mut();
            let st = i.deserialize(&bytes, &mut s);
            if st == OK {
                assert_eq!(i.free_fmu_state(&mut s), OK);
            }
            st
        }),
        case(deserialize, "Step Mode bytes into an issued state", valid, |i, ctx| {
            with_state(i, |i, s| {
                let mut s2 = s;
                let st = i.deserialize(&ctx.step_mode_bytes, &mut s2);
                assert_eq!(s2, s);
                st
            })
        }),
        case(deserialize, "truncated", refused, |i, ctx| {
            let b = &ctx.step_mode_bytes;
            i.deserialize(&b[..b.len() - 3], &mut null_mut())
        }),
        case(deserialize, "trailing byte", refused, |i, ctx| {
            let b = [ctx.step_mode_bytes.as_slice(), &[7]].concat();
            i.deserialize(&b, &mut null_mut())
        }),
        case(deserialize, "bad magic", refused, |i, ctx| {
            let mut b = ctx.step_mode_bytes.clone();
            b[3] ^= 0x55;
            i.deserialize(&b, &mut null_mut())
        }),
        case(deserialize, "another FMU's bytes", refused, |i, ctx| {
            if ctx.foreign_bytes.is_empty() {
                // Only one FMU in the registry: bytes of "another" FMU are ours with a changed GUID.
                let mut b = ctx.step_mode_bytes.clone();
                b[13] = if b[13] == b'a' { b'b' } else { b'a' };
                return i.deserialize(&b, &mut null_mut());
            }
            // The first answer that is not a refusal ends the case.
            ctx.foreign_bytes.iter().map(|b| i.deserialize(b, &mut null_mut())).find(|&s| s != ERROR).unwrap_or(ERROR)
        }),
    ]
}

/// One (row, case) cell: the failures it found.
/// The row, the layer's machine state of it, and the functions the layer's table allows there.
struct RowContext<'r, V: Matrix> {
    row: V::Row,
    machine: &'r str,
    allowed: &'r [&'static str],
}

fn run_case<V: Matrix>(
    fmu: &V,
    at: &RowContext<V>,
    case: &Case<V>,
    ctx: &Ctx,
    reference: &V::Reference,
) -> Vec<String> {
    let mut failures = Vec::new();
    let (row, machine) = (at.row, at.machine);
    let state = V::state_of(row);
    let state_ok = at.allowed.contains(&case.func);
    let capable = V::capability_allows(fmu, case.func);
    let unsupported = !capable || case.expect.only_in.is_some_and(|o| o.is_empty());
    let nan_input = case.expect.refused_at_nan_input && V::nan_input_row(fmu, row);
    let in_table = state_ok && case.expect.only_in.is_none_or(|o| o.contains(&state)) && capable && !nan_input;
    let (want, next) = if in_table {
        let next = match case.expect.next {
            Next::Same => state,
            Next::To(s) => s,
            Next::AfterRefusal => V::after_refusal(state),
        };
        (case.expect.status, next)
    } else {
        (ERROR, V::after_refusal(state))
    };
    let mut inst = fmu.instance("matrix");
    V::drive_row(&mut inst, row);
    let before = V::before(&inst);
    let got = (case.call)(&mut inst, ctx);
    let log = inst.take_log();
    let label = format!("{}: {}({}) in {row:?} ({machine})", fmu.id(), case.func, case.what);
    if got != want {
        let (got, want) = (V::status_name(got), V::status_name(want));
        failures.push(format!("{label}: returned {got}, the table says {want}; log: {log:?}"));
        return failures;
    }
    if want == ERROR {
        if !log.iter().any(|e| e.status == ERROR && !e.message.is_empty()) {
            failures.push(format!("{label}: {} without a message", V::status_name(ERROR)));
        }
        let says_why = |e: &LogEntry| {
            e.message.contains("illegal call sequence") || (unsupported && e.message.contains("not supported"))
        };
        if !state_ok && !log.iter().any(says_why) {
            failures.push(format!("{label}: refused without saying 'illegal call sequence': {log:?}"));
        }
        if let Err(e) = V::unchanged(&inst, row, reference, &before) {
            failures.push(format!("{label}: the refused call changed {e}"));
        }
    }
    if let Some(e) = log.iter().find(|e| !e.format_is_percent_s) {
        failures.push(format!("{label}: logger called with a format other than %s: {e:?}"));
    }
    if let Err(e) = V::verify(&mut inst, next) {
        failures.push(format!("{label}: expected {next:?} after the call: {e}"));
    }
    failures
}

fn state_function_matrix<V: Matrix>() {
    let _t = Timer::start(&format!("{} state x function matrix", V::VERSION));
    let fmus = V::all();
    let mut cases = V::cases();
    cases.extend(mode_cases::<V>());
    cases.extend(fmu_state_cases::<V>());
    // The table has one row per function of the version, and every function a case.
    let mut functions = V::functions();
    let mut rows: Vec<String> = V::table().iter().map(|(n, _)| n.to_string()).collect();
    functions.sort();
    rows.sort();
    assert_eq!(rows, functions, "the layer's table has a row per function of {}", V::VERSION);
    for f in &functions {
        assert!(cases.iter().any(|c| c.func == f) || V::WITHOUT_CASES.contains(&f.as_str()), "no case for {f}");
    }
    for c in &cases {
        assert!(rows.iter().any(|r| r == c.func), "{} has no row in the layer's table", c.func);
    }
    let mut total = 0usize;
    let mut failures = Vec::new();
    for fmu in &fmus {
        every_function_is_exported(fmu);
        V::check_fmu(fmu);
        let step_mode = |f: &V| {
            let mut i = f.instance("stepMode");
            V::drive(&mut i, V::STEP_MODE);
            i.snapshot_bytes()
        };
        let step_mode_bytes = step_mode(fmu);
        let foreign_bytes = fmus.iter().filter(|o| o.id() != fmu.id()).map(step_mode).collect();
        let ctx = Ctx { step_mode_bytes, foreign_bytes };
        let mut n = 0;
        for row in V::rows(fmu) {
            let reference = V::reference(fmu, row);
            let machine = V::machine(row);
            let allowed: Vec<&'static str> = V::table()
                .iter()
                .filter(|(_, states)| states.iter().any(|m| format!("{m:?}") == machine))
                .map(|(name, _)| *name)
                .collect();
            let at = RowContext { row, machine: &machine, allowed: &allowed };
            for case in cases.iter().filter(|c| (c.applies)(fmu)) {
                failures.extend(run_case(fmu, &at, case, &ctx, &reference));
                n += 1;
            }
            let mut inst = fmu.instance("matrix");
            V::drive_row(&mut inst, row);
            n += V::every_state_cases(fmu, inst);
        }
        n += V::instantiate_cases(fmu, &mut failures);
        println!("{}: {n} matrix cases", fmu.id());
        total += n;
    }
    println!(
        "{} state x function matrix: {total} cases over {} FMUs, {} failures",
        V::VERSION,
        fmus.len(),
        failures.len()
    );
    assert!(failures.is_empty(), "{} of {total} matrix cases failed:\n{}", failures.len(), failures.join("\n"));
}

/// Every function of the version's list, and the instantiate functions, is exported by `fmu`.
fn every_function_is_exported<V: Matrix>(fmu: &V) {
    let declared = V::functions().len() + V::INSTANTIATE.len();
    assert_eq!(declared, V::HEADER_FUNCTIONS, "{} declares {} functions", V::VERSION, V::HEADER_FUNCTIONS);
    let lib = unsafe { libloading::Library::new(fmu.so_path()) }.unwrap();
    let missing: Vec<String> = V::functions()
        .into_iter()
        .chain(V::INSTANTIATE.iter().map(|s| s.to_string()))
        .filter(|n| unsafe { lib.get::<*const ()>(n.as_bytes()) }.is_err())
        .collect();
    assert!(missing.is_empty(), "{}: not exported: {missing:?}", fmu.id());
}

for_each_version!(state_function_matrix);

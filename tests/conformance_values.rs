//! Conformance 5: bad values, through the FMI 2.0 and the FMI 3.0 API (`for_each_version!`).
//! NaN/Inf inputs are refused at the next doStep with a message naming the input, and the
//! instance is then where a failure leads (FMI 2.0 Error, FMI 3.0 Terminated); non-finite and
//! out-of-range parameters at ExitInitializationMode with a message naming the parameter; no
//! NaN leaves an FMU as an output with OK; unknown value references are refused by every typed
//! function (FMI 3.0 also every typed function of the wrong type, and an nValues that does not
//! match); a bad value never makes an FMU panic (Fatal) or hang.

mod common;

use common::fmi3::{Fmu3, Instance3};
use common::*;
use std::ptr::{null, null_mut};
use std::time::Duration;

const BAD: [f64; 3] = [f64::NAN, f64::INFINITY, f64::NEG_INFINITY];

fn fatal(s: u32, log: &[LogEntry]) -> bool {
    s == FATAL || log.iter().any(|e| e.status == FATAL)
}

/// An instance in Step Mode whose doStep with the input `v = x` was refused naming `v`.
fn refused_step<'a, V: Version>(fmu: &'a V, v: &Var, x: f64) -> V::Inst<'a> {
    let id = fmu.id();
    let mut inst = fmu.instance("bad");
    V::drive(&mut inst, V::STEP_MODE);
    assert_eq!(inst.set_real(&[v.vr], &[x]), OK, "{id}: Set{}({} = {x}) is accepted", V::REAL, v.name);
    let t = inst.time();
    let (s, _) = inst.do_step_at(t, fmu.step_size());
    let m = inst.messages();
    assert_eq!(s, ERROR, "{id}: doStep with {} = {x}: {}", v.name, V::status_name(s));
    assert!(names_word(&m, &v.name), "{id}: the message does not name {}: {m}", v.name);
    inst
}

fn non_finite_inputs_fail_at_the_next_do_step_naming_the_input<V: Version>() {
    let mut cases = 0;
    for fmu in V::all() {
        for v in fmu.inputs().into_iter().filter(|v| v.ty == Ty::Real) {
            for x in BAD {
                let mut inst = refused_step(&fmu, v, x);
                V::verify(&mut inst, V::AFTER_FAILURE)
                    .unwrap_or_else(|e| panic!("{}: after the failed doStep: {e}", fmu.id()));
                // The way on from there that both versions have: Reset.
                let mut inst = refused_step(&fmu, v, x);
                assert_eq!(inst.reset(), OK, "{}: reset: {}", fmu.id(), inst.messages());
                inst.init();
                inst.step(fmu.step_size());
                assert!(inst.reals(&fmu.output_vrs()).iter().all(|y| y.is_finite()), "{}", fmu.id());
                cases += 1;
            }
        }
    }
    println!("{} non-finite input cases: {cases}", V::VERSION);
}

fn non_finite_inputs_never_leave_as_outputs_or_panic<V: Version>() {
    let mut failures = Vec::new();
    let mut cases = 0;
    let get = format!("{}Get{}", V::PREFIX, V::REAL);
    for fmu in V::all() {
        let id = fmu.id();
        let outs = fmu.output_vrs();
        for v in fmu.inputs().into_iter().filter(|v| v.ty == Ty::Real) {
            for x in BAD {
                for state in [V::INITIALIZATION_MODE, V::STEP_MODE] {
                    let mut inst = fmu.instance("leak");
                    V::drive(&mut inst, state);
                    assert_eq!(inst.set_real(&[v.vr], &[x]), OK);
                    let (s, values) = inst.get_real(&outs);
                    let log = inst.take_log();
                    cases += 1;
                    let what = format!("{id}: {} = {x} in {state:?}, {get}(outputs)", v.name);
                    if fatal(s, &log) {
                        failures.push(format!("{what}: {}: {log:?}", V::status_name(FATAL)));
                    } else if s == OK {
                        let bad: Vec<String> = outs
                            .iter()
                            .zip(&values)
                            .filter(|(_, y)| !y.is_finite())
                            .map(|(vr, y)| format!("{} = {y}", fmu.by_vr(*vr, Ty::Real).unwrap().name))
                            .collect();
                        if !bad.is_empty() {
                            failures.push(format!("{what}: {} with {}", V::status_name(OK), bad.join(", ")));
                        }
                    } else if s != ERROR {
                        failures.push(format!("{what}: {}", V::status_name(s)));
                    }
                    // Still in Initialization Mode (the refusal changed nothing, or it answered):
                    // leaving it must not panic either.
                    if state == V::INITIALIZATION_MODE && (s == OK || V::after_refusal(state) == state) {
                        let s = inst.exit_init();
                        let log = inst.take_log();
                        cases += 1;
                        if fatal(s, &log) {
                            failures.push(format!(
                                "{id}: {} = {x}: {}ExitInitializationMode: {}: {log:?}",
                                v.name,
                                V::PREFIX,
                                V::status_name(FATAL)
                            ));
                        }
                    }
                }
            }
        }
    }
    println!("{} NaN-output cases: {cases}, failures: {}", V::VERSION, failures.len());
    assert!(failures.is_empty(), "{} NaN/Inf leaks or panics:\n{}", failures.len(), failures.join("\n"));
}

/// Sets `p = x` in Initialization Mode and exits it: refused naming `p`, then where a failure leads.
fn refused_at_exit<V: Version>(fmu: &V, p: &Var, x: f64) -> Result<(), String> {
    let id = fmu.id();
    let mut inst = fmu.instance("param");
    V::drive(&mut inst, V::INITIALIZATION_MODE);
    assert_eq!(inst.set_real(&[p.vr], &[x]), OK, "{id}: Set{}({} = {x})", V::REAL, p.name);
    let s = inst.exit_init();
    let m = inst.messages();
    if s != ERROR {
        return Err(format!("{id}: ExitInitializationMode with {} = {x}: {}", p.name, V::status_name(s)));
    }
    if !names_word(&m, &p.name) {
        return Err(format!("{id}: {} = {x}: the message does not name the variable: {m}", p.name));
    }
    V::verify(&mut inst, V::AFTER_FAILURE)
        .map_err(|e| format!("{id}: {} = {x}: not in {:?} after the refusal: {e}", p.name, V::AFTER_FAILURE))
}

fn non_finite_parameters_are_refused_at_exit_initialization_mode<V: Version>() {
    let mut cases = 0;
    let mut failures = Vec::new();
    for fmu in V::all() {
        for p in fmu.parameters().into_iter().filter(|v| v.ty == Ty::Real) {
            for x in BAD {
                failures.extend(refused_at_exit(&fmu, p, x).err());
                cases += 1;
            }
        }
    }
    println!("{} non-finite parameter cases: {cases}, failures: {}", V::VERSION, failures.len());
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

fn out_of_range_parameters_are_refused_at_exit_initialization_mode<V: Version>() {
    let mut cases = 0;
    let mut failures = Vec::new();
    for fmu in V::all() {
        for (name, x) in OUT_OF_RANGE {
            let Some(p) = fmu.vars().iter().find(|v| v.name == *name && v.is_parameter() && v.ty == Ty::Real) else {
                continue;
            };
            failures.extend(refused_at_exit(&fmu, p, *x).err());
            cases += 1;
        }
    }
    assert!(cases > 0);
    println!("{} out-of-range parameter cases: {cases}, failures: {}", V::VERSION, failures.len());
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

/// Every typed get and set function of a version, called with one value reference.
trait TypedCalls: Version {
    /// The calls with `vr` (and, in FMI 3.0, `n_values`): each one's name and status.
    fn typed_calls(inst: &Self::Inst<'_>, vr: u32, n_values: usize) -> Vec<(&'static str, u32)>;
    /// The version's refusals beyond unknown value references: the failures and the count.
    fn more_refusals(fmu: &Self) -> (Vec<String>, usize);
}

impl TypedCalls for Fmu {
    fn typed_calls(inst: &Instance, vr: u32, _: usize) -> Vec<(&'static str, u32)> {
        let (l, c) = (&inst.fmu.lib, inst.c);
        let vrs = [vr];
        let v = vrs.as_ptr();
        unsafe {
            vec![
                ("fmi2GetReal", l.fmi2GetReal(c, v, 1, [0.0].as_mut_ptr())),
                ("fmi2GetInteger", l.fmi2GetInteger(c, v, 1, [0].as_mut_ptr())),
                ("fmi2GetBoolean", l.fmi2GetBoolean(c, v, 1, [0].as_mut_ptr())),
                ("fmi2GetString", l.fmi2GetString(c, v, 1, [null()].as_mut_ptr())),
                ("fmi2SetReal", l.fmi2SetReal(c, v, 1, [0.0].as_ptr())),
                ("fmi2SetInteger", l.fmi2SetInteger(c, v, 1, [0].as_ptr())),
                ("fmi2SetBoolean", l.fmi2SetBoolean(c, v, 1, [0].as_ptr())),
                ("fmi2SetString", l.fmi2SetString(c, v, 1, [c"".as_ptr()].as_ptr())),
            ]
        }
    }
    fn more_refusals(_: &Fmu) -> (Vec<String>, usize) {
        (Vec::new(), 0)
    }
}

impl TypedCalls for Fmu3 {
    fn typed_calls(inst: &Instance3, vr: u32, nv: usize) -> Vec<(&'static str, u32)> {
        let (l, c) = (inst.lib(), inst.c);
        let vrs = [vr];
        let v = vrs.as_ptr();
        // The getter and the setter of each numeric type, on two values of that type's zero.
        macro_rules! get_and_set {
            ($($get:ident, $set:ident, $zero:expr;)*) => {
                vec![$(
                    (stringify!($get), l.$get(c, v, 1, [$zero; 2].as_mut_ptr(), nv)),
                    (stringify!($set), l.$set(c, v, 1, [$zero; 2].as_ptr(), nv)),
                )*]
            };
        }
        let mut calls = unsafe {
            get_and_set! {
                fmi3GetFloat32, fmi3SetFloat32, 0.0;
                fmi3GetFloat64, fmi3SetFloat64, 0.0;
                fmi3GetInt8, fmi3SetInt8, 0;
                fmi3GetUInt8, fmi3SetUInt8, 0;
                fmi3GetInt16, fmi3SetInt16, 0;
                fmi3GetUInt16, fmi3SetUInt16, 0;
                fmi3GetInt32, fmi3SetInt32, 0;
                fmi3GetUInt32, fmi3SetUInt32, 0;
                fmi3GetInt64, fmi3SetInt64, 0;
                fmi3GetUInt64, fmi3SetUInt64, 0;
                fmi3GetBoolean, fmi3SetBoolean, false;
            }
        };
        unsafe {
            calls.extend([
                ("fmi3GetString", l.fmi3GetString(c, v, 1, [null(); 2].as_mut_ptr(), nv)),
                ("fmi3GetBinary", l.fmi3GetBinary(c, v, 1, [0; 2].as_mut_ptr(), [null(); 2].as_mut_ptr(), nv)),
                ("fmi3SetString", l.fmi3SetString(c, v, 1, [c"".as_ptr(); 2].as_ptr(), nv)),
                ("fmi3SetBinary", l.fmi3SetBinary(c, v, 1, [0; 2].as_ptr(), [null(); 2].as_ptr(), nv)),
            ]);
        }
        calls
    }
    fn more_refusals(fmu: &Fmu3) -> (Vec<String>, usize) {
        let mut failures = Vec::new();
        // A Float64 input: every typed function but fmi3Get/SetFloat64 is of the wrong type.
        let vr = fmu.inputs().into_iter().find(|v| v.type_name == "Float64").map_or(fmu.output_vrs()[0], |v| v.vr);
        let (wrong_type, n) = refusals(fmu, vr, 1, "Float64", "fmi3GetFloat64");
        failures.extend(wrong_type.into_iter().filter(|e| !e.contains("fmi3SetFloat64")));
        // nValues 2 for one scalar: refused by every typed function.
        let (wrong_count, m) = refusals(fmu, vr, 2, "nValues", "");
        failures.extend(wrong_count);
        (failures, n + m)
    }
}

/// Runs each of `typed_calls` on a fresh Step Mode instance: the calls that did not return
/// Error with a message containing `says` (and leave the state a refusal leads to), skipping
/// the one `expected_ok`; and the number of calls.
fn refusals<V: TypedCalls>(fmu: &V, vr: u32, n_values: usize, says: &str, expected_ok: &str) -> (Vec<String>, usize) {
    let mut wrong = Vec::new();
    let id = fmu.id();
    let count = V::typed_calls(&fmu.instance("typed"), vr, n_values).len();
    for k in 0..count {
        let mut inst = fmu.instance("typed");
        V::drive(&mut inst, V::STEP_MODE);
        let (name, s) = V::typed_calls(&inst, vr, n_values).swap_remove(k);
        let m = inst.messages();
        if name == expected_ok {
            if s != OK {
                wrong.push(format!("{id}: {name}(vr {vr}) = {}: {m}", V::status_name(s)));
            }
            continue;
        }
        if s != ERROR || !m.contains(says) {
            wrong.push(format!("{id}: {name}(vr {vr}, nValues {n_values}) = {}: {m}", V::status_name(s)));
        } else if let Err(e) = V::verify(&mut inst, V::after_refusal(V::STEP_MODE)) {
            wrong.push(format!("{id}: {name}(vr {vr}, nValues {n_values}) refused: {e}"));
        }
    }
    (wrong, count)
}

fn unknown_value_references_and_wrong_types_are_refused<V: TypedCalls>() {
    let mut failures = Vec::new();
    let mut cases = 0;
    for fmu in V::all() {
        for vr in [fmu.unknown_vr(), u32::MAX, u32::MAX / 2] {
            let (wrong, n) = refusals(&fmu, vr, 1, "unknown value reference", "");
            failures.extend(wrong);
            cases += n;
        }
        let (wrong, n) = V::more_refusals(&fmu);
        failures.extend(wrong);
        cases += n;
        // After a refusal the instance works on: where the refusal left it, or after Reset.
        let mut inst = fmu.instance("vr");
        V::drive(&mut inst, V::STEP_MODE);
        assert_eq!(inst.get_real(&[fmu.unknown_vr()]).0, ERROR, "{}", fmu.id());
        if V::after_refusal(V::STEP_MODE) != V::STEP_MODE {
            assert_eq!(inst.reset(), OK, "{}: reset: {}", fmu.id(), inst.messages());
            inst.init();
        }
        inst.step(fmu.step_size());
        assert!(inst.reals(&fmu.output_vrs()).iter().all(|y| y.is_finite()), "{}", fmu.id());
    }
    println!(
        "{} unknown value reference / wrong type / nValues cases: {cases}, failures: {}",
        V::VERSION,
        failures.len()
    );
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

const HUGE_STEP_CHILD: &str = "CONFORMANCE_HUGE_STEP_CHILD";

fn huge_step_child<V: Version>() {
    let Ok(id) = std::env::var(HUGE_STEP_CHILD) else { return };
    let fmu = V::load(&id);
    let mut inst = fmu.instance("huge");
    V::drive(&mut inst, V::STEP_MODE);
    let t = inst.time();
    let (s, _) = inst.do_step_at(t, 1e6);
    let (g, v) = inst.get_real(&fmu.output_vrs());
    let finite = v.iter().all(|x| x.is_finite());
    raw_write(1, &format!("<<STATUS {} {} {finite}>>", V::status_name(s), V::status_name(g)));
    std::process::exit(0);
}

/// A doStep of 1e6 s must come back (done, or refused) in reasonable time: an FMU that loops
/// for hours on an absurd but legal step size hangs its master.
fn absurd_step_size_returns_promptly<V: Version>() {
    let mut failures = Vec::new();
    let child = format!("{}::huge_step_child", V::PREFIX);
    let ok = V::status_name(OK);
    for id in model_ids() {
        match run_child_within(&child, &[(HUGE_STEP_CHILD, id)], Duration::from_secs(20)) {
            Err(e) => failures.push(format!("{id}: {}DoStep(t, 1e6): {e}", V::PREFIX)),
            Ok((stdout, secs)) => {
                let line = between(&stdout, "<<STATUS ", ">>").unwrap_or("?").to_string();
                println!("{id}: {}DoStep(1e6): {line} in {secs:.1} s", V::PREFIX);
                if line.starts_with(ok) && !line.ends_with("true") {
                    failures.push(format!("{id}: {ok} with non-finite outputs after doStep(1e6)"));
                }
            }
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));
}

for_each_version!(
    non_finite_inputs_fail_at_the_next_do_step_naming_the_input,
    non_finite_inputs_never_leave_as_outputs_or_panic,
    non_finite_parameters_are_refused_at_exit_initialization_mode,
    out_of_range_parameters_are_refused_at_exit_initialization_mode,
    unknown_value_references_and_wrong_types_are_refused,
    huge_step_child,
    absurd_step_size_returns_promptly,
);

/// FMI 2.0 only: a refused initialisation leaves the instance in Error, from where
/// fmi2SetFMUstate leads out (FMI 3.0 has no Error state: conformance_matrix covers its
/// Terminated); resetting the parameter gives clean outputs.
#[test]
fn fmi2_set_fmu_state_leads_out_of_a_refused_initialisation() {
    for fmu in Fmu::all() {
        let Some(p) = fmu.parameters().into_iter().find(|v| v.ty == Ty::Real) else { continue };
        let mut inst = Instance::new(&fmu, "p");
        drive(&mut inst, State::InitializationMode);
        assert_eq!(inst.set_real(&[p.vr], &[f64::NAN]), OK);
        assert_eq!(inst.get_real(&fmu.output_vrs()).0, ERROR, "{}: outputs with a NaN parameter", fmu.id);
        let mut st = null_mut();
        assert_eq!(inst.get_fmu_state(&mut st), OK);
        assert_eq!(inst.exit_init(), ERROR);
        assert_eq!(inst.set_fmu_state(st), OK, "fmi2SetFMUstate leads out of Error");
        assert_eq!(probe(&inst), Some(State::InitializationMode));
        assert_eq!(inst.set_real(&[p.vr], &[p.start_real().unwrap()]), OK);
        assert_eq!(inst.exit_init(), OK, "{}: {}", fmu.id, inst.messages());
        assert_eq!(inst.free_fmu_state(&mut st), OK);
        continue_works(&mut inst, State::StepComplete);
    }
}

//! The C ABI of every FMU in the registry, called as an importer would: through the shared
//! library unpacked from `out/fmus/<Id>.fmu`, with the GUID and value references of its
//! `modelDescription.xml`.

mod common;

use common::*;
use std::ffi::{c_char, CString};
use std::ptr::{null, null_mut};

/// The platform and version strings; that every function is exported: conformance_matrix.rs
/// (`fmi2::state_function_matrix`).
#[test]
fn exports_the_full_api() {
    for fmu in Fmu::all() {
        let platform = unsafe { std::ffi::CStr::from_ptr(fmu.lib.fmi2GetTypesPlatform()) };
        let version = unsafe { std::ffi::CStr::from_ptr(fmu.lib.fmi2GetVersion()) };
        assert_eq!(platform.to_str().unwrap(), "default", "{}", fmu.id);
        assert_eq!(version.to_str().unwrap(), "2.0", "{}", fmu.id);
        assert_eq!(fmu.md.fmi_version, "2.0");
    }
}

#[test]
fn normal_call_sequence() {
    for fmu in Fmu::all() {
        let mut inst = Instance::new(&fmu, "normal");
        assert_eq!(inst.setup(0.0, Some(1.0)), OK, "{}", fmu.id);
        assert_eq!(inst.enter_init(), OK);
        inst.set_starts();
        assert!(succeeded(inst.exit_init()), "{}: {}", fmu.id, inst.messages());
        // Parameters and inputs read back exactly their XML start values.
        for v in fmu.reals().into_iter().filter(|v| v.is_parameter() || v.causality == Causality::Input) {
            let got = inst.reals(&[v.vr])[0];
            assert_eq!(got.to_bits(), v.start_real().unwrap().to_bits(), "{}: {} = {got}", fmu.id, v.name);
        }
        let outs = fmu.output_vrs();
        assert!(!outs.is_empty(), "{}: no outputs", fmu.id);
        let h = fmu.step_size();
        for k in 0..200 {
            for v in fmu.inputs().into_iter().filter(|v| v.ty == Ty::Real) {
                assert_eq!(inst.set_real(&[v.vr], &[fmu.sane_input(v, (k as f64 * 0.1).sin())]), OK);
            }
            inst.step(h);
            let values = inst.reals(&outs);
            assert!(values.iter().all(|x| x.is_finite()), "{}: step {k}: {values:?}", fmu.id);
        }
        let (s, t) = inst.real_status(LAST_SUCCESSFUL_TIME);
        assert_eq!(s, OK);
        assert!((t - 200.0 * h).abs() < 1e-12, "{}: time {t}", fmu.id);
        assert_eq!(inst.terminate(), OK);
        // Outputs stay readable after terminate.
        assert_eq!(inst.get_real(&outs).0, OK);
        let log = inst.take_log();
        assert!(log.iter().all(|e| e.status != ERROR && e.status != FATAL), "{}: {log:?}", fmu.id);
        inst.free();
    }
}

/// Every motor test needs the VibrationMotor in the registry.
fn motor() -> Fmu {
    assert!(model_ids().contains(&"VibrationMotor"), "the registry lost VibrationMotor");
    Fmu::load("VibrationMotor")
}

/// An instance of `fmu` named `name`, through initialization into Step Mode.
fn initialized<'a>(fmu: &'a Fmu, name: &str) -> Instance<'a> {
    let mut inst = Instance::new(fmu, name);
    inst.init();
    inst
}

type Call = fn(&mut Instance) -> fmi2Status;

fn illegal_calls() -> Vec<(State, &'static str, Call)> {
    fn first_output(i: &Instance) -> u32 {
        i.fmu.output_vrs()[0]
    }
    fn an_input_or_param(i: &Instance) -> u32 {
        i.fmu
            .inputs()
            .into_iter()
            .chain(i.fmu.parameters())
            .find(|v| v.ty == Ty::Real)
            .map(|v| v.vr)
            .expect("an input or parameter")
    }
    let mut calls: Vec<(State, &'static str, Call)> = vec![
        (State::Instantiated, "fmi2DoStep", |i| i.do_step(0.0, 1e-4)),
        (State::Instantiated, "fmi2ExitInitializationMode", |i| i.exit_init()),
        (State::Instantiated, "fmi2Terminate", |i| i.terminate()),
        (State::Instantiated, "fmi2GetReal", |i| i.get_real(&[first_output(i)]).0),
        (State::Instantiated, "fmi2GetRealStatus", |i| i.real_status(LAST_SUCCESSFUL_TIME).0),
        (State::Instantiated, "fmi2GetBooleanStatus", |i| i.boolean_status(TERMINATED).0),
        (State::InitializationMode, "fmi2DoStep", |i| i.do_step(0.0, 1e-4)),
        (State::InitializationMode, "fmi2EnterInitializationMode", |i| i.enter_init()),
        (State::InitializationMode, "fmi2SetupExperiment", |i| i.setup(0.0, None)),
        (State::InitializationMode, "fmi2Terminate", |i| i.terminate()),
        (State::InitializationMode, "fmi2GetRealStatus", |i| i.real_status(LAST_SUCCESSFUL_TIME).0),
        (State::StepComplete, "fmi2EnterInitializationMode", |i| i.enter_init()),
        (State::StepComplete, "fmi2ExitInitializationMode", |i| i.exit_init()),
        (State::StepComplete, "fmi2SetupExperiment", |i| i.setup(0.0, None)),
    ];
    // After fmi2Terminate and after an error alike, nothing may step or start the run again.
    let after_the_end: [(&'static str, Call); 6] = [
        ("fmi2DoStep", |i| {
            let t = i.t;
            i.do_step(t, 1e-4)
        }),
        ("fmi2Terminate", |i| i.terminate()),
        ("fmi2ExitInitializationMode", |i| i.exit_init()),
        ("fmi2EnterInitializationMode", |i| i.enter_init()),
        ("fmi2SetupExperiment", |i| i.setup(0.0, None)),
        ("fmi2SetReal", |i| {
            let vr = an_input_or_param(i);
            i.set_real(&[vr], &[0.5])
        }),
    ];
    for state in [State::Terminated, State::Error] {
        calls.extend(after_the_end.map(|(name, call)| (state, name, call)));
    }
    calls.push((State::Error, "fmi2GetRealStatus", |i| i.real_status(LAST_SUCCESSFUL_TIME).0));
    calls
}

#[test]
fn illegal_call_orders_are_refused_and_change_nothing() {
    let mut cases = 0;
    for fmu in Fmu::all() {
        for (state, name, call) in illegal_calls() {
            let mut inst = Instance::new(&fmu, "illegal");
            drive(&mut inst, state);
            let before = inst.snapshot_bytes();
            let status = call(&mut inst);
            let log = inst.take_log();
            assert_eq!(status, ERROR, "{}: {name} in {state:?} returned {}", fmu.id, status_name(status));
            assert!(
                log.iter().any(|e| e.status == ERROR
                    && e.message.contains("illegal call sequence")
                    && e.message.contains(name)),
                "{}: {name} in {state:?}: no 'illegal call sequence' message naming the call: {log:?}",
                fmu.id
            );
            assert!(log.iter().all(|e| e.format_is_percent_s && e.instance == "illegal"), "{log:?}");
            assert_eq!(
                inst.snapshot_bytes(),
                before,
                "{}: the refused {name} in {state:?} changed the FMU state",
                fmu.id
            );
            assert_eq!(probe(&inst), Some(state), "{}: {name} in {state:?}", fmu.id);
            continue_works(&mut inst, state);
            cases += 1;
        }
    }
    println!("illegal call orders checked: {cases}");
}

#[test]
fn fixed_parameter_after_initialization_is_refused() {
    for fmu in Fmu::all() {
        let fixed: Vec<&Var> = fmu.vars.iter().filter(|v| v.is_fixed_parameter() && v.ty == Ty::Real).collect();
        for p in fixed {
            let mut inst = Instance::new(&fmu, "fixed");
            drive(&mut inst, State::StepComplete);
            let before = inst.reals(&[p.vr]);
            assert_eq!(inst.set_real(&[p.vr], &[p.start_real().unwrap() * 0.5 + 1.0]), ERROR, "{}: {}", fmu.id, p.name);
            let m = inst.messages();
            assert!(m.contains(&p.name) && m.contains("fixed parameter"), "{}: {}: {m}", fmu.id, p.name);
            assert_eq!(bits(&inst.reals(&[p.vr])), bits(&before), "{}: {}", fmu.id, p.name);
            continue_works(&mut inst, State::StepComplete);
        }
        // Outputs can never be set.
        for o in fmu.outputs() {
            for state in [State::Instantiated, State::InitializationMode, State::StepComplete] {
                let mut inst = Instance::new(&fmu, "output");
                drive(&mut inst, state);
                assert_eq!(inst.set_real(&[o.vr], &[1.0]), ERROR, "{}: output {} in {state:?}", fmu.id, o.name);
                let m = inst.messages();
                let why = if o.ty == Ty::Real { "cannot be set" } else { "not a Real" };
                assert!(m.contains(&o.name) && m.contains(why), "{}: {}: {m}", fmu.id, o.name);
            }
        }
        // fmi2SetReal on a variable of another type says so, between steps as before them.
        for v in fmu.vars.iter().filter(|v| v.ty != Ty::Real) {
            for state in [State::Instantiated, State::StepComplete] {
                let mut inst = Instance::new(&fmu, "not-real");
                drive(&mut inst, state);
                assert_eq!(inst.set_real(&[v.vr], &[1.0]), ERROR, "{}: {} in {state:?}", fmu.id, v.name);
                let m = inst.messages();
                assert!(m.contains(&v.name) && m.contains("not a Real"), "{}: {} in {state:?}: {m}", fmu.id, v.name);
            }
        }
    }
}

/// Checks a rejected call: fmi2Error, an error message logged, nothing changed.
fn refused(inst: &Instance, before: &[u8], what: &str, status: fmi2Status) {
    assert_eq!(status, ERROR, "{}: {what} returned {}", inst.fmu.id, status_name(status));
    let log = inst.take_log();
    assert!(
        log.iter().any(|e| e.status == ERROR && !e.message.is_empty()),
        "{}: {what}: no message: {log:?}",
        inst.fmu.id
    );
    assert_eq!(inst.snapshot_bytes(), before, "{}: {what} changed the FMU state", inst.fmu.id);
}

#[test]
fn null_instance_is_refused_everywhere() {
    for fmu in Fmu::all() {
        let l = &fmu.lib;
        let c = null_mut();
        let vr = [0u32];
        let mut r = [0.0];
        let mut i = [0];
        let mut s: [fmi2String; 1] = [null()];
        let mut st: fmi2FMUstate = null_mut();
        let mut size = 0usize;
        let mut buf = [0 as c_char; 16];
        let mut status = 0;
        unsafe {
            let all = [
                ("SetDebugLogging", l.fmi2SetDebugLogging(c, 1, 0, null())),
                ("SetupExperiment", l.fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0)),
                ("EnterInitializationMode", l.fmi2EnterInitializationMode(c)),
                ("ExitInitializationMode", l.fmi2ExitInitializationMode(c)),
                ("Terminate", l.fmi2Terminate(c)),
                ("Reset", l.fmi2Reset(c)),
                ("GetReal", l.fmi2GetReal(c, vr.as_ptr(), 1, r.as_mut_ptr())),
                ("GetInteger", l.fmi2GetInteger(c, vr.as_ptr(), 1, i.as_mut_ptr())),
                ("GetBoolean", l.fmi2GetBoolean(c, vr.as_ptr(), 1, i.as_mut_ptr())),
                ("GetString", l.fmi2GetString(c, vr.as_ptr(), 1, s.as_mut_ptr())),
                ("SetReal", l.fmi2SetReal(c, vr.as_ptr(), 1, r.as_ptr())),
                ("SetInteger", l.fmi2SetInteger(c, vr.as_ptr(), 1, i.as_ptr())),
                ("SetBoolean", l.fmi2SetBoolean(c, vr.as_ptr(), 1, i.as_ptr())),
                ("SetString", l.fmi2SetString(c, vr.as_ptr(), 1, s.as_ptr())),
                ("GetFMUstate", l.fmi2GetFMUstate(c, &mut st)),
                ("SetFMUstate", l.fmi2SetFMUstate(c, st)),
                ("FreeFMUstate", l.fmi2FreeFMUstate(c, &mut st)),
                ("SerializedFMUstateSize", l.fmi2SerializedFMUstateSize(c, st, &mut size)),
                ("SerializeFMUstate", l.fmi2SerializeFMUstate(c, st, buf.as_mut_ptr(), 16)),
                ("DeSerializeFMUstate", l.fmi2DeSerializeFMUstate(c, buf.as_ptr(), 16, &mut st)),
                (
                    "GetDirectionalDerivative",
                    l.fmi2GetDirectionalDerivative(c, vr.as_ptr(), 1, vr.as_ptr(), 1, r.as_ptr(), r.as_mut_ptr()),
                ),
                ("SetRealInputDerivatives", l.fmi2SetRealInputDerivatives(c, vr.as_ptr(), 1, i.as_ptr(), r.as_ptr())),
                (
                    "GetRealOutputDerivatives",
                    l.fmi2GetRealOutputDerivatives(c, vr.as_ptr(), 1, i.as_ptr(), r.as_mut_ptr()),
                ),
                ("DoStep", l.fmi2DoStep(c, 0.0, 1e-3, 1)),
                ("CancelStep", l.fmi2CancelStep(c)),
                ("GetStatus", l.fmi2GetStatus(c, DO_STEP_STATUS, &mut status)),
                ("GetRealStatus", l.fmi2GetRealStatus(c, LAST_SUCCESSFUL_TIME, r.as_mut_ptr())),
                ("GetIntegerStatus", l.fmi2GetIntegerStatus(c, DO_STEP_STATUS, i.as_mut_ptr())),
                ("GetBooleanStatus", l.fmi2GetBooleanStatus(c, TERMINATED, i.as_mut_ptr())),
                ("GetStringStatus", l.fmi2GetStringStatus(c, PENDING_STATUS, s.as_mut_ptr())),
            ];
            for (name, status) in all {
                assert_eq!(status, ERROR, "{}: fmi2{name}(NULL, ...) returned {}", fmu.id, status_name(status));
            }
            l.fmi2FreeInstance(c);
        }
        assert!(st.is_null());
    }
}

#[test]
fn null_arguments_and_unknown_value_references_are_refused() {
    for fmu in Fmu::all() {
        for state in [State::Instantiated, State::InitializationMode, State::StepComplete, State::Terminated] {
            let mut inst = Instance::new(&fmu, "nulls");
            drive(&mut inst, state);
            let l = &fmu.lib;
            let c = inst.c;
            let before = inst.snapshot_bytes();
            let vr = [fmu.real_vrs()[0]];
            let bad = [fmu.unknown_vr()];
            let mut r = [0.0f64];
            let mut i = [0i32];
            let mut s: [fmi2String; 1] = [null()];
            let refused_in = |w: &str, status| refused(&inst, &before, &format!("{w} in {state:?}"), status);
            unsafe {
                refused_in("GetReal(vr NULL)", l.fmi2GetReal(c, null(), 1, r.as_mut_ptr()));
                refused_in("GetReal(value NULL)", l.fmi2GetReal(c, vr.as_ptr(), 1, null_mut()));
                refused_in("GetInteger(vr NULL)", l.fmi2GetInteger(c, null(), 1, i.as_mut_ptr()));
                refused_in("GetBoolean(value NULL)", l.fmi2GetBoolean(c, vr.as_ptr(), 1, null_mut()));
                refused_in("GetString(value NULL)", l.fmi2GetString(c, vr.as_ptr(), 1, null_mut()));
                refused_in("SetReal(vr NULL)", l.fmi2SetReal(c, null(), 1, r.as_ptr()));
                refused_in("SetReal(value NULL)", l.fmi2SetReal(c, vr.as_ptr(), 1, null()));
                refused_in("SetInteger(value NULL)", l.fmi2SetInteger(c, vr.as_ptr(), 1, null()));
                refused_in("SetBoolean(vr NULL)", l.fmi2SetBoolean(c, null(), 1, i.as_ptr()));
                refused_in("SetString(value NULL)", l.fmi2SetString(c, vr.as_ptr(), 1, null()));
                refused_in("SetString(string NULL)", l.fmi2SetString(c, vr.as_ptr(), 1, s.as_ptr()));
                refused_in("GetReal(unknown vr)", l.fmi2GetReal(c, bad.as_ptr(), 1, r.as_mut_ptr()));
                refused_in("SetReal(unknown vr)", l.fmi2SetReal(c, bad.as_ptr(), 1, r.as_ptr()));
                refused_in("GetInteger(unknown vr)", l.fmi2GetInteger(c, bad.as_ptr(), 1, i.as_mut_ptr()));
                refused_in("GetString(unknown vr)", l.fmi2GetString(c, bad.as_ptr(), 1, s.as_mut_ptr()));
                refused_in("GetFMUstate(NULL)", l.fmi2GetFMUstate(c, null_mut()));
                refused_in("SetFMUstate(NULL)", l.fmi2SetFMUstate(c, null_mut()));
                refused_in("FreeFMUstate(NULL)", l.fmi2FreeFMUstate(c, null_mut()));
                refused_in("SerializedFMUstateSize(NULL state)", l.fmi2SerializedFMUstateSize(c, null_mut(), &mut 0));
                let mut st = null_mut();
                assert_eq!(l.fmi2GetFMUstate(c, &mut st), OK);
                refused_in("SerializedFMUstateSize(size NULL)", l.fmi2SerializedFMUstateSize(c, st, null_mut()));
                refused_in("SerializeFMUstate(NULL buffer)", l.fmi2SerializeFMUstate(c, st, null_mut(), 100000));
                refused_in("DeSerializeFMUstate(NULL bytes)", l.fmi2DeSerializeFMUstate(c, null(), 100, &mut st));
                let bytes = inst.serialize(st).unwrap();
                refused_in(
                    "DeSerializeFMUstate(NULL out)",
                    l.fmi2DeSerializeFMUstate(c, bytes.as_ptr() as *const c_char, bytes.len(), null_mut()),
                );
                assert_eq!(l.fmi2FreeFMUstate(c, &mut st), OK);
                refused_in("SetDebugLogging(categories NULL)", l.fmi2SetDebugLogging(c, 1, 2, null()));
                let cats = [null::<c_char>()];
                refused_in("SetDebugLogging(category NULL)", l.fmi2SetDebugLogging(c, 1, 1, cats.as_ptr()));
                if matches!(state, State::StepComplete | State::Terminated) {
                    refused_in("GetRealStatus(value NULL)", l.fmi2GetRealStatus(c, LAST_SUCCESSFUL_TIME, null_mut()));
                    refused_in("GetBooleanStatus(value NULL)", l.fmi2GetBooleanStatus(c, TERMINATED, null_mut()));
                    refused_in("GetStatus(value NULL)", l.fmi2GetStatus(c, DO_STEP_STATUS, null_mut()));
                }
                // A partly valid request is refused whole.
                if state != State::Instantiated {
                    let mixed = [vr[0], bad[0]];
                    let mut out = [-1.5f64, -2.5];
                    refused_in("GetReal(valid + unknown)", l.fmi2GetReal(c, mixed.as_ptr(), 2, out.as_mut_ptr()));
                }
                let settable = fmu.inputs().into_iter().chain(fmu.parameters()).find(|v| v.ty == Ty::Real);
                if let (Some(v), State::Instantiated | State::InitializationMode) = (settable, state) {
                    let mixed = [v.vr, bad[0]];
                    refused_in("SetReal(valid + unknown)", l.fmi2SetReal(c, mixed.as_ptr(), 2, [0.25, 0.5].as_ptr()));
                }
            }
            assert_eq!(probe(&inst), Some(state));
            continue_works(&mut inst, state);
        }
    }
}

fn try_instantiate(
    fmu: &Fmu,
    name: *const c_char,
    kind: i32,
    guid: *const c_char,
    resources: *const c_char,
    callbacks: *const fmi_sys::fmi2::fmi2CallbackFunctions,
) -> fmi2Component {
    unsafe { fmu.lib.fmi2Instantiate(name, kind as _, guid, resources, callbacks, 0, 0) }
}

#[test]
fn instantiate_refuses_bad_arguments() {
    for fmu in Fmu::all() {
        let sink = Box::new(LogSink::default());
        let cb = callbacks(&*sink);
        let name = c"bad";
        let wrong_guid = c"{00000000-0000-0000-0000-000000000000}";
        let res = fmu.resource_uri.as_ptr();
        let take = || std::mem::take(&mut *sink.entries.lock().unwrap());
        let cases: [(&str, *const c_char, i32, *const c_char, bool); 6] = [
            ("fmuType 7", name.as_ptr(), 7, fmu.guid.as_ptr(), true),
            ("model exchange, wrong token", name.as_ptr(), MODEL_EXCHANGE as i32, wrong_guid.as_ptr(), true),
            ("wrong GUID", name.as_ptr(), CO_SIMULATION as i32, wrong_guid.as_ptr(), true),
            ("NULL GUID", name.as_ptr(), CO_SIMULATION as i32, null(), true),
            ("empty name", c"".as_ptr(), CO_SIMULATION as i32, fmu.guid.as_ptr(), true),
            ("NULL name", null(), CO_SIMULATION as i32, fmu.guid.as_ptr(), true),
        ];
        for (what, n, kind, guid, _) in cases {
            let c = try_instantiate(&fmu, n, kind, guid, res, &*cb);
            assert!(c.is_null(), "{}: fmi2Instantiate with {what} returned an instance", fmu.id);
            let log = take();
            assert!(
                log.iter().any(|e| e.status == ERROR && !e.message.is_empty()),
                "{}: {what}: no message: {log:?}",
                fmu.id
            );
            if what.contains("GUID") {
                assert!(log.iter().any(|e| e.message.contains("GUID")), "{}: {what}: {log:?}", fmu.id);
            }
            if what == "fmuType 7" {
                assert!(log.iter().any(|e| e.message.contains("fmuType 7")), "{log:?}");
            }
        }
        // No callbacks at all, and callbacks without a logger.
        let c = try_instantiate(&fmu, name.as_ptr(), CO_SIMULATION as i32, fmu.guid.as_ptr(), res, null());
        assert!(c.is_null(), "{}: NULL functions accepted", fmu.id);
        let mut no_logger = callbacks(&*sink);
        no_logger.logger = None;
        let c = try_instantiate(&fmu, name.as_ptr(), CO_SIMULATION as i32, fmu.guid.as_ptr(), res, &*no_logger);
        assert!(c.is_null(), "{}: functions without a logger accepted", fmu.id);
    }
}

#[test]
fn instantiate_accepts_resource_locations() {
    for fmu in Fmu::all() {
        let spaced = fmu.root.join("with space é");
        std::fs::create_dir_all(&spaced).unwrap();
        let encoded = url::Url::from_directory_path(&spaced).unwrap().to_string();
        assert!(encoded.contains("%20"), "{encoded}");
        let dir = fmu.root.join("resources").display().to_string();
        let locations: Vec<Option<String>> = vec![
            None,
            Some(format!("file:{dir}")),
            Some(format!("file://{dir}")),
            Some(format!("file:///{}", dir.trim_start_matches('/'))),
            Some(encoded),
            Some(format!("{dir}/")),
        ];
        for loc in locations {
            let sink = Box::new(LogSink::default());
            let cb = callbacks(&*sink);
            let cloc = loc.as_ref().map(|l| CString::new(l.as_str()).unwrap());
            let p = cloc.as_ref().map_or(null(), |c| c.as_ptr());
            let c = try_instantiate(&fmu, c"res".as_ptr(), CO_SIMULATION as i32, fmu.guid.as_ptr(), p, &*cb);
            let log = sink.entries.lock().unwrap().clone();
            assert!(!c.is_null(), "{}: fmuResourceLocation {loc:?} refused: {log:?}", fmu.id);
            assert!(log.is_empty(), "{}: fmuResourceLocation {loc:?}: {log:?}", fmu.id);
            unsafe { fmu.lib.fmi2FreeInstance(c) };
        }
    }
}

#[test]
fn fmu_state_round_trip_continues_bit_identically() {
    for fmu in Fmu::all() {
        assert!(fmu.cap(|c| c.can_get_and_set_fmu_state), "{}: canGetAndSetFMUstate", fmu.id);
        assert!(fmu.cap(|c| c.can_serialize_fmu_state), "{}: canSerializeFMUstate", fmu.id);
        let h = fmu.step_size();
        let mut a = initialized(&fmu, "A");
        run_steps(&mut a, 0, 100, h, 0.0);
        let mut saved = null_mut();
        assert_eq!(a.get_fmu_state(&mut saved), OK);
        let t_saved = a.t;
        let reference = run_steps(&mut a, 100, 100, h, 0.0);
        // Restore in the same instance.
        assert_eq!(a.set_fmu_state(saved), OK);
        a.t = t_saved;
        assert_eq!(a.real_status(LAST_SUCCESSFUL_TIME), (OK, t_saved));
        assert_eq!(run_steps(&mut a, 100, 100, h, 0.0), reference, "{}: restored run differs", fmu.id);
        // Serialize, deserialize into a second instance, continue there.
        let bytes = a.serialize(saved).unwrap();
        let mut b = Instance::new(&fmu, "B");
        let mut restored = null_mut();
        assert_eq!(b.deserialize(&bytes, &mut restored), OK, "{}: {}", fmu.id, b.messages());
        assert_eq!(b.set_fmu_state(restored), OK);
        b.t = t_saved;
        assert_eq!(probe(&b), Some(State::StepComplete));
        assert_eq!(run_steps(&mut b, 100, 100, h, 0.0), reference, "{}: deserialized run differs", fmu.id);
        // The serialized form of the deserialized state is the same bytes.
        assert_eq!(b.serialize(restored).unwrap(), bytes);
        assert_eq!(b.free_fmu_state(&mut restored), OK);
        assert!(restored.is_null());
        assert_eq!(a.free_fmu_state(&mut saved), OK);
        // A state freed is no longer accepted... (its pointer value is kept only to compare).
    }
}

#[test]
fn get_fmu_state_with_existing_state_reuses_it() {
    for fmu in Fmu::all() {
        let h = fmu.step_size();
        let mut a = initialized(&fmu, "reuse");
        let mut s = null_mut();
        assert_eq!(a.get_fmu_state(&mut s), OK);
        let first = s;
        let t0 = a.t;
        run_steps(&mut a, 0, 20, h, 1.0);
        let t1 = a.t;
        let later = a.snapshot_bytes();
        assert_eq!(a.get_fmu_state(&mut s), OK);
        assert_eq!(s, first, "{}: fmi2GetFMUstate with a state did not reuse it", fmu.id);
        assert_eq!(a.serialize(s).unwrap(), later, "{}: the reused state does not hold the new state", fmu.id);
        run_steps(&mut a, 20, 5, h, 1.0);
        assert_eq!(a.set_fmu_state(s), OK);
        assert_eq!(a.real_status(LAST_SUCCESSFUL_TIME), (OK, t1));
        assert_ne!(t0, t1);
        // A state this instance did not issue is refused, in the slot and as an argument.
        let mut foreign = Box::new([0u64; 32]);
        let mut garbage: fmi2FMUstate = foreign.as_mut_ptr() as fmi2FMUstate;
        let before = a.snapshot_bytes();
        refused(&a, &before, "GetFMUstate(garbage slot)", a.get_fmu_state(&mut garbage));
        refused(&a, &before, "SetFMUstate(garbage)", a.set_fmu_state(garbage));
        refused(&a, &before, "FreeFMUstate(garbage)", a.free_fmu_state(&mut garbage));
        assert_eq!(foreign[0], 0, "the FMU wrote into memory it did not own");
        // Another instance's state is not ours either.
        let b = initialized(&fmu, "other");
        let before_b = b.snapshot_bytes();
        refused(&b, &before_b, "SetFMUstate(another instance's)", b.set_fmu_state(s));
        let mut s2 = s;
        refused(&b, &before_b, "FreeFMUstate(another instance's)", b.free_fmu_state(&mut s2));
        // Freed: refused afterwards; freeing NULL is a no-op.
        assert_eq!(a.free_fmu_state(&mut s), OK);
        assert!(s.is_null());
        let mut dangling = first;
        refused(&a, &before, "SetFMUstate(freed)", a.set_fmu_state(dangling));
        refused(&a, &before, "FreeFMUstate(freed)", a.free_fmu_state(&mut dangling));
        let mut none = null_mut();
        assert_eq!(a.free_fmu_state(&mut none), OK);
    }
}

/// Bytes that claim to be a state of another FMU: the same header with another GUID.
fn with_other_guid(bytes: &[u8], guid: &str) -> Vec<u8> {
    let mut b = bytes.to_vec();
    let at = b.windows(guid.len()).position(|w| w == guid.as_bytes()).expect("GUID inside the state");
    b[at + 1] = if b[at + 1] == b'0' { b'1' } else { b'0' };
    b
}

#[test]
fn deserialize_refuses_foreign_corrupt_and_truncated_bytes() {
    let fmus = Fmu::all();
    let mut foreign_checked = 0;
    for fmu in &fmus {
        let mut a = Instance::new(fmu, "deser");
        drive(&mut a, State::StepComplete);
        let bytes = a.snapshot_bytes();
        let before = bytes.clone();
        let mut bad: Vec<(String, Vec<u8>)> = vec![
            ("empty".into(), vec![]),
            ("truncated by one".into(), bytes[..bytes.len() - 1].to_vec()),
            ("half".into(), bytes[..bytes.len() / 2].to_vec()),
            ("header only".into(), bytes[..8].to_vec()),
            ("one trailing byte".into(), [bytes.as_slice(), &[0]].concat()),
            ("bad magic".into(), {
                let mut b = bytes.clone();
                b[0] ^= 0xff;
                b
            }),
            ("other GUID".into(), with_other_guid(&bytes, &fmu.md.guid)),
            ("GUID length absurd".into(), {
                let mut b = bytes.clone();
                b[8..12].copy_from_slice(&u32::MAX.to_le_bytes());
                b
            }),
            ("random".into(), (0..bytes.len()).map(|i| (i * 7919 % 251) as u8).collect()),
        ];
        for other in fmus.iter().filter(|o| o.id != fmu.id) {
            let mut o = Instance::new(other, "other");
            drive(&mut o, State::StepComplete);
            bad.push((format!("state of {}", other.id), o.snapshot_bytes()));
            foreign_checked += 1;
        }
        for (what, b) in &bad {
            let mut s = null_mut();
            let status = a.deserialize(b, &mut s);
            assert!(s.is_null(), "{}: {what}: a state was issued", fmu.id);
            refused(&a, &before, &format!("DeSerializeFMUstate({what})"), status);
            // Into an existing state: refused, the state keeps its content.
            let mut existing = null_mut();
            assert_eq!(a.get_fmu_state(&mut existing), OK);
            let kept = existing;
            refused(&a, &before, &format!("DeSerializeFMUstate({what}) into a state"), a.deserialize(b, &mut existing));
            assert_eq!(existing, kept);
            assert_eq!(a.serialize(existing).unwrap(), before);
            assert_eq!(a.free_fmu_state(&mut existing), OK);
        }
        continue_works(&mut a, State::StepComplete);
    }
    println!("foreign FMU states checked: {foreign_checked}");
}

#[test]
fn two_motor_instances_d_and_e_are_independent() {
    let fmu = motor();
    let phi = fmu.var("phi").vr;
    let vs = fmu.var("V_s").vr;
    let outs = fmu.output_vrs();
    let h = fmu.step_size();
    let run_alone = |angle: f64| {
        let mut i = Instance::new(&fmu, "alone");
        i.init_with(&[(phi, angle)]);
        let mut rec = Vec::new();
        for _ in 0..500 {
            assert_eq!(i.set_real(&[vs], &[1.2]), OK);
            i.step(h);
            rec.push(i.reals(&outs));
        }
        rec
    };
    let d_alone = run_alone(std::f64::consts::FRAC_PI_2);
    let e_alone = run_alone(-std::f64::consts::FRAC_PI_2);
    let mut d = Instance::new(&fmu, "motorD");
    let mut e = Instance::new(&fmu, "motorE");
    assert_eq!(d.setup(0.0, None), OK);
    assert_eq!(e.setup(0.0, None), OK);
    assert_eq!(d.enter_init(), OK);
    assert_eq!(e.enter_init(), OK);
    assert_eq!(d.set_real(&[phi], &[std::f64::consts::FRAC_PI_2]), OK);
    assert_eq!(e.set_real(&[phi], &[-std::f64::consts::FRAC_PI_2]), OK);
    assert_eq!(d.exit_init(), OK);
    assert_eq!(e.exit_init(), OK);
    let f_x = outs.iter().position(|&v| v == fmu.var("f_x").vr).unwrap();
    let mut moved = false;
    for k in 0..500 {
        assert_eq!(d.set_real(&[vs], &[1.2]), OK);
        assert_eq!(e.set_real(&[vs], &[1.2]), OK);
        d.step(h);
        e.step(h);
        let (dv, ev) = (d.reals(&outs), e.reals(&outs));
        assert_eq!(bits(&dv), bits(&d_alone[k]), "motor D, step {k}: interleaving changed it");
        assert_eq!(bits(&ev), bits(&e_alone[k]), "motor E, step {k}: interleaving changed it");
        // Eq (2): f_x is proportional to sin(phi), the rotor dynamics do not depend on phi.
        assert_eq!(dv[f_x], -ev[f_x], "step {k}: f_x of D and E");
        moved |= dv[f_x] != 0.0;
    }
    assert!(moved, "f_x stayed 0: the motors never turned");
    assert_eq!(d.messages(), "");
    assert_eq!(e.messages(), "");
}

#[test]
fn instances_of_every_fmu_are_independent() {
    for fmu in Fmu::all() {
        let h = fmu.step_size();
        let mut alone1 = initialized(&fmu, "a1");
        let r1 = run_steps(&mut alone1, 0, 100, h, 0.0);
        let mut alone2 = initialized(&fmu, "a2");
        let r2 = run_steps(&mut alone2, 0, 100, h, 2.0);
        let mut x = Instance::new(&fmu, "x");
        let mut y = Instance::new(&fmu, "y");
        x.init();
        y.init();
        let mut rx = Vec::new();
        let mut ry = Vec::new();
        for k in 0..100 {
            rx.extend(run_steps(&mut x, k, 1, h, 0.0));
            ry.extend(run_steps(&mut y, k, 1, h, 2.0));
        }
        assert_eq!(rx, r1, "{}: interleaved instance x differs", fmu.id);
        assert_eq!(ry, r2, "{}: interleaved instance y differs", fmu.id);
    }
}

#[test]
fn reset_returns_to_start_values() {
    for fmu in Fmu::all() {
        let h = fmu.step_size();
        let reals = fmu.real_vrs();
        let mut fresh = Instance::new(&fmu, "fresh");
        let fresh_instantiated = fresh.snapshot_bytes();
        fresh.init();
        let fresh_values = fresh.reals(&reals);
        for from in REACHABLE {
            let mut inst = Instance::new(&fmu, "reset");
            drive(&mut inst, from);
            if from == State::StepComplete {
                run_steps(&mut inst, 0, 50, h, 0.5);
                // Change every parameter, too.
                for p in fmu.parameters().into_iter().filter(|v| v.is_tunable_parameter() && v.ty == Ty::Real) {
                    assert_eq!(inst.set_real(&[p.vr], &[p.start_real().unwrap() * 1.01]), OK);
                }
            }
            if from == State::InitializationMode {
                for p in fmu.parameters().into_iter().filter(|v| v.ty == Ty::Real) {
                    assert_eq!(inst.set_real(&[p.vr], &[p.start_real().unwrap() * 1.01 + 0.001]), OK);
                }
            }
            assert_eq!(inst.reset(), OK, "{}: reset in {from:?}: {}", fmu.id, inst.messages());
            assert_eq!(probe(&inst), Some(State::Instantiated));
            assert_eq!(
                inst.snapshot_bytes(),
                fresh_instantiated,
                "{}: reset from {from:?} != a fresh instance",
                fmu.id
            );
            inst.init();
            assert_eq!(bits(&inst.reals(&reals)), bits(&fresh_values), "{}: values after reset from {from:?}", fmu.id);
        }
    }
}

#[test]
fn debug_logging_categories() {
    for fmu in Fmu::all() {
        let declared: Vec<String> = fmu
            .md
            .log_categories
            .as_ref()
            .map(|l| l.categories.iter().map(|c| c.name.clone()).collect())
            .unwrap_or_default();
        assert_eq!(declared, CATEGORIES, "{}: log categories of the XML", fmu.id);
        let inst = Instance::new(&fmu, "dbg");
        let before = inst.snapshot_bytes();
        assert_eq!(inst.set_debug_logging(true, &["logNoSuchThing"]), ERROR);
        let m = inst.messages();
        assert!(m.contains("logNoSuchThing"), "{}: {m}", fmu.id);
        assert_eq!(inst.set_debug_logging(true, &["logEvents", "nope"]), ERROR);
        assert!(inst.messages().contains("nope"));
        assert_eq!(inst.snapshot_bytes(), before);
        // Nothing was enabled by the refused calls: a legal call logs nothing.
        assert_eq!(inst.enter_init(), OK);
        assert!(inst.take_log().is_empty(), "{}: a refused SetDebugLogging enabled something", fmu.id);
        for c in CATEGORIES {
            assert_eq!(inst.set_debug_logging(true, &[c]), OK, "{}: {c}", fmu.id);
        }
        assert_eq!(inst.set_debug_logging(false, &[]), OK);
        assert_eq!(inst.set_debug_logging(true, &["logAll"]), OK);
        inst.clear_log();
        assert_eq!(inst.exit_init(), OK);
        let log = inst.take_log();
        assert!(
            log.iter().any(|e| e.category == "logAll" && e.message.contains("fmi2ExitInitializationMode")),
            "{}: {log:?}",
            fmu.id
        );
        assert_eq!(inst.set_debug_logging(false, &[]), OK);
        inst.clear_log();
        assert_eq!(unsafe { fmu.lib.fmi2GetString(inst.c, null(), 0, null_mut()) }, OK);
        assert!(inst.take_log().is_empty(), "{}: logging off still logs", fmu.id);
    }
}

#[test]
fn status_queries_answer() {
    for fmu in Fmu::all() {
        let mut inst = initialized(&fmu, "status");
        let h = fmu.step_size();
        for _ in 0..7 {
            inst.step(h);
        }
        let t = inst.t;
        assert_eq!(inst.real_status(LAST_SUCCESSFUL_TIME), (OK, t), "{}", fmu.id);
        assert_eq!(inst.boolean_status(TERMINATED), (OK, 0), "{}", fmu.id);
        let mut st = 77;
        assert_eq!(unsafe { fmu.lib.fmi2GetStatus(inst.c, DO_STEP_STATUS, &mut st) }, DISCARD, "{}", fmu.id);
        assert_eq!(inst.real_status(DO_STEP_STATUS).0, DISCARD);
        assert_eq!(inst.real_status(99).0, DISCARD, "unknown status kind");
        assert_eq!(inst.boolean_status(99).0, DISCARD, "unknown status kind");
        assert_eq!(inst.terminate(), OK);
        assert_eq!(inst.real_status(LAST_SUCCESSFUL_TIME), (OK, t));
        assert_eq!(inst.boolean_status(TERMINATED), (OK, 0));
    }
}

#[test]
fn do_step_arguments_are_checked() {
    for fmu in Fmu::all() {
        let mut inst = initialized(&fmu, "steps");
        let h = fmu.step_size();
        inst.step(h);
        let t = inst.t;
        let before = inst.snapshot_bytes();
        for (what, tt, hh) in [
            ("h = 0", t, 0.0),
            ("h < 0", t, -h),
            ("h NaN", t, f64::NAN),
            ("h infinite", t, f64::INFINITY),
            ("t ahead", t + h, h),
            ("t behind", t - h, h),
            ("t = 0 after a step", 0.0, h),
            ("t NaN", f64::NAN, h),
        ] {
            let s = inst.do_step(tt, hh);
            refused(&inst, &before, &format!("fmi2DoStep({what})"), s);
        }
        inst.step(h);
        // Stop time.
        let mut stop = Instance::new(&fmu, "stop");
        assert_eq!(stop.setup(0.0, Some(3.0 * h)), OK);
        assert_eq!(stop.enter_init(), OK);
        assert_eq!(stop.exit_init(), OK);
        stop.step(2.0 * h);
        let before = stop.snapshot_bytes();
        {
            let st = stop.do_step(2.0 * h, 2.0 * h);
            refused(&stop, &before, "fmi2DoStep past stopTime", st);
        }
        stop.step(h);
        // SetupExperiment arguments.
        let mut s = Instance::new(&fmu, "setup");
        let before = s.snapshot_bytes();
        {
            let st = s.setup(f64::NAN, None);
            refused(&s, &before, "SetupExperiment(start NaN)", st);
        }
        {
            let st = s.setup(1.0, Some(0.5));
            refused(&s, &before, "SetupExperiment(stop < start)", st);
        }
        {
            let st = s.setup(0.0, Some(f64::NAN));
            refused(&s, &before, "SetupExperiment(stop NaN)", st);
        }
        // A start time other than 0.
        assert_eq!(s.setup(2.5, None), OK);
        assert_eq!(s.enter_init(), OK);
        assert_eq!(s.exit_init(), OK);
        let before = s.snapshot_bytes();
        {
            let st = s.do_step(0.0, h);
            refused(&s, &before, "fmi2DoStep(t = 0 with startTime 2.5)", st);
        }
        s.step(h);
        assert_eq!(s.real_status(LAST_SUCCESSFUL_TIME), (OK, 2.5 + h));
    }
}

#[test]
fn variable_step_sizes_work() {
    for fmu in Fmu::all() {
        let base = fmu.step_size();
        let mut inst = initialized(&fmu, "var");
        let outs = fmu.output_vrs();
        let mut t = 0.0;
        for k in 0..300 {
            let h = base * [1.0, 0.5, 3.0, 0.125, 7.3, 1e-3][k % 6];
            inst.step(h);
            t += h;
            let v = inst.reals(&outs);
            assert!(v.iter().all(|x| x.is_finite()), "{}: {v:?}", fmu.id);
        }
        assert_eq!(inst.real_status(LAST_SUCCESSFUL_TIME), (OK, t));
        // One step of 2h and two of h end at the same time (results may differ by the solver).
        let mut a = Instance::new(&fmu, "a");
        let mut b = Instance::new(&fmu, "b");
        a.init();
        b.init();
        a.step(2.0 * base);
        b.step(base);
        b.step(base);
        assert_eq!(a.real_status(LAST_SUCCESSFUL_TIME).1, b.real_status(LAST_SUCCESSFUL_TIME).1);
    }
}

const QUIET_CHILD: &str = "C_ABI_QUIET_CHILD";

/// In the child: a normal run and every kind of error, between markers on fd 1 and fd 2.
#[test]
fn quiet_child_sequence() {
    if std::env::var(QUIET_CHILD).is_err() {
        return; // only meaningful as the child of fmu_never_writes_to_stdout_or_stderr
    }
    raw_write(1, "<<BEGIN>>");
    raw_write(2, "<<BEGIN>>");
    for fmu in Fmu::all() {
        let mut inst = Instance::with_logging(&fmu, "quiet", true);
        assert_eq!(inst.set_debug_logging(true, &[]), OK);
        assert_eq!(inst.do_step(0.0, 1.0), ERROR);
        inst.init();
        run_steps(&mut inst, 0, 20, fmu.step_size(), 0.0);
        assert_eq!(inst.set_debug_logging(true, &["noSuchCategory"]), ERROR);
        assert_eq!(inst.get_real(&[fmu.unknown_vr()]).0, ERROR);
        let mut s = null_mut();
        assert_eq!(inst.deserialize(b"garbage", &mut s), ERROR);
        drop(inst);
        let mut e = Instance::new(&fmu, "error");
        drive(&mut e, State::Error);
        assert_eq!(e.terminate(), ERROR);
        let _ = try_instantiate(&fmu, c"x".as_ptr(), MODEL_EXCHANGE as i32, fmu.guid.as_ptr(), null(), null());
        let cb = callbacks(null());
        let _ = try_instantiate(&fmu, c"x".as_ptr(), CO_SIMULATION as i32, c"{bad}".as_ptr(), null(), &*cb);
    }
    raw_write(1, "<<END>>");
    raw_write(2, "<<END>>");
    std::process::exit(0);
}

#[test]
fn fmu_never_writes_to_stdout_or_stderr() {
    let out = run_child("quiet_child_sequence", &[(QUIET_CHILD, "1")]);
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "child failed: {}\nstdout: {stdout}\nstderr: {stderr}", out.status);
    for (name, text) in [("stdout", &stdout), ("stderr", &stderr)] {
        let inner = between(text, "<<BEGIN>>", "<<END>>").unwrap_or_else(|| panic!("{name}: markers missing: {text}"));
        assert_eq!(inner, "", "the FMU wrote to {name}");
        let after = &text[text.find("<<END>>").unwrap() + 7..];
        assert_eq!(after, "", "the FMU wrote to {name} at exit");
    }
}

/// An FMU state carries nothing of the instance that made it: a PositionController state taken
/// before initialization, restored into an instance unpacked elsewhere after the first one's
/// folder is gone, reads its feed-forward table from its own resources.
#[test]
fn a_restored_state_uses_the_restoring_instances_resources() {
    let (bytes, old_root) = {
        let fmu = Fmu::load("PositionController");
        let mut a = Instance::new(&fmu, "a");
        assert_eq!(a.setup(0.0, None), OK, "{}", a.messages());
        let bytes = a.snapshot_bytes();
        a.free();
        (bytes, fmu.root.clone())
    };
    assert!(!old_root.exists(), "the first unpack folder is deleted");
    let old = old_root.to_string_lossy().into_owned();
    assert!(!bytes.windows(old.len()).any(|w| w == old.as_bytes()), "the state bytes hold no local path");
    let fmu = Fmu::load("PositionController");
    let mut b = Instance::new(&fmu, "b");
    let mut state = null_mut();
    assert_eq!(b.deserialize(&bytes, &mut state), OK, "{}", b.messages());
    assert_eq!(b.set_fmu_state(state), OK, "{}", b.messages());
    assert_eq!(b.enter_init(), OK, "{}", b.messages());
    assert_eq!(b.exit_init(), OK, "{}", b.messages());
    b.step(1e-5);
    assert_eq!(b.free_fmu_state(&mut state), OK);
    b.free();
}

/// Importers built on FMI Library instantiate with loggingOn = fmi2True whenever their own log
/// level is above zero. That enables events and warnings (errors always pass) but not the
/// per-call trace of logAll, which only fmi2SetDebugLogging turns on (issue 13 item 5).
#[test]
fn logging_on_at_instantiate_does_not_trace_calls() {
    for fmu in Fmu::all() {
        let mut inst = Instance::with_logging(&fmu, "loggingOn", true);
        inst.init();
        run_steps(&mut inst, 0, 20, fmu.step_size(), 0.3);
        let _ = inst.reals(&fmu.output_vrs());
        let log = inst.take_log();
        assert!(log.iter().all(|e| e.category != "logAll"), "{}: loggingOn alone traced calls: {log:?}", fmu.id);
        // An error still arrives.
        assert_eq!(inst.get_real(&[fmu.unknown_vr()]).0, ERROR);
        let log = inst.take_log();
        assert!(log.iter().any(|e| e.status == ERROR && e.category == "logStatusError"), "{}: {log:?}", fmu.id);
        // Naming logAll turns the trace on; naming it off turns it off again.
        assert_eq!(inst.set_debug_logging(true, &["logAll"]), OK);
        inst.step(fmu.step_size());
        let log = inst.take_log();
        assert!(log.iter().any(|e| e.category == "logAll" && e.message.contains("fmi2DoStep")), "{}: {log:?}", fmu.id);
        assert_eq!(inst.set_debug_logging(false, &["logAll"]), OK);
        inst.clear_log(); // that call itself was still traced
        inst.step(fmu.step_size());
        let log = inst.take_log();
        assert!(log.iter().all(|e| e.category != "logAll"), "{}: logAll off still traces: {log:?}", fmu.id);
        // The standard's "nCategories = 0: all debug messages" includes the trace.
        assert_eq!(inst.set_debug_logging(true, &[]), OK);
        inst.step(fmu.step_size());
        assert!(inst.take_log().iter().any(|e| e.category == "logAll"), "{}: all categories on", fmu.id);
    }
}

/// With loggingOn = fmi2True and no fmi2SetDebugLogging, a doStep that warns (the Platform's
/// first lift-off) sends the warning and no trace; with logAll requested the trace comes too.
#[test]
fn logging_on_still_passes_warnings_of_do_step() {
    let fmu = Fmu::load("Platform");
    // Both motors pull up with 1 N: far more than the platform's weight, so legs lift off.
    let up = [(fmu.var("f_z_d").vr, 1.0), (fmu.var("f_z_e").vr, 1.0)];
    for trace in [false, true] {
        let mut inst = Instance::with_logging(&fmu, "hop", true);
        if trace {
            assert_eq!(inst.set_debug_logging(true, &["logAll"]), OK);
        }
        inst.init_with(&up);
        inst.clear_log();
        let h = fmu.step_size();
        let mut status = OK;
        for _ in 0..1000 {
            let t = inst.t;
            status = inst.do_step(t, h);
            if status != OK {
                break;
            }
        }
        assert_eq!(status, WARNING, "trace {trace}: no lift-off warning within 1000 steps: {}", inst.messages());
        let log = inst.take_log();
        let warned = log
            .iter()
            .any(|e| e.status == WARNING && e.category == "logStatusWarning" && e.message.contains("lifted off"));
        assert!(warned, "trace {trace}: {log:?}");
        let traced = log.iter().filter(|e| e.category == "logAll" && e.message.contains("fmi2DoStep")).count();
        if trace {
            assert!(traced >= 1, "logAll requested but no doStep traced: {log:?}");
        } else {
            assert_eq!(traced, 0, "loggingOn alone traced doStep: {log:?}");
        }
    }
}

fn max_output_derivative_order(fmu: &Fmu) -> u32 {
    fmu.md.co_simulation.as_ref().and_then(|c| c.max_output_derivative_order).unwrap_or(0)
}

fn output_derivatives(inst: &Instance, vrs: &[u32], order: i32) -> (fmi2Status, Vec<f64>) {
    let orders = vec![order; vrs.len()];
    let mut v = vec![f64::NAN; vrs.len()];
    let s = unsafe {
        inst.fmu.lib.fmi2GetRealOutputDerivatives(inst.c, vrs.as_ptr(), vrs.len(), orders.as_ptr(), v.as_mut_ptr())
    };
    (s, v)
}

/// Every FMU that declares maxOutputDerivativeOrder > 0 gives, for each output that has them,
/// derivatives that match central finite differences of its own outputs over +-delta (stepping
/// to t - delta, t, t + delta); an output without derivatives refuses with a message. FMUs that
/// declare 0 refuse the call as not supported.
#[test]
fn output_derivatives_match_finite_differences() {
    let mut checked = 0;
    for fmu in Fmu::all() {
        let max = max_output_derivative_order(&fmu);
        let outs = fmu.output_vrs();
        let inst = initialized(&fmu, "deriv");
        if max == 0 {
            assert_eq!(output_derivatives(&inst, &outs[..1], 1).0, ERROR, "{}", fmu.id);
            assert!(inst.messages().contains("not supported"), "{}", fmu.id);
            continue;
        }
        let stop = fmu.md.default_experiment.as_ref().and_then(|d| d.stop_time).unwrap_or(1.0);
        let delta = fmu.step_size();
        let mut given = 0;
        for frac in [0.1, 0.45, 0.8, 0.95] {
            let t = frac * stop;
            let mut inst = initialized(&fmu, "deriv");
            let h = fmu.step_size();
            while inst.t + h < t - delta - 1e-12 {
                inst.step(h);
            }
            let last = t - delta - inst.t;
            if last > 1e-12 {
                inst.step(last);
            }
            let before = inst.reals(&outs);
            inst.step(delta);
            let now = inst.reals(&outs);
            let mut d = Vec::new();
            for order in 1..=max as i32 {
                let mut per_output = Vec::new();
                for &vr in &outs {
                    let (s, v) = output_derivatives(&inst, &[vr], order);
                    let name = &fmu.by_vr(vr, Ty::Real).unwrap().name;
                    if s == OK {
                        per_output.push(Some(v[0]));
                    } else {
                        assert_eq!(s, ERROR, "{}: {name} order {order}", fmu.id);
                        assert!(!inst.messages().is_empty(), "{}: {name} refused without a message", fmu.id);
                        per_output.push(None);
                    }
                }
                d.push(per_output);
            }
            // Asking for all at once gives the same as one by one.
            let all = output_derivatives(&inst, &outs, 1);
            if d[0].iter().all(Option::is_some) {
                assert_eq!(all.0, OK);
            } else {
                assert_eq!(all.0, ERROR);
                assert!(all.1.iter().all(|x| x.is_nan()), "{}: a refused call wrote values", fmu.id);
            }
            inst.step(delta);
            let after = inst.reals(&outs);
            for (j, &vr) in outs.iter().enumerate() {
                let name = &fmu.by_vr(vr, Ty::Real).unwrap().name;
                let fd =
                    [(after[j] - before[j]) / (2.0 * delta), (after[j] - 2.0 * now[j] + before[j]) / (delta * delta)];
                for (k, fd_k) in fd.iter().enumerate().take(max as usize) {
                    if let Some(x) = d[k][j] {
                        given += 1;
                        let tol = 1e-6 * (x.abs() + fd_k.abs()) + 1e-12;
                        assert!(
                            (x - fd_k).abs() <= tol,
                            "{}: d^{}({name})/dt^{} at t = {t}: {x} against finite differences {fd_k}",
                            fmu.id,
                            k + 1,
                            k + 1
                        );
                    }
                }
            }
        }
        assert!(given > 0, "{}: declares maxOutputDerivativeOrder = {max} but gives no derivative", fmu.id);
        checked += 1;
    }
    eprintln!("{checked} FMU(s) with output derivatives checked");
}

//! The FMI 3.0 C ABI of every FMU in the registry, called as an importer would: through the
//! library unpacked from `out/fmus/fmi3/<Id>.fmu` (`cargo fmus`), with the instantiationToken
//! and value references of its modelDescription.xml 3.0. Each FMU is walked through the
//! co-simulation state machine, with the refusals the table in fmu/export/src/ffi3/states.rs
//! promises, and compared bit for bit with the same library's FMI 2.0 API.

#[path = "common/functions.rs"]
mod functions;

use fmi_model_description::fmi3::{ModelDescription, Variable};
use fmi_model_description::Causality;
use fmi_sys::{fmi2 as f2, fmi3 as f3};
use std::ffi::{c_char, c_void, CStr, CString};
use std::path::PathBuf;
use std::ptr::{null, null_mut};
use std::sync::Mutex;

const OK: f3::fmi3Status = f3::fmi3Status_fmi3OK;
const ERROR: f3::fmi3Status = f3::fmi3Status_fmi3Error;

/// This platform's library in an FMI 3.0 .fmu: x86_64-linux, or x86_64-windows when the suite is
/// cross-built for Windows and run under wine (scripts/test-windows.sh).
fn library(id: &str) -> String {
    if cfg!(windows) {
        format!("binaries/x86_64-windows/{id}.dll")
    } else {
        format!("binaries/x86_64-linux/{id}.so")
    }
}

fn fmu_dir() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("out/fmus")
}

/// One unpacked FMI 3.0 FMU with its library loaded through both APIs.
struct Fmu3 {
    id: &'static str,
    md: ModelDescription,
    token: CString,
    resources: CString,
    lib: f3::Fmi3Binding,
    /// The same library through its fmi2 symbols.
    lib2: f2::Fmi2Binding,
    _dir: tempfile::TempDir,
}

impl Fmu3 {
    fn load(id: &'static str) -> Fmu3 {
        let path = fmu_dir().join("fmi3").join(format!("{id}.fmu"));
        let file = std::fs::File::open(&path).unwrap_or_else(|e| panic!("{}: {e}: run cargo fmus", path.display()));
        let dir = tempfile::Builder::new().prefix(&format!("fmu3-{id}-")).tempdir().unwrap();
        zip::ZipArchive::new(file).unwrap().extract(dir.path()).unwrap();
        let xml = std::fs::read_to_string(dir.path().join("modelDescription.xml")).unwrap();
        let md = ModelDescription::from_xml(&xml).unwrap_or_else(|e| panic!("{id}: {e}"));
        assert_eq!(md.fmi_version, "3.0");
        assert_eq!(md.model_identifier(), Some(id));
        let entry = microrobot::registry::find(id).unwrap();
        let built = (entry.description_3)().instantiation_token;
        assert_eq!(md.instantiation_token, built, "{}: stale, run cargo fmus", path.display());
        let so = dir.path().join(library(id));
        assert!(so.is_file(), "{}: no {}", path.display(), library(id));
        let lib = unsafe { f3::Fmi3Binding::new(&so) }.unwrap();
        let lib2 = unsafe { f2::Fmi2Binding::new(&so) }.unwrap();
        let resources = CString::new(format!("{}", dir.path().join("resources").join("").display())).unwrap();
        let token = CString::new(md.instantiation_token.clone()).unwrap();
        Fmu3 { id, md, token, resources, lib, lib2, _dir: dir }
    }

    fn all() -> Vec<Fmu3> {
        microrobot::registry::FMUS.iter().map(|e| Fmu3::load((e.model_identifier)())).collect()
    }

    fn vrs(&self, type_name: &str, causality: Option<fmi_model_description::Causality>) -> Vec<u32> {
        let vars = self.md.model_variables.variables.iter();
        vars.filter(|v| v.type_name() == type_name && causality.is_none_or(|c| v.causality() == Ok(c)))
            .map(Variable::value_reference)
            .collect()
    }

    fn time_vr(&self) -> u32 {
        let time = self.md.variable("time").expect("an independent variable time");
        assert_eq!(time.causality(), Ok(fmi_model_description::Causality::Independent));
        time.value_reference()
    }

    fn step_size(&self) -> f64 {
        self.md.default_experiment.as_ref().and_then(|e| e.step_size).unwrap()
    }
}

/// The messages an instance logged: (status, category, message).
#[derive(Default)]
struct Log(Mutex<Vec<(f3::fmi3Status, String, String)>>);

impl Log {
    fn take(&self) -> String {
        let entries = std::mem::take(&mut *self.0.lock().unwrap());
        entries.iter().map(|(s, c, m)| format!("[{s} {c}] {m}")).collect::<Vec<_>>().join("\n")
    }
}

unsafe fn text(p: *const c_char) -> String {
    if p.is_null() {
        "<NULL>".into()
    } else {
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }
}

unsafe extern "C" fn record(env: *mut c_void, status: f3::fmi3Status, category: *const c_char, message: *const c_char) {
    let log = unsafe { &*(env as *const Log) };
    log.0.lock().unwrap().push((status, unsafe { text(category) }, unsafe { text(message) }));
}

struct Inst<'a> {
    fmu: &'a Fmu3,
    c: f3::fmi3Instance,
    log: Box<Log>,
    /// Where `refused` brings the instance back to (None: fmi3Reset).
    saved: std::cell::Cell<f3::fmi3FMUState>,
}

impl<'a> Inst<'a> {
    fn try_new(fmu: &'a Fmu3, token: &CStr, event_mode_used: bool) -> (f3::fmi3Instance, Box<Log>) {
        let log = Box::<Log>::default();
        let env = &*log as *const Log as *mut c_void;
        let c = unsafe {
            fmu.lib.fmi3InstantiateCoSimulation(
                c"inst".as_ptr(),
                token.as_ptr(),
                fmu.resources.as_ptr(),
                false,
                false,
                event_mode_used,
                false,
                null(),
                0,
                env,
                Some(record),
                None,
            )
        };
        (c, log)
    }

    fn new(fmu: &'a Fmu3) -> Inst<'a> {
        let (c, log) = Inst::try_new(fmu, &fmu.token, false);
        assert!(!c.is_null(), "{}: fmi3InstantiateCoSimulation: {}", fmu.id, log.take());
        Inst { fmu, c, log, saved: std::cell::Cell::new(null_mut()) }
    }

    fn init(&self) {
        let stop = self.fmu.md.default_experiment.as_ref().and_then(|e| e.stop_time).unwrap();
        let lib = &self.fmu.lib;
        assert_eq!(
            unsafe { lib.fmi3EnterInitializationMode(self.c, false, 0.0, 0.0, true, stop) },
            OK,
            "{}",
            self.log.take()
        );
        assert_eq!(unsafe { lib.fmi3ExitInitializationMode(self.c) }, OK, "{}", self.log.take());
    }

    fn get_f64(&self, vrs: &[u32]) -> (f3::fmi3Status, Vec<f64>) {
        let mut v = vec![f64::NAN; vrs.len()];
        let s = unsafe { self.fmu.lib.fmi3GetFloat64(self.c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr(), v.len()) };
        (s, v)
    }

    /// fmi3DoStep with its out-arguments: (status, eventHandlingNeeded, terminateSimulation,
    /// earlyReturn, lastSuccessfulTime).
    fn do_step(&self, t: f64, h: f64) -> (f3::fmi3Status, [bool; 3], f64) {
        let (mut event, mut term, mut early, mut last) = (true, true, true, f64::NAN);
        let s = unsafe { self.fmu.lib.fmi3DoStep(self.c, t, h, true, &mut event, &mut term, &mut early, &mut last) };
        (s, [event, term, early], last)
    }

    /// Asserts fmi3Error with a logged error message that contains `expected`.
    fn check_refusal(&self, status: f3::fmi3Status, expected: &str) {
        let log = self.log.take();
        assert_eq!(status, ERROR, "{}: expected fmi3Error ({expected}); log: {log}", self.fmu.id);
        assert!(log.contains(expected), "{}: expected a message with {expected:?}, got {log:?}", self.fmu.id);
    }

    /// `check_refusal`, then back to the state `save` took (or to Instantiated): every fmi3Error
    /// leaves the instance in the error state (FMI 3.0.2 section 3.3).
    fn refused(&self, status: f3::fmi3Status, expected: &str) {
        self.check_refusal(status, expected);
        let lib = &self.fmu.lib;
        let state = self.saved.get();
        let back = if state.is_null() {
            unsafe { lib.fmi3Reset(self.c) }
        } else {
            unsafe { lib.fmi3SetFMUState(self.c, state) }
        };
        assert_eq!(back, OK, "{}: leaving the error state: {}", self.fmu.id, self.log.take());
    }

    /// The state `refused` returns to from now on.
    fn save(&self) {
        let mut state = self.saved.get();
        assert_eq!(unsafe { self.fmu.lib.fmi3GetFMUState(self.c, &mut state) }, OK);
        self.saved.set(state);
    }
}

impl Drop for Inst<'_> {
    fn drop(&mut self) {
        unsafe { self.fmu.lib.fmi3FreeInstance(self.c) };
    }
}

#[test]
fn exports_both_apis_from_one_library() {
    for fmu in Fmu3::all() {
        let so = fmu._dir.path().join(library(fmu.id));
        let lib = unsafe { libloading::Library::new(&so) }.unwrap();
        let mut api = functions::fmi3::all_functions();
        assert_eq!(api.len(), 75, "fmi3Functions.h declares 75 functions");
        for name in &api {
            assert!(unsafe { lib.get::<unsafe extern "C" fn()>(name.as_bytes()) }.is_ok(), "{}: {name}", fmu.id);
        }
        assert!(unsafe { lib.get::<unsafe extern "C" fn()>(b"fmi2DoStep") }.is_ok(), "{}: fmi2DoStep", fmu.id);
        assert_eq!(unsafe { CStr::from_ptr(fmu.lib.fmi3GetVersion()) }.to_str().unwrap(), "3.0");
        assert_eq!(unsafe { CStr::from_ptr(fmu.lib2.fmi2GetVersion()) }.to_str().unwrap(), "2.0");
        // The table of docs/fmi3.md covers exactly these functions.
        let mut documented: Vec<&str> = fmi_export::ffi3::FUNCTIONS_FMI3.iter().map(|r| r.0).collect();
        documented.extend(fmi_export::ffi3::INSTANTIATE_FMI3.iter().map(|r| r.0));
        documented.sort_unstable();
        api.sort_unstable();
        assert_eq!(documented, api);
    }
}

#[test]
fn walks_the_co_simulation_state_machine() {
    for fmu in Fmu3::all() {
        let inst = Inst::new(&fmu);
        let lib = &fmu.lib;
        let floats = fmu.vrs("Float64", None);
        let time = fmu.time_vr();
        // Instantiated: no reads, no steps.
        inst.refused(inst.get_f64(&floats).0, "illegal call sequence: not allowed in state Instantiated");
        inst.refused(inst.do_step(0.0, 0.1).0, "fmi3DoStep: illegal call sequence");
        inst.init();
        let (s, values) = inst.get_f64(&floats);
        assert_eq!(s, OK, "{}: {}", fmu.id, inst.log.take());
        assert!(values.iter().all(|v| v.is_finite()), "{}: {values:?}", fmu.id);
        assert_eq!(inst.get_f64(&[time]), (OK, vec![0.0]));
        // Step Mode: steps with their out-arguments, time advancing.
        let h = fmu.step_size();
        let (mut t, mut last) = (0.0, 0.0);
        for _ in 0..5 {
            let (s, flags, lst) = inst.do_step(t, h);
            assert_eq!(s, OK, "{}: {}", fmu.id, inst.log.take());
            assert_eq!(flags, [false; 3], "{}: eventHandlingNeeded, terminateSimulation, earlyReturn", fmu.id);
            assert!(lst > last && (lst - (t + h)).abs() < 1e-12, "{}: lastSuccessfulTime {lst}", fmu.id);
            (t, last) = (t + h, lst);
        }
        assert_eq!(inst.get_f64(&[time]), (OK, vec![t]));
        // The other types this FMU has, read through their own functions.
        let booleans = fmu.vrs("Boolean", None);
        let mut b = vec![7u8; booleans.len()];
        let s = unsafe { lib.fmi3GetBoolean(inst.c, booleans.as_ptr(), b.len(), b.as_mut_ptr().cast(), b.len()) };
        assert_eq!(s, OK, "{}: {}", fmu.id, inst.log.take());
        assert!(b.iter().all(|&x| x <= 1), "{}: booleans {b:?}", fmu.id);
        let strings = fmu.vrs("String", None);
        let mut p = vec![null(); strings.len()];
        let s = unsafe { lib.fmi3GetString(inst.c, strings.as_ptr(), p.len(), p.as_mut_ptr(), p.len()) };
        assert_eq!(s, OK, "{}: {}", fmu.id, inst.log.take());
        assert!(p.iter().all(|p| !p.is_null()));
        // A step that does not start at the FMU's time: refused, and the instance is in the error
        // state (values readable, no steps) until fmi3SetFMUState brings back the saved one.
        inst.save();
        inst.check_refusal(inst.do_step(t + 1.0, h).0, "does not match the FMU's time");
        assert_eq!(inst.get_f64(&[time]), (OK, vec![t]));
        inst.refused(inst.do_step(t, h).0, "not allowed in state Error");
        let mut last_time = 0.0;
        let s = unsafe { lib.fmi3DoStep(inst.c, t, h, false, null_mut(), null_mut(), null_mut(), &mut last_time) };
        inst.refused(s, "is NULL");
        assert_eq!(inst.get_f64(&[time]), (OK, vec![t]));
        // Terminated: values stay readable, no more steps; Reset leads back to Instantiated.
        assert_eq!(unsafe { lib.fmi3Terminate(inst.c) }, OK);
        assert_eq!(inst.get_f64(&floats).0, OK);
        inst.check_refusal(inst.do_step(t, h).0, "not allowed in state Terminated");
        assert_eq!(unsafe { lib.fmi3Reset(inst.c) }, OK);
        inst.check_refusal(inst.get_f64(&[time]).0, "not allowed in state Instantiated");
        assert_eq!(unsafe { lib.fmi3Reset(inst.c) }, OK);
        inst.init();
        assert_eq!(inst.get_f64(&[time]), (OK, vec![0.0]));
    }
}

#[test]
fn refuses_what_it_does_not_support_with_the_tables_reason() {
    for fmu in Fmu3::all() {
        let lib = &fmu.lib;
        // Instantiation: another build's token, Event Mode, the other interface types.
        let (c, log) = Inst::try_new(&fmu, c"{not-this-build}", false);
        assert!(c.is_null() && log.take().contains("instantiationToken"), "{}", fmu.id);
        let (c, log) = Inst::try_new(&fmu, &fmu.token, true);
        assert!(c.is_null() && log.take().contains("hasEventMode=false"), "{}", fmu.id);
        let log = Box::<Log>::default();
        let env = &*log as *const Log as *mut c_void;
        let c = unsafe {
            lib.fmi3InstantiateModelExchange(
                c"me".as_ptr(),
                fmu.token.as_ptr(),
                null(),
                false,
                false,
                env,
                Some(record),
            )
        };
        assert!(c.is_null() && log.take().contains("Model Exchange is not supported"), "{}", fmu.id);

        let inst = Inst::new(&fmu);
        let c = inst.c;
        inst.refused(unsafe { lib.fmi3EnterConfigurationMode(c) }, "no structural parameters");
        inst.refused(unsafe { lib.fmi3EnterEventMode(c) }, "hasEventMode=false");
        inst.init();
        inst.save();
        inst.refused(unsafe { lib.fmi3EnterStepMode(c) }, "never in Event Mode");
        inst.refused(unsafe { lib.fmi3SetTime(c, 1.0) }, "Model Exchange is not supported");
        inst.refused(unsafe { lib.fmi3ActivateModelPartition(c, 0, 0.0) }, "Scheduled Execution");
        let mut clocks = [false];
        inst.refused(unsafe { lib.fmi3GetClock(c, [0].as_ptr(), 1, clocks.as_mut_ptr()) }, "no clocks");
        // The knowns of a directional derivative are inputs; nSeed is nKnowns.
        let (time, output) = (fmu.time_vr(), fmu.vrs("Float64", Some(fmi_model_description::Causality::Output))[0]);
        inst.refused(directional(&inst, &[output], &[time], &[1.0]).0, "the knowns are this FMU's Real inputs");
        let mut sens = [0.0];
        let s = unsafe {
            lib.fmi3GetDirectionalDerivative(
                c,
                [output].as_ptr(),
                1,
                null(),
                0,
                [1.0].as_ptr(),
                1,
                sens.as_mut_ptr(),
                1,
            )
        };
        inst.refused(s, "nValues = 1 but nValueReferences = 0");
        assert_eq!(directional(&inst, &[output], &[], &[]), (OK, vec![0.0]));
        // Types without variables: none asked is fine, any value reference is not one.
        let float = fmu.vrs("Float64", None)[0];
        let mut f32s = [0.0f32];
        assert_eq!(unsafe { lib.fmi3GetFloat32(c, null(), 0, f32s.as_mut_ptr(), 0) }, OK);
        inst.refused(
            unsafe { lib.fmi3GetFloat32(c, [float].as_ptr(), 1, f32s.as_mut_ptr(), 1) },
            "is a Float64, not a Float32",
        );
        let mut u64s = [0u64];
        inst.refused(
            unsafe { lib.fmi3GetUInt64(c, [99_999].as_ptr(), 1, u64s.as_mut_ptr(), 1) },
            "unknown value reference 99999",
        );
        // nValues must be nValueReferences; time cannot be set; an output cannot be set.
        let mut v = [0.0; 2];
        inst.refused(unsafe { lib.fmi3GetFloat64(c, [float].as_ptr(), 1, v.as_mut_ptr(), 2) }, "nValues = 2");
        let time = fmu.time_vr();
        inst.refused(unsafe { lib.fmi3SetFloat64(c, [time].as_ptr(), 1, [1.0].as_ptr(), 1) }, "independent variable");
        let output = fmu.vrs("Float64", Some(fmi_model_description::Causality::Output))[0];
        inst.refused(unsafe { lib.fmi3SetFloat64(c, [output].as_ptr(), 1, [1.0].as_ptr(), 1) }, "cannot be set");
        // A handle of the other API is refused by both.
        let s = unsafe { fmu.lib2.fmi2DoStep(c, 0.0, 0.1, 1) };
        inst.refused(s, "made by the other FMI version's instantiate function");
        // An unknown log category; then all categories on.
        let cats = [c"logNothing".as_ptr()];
        inst.refused(unsafe { lib.fmi3SetDebugLogging(c, true, 1, cats.as_ptr()) }, "unknown log category");
        assert_eq!(unsafe { lib.fmi3SetDebugLogging(c, true, 0, null()) }, OK);
        assert_eq!(inst.do_step(0.0, fmu.step_size()).0, OK);
        assert!(
            inst.log.take().contains("fmi3DoStep in state StepMode"),
            "{}: the trace names FMI 3.0's state",
            fmu.id
        );
    }
}

/// fmi3GetDirectionalDerivative of `unknowns` by `knowns` with `seed`.
fn directional(inst: &Inst, unknowns: &[u32], knowns: &[u32], seed: &[f64]) -> (f3::fmi3Status, Vec<f64>) {
    let mut sens = vec![f64::NAN; unknowns.len()];
    let (z, v) = (unknowns, knowns);
    let s = unsafe {
        inst.fmu.lib.fmi3GetDirectionalDerivative(
            inst.c,
            z.as_ptr(),
            z.len(),
            v.as_ptr(),
            v.len(),
            seed.as_ptr(),
            seed.len(),
            sens.as_mut_ptr(),
            sens.len(),
        )
    };
    (s, sens)
}

#[test]
fn directional_derivatives_are_the_fmi2_ones() {
    let mut checked = 0;
    for fmu in Fmu3::all() {
        // The Float64 outputs with direct feedthrough, by their Float64 inputs.
        let (outputs, inputs) =
            (fmu.vrs("Float64", Some(Causality::Output)), fmu.vrs("Float64", Some(Causality::Input)));
        let feedthrough: Vec<(u32, Vec<u32>)> = fmu
            .md
            .model_structure
            .outputs
            .iter()
            .filter(|u| outputs.contains(&u.value_reference))
            .filter_map(|u| {
                let deps = u.dependencies.as_deref()?.split_whitespace().map(|d| d.parse::<u32>().unwrap());
                let deps: Vec<u32> = deps.filter(|d| inputs.contains(d)).collect();
                (!deps.is_empty()).then_some((u.value_reference, deps))
            })
            .collect();
        let inst = Inst::new(&fmu);
        inst.init();
        let h = fmu.step_size();
        assert_eq!(inst.do_step(0.0, h).0, OK);
        let c2 = instantiate2(&fmu, fmu.resources.as_ptr());
        let stop = fmu.md.default_experiment.as_ref().and_then(|e| e.stop_time).unwrap();
        unsafe {
            assert_eq!(fmu.lib2.fmi2SetupExperiment(c2, 0, 0.0, 0.0, 1, stop), OK);
            assert_eq!(fmu.lib2.fmi2EnterInitializationMode(c2), OK);
            assert_eq!(fmu.lib2.fmi2ExitInitializationMode(c2), OK);
            assert_eq!(fmu.lib2.fmi2DoStep(c2, 0.0, h, 1), OK);
        }
        for (output, knowns) in feedthrough {
            let seed: Vec<f64> = (1..=knowns.len()).map(|k| k as f64 * 0.5).collect();
            let (s, d3) = directional(&inst, &[output], &knowns, &seed);
            assert_eq!(s, OK, "{}: {}", fmu.id, inst.log.take());
            let mut d2 = [f64::NAN];
            let s2 = unsafe {
                fmu.lib2.fmi2GetDirectionalDerivative(
                    c2,
                    [output].as_ptr(),
                    1,
                    knowns.as_ptr(),
                    knowns.len(),
                    seed.as_ptr(),
                    d2.as_mut_ptr(),
                )
            };
            assert_eq!(s2, OK, "{}", fmu.id);
            assert!(d3[0].is_finite() && d3[0].to_bits() == d2[0].to_bits(), "{}: {d3:?} vs {d2:?}", fmu.id);
            checked += 1;
        }
        unsafe { fmu.lib2.fmi2FreeInstance(c2) };
    }
    assert!(checked > 0, "no FMU has an output with direct feedthrough");
}

/// An instance of the same library through fmi2Instantiate, with the modelDescription 3.0's
/// instantiationToken as its GUID (they are one value); messages go to the master's own log.
fn instantiate2(fmu: &Fmu3, resource_uri: *const c_char) -> f2::fmi2Component {
    let functions = Box::leak(Box::new(f2::fmi2CallbackFunctions {
        logger: microrobot::master::importer::fmu_logger(),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: null_mut(),
    }));
    let guid = CString::new(fmu.md.instantiation_token.clone()).unwrap();
    let c = unsafe {
        fmu.lib2.fmi2Instantiate(
            c"i2".as_ptr(),
            f2::fmi2Type_fmi2CoSimulation,
            guid.as_ptr(),
            resource_uri,
            functions,
            0,
            0,
        )
    };
    assert!(!c.is_null(), "{}: fmi2Instantiate with the instantiationToken as GUID", fmu.id);
    c
}

/// Runs `steps` steps from a fresh instance through `api` (2 or 3) of the same library, and
/// returns every Float64 value after each step, as bits.
fn trajectory(fmu: &Fmu3, api: u8, steps: usize) -> Vec<u64> {
    let floats: Vec<u32> = fmu.vrs("Float64", None).into_iter().filter(|&vr| vr != fmu.time_vr()).collect();
    let h = fmu.step_size();
    let mut out = Vec::new();
    let mut v = vec![0.0; floats.len()];
    if api == 3 {
        let inst = Inst::new(fmu);
        inst.init();
        for k in 0..steps {
            assert_eq!(inst.do_step(k as f64 * h, h).0, OK);
            let (s, values) = inst.get_f64(&floats);
            assert_eq!(s, OK);
            out.extend(values.iter().map(|x| x.to_bits()));
        }
        return out;
    }
    let lib = &fmu.lib2;
    // A plain path, which fmi2Instantiate also takes: the same on Linux and Windows.
    let c = instantiate2(fmu, fmu.resources.as_ptr());
    let stop = fmu.md.default_experiment.as_ref().and_then(|e| e.stop_time).unwrap();
    unsafe {
        assert_eq!(lib.fmi2SetupExperiment(c, 0, 0.0, 0.0, 1, stop), OK);
        assert_eq!(lib.fmi2EnterInitializationMode(c), OK);
        assert_eq!(lib.fmi2ExitInitializationMode(c), OK);
        for k in 0..steps {
            assert_eq!(lib.fmi2DoStep(c, k as f64 * h, h, 1), OK);
            assert_eq!(lib.fmi2GetReal(c, floats.as_ptr(), floats.len(), v.as_mut_ptr()), OK);
            out.extend(v.iter().map(|x| x.to_bits()));
        }
        lib.fmi2FreeInstance(c);
    }
    out
}

#[test]
fn gives_the_fmi2_results_bit_for_bit() {
    for fmu in Fmu3::all() {
        assert_eq!(trajectory(&fmu, 3, 50), trajectory(&fmu, 2, 50), "{}", fmu.id);
    }
}

#[test]
fn fmu_states_serialize_and_are_accepted_across_the_two_apis_of_one_build() {
    for fmu in Fmu3::all() {
        let inst = Inst::new(&fmu);
        let lib = &fmu.lib;
        inst.init();
        let h = fmu.step_size();
        assert_eq!(inst.do_step(0.0, h).0, OK);
        let mut state: f3::fmi3FMUState = null_mut();
        assert_eq!(unsafe { lib.fmi3GetFMUState(inst.c, &mut state) }, OK);
        let mut size = 0;
        assert_eq!(unsafe { lib.fmi3SerializedFMUStateSize(inst.c, state, &mut size) }, OK);
        let mut bytes = vec![0u8; size];
        assert_eq!(unsafe { lib.fmi3SerializeFMUState(inst.c, state, bytes.as_mut_ptr(), size) }, OK);
        assert_eq!(&bytes[..7], b"MRFMUst", "{}: the versioned format", fmu.id);
        // Into a second FMI 3.0 instance: it continues from t = h as the first one does.
        let other = Inst::new(&fmu);
        let mut restored: f3::fmi3FMUState = null_mut();
        assert_eq!(unsafe { lib.fmi3DeserializeFMUState(other.c, bytes.as_ptr(), size, &mut restored) }, OK);
        assert_eq!(unsafe { lib.fmi3SetFMUState(other.c, restored) }, OK, "{}", other.log.take());
        let floats = fmu.vrs("Float64", Some(fmi_model_description::Causality::Output));
        assert_eq!(inst.do_step(h, h).0, OK);
        assert_eq!(other.do_step(h, h).0, OK);
        let bits = |v: Vec<f64>| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
        assert_eq!(bits(inst.get_f64(&floats).1), bits(other.get_f64(&floats).1), "{}", fmu.id);
        // The FMI 2.0 API of the same build reads the same bytes (deliberately: same model, same
        // state, same token); a corrupted token is refused.
        let c2 = instantiate2(&fmu, null());
        let mut s2: f2::fmi2FMUstate = null_mut();
        assert_eq!(unsafe { fmu.lib2.fmi2DeSerializeFMUstate(c2, bytes.as_ptr().cast(), size, &mut s2) }, OK);
        assert_eq!(unsafe { fmu.lib2.fmi2SetFMUstate(c2, s2) }, OK);
        unsafe { fmu.lib2.fmi2FreeInstance(c2) };
        let mut garbled = bytes.clone();
        garbled[13] ^= 0x20;
        let mut s3: f3::fmi3FMUState = null_mut();
        let s = unsafe { lib.fmi3DeserializeFMUState(other.c, garbled.as_ptr(), size, &mut s3) };
        other.refused(s, "belongs to another FMU or version");
        assert_eq!(unsafe { lib.fmi3FreeFMUState(inst.c, &mut state) }, OK);
        assert!(state.is_null());
    }
}

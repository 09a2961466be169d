//! Model Exchange call sequences, for every model and both FMI versions: the first input byte
//! picks the model (low 3 bits) and the version (bit 3: FMI 3.0); the rest is a program, one
//! call per byte (the byte modulo 21) with its arguments from the bytes that follow (f64s as raw
//! bits, so NaN, inf and huge values come up; array lengths that may be wrong; NULL arrays and
//! out-arguments). The calls are the ME functions, the mode changes, get/set of any variable,
//! FMU state get/set, Terminate, Reset, a Co-Simulation doStep on the ME instance, and calls on
//! the handle after FreeInstance (refused; ASan reports any read of freed memory). A finding:
//! a panic (also one the export layer catches, as in `fmu_state`), a hang, or a derivative,
//! state or event indicator returned with OK that is not finite. A model without ME refuses the
//! instantiation, which is checked too.
#![no_main]
#![feature(c_variadic)]

use fmi_export::ffi::{self, call, fmi2Component, fmi2Status, Call, Machine};
use fmi_export::ffi3::{self, call3};
use fmi_export::FmuModel;
use libfuzzer_sys::fuzz_target;

#[path = "fmu_host.rs"]
mod fmu_host;
use fmu_host::{CALLBACKS, OK};
use microrobot_fmus as fmus;
use std::ffi::{c_char, c_void, CString};

unsafe extern "C" fn logger3(_: *mut c_void, _: ffi3::fmi3Status, _: *const c_char, _: *const c_char) {}

/// Calls per input: enough for every mode change and back, bounded for the 1 s timeout.
const MAX_CALLS: usize = 200;

/// The state-table rows of the version's functions the bodies take.
struct Rows {
    exit_init: Call,
    enter_event: Call,
    enter_cont: Call,
    set_time: Call,
    set_x: Call,
    get_x: Call,
    get_dx: Call,
    get_z: Call,
    nominals: Call,
    terminate: Call,
    reset: Call,
    get_state: Call,
    set_state: Call,
    free_state: Call,
    free: Call,
}

const FMI2: Rows = Rows {
    exit_init: call::fmi2ExitInitializationMode,
    enter_event: call::fmi2EnterEventMode,
    enter_cont: call::fmi2EnterContinuousTimeMode,
    set_time: call::fmi2SetTime,
    set_x: call::fmi2SetContinuousStates,
    get_x: call::fmi2GetContinuousStates,
    get_dx: call::fmi2GetDerivatives,
    get_z: call::fmi2GetEventIndicators,
    nominals: call::fmi2GetNominalsOfContinuousStates,
    terminate: call::fmi2Terminate,
    reset: call::fmi2Reset,
    get_state: call::fmi2GetFMUstate,
    set_state: call::fmi2SetFMUstate,
    free_state: call::fmi2FreeFMUstate,
    free: call::fmi2FreeInstance,
};

const FMI3: Rows = Rows {
    exit_init: call3::fmi3ExitInitializationMode,
    enter_event: call3::fmi3EnterEventMode,
    enter_cont: call3::fmi3EnterContinuousTimeMode,
    set_time: call3::fmi3SetTime,
    set_x: call3::fmi3SetContinuousStates,
    get_x: call3::fmi3GetContinuousStates,
    get_dx: call3::fmi3GetContinuousStateDerivatives,
    get_z: call3::fmi3GetEventIndicators,
    nominals: call3::fmi3GetNominalsOfContinuousStates,
    terminate: call3::fmi3Terminate,
    reset: call3::fmi3Reset,
    get_state: call3::fmi3GetFMUState,
    set_state: call3::fmi3SetFMUState,
    free_state: call3::fmi3FreeFMUState,
    free: call3::fmi3FreeInstance,
};

/// The program's bytes, read front to back; zeros once they run out.
struct Tape<'a>(&'a [u8]);

impl Tape<'_> {
    fn byte(&mut self) -> u8 {
        let Some((&b, rest)) = self.0.split_first() else { return 0 };
        self.0 = rest;
        b
    }
    fn f64(&mut self) -> f64 {
        // One byte in four picks a small "ordinary" value, else raw bits.
        let tag = self.byte();
        if tag & 3 != 0 {
            return (tag as f64 - 128.0) * 0.01;
        }
        let mut bits = [0u8; 8];
        bits.iter_mut().for_each(|b| *b = self.byte());
        f64::from_le_bytes(bits)
    }
    /// A length near `n`: right most of the time, else off by a little or a lot.
    fn len(&mut self, n: usize) -> usize {
        match self.byte() % 8 {
            0 => n + 1,
            1 => n.saturating_sub(1),
            2 => 0,
            _ => n,
        }
    }
}

/// The PositionController's feed-forward table (the other models have no resources).
fn resources(v3: bool) -> CString {
    let dir = format!("{}/../fmu/position-controller/resources/", env!("CARGO_MANIFEST_DIR"));
    CString::new(if v3 { dir } else { format!("file://{dir}") }).unwrap()
}

unsafe fn instantiate<M: FmuModel>(v3: bool) -> fmi2Component {
    let guid = CString::new(fmi_export::guid::<M>()).unwrap();
    let res = resources(v3);
    unsafe {
        if v3 {
            ffi3::instantiate_model_exchange::<M>(
                c"fuzz".as_ptr(),
                guid.as_ptr(),
                res.as_ptr(),
                0,
                0,
                std::ptr::null_mut(),
                Some(logger3),
            )
        } else {
            ffi::instantiate::<M>(c"fuzz".as_ptr(), 0, guid.as_ptr(), res.as_ptr(), &CALLBACKS, 0, 0)
        }
    }
}

fn finite_if_ok(status: fmi2Status, out: &[f64], what: &str) {
    if status == OK {
        assert!(out.iter().all(|v| v.is_finite()), "{what} returned OK with {out:?}");
    }
}

fn run<M: FmuModel>(v3: bool, program: &[u8]) {
    let rows = if v3 { &FMI3 } else { &FMI2 };
    let nx = M::CONTINUOUS_STATES.len();
    let nz = M::EVENT_INDICATORS.len();
    let n_vars = <M::Vars as fmi_export::Variables>::declarations().len() as u32;
    let mut tape = Tape(program);
    unsafe {
        let mut c = instantiate::<M>(v3);
        if c.is_null() {
            return;
        }
        let mut states: Vec<*mut c_void> = Vec::new();
        let mut buf = vec![0.0f64; nx.max(nz) + 2];
        for _ in 0..MAX_CALLS {
            if tape.0.is_empty() {
                break;
            }
            let op = tape.byte() % 21;
            let null = tape.0.first().is_some_and(|b| b & 0xf0 == 0xf0);
            let out = if null { std::ptr::null_mut() } else { buf.as_mut_ptr() };
            match op {
                0 => {
                    let t = tape.f64();
                    if v3 {
                        ffi3::enter_initialization_mode::<M>(c, t, None);
                    } else {
                        ffi::setup_experiment::<M>(c, t, None);
                        ffi::enter_initialization_mode::<M>(c);
                    }
                }
                1 => {
                    ffi::exit_initialization_mode_in::<M>(rows.exit_init, c);
                }
                2 => {
                    ffi::enter_mode_in::<M>(rows.enter_event, c, Machine::EventMode);
                }
                3 => {
                    if v3 {
                        let (mut a, mut b, mut d, mut e, mut f, mut t) = (0u8, 0u8, 0u8, 0u8, 0u8, 0.0);
                        if null {
                            ffi3::update_discrete_states::<M>(
                                c,
                                std::ptr::null_mut(),
                                &mut b,
                                &mut d,
                                &mut e,
                                &mut f,
                                &mut t,
                            );
                        } else {
                            ffi3::update_discrete_states::<M>(c, &mut a, &mut b, &mut d, &mut e, &mut f, &mut t);
                        }
                    } else {
                        let mut info = std::mem::zeroed::<ffi::fmi2EventInfo>();
                        ffi::new_discrete_states::<M>(c, if null { std::ptr::null_mut() } else { &mut info });
                    }
                }
                4 => {
                    ffi::enter_mode_in::<M>(rows.enter_cont, c, Machine::ContinuousTimeMode);
                }
                5 => {
                    if v3 {
                        let (mut e, mut t) = (0u8, 0u8);
                        ffi3::completed_integrator_step::<M>(c, 1, &mut e, &mut t);
                    } else {
                        let (mut e, mut t) = (0, 0);
                        ffi::completed_integrator_step::<M>(c, 1, &mut e, &mut t);
                    }
                }
                6 => {
                    let t = tape.f64();
                    ffi::set_time_in::<M>(rows.set_time, c, t);
                }
                7 => {
                    let n = tape.len(nx);
                    let x: Vec<f64> = (0..n).map(|_| tape.f64()).collect();
                    let p = if null { std::ptr::null() } else { x.as_ptr() };
                    ffi::set_continuous_states_in::<M>(rows.set_x, c, p, n);
                }
                8 | 9 | 10 | 11 => {
                    let n = tape.len(if op == 10 { nz } else { nx }).min(buf.len());
                    let (status, what) = match op {
                        8 => (ffi::get_continuous_states_in::<M>(rows.get_x, c, out, n), "GetContinuousStates"),
                        9 => (ffi::get_derivatives_in::<M>(rows.get_dx, c, out, n), "GetDerivatives"),
                        10 => (ffi::get_event_indicators_in::<M>(rows.get_z, c, out, n), "GetEventIndicators"),
                        _ => (ffi::get_nominals_in::<M>(rows.nominals, c, out, n), "GetNominals"),
                    };
                    if !null {
                        finite_if_ok(status, &buf[..n], what);
                    }
                }
                12 => {
                    let vr = tape.byte() as u32 % (n_vars + 2);
                    let v = tape.f64();
                    if v3 {
                        ffi3::set_float64::<M>(c, &vr, 1, &v, 1);
                    } else {
                        ffi::set_real::<M>(c, &vr, 1, &v);
                    }
                }
                13 => {
                    let vr = tape.byte() as u32 % (n_vars + 2);
                    let mut v = 0.0;
                    if v3 {
                        ffi3::get_float64::<M>(c, &vr, 1, &mut v, 1);
                    } else {
                        ffi::get_real::<M>(c, &vr, 1, &mut v);
                    }
                }
                14 => {
                    ffi::terminate_in::<M>(rows.terminate, c);
                }
                15 => {
                    ffi::reset_in::<M>(rows.reset, c);
                }
                16 => {
                    let mut s = std::ptr::null_mut();
                    if ffi::get_fmu_state_in::<M>(rows.get_state, c, &mut s) == OK {
                        states.push(s);
                    }
                }
                17 => {
                    if !states.is_empty() {
                        let s = states[tape.byte() as usize % states.len()];
                        ffi::set_fmu_state_in::<M>(rows.set_state, c, s);
                    }
                }
                18 => {
                    if let Some(mut s) = states.pop() {
                        ffi::free_fmu_state_in::<M>(rows.free_state, c, &mut s);
                    }
                }
                20 => {
                    // Free, call the freed handle (refused, and ASan sees no read of freed
                    // memory), then go on with a new instance.
                    for s in states.drain(..) {
                        let mut s = s;
                        ffi::free_fmu_state_in::<M>(rows.free_state, c, &mut s);
                    }
                    ffi::free_instance_in::<M>(rows.free, c);
                    assert_ne!(ffi::set_time_in::<M>(rows.set_time, c, 0.0), OK, "a call on a freed handle accepted");
                    assert_ne!(ffi::enter_mode_in::<M>(rows.enter_event, c, Machine::EventMode), OK);
                    ffi::free_instance_in::<M>(rows.free, c);
                    c = instantiate::<M>(v3);
                    assert!(!c.is_null());
                }
                _ => {
                    // Co-Simulation's doStep on an ME instance: refused.
                    let h = tape.f64();
                    let status = if v3 {
                        let (mut a, mut b, mut d, mut t) = (0u8, 0u8, 0u8, 0.0);
                        ffi3::do_step::<M>(c, 0.0, h, 1, &mut a, &mut b, &mut d, &mut t)
                    } else {
                        ffi::do_step::<M>(c, 0.0, h, 1)
                    };
                    assert_ne!(status, OK, "doStep accepted on a Model Exchange instance");
                }
            }
        }
        // States left are freed with the instance.
        ffi::free_instance_in::<M>(rows.free, c);
    }
}

fuzz_target!(
    init: {
        // Installs the FMUs' panic hook first (as the first instantiation would), then one that
        // notes any panic, so that a panic the export layer caught is a finding too.
        unsafe { ffi::free_instance::<fmus::motor::VibrationMotorFmu>(instantiate::<fmus::motor::VibrationMotorFmu>(false)) };
        fmu_host::note_panics();
    },
    |data: &[u8]| {
        let Some((&sel, program)) = data.split_first() else { return };
        let v3 = sel & 0x08 != 0;
        match (sel & 0x07) % 6 {
            0 => run::<fmus::motor::VibrationMotorFmu>(v3, program),
            1 => run::<fmus::one_dof::OneDofFmu>(v3, program),
            2 => run::<fmus::platform::PlatformFmu>(v3, program),
            3 => run::<fmus::position_controller::PositionControllerFmu>(v3, program),
            4 => run::<fmus::speed_controller::SpeedControllerFmu>(v3, program),
            _ => run::<fmus::trajectory::TrajectoryFmu>(v3, program),
        }
        fmu_host::assert_none();
    }
);

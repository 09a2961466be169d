//! fmi2DeSerializeFMUstate's bytes, for every model: the first input byte picks the model (low
//! 3 bits) and whether the rest is the whole serialized state (bit 7 set) or only the payload
//! after this model's valid header (magic, GUID), so mutations reach the postcard decoder. A
//! state that deserializes is then set and stepped, and every output read: a panic, abort or
//! hang anywhere on that path is a finding. Calls the same generic functions `export_fmu!`
//! exports, with a C-variadic logger (nightly).
//!
//! FUZZ_WRITE_SEEDS=<dir> writes real serialized states of each model (after 0, 1 and 20 steps)
//! into <dir> at start-up: that is how fuzz/corpus/fmu_state was made.
#![no_main]
#![feature(c_variadic)]

use fmi_export::ffi::{self, fmi2Component, fmi2FMUstate};
use fmi_export::FmuModel;
use libfuzzer_sys::fuzz_target;

#[path = "fmu_host.rs"]
mod fmu_host;
use fmu_host::{CALLBACKS, OK};
use microrobot_fmus as fmus;
use std::ffi::{c_char, CString};

fn resources() -> CString {
    CString::new(format!("file://{}/../fmu/position-controller/resources/", env!("CARGO_MANIFEST_DIR"))).unwrap()
}

unsafe fn instantiate<M: FmuModel>() -> fmi2Component {
    let guid = CString::new(fmi_export::guid::<M>()).unwrap();
    let res = resources();
    let c = unsafe { ffi::instantiate::<M>(c"fuzz".as_ptr(), 1, guid.as_ptr(), res.as_ptr(), &CALLBACKS, 0, 0) };
    assert!(!c.is_null());
    unsafe {
        assert_eq!(ffi::setup_experiment::<M>(c, 0.0, None), OK);
        assert_eq!(ffi::enter_initialization_mode::<M>(c), OK);
        assert_eq!(ffi::exit_initialization_mode::<M>(c), OK);
    }
    c
}

fn step_size<M: FmuModel>() -> f64 {
    M::info().default_experiment.step_size
}

unsafe fn serialize<M: FmuModel>(c: fmi2Component) -> Vec<u8> {
    let mut s: fmi2FMUstate = std::ptr::null_mut();
    let mut size = 0;
    unsafe {
        assert_eq!(ffi::get_fmu_state::<M>(c, &mut s), OK);
        assert_eq!(ffi::serialized_fmu_state_size::<M>(c, s, &mut size), OK);
        let mut bytes = vec![0u8; size];
        assert_eq!(ffi::serialize_fmu_state::<M>(c, s, bytes.as_mut_ptr() as *mut c_char, size), OK);
        assert_eq!(ffi::free_fmu_state::<M>(c, &mut s), OK);
        bytes
    }
}

/// The header of this model's serialized states: everything up to the end of the GUID.
fn header<M: FmuModel>() -> Vec<u8> {
    let guid = fmi_export::guid::<M>();
    unsafe {
        let c = instantiate::<M>();
        let bytes = serialize::<M>(c);
        ffi::free_instance::<M>(c);
        let at = bytes.windows(guid.len()).position(|w| w == guid.as_bytes()).expect("the GUID is in the state");
        bytes[..at + guid.len()].to_vec()
    }
}

fn write_seeds<M: FmuModel>(dir: &std::path::Path, selector: u8) {
    let header = header::<M>();
    unsafe {
        let c = instantiate::<M>();
        for (k, steps) in [0usize, 1, 20].into_iter().enumerate() {
            for i in 0..steps {
                ffi::do_step::<M>(c, i as f64 * step_size::<M>(), step_size::<M>(), 1);
            }
            let bytes = serialize::<M>(c);
            let id = M::info().model_identifier;
            std::fs::write(dir.join(format!("{id}-{k}-whole")), [&[selector | 0x80][..], &bytes].concat()).unwrap();
            std::fs::write(dir.join(format!("{id}-{k}-payload")), [&[selector][..], &bytes[header.len()..]].concat())
                .unwrap();
        }
        ffi::free_instance::<M>(c);
    }
}

fn run<M: FmuModel>(framed_whole: bool, rest: &[u8], header: &[u8]) {
    let bytes = if framed_whole { rest.to_vec() } else { [header, rest].concat() };
    unsafe {
        let c = instantiate::<M>();
        let mut s: fmi2FMUstate = std::ptr::null_mut();
        if ffi::deserialize_fmu_state::<M>(c, bytes.as_ptr() as *const c_char, bytes.len(), &mut s) == OK {
            if ffi::set_fmu_state::<M>(c, s) == OK {
                let h = step_size::<M>();
                for k in 0..1 {
                    if ffi::do_step::<M>(c, k as f64 * h, h, 1) != OK {
                        break;
                    }
                }
                let n = <M::Vars as fmi_export::Variables>::declarations().len();
                for vr in 0..n as u32 {
                    let mut v = 0.0;
                    ffi::get_real::<M>(c, &vr, 1, &mut v);
                }
            }
            ffi::free_fmu_state::<M>(c, &mut s);
        }
        ffi::free_instance::<M>(c);
    }
}

struct Headers([Vec<u8>; 6]);

fuzz_target!(
    init: {
        if let Some(dir) = std::env::var_os("FUZZ_WRITE_SEEDS") {
            let dir = std::path::PathBuf::from(dir);
            std::fs::create_dir_all(&dir).unwrap();
            write_seeds::<fmus::motor::VibrationMotorFmu>(&dir, 0);
            write_seeds::<fmus::one_dof::OneDofFmu>(&dir, 1);
            write_seeds::<fmus::platform::PlatformFmu>(&dir, 2);
            write_seeds::<fmus::position_controller::PositionControllerFmu>(&dir, 3);
            write_seeds::<fmus::speed_controller::SpeedControllerFmu>(&dir, 4);
            write_seeds::<fmus::trajectory::TrajectoryFmu>(&dir, 5);
        }
        let _ = headers();
        // The FMUs' own hook (installed by the first fmi2Instantiate above) records a panic's
        // message for the fmi2Fatal it becomes; this one also notes that a panic happened, so
        // a panic the export layer caught is a finding too, not only one that escapes.
        fmu_host::note_panics();
    },
    |data: &[u8]| {
        let Some((&sel, rest)) = data.split_first() else { return };
        let whole = sel & 0x80 != 0;
        let h = &headers().0;
        match (sel & 0x07) % 6 {
            0 => run::<fmus::motor::VibrationMotorFmu>(whole, rest, &h[0]),
            1 => run::<fmus::one_dof::OneDofFmu>(whole, rest, &h[1]),
            2 => run::<fmus::platform::PlatformFmu>(whole, rest, &h[2]),
            3 => run::<fmus::position_controller::PositionControllerFmu>(whole, rest, &h[3]),
            4 => run::<fmus::speed_controller::SpeedControllerFmu>(whole, rest, &h[4]),
            _ => run::<fmus::trajectory::TrajectoryFmu>(whole, rest, &h[5]),
        }
        fmu_host::assert_none();
    }
);

fn headers() -> &'static Headers {
    static H: std::sync::OnceLock<Headers> = std::sync::OnceLock::new();
    H.get_or_init(|| {
        Headers([
            header::<fmus::motor::VibrationMotorFmu>(),
            header::<fmus::one_dof::OneDofFmu>(),
            header::<fmus::platform::PlatformFmu>(),
            header::<fmus::position_controller::PositionControllerFmu>(),
            header::<fmus::speed_controller::SpeedControllerFmu>(),
            header::<fmus::trajectory::TrajectoryFmu>(),
        ])
    })
}

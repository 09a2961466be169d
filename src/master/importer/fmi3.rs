//! The FMI 3.0 calls of the importer: the library's functions, checked up front (since
//! `Fmi3Binding`'s methods panic on a missing symbol), the log callback (3.0's is not
//! variadic, so it is Rust) and one co-simulation instance's calls. Statuses are returned as
//! they come; [`super::Instance`] turns them into errors. The three calls of every step go
//! through adapters with the fmi2 signatures (see [`HotPath`]), so the step loop has no
//! version branch.

use super::{c_text, record, HotPath, Interface, LogSink, StepFunctions, STEP_REPORTED};
use crate::master::{config, Error};
use fmi_sys::fmi2 as f2;
use fmi_sys::fmi3 as f;
use std::cell::Cell;
use std::ffi::{c_char, c_void, CStr, CString};
use std::path::Path;
use std::sync::Arc;

required_functions! { f::Fmi3Binding, fmi3GetVersion() accepts fmi_model_description::is_fmi3, expecting "3.0":
    fmi3GetVersion, fmi3InstantiateCoSimulation, fmi3FreeInstance,
    fmi3EnterInitializationMode, fmi3ExitInitializationMode, fmi3Terminate,
    fmi3GetFloat64, fmi3GetInt32, fmi3GetBoolean, fmi3GetString,
    fmi3SetFloat64, fmi3SetInt32, fmi3SetBoolean, fmi3SetString,
    fmi3DoStep,
}

/// A loaded FMI 3.0 library.
pub(super) struct Api3 {
    pub(super) binding: f::Fmi3Binding,
    step: Step3,
}

type GetFloat64 =
    unsafe extern "C" fn(f::fmi3Instance, *const f::fmi3ValueReference, usize, *mut f64, usize) -> f::fmi3Status;
type SetFloat64 =
    unsafe extern "C" fn(f::fmi3Instance, *const f::fmi3ValueReference, usize, *const f64, usize) -> f::fmi3Status;
type DoStep =
    unsafe extern "C" fn(f::fmi3Instance, f64, f64, bool, *mut bool, *mut bool, *mut bool, *mut f64) -> f::fmi3Status;

/// The functions of every communication step, resolved once.
#[derive(Clone, Copy)]
struct Step3 {
    do_step: DoStep,
    get_float64: GetFloat64,
    set_float64: SetFloat64,
}

/// What the step adapters are called on: the instance, its step functions and what the last
/// fmi3DoStep reported besides its status.
struct Hot3 {
    instance: f::fmi3Instance,
    step: Step3,
    report: Cell<StepReport>,
}

/// fmi3DoStep as an fmi2DoStep on a `Hot3` (noSetFMUStatePriorToCurrentPoint: the master never
/// goes back). Returns [`STEP_REPORTED`] when the FMU set terminateSimulation or earlyReturn
/// with an OK or Warning status; the report is kept for the error.
///
/// # Safety
/// `target` is the `Hot3` of a live instance.
unsafe extern "C" fn do_step_adapter(target: f2::fmi2Component, t: f64, h: f64, _: f2::fmi2Boolean) -> f2::fmi2Status {
    let hot = unsafe { &*(target as *const Hot3) };
    let (mut event, mut terminate, mut early, mut last) = (false, false, false, t + h);
    let s = unsafe { (hot.step.do_step)(hot.instance, t, h, true, &mut event, &mut terminate, &mut early, &mut last) }
        as i32;
    if s <= 1 && (terminate || early) {
        let report = StepReport { status: s, terminate_simulation: terminate, last_successful_time: last };
        hot.report.set(report);
        return STEP_REPORTED as f2::fmi2Status;
    }
    s as f2::fmi2Status
}

/// fmi3GetFloat64 / fmi3SetFloat64 of scalars (nValues = nvr) as an fmi2GetReal / fmi2SetReal
/// on a `Hot3`, so that the hot path calls one function pointer for both versions.
macro_rules! float64_adapter {
    ($name:ident, $call:ident, $values:ty) => {
        /// # Safety
        /// `target` is the `Hot3` of a live instance; `vrs` and `values` hold `n` elements.
        unsafe extern "C" fn $name(
            target: f2::fmi2Component,
            vrs: *const u32,
            n: usize,
            values: $values,
        ) -> f2::fmi2Status {
            let hot = unsafe { &*(target as *const Hot3) };
            (unsafe { (hot.step.$call)(hot.instance, vrs, n, values, n) }) as i32 as f2::fmi2Status
        }
    };
}
float64_adapter!(get_real_adapter, get_float64, *mut f64);
float64_adapter!(set_real_adapter, set_float64, *const f64);

impl Api3 {
    /// Loads `path` (see `load_binding`) and resolves the step's calls.
    pub(super) fn load(path: &Path, fmu: &Path) -> Result<Api3, Error> {
        let binding = load_binding(path, fmu)?;
        Ok(Api3 {
            step: Step3 {
                do_step: super::resolved(binding.fmi3DoStep.as_ref(), fmu)?,
                get_float64: super::resolved(binding.fmi3GetFloat64.as_ref(), fmu)?,
                set_float64: super::resolved(binding.fmi3SetFloat64.as_ref(), fmu)?,
            },
            binding,
        })
    }
}

/// The fmi3LogMessageCallback of every instance: files the message under the instance whose
/// `LogSink` is the instanceEnvironment. Never unwinds into C.
///
/// # Safety
/// The strings are NUL-terminated or null; `env` is null or an instance's `LogSink`.
unsafe extern "C" fn log_message(
    env: f::fmi3InstanceEnvironment,
    status: f::fmi3Status,
    category: f::fmi3String,
    message: f::fmi3String,
) {
    let _ = std::panic::catch_unwind(|| {
        let text = |p| unsafe { c_text(p) };
        // SAFETY: every instance's instanceEnvironment is its LogSink, alive as long as it is.
        let sink = unsafe { (env as *const LogSink).as_ref() };
        let name = sink.map(|s| s.name.clone()).unwrap_or_default();
        record(sink, &name, status as i32, &text(category), text(message));
    });
}

/// What an fmi3DoStep that set terminateSimulation or earlyReturn reported (without
/// terminateSimulation it returned early).
#[derive(Clone, Copy, Debug, Default)]
pub(super) struct StepReport {
    pub status: i32,
    pub terminate_simulation: bool,
    pub last_successful_time: f64,
}

/// One FMI 3.0 co-simulation instance (freed by [`super::Instance`]'s Drop, through
/// [`Instance3::free`]).
pub(super) struct Instance3 {
    pub(super) instance: f::fmi3Instance,
    /// Boxed: the step adapters hold its address.
    hot: Box<Hot3>,
    pub(super) api: Arc<Api3>,
    /// From SetupExperiment, for fmi3EnterInitializationMode (3.0 has no separate call).
    start: f64,
    stop: Option<f64>,
}

impl Instance3 {
    /// fmi3InstantiateCoSimulation without event mode, early return or intermediate update
    /// (the master steps a fixed grid); `None` where it returns NULL. `sink` must outlive the
    /// instance (it is its instanceEnvironment).
    pub(super) fn instantiate(
        api: &Arc<Api3>,
        name: &CString,
        token: &CString,
        resource_path: &CString,
        sink: &LogSink,
        interface: Interface,
    ) -> Option<Instance3> {
        let environment = sink as *const LogSink as *mut c_void;
        let instance = match interface {
            Interface::ModelExchange => unsafe {
                let (name, token, path) = (name.as_ptr(), token.as_ptr(), resource_path.as_ptr());
                api.binding.fmi3InstantiateModelExchange(
                    name,
                    token,
                    path,
                    false,
                    false,
                    environment,
                    Some(log_message),
                )
            },
            Interface::CoSimulation => unsafe {
                api.binding.fmi3InstantiateCoSimulation(
                    name.as_ptr(),
                    token.as_ptr(),
                    resource_path.as_ptr(),
                    false,
                    false,
                    false,
                    false,
                    std::ptr::null(),
                    0,
                    environment,
                    Some(log_message),
                    None,
                )
            },
        };
        (!instance.is_null()).then(|| Instance3 {
            instance,
            hot: Box::new(Hot3 { instance, step: api.step, report: Cell::new(StepReport::default()) }),
            api: api.clone(),
            start: 0.0,
            stop: None,
        })
    }

    /// Keeps the experiment for fmi3EnterInitializationMode.
    pub(super) fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> i32 {
        (self.start, self.stop) = (start, stop);
        0
    }

    pub(super) fn enter_initialization_mode(&self) -> i32 {
        let (defined, stop) = (self.stop.is_some(), self.stop.unwrap_or(0.0));
        (unsafe { self.api.binding.fmi3EnterInitializationMode(self.instance, false, 0.0, self.start, defined, stop) })
            as i32
    }

    pub(super) fn exit_initialization_mode(&self) -> i32 {
        (unsafe { self.api.binding.fmi3ExitInitializationMode(self.instance) }) as i32
    }

    /// The step functions on this instance: the adapters on its `Hot3`.
    pub(super) fn hot_path(&self) -> HotPath {
        HotPath {
            target: &*self.hot as *const Hot3 as *mut c_void,
            fns: StepFunctions {
                do_step: do_step_adapter,
                get_real: get_real_adapter,
                set_real: set_real_adapter,
                get_output_derivatives: None,
                set_input_derivatives: None,
            },
        }
    }

    /// What the last fmi3DoStep that returned [`STEP_REPORTED`] reported.
    pub(super) fn last_report(&self) -> StepReport {
        self.hot.report.get()
    }

    pub(super) fn set_integer(&self, vrs: &[u32], values: &[i32]) -> i32 {
        let n = vrs.len();
        (unsafe { self.api.binding.fmi3SetInt32(self.instance, vrs.as_ptr(), n, values.as_ptr(), n) }) as i32
    }

    pub(super) fn get_integer(&self, vrs: &[u32], values: &mut [i32]) -> i32 {
        let n = vrs.len();
        (unsafe { self.api.binding.fmi3GetInt32(self.instance, vrs.as_ptr(), n, values.as_mut_ptr(), n) }) as i32
    }

    /// Booleans as 0/1 on the master's side, C `bool` on the FMU's.
    pub(super) fn set_boolean(&self, vrs: &[u32], values: &[i32]) -> i32 {
        let flags: Vec<bool> = values.iter().map(|&v| v != 0).collect();
        let n = vrs.len();
        (unsafe { self.api.binding.fmi3SetBoolean(self.instance, vrs.as_ptr(), n, flags.as_ptr(), n) }) as i32
    }

    pub(super) fn get_boolean(&self, vrs: &[u32], values: &mut [i32]) -> i32 {
        let mut flags = vec![false; vrs.len()];
        let n = vrs.len();
        let s = unsafe { self.api.binding.fmi3GetBoolean(self.instance, vrs.as_ptr(), n, flags.as_mut_ptr(), n) };
        for (v, f) in values.iter_mut().zip(flags) {
            *v = f as i32;
        }
        s as i32
    }

    pub(super) fn set_string(&self, vrs: &[u32], values: &[*const c_char]) -> i32 {
        let n = vrs.len();
        (unsafe { self.api.binding.fmi3SetString(self.instance, vrs.as_ptr(), n, values.as_ptr(), n) }) as i32
    }

    pub(super) fn terminate(&self) -> i32 {
        (unsafe { self.api.binding.fmi3Terminate(self.instance) }) as i32
    }

    /// fmi3FreeInstance; the instance is not used again.
    pub(super) fn free(&mut self) {
        super::free_once(&mut self.instance, |handle| unsafe { self.api.binding.fmi3FreeInstance(handle) });
    }
}

//! The FMI 2.0 calls of the importer: the library's functions, checked up front (since
//! `Fmi2Binding`'s methods panic on a missing symbol), and one instance's calls. Statuses are
//! returned as they come; [`super::Instance`] turns them into errors.

use super::{allocate, fmu_logger, release, HotPath, Interface, LogSink, StepFunctions};
use crate::master::{config, Error};
use fmi_sys::fmi2 as f;
use std::ffi::{c_char, c_void, CStr, CString};
use std::path::Path;
use std::sync::Arc;

required_functions! { f::Fmi2Binding, fmi2GetVersion() accepts |v| v == "2.0", expecting "2.0":
    fmi2GetVersion, fmi2Instantiate, fmi2FreeInstance,
    fmi2SetupExperiment, fmi2EnterInitializationMode, fmi2ExitInitializationMode, fmi2Terminate,
    fmi2GetReal, fmi2GetInteger, fmi2GetBoolean, fmi2GetString,
    fmi2SetReal, fmi2SetInteger, fmi2SetBoolean, fmi2SetString,
    fmi2DoStep,
}

/// A loaded FMI 2.0 library.
pub(super) struct Api2 {
    pub(super) binding: f::Fmi2Binding,
    /// fmi2DoStep, fmi2GetReal and fmi2SetReal, resolved once (the binding's methods check
    /// for a missing symbol on every call).
    pub(super) hot: StepFunctions,
}

impl Api2 {
    /// Loads `path` (see `load_binding`) and resolves the step's calls.
    pub(super) fn load(path: &Path, fmu: &Path) -> Result<Api2, Error> {
        let binding = load_binding(path, fmu)?;
        let hot = StepFunctions {
            do_step: super::resolved(binding.fmi2DoStep.as_ref(), fmu)?,
            get_real: super::resolved(binding.fmi2GetReal.as_ref(), fmu)?,
            set_real: super::resolved(binding.fmi2SetReal.as_ref(), fmu)?,
            get_output_derivatives: binding.fmi2GetRealOutputDerivatives.as_ref().ok().copied(),
            set_input_derivatives: binding.fmi2SetRealInputDerivatives.as_ref().ok().copied(),
        };
        Ok(Api2 { binding, hot })
    }
}

/// One FMI 2.0 instance (freed by [`super::Instance`]'s Drop, through [`Instance2::free`]).
pub(super) struct Instance2 {
    pub(super) component: f::fmi2Component,
    pub(super) api: Arc<Api2>,
    _callbacks: Box<f::fmi2CallbackFunctions>,
}

impl Instance2 {
    /// fmi2Instantiate for `interface`; `None` where it returns NULL. `sink` must outlive
    /// the instance (it is its componentEnvironment).
    pub(super) fn instantiate(
        api: &Arc<Api2>,
        name: &CString,
        guid: &CString,
        resource_uri: &CString,
        sink: &LogSink,
        interface: Interface,
    ) -> Option<Instance2> {
        let callbacks = Box::new(f::fmi2CallbackFunctions {
            logger: fmu_logger(),
            allocateMemory: Some(allocate),
            freeMemory: Some(release),
            stepFinished: None,
            componentEnvironment: sink as *const LogSink as *mut c_void,
        });
        let component = unsafe {
            api.binding.fmi2Instantiate(
                name.as_ptr(),
                match interface {
                    Interface::CoSimulation => f::fmi2Type_fmi2CoSimulation,
                    Interface::ModelExchange => f::fmi2Type_fmi2ModelExchange,
                },
                guid.as_ptr(),
                resource_uri.as_ptr(),
                &*callbacks,
                0,
                0,
            )
        };
        (!component.is_null()).then(|| Instance2 { component, api: api.clone(), _callbacks: callbacks })
    }

    /// The step functions on this instance: the FMU's own.
    pub(super) fn hot_path(&self) -> HotPath {
        HotPath { target: self.component, fns: self.api.hot }
    }

    pub(super) fn setup_experiment(&self, start: f64, stop: Option<f64>) -> i32 {
        let (defined, stop) = (stop.is_some() as i32, stop.unwrap_or(0.0));
        (unsafe { self.api.binding.fmi2SetupExperiment(self.component, 0, 0.0, start, defined, stop) }) as i32
    }

    pub(super) fn enter_initialization_mode(&self) -> i32 {
        (unsafe { self.api.binding.fmi2EnterInitializationMode(self.component) }) as i32
    }

    pub(super) fn exit_initialization_mode(&self) -> i32 {
        (unsafe { self.api.binding.fmi2ExitInitializationMode(self.component) }) as i32
    }

    pub(super) fn set_integer(&self, vrs: &[u32], values: &[i32]) -> i32 {
        (unsafe { self.api.binding.fmi2SetInteger(self.component, vrs.as_ptr(), vrs.len(), values.as_ptr()) }) as i32
    }

    pub(super) fn get_integer(&self, vrs: &[u32], values: &mut [i32]) -> i32 {
        (unsafe { self.api.binding.fmi2GetInteger(self.component, vrs.as_ptr(), vrs.len(), values.as_mut_ptr()) })
            as i32
    }

    pub(super) fn set_boolean(&self, vrs: &[u32], values: &[i32]) -> i32 {
        (unsafe { self.api.binding.fmi2SetBoolean(self.component, vrs.as_ptr(), vrs.len(), values.as_ptr()) }) as i32
    }

    pub(super) fn get_boolean(&self, vrs: &[u32], values: &mut [i32]) -> i32 {
        (unsafe { self.api.binding.fmi2GetBoolean(self.component, vrs.as_ptr(), vrs.len(), values.as_mut_ptr()) })
            as i32
    }

    pub(super) fn set_string(&self, vrs: &[u32], values: &[*const c_char]) -> i32 {
        (unsafe { self.api.binding.fmi2SetString(self.component, vrs.as_ptr(), vrs.len(), values.as_ptr()) }) as i32
    }

    pub(super) fn terminate(&self) -> i32 {
        (unsafe { self.api.binding.fmi2Terminate(self.component) }) as i32
    }

    /// fmi2FreeInstance; the instance is not used again.
    pub(super) fn free(&mut self) {
        super::free_once(&mut self.component, |handle| unsafe { self.api.binding.fmi2FreeInstance(handle) });
    }
}

//! Importing FMI 2.0 and 3.0 co-simulation FMUs: unpacking, the model description (either
//! version, read into one version-neutral description), the shared library (with every
//! function the master calls checked up front) and instances with their own message log.
//! [`Instance`] is the one interface the rest of the master uses; the version-specific calls
//! are in [`fmi2`] and [`fmi3`]. All of the master's `unsafe` FFI is in this module and those
//! two. The FMI 2 logger callback is C (`logger.c`), since it is variadic; it expands the
//! printf message and passes the text back here. FMI 3's is plain, in [`fmi3`].

/// One version's `REQUIRED_FUNCTIONS` (the functions the master calls: a library must export
/// each) and `load_binding`, which loads a library with all of them and the version expected,
/// from one list.
macro_rules! required_functions {
    ($binding:ty, $get_version:ident() accepts $accepts:expr, expecting $expected:literal: $($function:ident),* $(,)?) => {
        /// The functions the master calls; each must be exported.
        pub const REQUIRED_FUNCTIONS: &[&str] = &[$(stringify!($function)),*];

        /// Loads `path` (already checked to be a shared library of this machine) and checks
        /// that it exports every required function and answers the version expected; `fmu`
        /// names the archive in errors.
        fn load_binding(path: &Path, fmu: &Path) -> Result<$binding, Error> {
            let binding = unsafe { <$binding>::new(path) }
                .map_err(|e| Error::Config(format!("FMU {}: cannot load {}: {e}", fmu.display(), path.display())))?;
            super::check_exports(REQUIRED_FUNCTIONS, &[$(binding.$function.is_ok()),*], path, fmu)?;
            let version = unsafe { CStr::from_ptr(binding.$get_version()) }.to_string_lossy().into_owned();
            if !($accepts)(version.as_str()) {
                let call = stringify!($get_version);
                return config(format!("FMU {}: {call} returns {version:?}, expected \"{}\"", fmu.display(), $expected));
            }
            Ok(binding)
        }
    };
}

mod fmi2;
mod fmi3;
#[cfg(feature = "model-exchange")]
pub mod me;
mod messages;

use super::{config, Error, FmuError};
use fmi2::{Api2, Instance2};
use fmi3::{Api3, Instance3};
use fmi_model_description::{ModelDescription, ScalarVariable};
use fmi_sys::fmi2 as f;
use std::ffi::{c_char, c_void, CString};
use std::path::{Path, PathBuf};
use std::sync::Arc;

pub use fmi2::REQUIRED_FUNCTIONS;
pub use fmi3::REQUIRED_FUNCTIONS as REQUIRED_FMI3_FUNCTIONS;
use messages::{allocate, c_text, record, release, take_messages, LogSink};
pub use messages::{fmu_logger, LogReceiver, MessageLog};

/// The FMI version of an FMU, from its modelDescription.xml's `fmiVersion`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FmiVersion {
    V2,
    V3,
}

impl FmiVersion {
    /// The folder under `binaries/` holding this machine's library: FMI 2.0's `linux64`,
    /// `win64`, ... or FMI 3.0's `<arch>-<os>` (`x86_64-linux`, `aarch64-linux`, `x86_64-windows`).
    pub fn platform_folder(self) -> String {
        match self {
            FmiVersion::V2 => fmi2_platform_folder().to_string(),
            FmiVersion::V3 => {
                let os = match std::env::consts::OS {
                    "macos" => "darwin",
                    os => os,
                };
                format!("{}-{os}", std::env::consts::ARCH)
            }
        }
    }
}

/// Which of its interfaces an FMU is instantiated for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Interface {
    #[default]
    CoSimulation,
    ModelExchange,
}

/// An unpacked FMU and its parsed description (no code loaded yet).
pub struct FmuPackage {
    pub path: PathBuf,
    /// The description; for an FMI 3.0 FMU converted to the 2.0 shape (its
    /// `instantiationToken` in `guid`; see `fmi_model_description::fmi3`).
    pub description: ModelDescription,
    pub version: FmiVersion,
    pub model_identifier: String,
    dir: tempfile::TempDir,
}

impl FmuPackage {
    /// Unzips `path` into a fresh temp folder and parses its modelDescription.xml.
    pub fn unpack(path: &Path) -> Result<FmuPackage, Error> {
        let dir = tempfile::Builder::new()
            .prefix("microrobot-fmu-")
            .tempdir()
            .map_err(|e| Error::Io(format!("temp dir: {e}")))?;
        // Only what the master uses: the description, this platform's binaries (under either
        // version's folder name: the version is known once the description is read), resources.
        let binaries = [FmiVersion::V2, FmiVersion::V3].map(|v| format!("binaries/{}/", v.platform_folder()));
        let keep = |name: &str| {
            name == "modelDescription.xml"
                || binaries.iter().any(|b| name.starts_with(b.as_str()))
                || name.starts_with("resources/")
        };
        super::archive::extract(path, dir.path(), keep, &Default::default())
            .map_err(|e| Error::Config(format!("FMU {}: {e}", path.display())))?;
        let md_path = dir.path().join("modelDescription.xml");
        let xml = super::archive::read_xml_file(&md_path)
            .map_err(|e| Error::Config(format!("FMU {}: no readable modelDescription.xml: {e}", path.display())))?;
        let description = super::archive::parse_model_description(&xml)
            .map_err(|e| Error::Config(format!("FMU {}: {e}", path.display())))?;
        let version = if description.fmi_version == "2.0" {
            FmiVersion::V2
        } else if fmi_model_description::is_fmi3(&description.fmi_version) {
            FmiVersion::V3
        } else {
            return config(format!(
                "FMU {}: fmiVersion {:?}; only FMI 2.0 and 3.0 are supported",
                path.display(),
                description.fmi_version
            ));
        };
        let Some(id) = description.model_identifier().map(String::from) else {
            return config(format!("FMU {}: not a co-simulation FMU (no <CoSimulation> element)", path.display()));
        };
        std::fs::create_dir_all(dir.path().join("resources")).map_err(|e| Error::Io(format!("temp dir: {e}")))?;
        Ok(FmuPackage { path: path.to_path_buf(), description, version, model_identifier: id, dir })
    }

    /// The unpacked folder.
    pub fn dir(&self) -> &Path {
        self.dir.path()
    }

    /// `binaries/<platform>/<modelIdentifier>.<so|dll|dylib>` for the platform the master is built for.
    pub fn library_path(&self) -> PathBuf {
        let ext = std::env::consts::DLL_EXTENSION;
        let folder = self.version.platform_folder();
        self.dir.path().join("binaries").join(folder).join(format!("{}.{ext}", self.model_identifier))
    }

    /// `resources/` as a file URI (with trailing slash), as fmi2Instantiate expects.
    pub fn resource_uri(&self) -> Result<String, Error> {
        let res = self.dir.path().join("resources");
        url::Url::from_directory_path(&res)
            .map(|u| u.to_string())
            .map_err(|_| Error::Config(format!("{}: cannot form a file URI", res.display())))
    }

    /// `resources/` as an absolute path with a trailing separator, as fmi3Instantiate* expects.
    pub fn resource_path(&self) -> String {
        format!("{}{}", self.dir.path().join("resources").display(), std::path::MAIN_SEPARATOR)
    }

    pub fn variable(&self, name: &str) -> Option<(usize, &ScalarVariable)> {
        self.description.model_variables.variables.iter().enumerate().find(|(_, v)| v.name == name)
    }
}

fn fmi2_platform_folder() -> &'static str {
    if cfg!(all(target_os = "linux", target_pointer_width = "64")) {
        "linux64"
    } else if cfg!(target_os = "linux") {
        "linux32"
    } else if cfg!(all(target_os = "windows", target_pointer_width = "64")) {
        "win64"
    } else if cfg!(target_os = "windows") {
        "win32"
    } else {
        "darwin64"
    }
}

/// A function of the step, resolved once (the binding's methods look the symbol up on every
/// call); `load_binding` has checked it is exported.
fn resolved<F: Copy>(symbol: Result<&F, &libloading::Error>, fmu: &Path) -> Result<F, Error> {
    symbol.copied().map_err(|e| Error::Config(format!("FMU {}: cannot resolve a step function: {e}", fmu.display())))
}

/// Frees an instance handle once: `free` gets it unless it is null already, and it is null
/// afterwards (so a second free, or Drop after an explicit free, does nothing).
fn free_once(handle: &mut *mut c_void, free: impl FnOnce(*mut c_void)) {
    let taken = std::mem::replace(handle, std::ptr::null_mut());
    if !taken.is_null() {
        free(taken);
    }
}

/// Refuses a library that lacks any of `required` (`present[i]` tells whether `required[i]`
/// resolved).
fn check_exports(required: &[&str], present: &[bool], path: &Path, fmu: &Path) -> Result<(), Error> {
    debug_assert_eq!(present.len(), required.len());
    let missing: Vec<&str> = required.iter().zip(present).filter(|(_, ok)| !**ok).map(|(n, _)| *n).collect();
    if missing.is_empty() {
        return Ok(());
    }
    config(format!(
        "FMU {}: {} does not export the required function(s) {}",
        fmu.display(),
        path.file_name().unwrap_or_default().to_string_lossy(),
        missing.join(", ")
    ))
}

/// The three calls of every communication step with fmi2's signatures, on `target`: for an
/// FMI 2 instance its own functions and component, for FMI 3 adapters over the fmi3 functions
/// (`fmi3.rs`). So the step loop calls through one pointer per call whatever the version, at
/// the cost it had before FMI 3 (docs/performance.md).
#[derive(Clone, Copy)]
struct HotPath {
    target: f::fmi2Component,
    fns: StepFunctions,
}

/// The functions of a [`HotPath`] (without the instance, so a library holding them stays
/// `Send` and `Sync`).
#[derive(Clone, Copy)]
struct StepFunctions {
    do_step: unsafe extern "C" fn(f::fmi2Component, f::fmi2Real, f::fmi2Real, f::fmi2Boolean) -> f::fmi2Status,
    get_real:
        unsafe extern "C" fn(f::fmi2Component, *const f::fmi2ValueReference, usize, *mut f::fmi2Real) -> f::fmi2Status,
    set_real: unsafe extern "C" fn(
        f::fmi2Component,
        *const f::fmi2ValueReference,
        usize,
        *const f::fmi2Real,
    ) -> f::fmi2Status,
    /// fmi2GetRealOutputDerivatives and fmi2SetRealInputDerivatives, where exported (only
    /// needed with input interpolation).
    get_output_derivatives: Option<DerivativeGet>,
    set_input_derivatives: Option<DerivativeSet>,
}

/// What the FMI 3 step adapter returns when fmi3DoStep succeeded but set terminateSimulation
/// or earlyReturn (not a status of either standard).
const STEP_REPORTED: i32 = 100;

/// The loaded functions of one FMI version.
enum Api {
    Fmi2(Arc<Api2>),
    Fmi3(Arc<Api3>),
}

/// A loaded FMU shared library. Shared by all instances of the FMU.
pub struct Library {
    pub package: Arc<FmuPackage>,
    api: Api,
}

type DerivativeGet = unsafe extern "C" fn(
    f::fmi2Component,
    *const f::fmi2ValueReference,
    usize,
    *const f::fmi2Integer,
    *mut f::fmi2Real,
) -> f::fmi2Status;
type DerivativeSet = unsafe extern "C" fn(
    f::fmi2Component,
    *const f::fmi2ValueReference,
    usize,
    *const f::fmi2Integer,
    *const f::fmi2Real,
) -> f::fmi2Status;

impl Library {
    /// Checks and loads this platform's binary of the FMU, with every function the master
    /// calls resolved (the FMU's fmiVersion tells which set).
    pub fn load(package: Arc<FmuPackage>) -> Result<Library, Error> {
        let path = package.library_path();
        if !path.is_file() {
            return config(format!(
                "FMU {}: no binary for this platform: {} is missing (binaries for: {:?})",
                package.path.display(),
                path.strip_prefix(package.dir()).unwrap_or(&path).display(),
                super::archive::binary_platforms(&package.path)
            ));
        }
        super::archive::check_shared_library(&path)
            .map_err(|e| Error::Config(format!("FMU {}: {e}", package.path.display())))?;
        let api = match package.version {
            FmiVersion::V2 => Api::Fmi2(Arc::new(Api2::load(&path, &package.path)?)),
            FmiVersion::V3 => Api::Fmi3(Arc::new(Api3::load(&path, &package.path)?)),
        };
        Ok(Library { package, api })
    }

    /// fmi2GetRealOutputDerivatives and fmi2SetRealInputDerivatives where the library exports
    /// them (an FMI 3 library: the master passes no derivatives, see scenarios/README.md).
    fn derivative_functions(&self) -> (Option<DerivativeGet>, Option<DerivativeSet>) {
        match &self.api {
            Api::Fmi2(api) => (api.hot.get_output_derivatives, api.hot.set_input_derivatives),
            Api::Fmi3(_) => (None, None),
        }
    }

    /// The FMU's `maxOutputDerivativeOrder` if the master can read its output derivatives
    /// (an FMI 2 FMU that exports fmi2GetRealOutputDerivatives), else 0.
    pub fn max_output_derivative_order(&self) -> u32 {
        let cs = self.package.description.co_simulation.as_ref();
        match self.derivative_functions().0 {
            Some(_) => cs.and_then(|c| c.max_output_derivative_order).unwrap_or(0),
            None => 0,
        }
    }

    /// Whether the FMU declares `canInterpolateInputs` and exports fmi2SetRealInputDerivatives
    /// (FMI 3.0 co-simulation has no input derivatives: always false there).
    pub fn can_interpolate_inputs(&self) -> bool {
        let cs = self.package.description.co_simulation.as_ref();
        self.derivative_functions().1.is_some() && cs.and_then(|c| c.can_interpolate_inputs).unwrap_or(false)
    }
}

// ---------------------------------------------------------------- instances

/// Where an instance is in its life, for a clean shutdown.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    Instantiated,
    Initializing,
    Stepping,
    Failed,
    Terminated,
}

/// The version-specific half of an instance.
enum Handle {
    Fmi2(Instance2),
    Fmi3(Instance3),
}

/// One FMU instance of either FMI version. Frees itself (after fmiXTerminate where that is
/// legal) when dropped.
pub struct Instance {
    /// The step functions, first: the step loop reads nothing else of the instance.
    hot: HotPath,
    pub name: String,
    handle: Handle,
    phase: Phase,
    /// Time of the last communication point, for error reports.
    pub time: f64,
    sink: Box<LogSink>,
    /// Kept alive for as long as the FMU may read them.
    _strings: Vec<CString>,
    pub library: Arc<Library>,
}

/// Calls the same method on either version's instance.
macro_rules! either {
    ($self:expr, $h:ident => $call:expr) => {
        match &mut $self.handle {
            Handle::Fmi2($h) => $call,
            Handle::Fmi3($h) => $call,
        }
    };
}

/// An Integer or Boolean getter or setter: the handle's call of the same name, checked and
/// named as the FMU's version names it.
macro_rules! scalar_call {
    ($name:ident, $values:ty, $fmi2:literal, $fmi3:literal) => {
        pub fn $name(&mut self, vrs: &[u32], values: $values) -> Result<(), FmuError> {
            if vrs.is_empty() {
                return Ok(());
            }
            let m = self.mark();
            let s = either!(self, h => h.$name(vrs, values));
            self.check(s, self.call_name($fmi2, $fmi3), m)
        }
    };
}

impl Instance {
    /// fmi2Instantiate or fmi3InstantiateCoSimulation, as the FMU's version says.
    pub fn instantiate(library: Arc<Library>, name: &str) -> Result<Instance, Error> {
        Self::instantiate_for(library, name, Interface::CoSimulation)
    }

    /// fmi2Instantiate or fmi3Instantiate{CoSimulation, ModelExchange} for `interface`.
    pub fn instantiate_for(library: Arc<Library>, name: &str, interface: Interface) -> Result<Instance, Error> {
        let package = &library.package;
        let sink = Box::new(LogSink::new(name));
        let cname = CString::new(name).map_err(|_| Error::Config(format!("instance name {name:?} contains NUL")))?;
        let token = CString::new(package.description.guid.as_str())
            .map_err(|_| Error::Config("GUID / instantiationToken contains NUL".into()))?;
        let (handle, call) = match &library.api {
            Api::Fmi2(api) => {
                let uri =
                    CString::new(package.resource_uri()?).map_err(|_| Error::Config("URI contains NUL".into()))?;
                let made = Instance2::instantiate(api, &cname, &token, &uri, &sink, interface);
                (made.map(Handle::Fmi2), "fmi2Instantiate")
            }
            Api::Fmi3(api) => {
                let path = CString::new(package.resource_path())
                    .map_err(|_| Error::Config("resource path contains NUL".into()))?;
                let made = Instance3::instantiate(api, &cname, &token, &path, &sink, interface);
                let call = match interface {
                    Interface::CoSimulation => "fmi3InstantiateCoSimulation",
                    Interface::ModelExchange => "fmi3InstantiateModelExchange",
                };
                (made.map(Handle::Fmi3), call)
            }
        };
        let Some(handle) = handle else {
            return Err(Error::Fmu(FmuError {
                instance: name.into(),
                call,
                time: 0.0,
                status: None,
                messages: take_messages(&sink, 0),
            }));
        };
        let hot = match &handle {
            Handle::Fmi2(i) => i.hot_path(),
            Handle::Fmi3(i) => i.hot_path(),
        };
        Ok(Instance {
            hot,
            name: name.to_string(),
            handle,
            phase: Phase::Instantiated,
            time: 0.0,
            sink,
            _strings: vec![cname, token],
            library: library.clone(),
        })
    }

    /// The FMI version of the instance's FMU.
    pub fn version(&self) -> FmiVersion {
        self.library.package.version
    }

    fn mark(&self) -> usize {
        self.sink.log.lock().map(|l| l.messages.len()).unwrap_or(0)
    }

    /// Number of warnings logged so far and the first few.
    pub fn warnings(&self) -> (usize, Vec<String>) {
        self.sink.log.lock().map(|l| (l.warnings, l.first_warnings.clone())).unwrap_or_default()
    }

    /// The name of a call in this instance's FMI version (`call2` or `call3`).
    fn call_name(&self, call2: &'static str, call3: &'static str) -> &'static str {
        match self.handle {
            Handle::Fmi2(_) => call2,
            Handle::Fmi3(_) => call3,
        }
    }

    #[inline]
    fn check(&mut self, status: i32, call: &'static str, mark: usize) -> Result<(), FmuError> {
        match status {
            0 | 1 => Ok(()),
            s => {
                if s >= 3 {
                    self.phase = Phase::Failed;
                }
                Err(self.error(call, Some(s), take_messages(&self.sink, mark)))
            }
        }
    }

    /// `check` of the call named `call2` in FMI 2, `call3` in FMI 3; on success the instance is
    /// in `phase`.
    fn check_then_enter(
        &mut self,
        status: i32,
        mark: usize,
        phase: Phase,
        call2: &'static str,
        call3: &'static str,
    ) -> Result<(), FmuError> {
        self.check(status, self.call_name(call2, call3), mark)?;
        self.phase = phase;
        Ok(())
    }

    fn error(&self, call: &'static str, status: Option<i32>, messages: Vec<String>) -> FmuError {
        FmuError { instance: self.name.clone(), call, time: self.time, status, messages }
    }

    /// FMI 2: fmi2SetupExperiment. FMI 3: kept for fmi3EnterInitializationMode.
    pub fn setup_experiment(&mut self, start: f64, stop: Option<f64>) -> Result<(), FmuError> {
        self.time = start;
        let m = self.mark();
        let s = either!(self, h => h.setup_experiment(start, stop));
        self.check(s, "fmi2SetupExperiment", m)
    }

    pub fn enter_initialization_mode(&mut self) -> Result<(), FmuError> {
        let m = self.mark();
        let s = either!(self, h => h.enter_initialization_mode());
        self.check_then_enter(s, m, Phase::Initializing, "fmi2EnterInitializationMode", "fmi3EnterInitializationMode")
    }

    pub fn exit_initialization_mode(&mut self) -> Result<(), FmuError> {
        let m = self.mark();
        let s = either!(self, h => h.exit_initialization_mode());
        self.check_then_enter(s, m, Phase::Stepping, "fmi2ExitInitializationMode", "fmi3ExitInitializationMode")
    }

    /// One communication step. An FMI 3 FMU that asks to end the simulation
    /// (terminateSimulation) or returns early (which the master did not allow) ends the run
    /// with an error saying so.
    #[inline(always)]
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), FmuError> {
        self.time = t;
        let s = unsafe { (self.hot.fns.do_step)(self.hot.target, t, h, 1) } as i32;
        if s == 0 {
            return Ok(());
        }
        self.step_failed(s, t + h)
    }

    /// A step that returned `status`, not fmiXOK: Ok for a warning, else the error.
    #[cold]
    #[inline(never)]
    fn step_failed(&mut self, status: i32, end: f64) -> Result<(), FmuError> {
        let report = match &self.handle {
            Handle::Fmi3(i) if status == STEP_REPORTED => i.last_report(),
            _ => return self.check(status, self.call_name("fmi2DoStep", "fmi3DoStep"), usize::MAX),
        };
        self.check(report.status, "fmi3DoStep", usize::MAX)?;
        let why = if report.terminate_simulation {
            format!("the FMU asked to end the simulation (terminateSimulation) at t = {}", report.last_successful_time)
        } else {
            format!(
                "the FMU returned early at t = {} of a step to t = {end}, although the master instantiated it with earlyReturnAllowed = false",
                report.last_successful_time
            )
        };
        let mut messages = take_messages(&self.sink, usize::MAX);
        messages.insert(0, why);
        Err(self.error("fmi3DoStep", Some(report.status), messages))
    }

    /// `status` of a Real get or set: fmiXOK, or the error naming the call.
    #[inline(always)]
    fn real_checked(&mut self, status: i32, call2: &'static str, call3: &'static str) -> Result<(), FmuError> {
        if status == 0 {
            return Ok(());
        }
        self.real_failed(status, call2, call3)
    }

    /// A Real get or set that returned `status`, not fmiXOK.
    #[cold]
    #[inline(never)]
    fn real_failed(&mut self, status: i32, call2: &'static str, call3: &'static str) -> Result<(), FmuError> {
        self.check(status, self.call_name(call2, call3), usize::MAX)
    }

    #[inline(always)]
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), FmuError> {
        debug_assert_eq!(vrs.len(), values.len());
        if vrs.is_empty() {
            return Ok(());
        }
        let s = unsafe { (self.hot.fns.set_real)(self.hot.target, vrs.as_ptr(), vrs.len(), values.as_ptr()) } as i32;
        self.real_checked(s, "fmi2SetReal", "fmi3SetFloat64")
    }

    #[inline(always)]
    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), FmuError> {
        debug_assert_eq!(vrs.len(), values.len());
        if vrs.is_empty() {
            return Ok(());
        }
        let s =
            unsafe { (self.hot.fns.get_real)(self.hot.target, vrs.as_ptr(), vrs.len(), values.as_mut_ptr()) } as i32;
        self.real_checked(s, "fmi2GetReal", "fmi3GetFloat64")
    }

    /// fmi2GetRealOutputDerivatives: `values[i]` = the `orders[i]`-th time derivative of output
    /// `vrs[i]` at the current communication point. Only called on an FMU whose library
    /// [`Library::max_output_derivative_order`] is > 0.
    #[inline]
    pub fn get_output_derivatives(&mut self, vrs: &[u32], orders: &[i32], values: &mut [f64]) -> Result<(), FmuError> {
        debug_assert!(vrs.len() == orders.len() && vrs.len() == values.len());
        let Some(get) = self.hot.fns.get_output_derivatives.filter(|_| !vrs.is_empty()) else {
            return Ok(());
        };
        let s = unsafe { get(self.hot.target, vrs.as_ptr(), vrs.len(), orders.as_ptr(), values.as_mut_ptr()) } as i32;
        // Only an FMI 2.0 FMU has these calls.
        self.real_checked(s, "fmi2GetRealOutputDerivatives", "fmi2GetRealOutputDerivatives")
    }

    /// fmi2SetRealInputDerivatives: the `orders[i]`-th time derivative of input `vrs[i]` at the
    /// current communication point, for the next fmi2DoStep. Only called on an FMU whose library
    /// [`Library::can_interpolate_inputs`].
    #[inline]
    pub fn set_input_derivatives(&mut self, vrs: &[u32], orders: &[i32], values: &[f64]) -> Result<(), FmuError> {
        debug_assert!(vrs.len() == orders.len() && vrs.len() == values.len());
        let Some(set) = self.hot.fns.set_input_derivatives.filter(|_| !vrs.is_empty()) else {
            return Ok(());
        };
        let s = unsafe { set(self.hot.target, vrs.as_ptr(), vrs.len(), orders.as_ptr(), values.as_ptr()) } as i32;
        // Only an FMI 2.0 FMU has these calls.
        self.real_checked(s, "fmi2SetRealInputDerivatives", "fmi2SetRealInputDerivatives")
    }

    scalar_call!(set_integer, &[i32], "fmi2SetInteger", "fmi3SetInt32");
    scalar_call!(get_integer, &mut [i32], "fmi2GetInteger", "fmi3GetInt32");
    scalar_call!(set_boolean, &[i32], "fmi2SetBoolean", "fmi3SetBoolean");
    scalar_call!(get_boolean, &mut [i32], "fmi2GetBoolean", "fmi3GetBoolean");

    pub fn set_string(&mut self, vrs: &[u32], values: &[&str]) -> Result<(), FmuError> {
        if vrs.is_empty() {
            return Ok(());
        }
        let owned: Vec<CString> =
            values.iter().map(|v| CString::new(v.replace('\0', " ")).unwrap_or_default()).collect();
        let ptrs: Vec<*const c_char> = owned.iter().map(|c| c.as_ptr()).collect();
        let m = self.mark();
        let s = either!(self, h => h.set_string(vrs, &ptrs));
        self.check(s, self.call_name("fmi2SetString", "fmi3SetString"), m)
    }
}

impl Drop for Instance {
    fn drop(&mut self) {
        let stepping = matches!(self.phase, Phase::Stepping);
        either!(self, h => {
            if stepping {
                let _ = h.terminate();
            }
            h.free();
        });
        self.phase = Phase::Terminated;
    }
}

//! The co-simulation master: reads an SSP 1.0 system (a `.ssp` archive, or a scenario folder
//! holding `SystemStructure.ssd` plus a folder of FMUs), imports the FMI 2.0 and 3.0
//! co-simulation FMUs it references (each component's FMU file decides its version), checks the whole description before anything is instantiated, and steps the
//! system with a fixed communication step (Gauss-Seidel or Jacobi).
//!
//! * [`ssd`]: serde types of the SSP 1.0 `SystemStructure.ssd` and its resolution into a
//!   [`ssd::SystemSpec`] (components, connectors, connections, parameter values, experiment).
//! * [`importer`]: unpacking an FMU, its modelDescription.xml (2.0 or 3.0), loading the shared
//!   library with every required fmi2/fmi3 function checked, instances (one interface for both
//!   versions) with a per-instance message log.
//! * [`system`]: the [`System`]: type checks, algebraic-loop detection, execution order,
//!   initialization, the allocation-free step loop, signal access.
//! * [`output`]: the CSV recorder (FMPy `read_csv` compatible) and the PNG plot.
//! * [`accuracy`]: distance of a step and interpolation order from the fine step (scenarios
//!   (b) and (c)), behind `microrobot accuracy`.
//! * [`run`]: the scenario runner behind `microrobot run` and the `.ssp` packager behind
//!   `microrobot ssp`.

pub mod accuracy;
pub mod api;
pub mod archive;
pub mod importer;
pub mod output;
pub mod run;
pub mod ssd;
pub mod system;

pub use api::{Perturbation, RunOptions, Simulated};
pub use run::{package_ssp, run_scenario, RunReport};
pub use ssd::{Method, Scenario};
pub use system::System;

use std::fmt;

/// The status an FMU returned, as text.
pub fn status_name(status: i32) -> &'static str {
    match status {
        0 => "fmi2OK",
        1 => "fmi2Warning",
        2 => "fmi2Discard",
        3 => "fmi2Error",
        4 => "fmi2Fatal",
        5 => "fmi2Pending",
        _ => "unknown status",
    }
}

/// A failed call into one FMU instance.
#[derive(Clone, Debug)]
pub struct FmuError {
    /// The SSD component (instance) name.
    pub instance: String,
    /// The fmi2/fmi3 function that failed.
    pub call: &'static str,
    /// Simulation time of the call (the communication point).
    pub time: f64,
    /// The status it returned (`fmi2Error`, `fmi2Fatal`, ...; `None` where fmi2Instantiate
    /// returned NULL).
    pub status: Option<i32>,
    /// What the FMU logged through the logger callback during that call (and before, if the
    /// call logged nothing).
    pub messages: Vec<String>,
}

impl fmt::Display for FmuError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        // The status's name in the call's FMI version (fmi2Error, fmi3Error, ...).
        let status = match self.status.map(status_name) {
            Some(name) if self.call.starts_with("fmi3") => name.replacen("fmi2", "fmi3", 1),
            Some(name) => name.to_string(),
            None => "NULL".to_string(),
        };
        write!(f, "FMU instance {} failed: {} returned {} at t = {}", self.instance, self.call, status, self.time)?;
        if self.messages.is_empty() {
            write!(f, " (the FMU logged no message)")
        } else {
            write!(f, "; the FMU logged: {}", self.messages.join(" | "))
        }
    }
}

/// Every error of the master.
#[derive(Clone, Debug)]
pub enum Error {
    /// The system description is unusable (bad XML, missing FMU, unknown connector or
    /// parameter, type mismatch, algebraic loop, ...). Raised before any FMU is instantiated.
    Config(String),
    /// An FMU failed during the simulation.
    Fmu(FmuError),
    /// Reading or writing files.
    Io(String),
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Error::Config(m) => write!(f, "invalid system: {m}"),
            Error::Fmu(e) => e.fmt(f),
            Error::Io(m) => write!(f, "{m}"),
        }
    }
}

impl std::error::Error for Error {}

impl From<FmuError> for Error {
    fn from(e: FmuError) -> Self {
        Error::Fmu(e)
    }
}

pub(crate) fn config<T>(message: impl Into<String>) -> Result<T, Error> {
    Err(Error::Config(message.into()))
}

pub(crate) fn io_err(context: impl fmt::Display) -> impl FnOnce(std::io::Error) -> Error {
    move |e| Error::Io(format!("{context}: {e}"))
}

//! What the conformance suites ask of one FMI version beyond [`Api`]: its states, the two
//! rules in which FMI 2.0 and 3.0 differ for the suites (where a failure leaves an instance,
//! and whether a refused call changes the state), and how to reach and recognise a state.
//! `for_each_version!` instantiates a suite's generic tests once per version.

use super::fmi3::{Fmu3, State3, Way};
use super::{Api, Fmu, State};

pub trait Version: Api + 'static {
    type State: Copy + Eq + std::fmt::Debug;
    /// The functions' prefix: "fmi2", "fmi3"; also the module `for_each_version!` puts the
    /// version's tests in (`fmi2::<test>`), for the tests that re-run the binary for one test.
    const PREFIX: &'static str;
    const INSTANTIATED: Self::State;
    const INITIALIZATION_MODE: Self::State;
    /// Where a successful ExitInitializationMode leads (FMI 2.0 stepComplete, FMI 3.0 Step Mode
    /// without eventModeUsed).
    const STEP_MODE: Self::State;
    /// Where a failed doStep or ExitInitializationMode leaves an instance: FMI 2.0's Error, FMI
    /// 3.0's Terminated ("If any function ... returns fmi3Error, the FMU enters state Terminated").
    const AFTER_FAILURE: Self::State;
    const TERMINATED: Self::State;
    /// The name of the Float64 type in the functions' names: "Real", "Float64".
    const REAL: &'static str;
    fn status_name(s: u32) -> &'static str;
    /// Every function of the version's header (`fmi2Functions.h`, `fmi3Functions.h`) but the
    /// instantiate functions: the suites' one list, written from the standard.
    fn functions() -> Vec<String>;
    /// The names of Get, Set, Free, SerializedSize, Serialize and Deserialize of the FMU state.
    const FMU_STATE_FUNCTIONS: [&'static str; 6];
    /// The instantiate functions.
    const INSTANTIATE: &'static [&'static str];
    /// How many functions the header declares (the two lists together).
    const HEADER_FUNCTIONS: usize;
    /// The loaded shared library.
    fn so_path(&self) -> &std::path::Path;
    /// Where a refused call of a function other than doStep and ExitInitializationMode leaves
    /// an instance that was in `state`: there (FMI 2.0, our policy), or Terminated like every
    /// fmi3Error.
    fn after_refusal(state: Self::State) -> Self::State;
    /// The call that sets the start (and stop) time: fmi2SetupExperiment, fmi3EnterInitializationMode.
    const EXPERIMENT: &'static str;
    /// Where it leads (None: the state stays).
    const EXPERIMENT_LEADS_TO: Option<Self::State>;
    fn start_experiment(inst: &mut Self::Inst<'_>, start: f64, stop: Option<f64>) -> u32;
    /// Drives a freshly instantiated instance into `state` by legal calls.
    fn drive(inst: &mut Self::Inst<'_>, state: Self::State);
    /// Whether the instance behaves as in `state`; may change the state (the last check of a case).
    fn verify(inst: &mut Self::Inst<'_>, state: Self::State) -> Result<(), String>;
}

impl Version for Fmu {
    type State = State;
    const PREFIX: &'static str = "fmi2";
    const INSTANTIATED: State = State::Instantiated;
    const INITIALIZATION_MODE: State = State::InitializationMode;
    const TERMINATED: State = State::Terminated;
    const STEP_MODE: State = State::StepComplete;
    const AFTER_FAILURE: State = State::Error;
    const REAL: &'static str = "Real";
    const INSTANTIATE: &'static [&'static str] = &["fmi2Instantiate"];
    const FMU_STATE_FUNCTIONS: [&'static str; 6] = super::functions::fmi2::FMU_STATE;
    const HEADER_FUNCTIONS: usize = 34;
    fn status_name(s: u32) -> &'static str {
        super::status_name(s)
    }
    fn functions() -> Vec<String> {
        super::functions::fmi2::FUNCTIONS.map(String::from).to_vec()
    }
    fn so_path(&self) -> &std::path::Path {
        &self.so_path
    }
    fn after_refusal(state: State) -> State {
        state
    }
    const EXPERIMENT: &'static str = "fmi2SetupExperiment";
    const EXPERIMENT_LEADS_TO: Option<State> = None;
    fn start_experiment(inst: &mut super::Instance<'_>, start: f64, stop: Option<f64>) -> u32 {
        inst.setup(start, stop)
    }
    fn drive(inst: &mut super::Instance<'_>, state: State) {
        super::drive(inst, state)
    }
    fn verify(inst: &mut super::Instance<'_>, state: State) -> Result<(), String> {
        match super::probe(inst) {
            Some(s) if s == state => Ok(()),
            other => Err(format!("the probes say {other:?}")),
        }
    }
}

impl Version for Fmu3 {
    type State = State3;
    const PREFIX: &'static str = "fmi3";
    const INSTANTIATED: State3 = State3::Instantiated;
    const INITIALIZATION_MODE: State3 = State3::InitializationMode;
    const TERMINATED: State3 = State3::Terminated;
    const STEP_MODE: State3 = State3::StepMode;
    const AFTER_FAILURE: State3 = State3::Terminated;
    const REAL: &'static str = "Float64";
    const INSTANTIATE: &'static [&'static str] = &super::functions::fmi3::INSTANTIATE;
    const HEADER_FUNCTIONS: usize = 75;
    const FMU_STATE_FUNCTIONS: [&'static str; 6] = super::functions::fmi3::FMU_STATE;
    fn status_name(s: u32) -> &'static str {
        super::fmi3::status_name3(s)
    }
    fn functions() -> Vec<String> {
        let mut names = super::fmi3::instance_functions();
        names.push("fmi3GetVersion".into());
        names
    }
    fn so_path(&self) -> &std::path::Path {
        &self.so_path
    }
    fn after_refusal(_: State3) -> State3 {
        State3::Terminated
    }
    const EXPERIMENT: &'static str = "fmi3EnterInitializationMode";
    const EXPERIMENT_LEADS_TO: Option<State3> = Some(State3::InitializationMode);
    fn start_experiment(inst: &mut super::fmi3::Instance3<'_>, start: f64, stop: Option<f64>) -> u32 {
        inst.enter_init(start, stop)
    }
    fn drive(inst: &mut super::fmi3::Instance3<'_>, state: State3) {
        inst.drive(state, Way::Legal)
    }
    fn verify(inst: &mut super::fmi3::Instance3<'_>, state: State3) -> Result<(), String> {
        inst.verify_state(state)
    }
}

/// Instantiates each generic test `name::<V>()` of a suite once per FMI version, as
/// `fmi2::name` and `fmi3::name`. A new interface kind adds one module here.
#[macro_export]
macro_rules! for_each_version {
    ($($test:ident),* $(,)?) => {
        /// FMI 2.0 co-simulation.
        mod fmi2 {
            $(#[test]
            fn $test() {
                super::$test::<$crate::common::Fmu>()
            })*
        }
        /// FMI 3.0 co-simulation.
        mod fmi3 {
            $(#[test]
            fn $test() {
                super::$test::<$crate::common::fmi3::Fmu3>()
            })*
        }
    };
}

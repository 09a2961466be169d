//! The FMI 2.0 state machines, Co-Simulation (section 4.2.4) and Model Exchange (section
//! 3.2.3): the states an instance can be in, and the one table of the states each fmi2 function
//! may be called in, per interface kind. Every call site checks its row of this table
//! (`Instance::require`), and the conformance matrix test reads the same table
//! (`fmi_export::ALLOWED_STATES`).

use crate::VarType;
use serde::{Deserialize, Serialize};

/// The states this implementation can be in, both interfaces' (FMI 2.0 and 3.0 name them alike
/// but for Step Mode). doStep is synchronous, so stepInProgress and stepCanceled never occur;
/// a Co-Simulation instance is never in EventMode or ContinuousTimeMode, a Model Exchange one
/// never in StepComplete or StepFailed. The two Model Exchange states come last, so an FMU state
/// serialized before they existed reads the same.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[repr(u8)]
pub enum Machine {
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    Terminated,
    Error,
    Fatal,
    EventMode,
    ContinuousTimeMode,
}
use Machine::*;

impl Machine {
    /// Every state, in the order of the standard's tables (Model Exchange's modes beside Step Mode).
    pub const ALL: [Machine; 9] = [
        Instantiated,
        InitializationMode,
        EventMode,
        ContinuousTimeMode,
        StepComplete,
        StepFailed,
        Terminated,
        Error,
        Fatal,
    ];
}

/// The interface an instance was made for: the second dimension of the state table.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[repr(u8)]
pub enum Interface {
    CoSimulation,
    ModelExchange,
}

impl Interface {
    /// The first bit of this interface's half of a `States` set.
    #[inline(always)]
    const fn shift(self) -> u32 {
        self as u32 * 16
    }

    /// The states an instance of this interface can be in.
    pub const fn states(self) -> States {
        match self {
            Interface::CoSimulation => {
                States::of(&[Instantiated, InitializationMode, StepComplete, StepFailed, Terminated, Error, Fatal])
            }
            Interface::ModelExchange => {
                States::me(&[Instantiated, InitializationMode, EventMode, ContinuousTimeMode, Terminated, Error, Fatal])
            }
        }
    }

    /// As the standard names it.
    pub const fn name(self) -> &'static str {
        match self {
            Interface::CoSimulation => "Co-Simulation",
            Interface::ModelExchange => "Model Exchange",
        }
    }
}

/// A set of (interface, state) pairs, one bit each (Co-Simulation in the low half, Model
/// Exchange in the high half): the hot calls test membership with one shift and one AND.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct States(u32);

impl States {
    const fn bits(list: &[Machine], interface: Interface) -> u32 {
        let mut bits = 0u32;
        let mut i = 0;
        while i < list.len() {
            bits |= 1 << (list[i] as u32 + interface.shift());
            i += 1;
        }
        bits
    }

    /// Co-Simulation states.
    pub const fn of(list: &[Machine]) -> States {
        States(Self::bits(list, Interface::CoSimulation))
    }

    /// Model Exchange states.
    pub const fn me(list: &[Machine]) -> States {
        States(Self::bits(list, Interface::ModelExchange))
    }

    /// The same states in both interfaces.
    pub const fn both(list: &[Machine]) -> States {
        States(Self::bits(list, Interface::CoSimulation) | Self::bits(list, Interface::ModelExchange))
    }

    /// Either set's pairs.
    pub const fn with(self, other: States) -> States {
        States(self.0 | other.0)
    }

    /// Whether a Co-Simulation instance may be in `m` (the rows as FMI 2.0 section 4.2.4 gives them).
    #[inline(always)]
    pub const fn contains(self, m: Machine) -> bool {
        self.contains_in(Interface::CoSimulation, m)
    }

    #[inline(always)]
    pub const fn contains_in(self, interface: Interface, m: Machine) -> bool {
        self.0 & (1 << (m as u32 + interface.shift())) != 0
    }

    /// Whether the set has any state of `interface`.
    pub const fn any_in(self, interface: Interface) -> bool {
        self.0 & (0xffff << interface.shift()) != 0
    }

    /// The Co-Simulation states of the set, in the order of `Machine::ALL`.
    pub fn iter(self) -> impl Iterator<Item = Machine> {
        self.iter_in(Interface::CoSimulation)
    }

    /// The states of the set for `interface`, in the order of `Machine::ALL`.
    pub fn iter_in(self, interface: Interface) -> impl Iterator<Item = Machine> {
        Machine::ALL.into_iter().filter(move |&m| self.contains_in(interface, m))
    }
}

/// Which C API an instance was made through: its calls and messages use that version's names.
/// `Machine::StepComplete` is FMI 3.0's Step Mode; the other states have the same names.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Api {
    Fmi2,
    Fmi3,
}

impl Api {
    /// The API a function belongs to, from its name ("fmi2..." or "fmi3...").
    #[inline(always)]
    pub const fn of(call: &str) -> Api {
        if call.len() > 3 && call.as_bytes()[3] == b'3' {
            Api::Fmi3
        } else {
            Api::Fmi2
        }
    }

    /// The prefix of the API's function names.
    pub const fn prefix(self) -> &'static str {
        match self {
            Api::Fmi2 => "fmi2",
            Api::Fmi3 => "fmi3",
        }
    }

    /// A variable type as this version of the standard names it.
    pub fn type_name(self, t: VarType) -> &'static str {
        match (self, t) {
            (Api::Fmi3, VarType::Real) => "Float64",
            (Api::Fmi3, VarType::Integer) => "Int32",
            (_, t) => t.as_str(),
        }
    }

    /// A state as this version of the standard names it.
    pub fn state_name(self, m: Machine) -> &'static str {
        match (self, m) {
            (Api::Fmi3, StepComplete) => "StepMode",
            (_, Instantiated) => "Instantiated",
            (_, InitializationMode) => "InitializationMode",
            (_, StepComplete) => "StepComplete",
            (_, StepFailed) => "StepFailed",
            (_, Terminated) => "Terminated",
            (_, Error) => "Error",
            (_, Fatal) => "Fatal",
            (_, EventMode) => "EventMode",
            (_, ContinuousTimeMode) => "ContinuousTimeMode",
        }
    }
}

/// A function of the C API as its body sees it: its name (for messages) and its row of the
/// state table. Shared bodies take one, so the FMI 2.0 and 3.0 exports use the same code.
#[derive(Clone, Copy, Debug)]
pub struct Call {
    pub name: &'static str,
    pub allowed: States,
}

/// Every state with an instance but Fatal, in both interfaces.
pub(crate) const ALL_BUT_FATAL: States = States::of(&[StepComplete, StepFailed])
    .with(States::me(&[EventMode, ContinuousTimeMode]))
    .with(States::both(&[Instantiated, InitializationMode, Terminated, Error]));
/// Where values can be read (both interfaces).
pub(crate) const READABLE: States = States::of(&[StepComplete, StepFailed])
    .with(States::me(&[EventMode, ContinuousTimeMode]))
    .with(States::both(&[InitializationMode, Terminated, Error]));
/// Where values can be written (which variables, the footnotes say: see `SETTABLE_*`).
pub(crate) const WRITABLE: States = States::of(&[StepComplete])
    .with(States::me(&[EventMode, ContinuousTimeMode]))
    .with(States::both(&[Instantiated, InitializationMode]));
/// Every state of either interface.
pub(crate) const EVERY: States = Interface::CoSimulation.states().with(Interface::ModelExchange.states());
/// Where the status queries answer.
const STATUS: States = States::of(&[StepComplete, StepFailed, Terminated]);
/// Model Exchange: where the model's equations can be evaluated (event indicators, states).
pub(crate) const EVALUABLE: States =
    States::me(&[InitializationMode, EventMode, ContinuousTimeMode, Terminated, Error]);

/// Writes one `pub const` mask per fmi2 function, named after it, and `ALLOWED_STATES`, the same
/// rows as a list: the two cannot disagree.
macro_rules! state_table {
    ($( $(#[$doc:meta])* $call:ident: $states:expr; )*) => {
        /// One mask per fmi2 function: the states it may be called in.
        #[allow(non_upper_case_globals)]
        pub mod allowed {
            use super::*;
            $( $(#[$doc])* pub const $call: States = $states; )*
        }

        /// Each function as a `Call` (its name and its row), for the shared bodies.
        #[allow(non_upper_case_globals, dead_code)]
        pub mod call {
            use super::*;
            $( pub const $call: Call = Call { name: stringify!($call), allowed: allowed::$call }; )*
        }

        /// The table as rows (function name, allowed states), for tests and documentation.
        pub const ALLOWED_STATES: &[(&str, States)] = &[$( (stringify!($call), allowed::$call) ),*];
    };
}

// FMI 2.0.x, section 4.2.4 "State Machine of Calling Sequence from Master to Slave"
// (Co-Simulation) and section 3.2.3 "State Machine of Calling Sequence" (Model Exchange): the
// tables of the functions each state allows. The Co-Simulation columns are start/end,
// instantiated, initializationMode, stepComplete, stepInProgress, stepFailed, stepCanceled,
// terminated, error, fatal; stepInProgress and stepCanceled are left out (this FMU's doStep is
// synchronous, so it is never in them). The Model Exchange columns are start/end,
// instantiated, Initialization Mode, Event Mode, Continuous-Time Mode, terminated, error,
// fatal. start/end only allows fmi2GetTypesPlatform, fmi2GetVersion and fmi2Instantiate,
// which need no instance. `States::of` is a row's Co-Simulation part, `States::me` its Model
// Exchange part, `States::both` the same states in both.
//
// Where this implementation answers differently from its row, the function says so: the
// functions that are not provided (fmi2CancelStep, and fmi2SetRealInputDerivatives /
// fmi2GetRealOutputDerivatives for a model that declares no derivative order) return fmi2Error
// "not supported" in every state, and fmi2FreeInstance frees the instance in every state, Fatal
// included.
state_table! {
    /// "fmi2GetTypesPlatform, fmi2GetVersion": every state.
    fmi2GetTypesPlatform: EVERY;
    fmi2GetVersion: EVERY;
    /// "fmi2SetDebugLogging": every state with an instance but fatal.
    fmi2SetDebugLogging: ALL_BUT_FATAL;
    fmi2FreeInstance: ALL_BUT_FATAL;
    /// "fmi2SetupExperiment, fmi2EnterInitializationMode": instantiated.
    fmi2SetupExperiment: States::both(&[Instantiated]);
    fmi2EnterInitializationMode: States::both(&[Instantiated]);
    /// "fmi2ExitInitializationMode": initializationMode.
    fmi2ExitInitializationMode: States::both(&[InitializationMode]);
    /// "fmi2Terminate": stepComplete, stepFailed; Model Exchange: Event Mode, Continuous-Time Mode.
    fmi2Terminate: States::of(&[StepComplete, StepFailed]).with(States::me(&[EventMode, ContinuousTimeMode]));
    fmi2Reset: ALL_BUT_FATAL;
    /// "fmi2GetReal/Integer/Boolean/String": initializationMode, stepComplete, stepFailed,
    /// stepCanceled, terminated, error; Model Exchange: also Event and Continuous-Time Mode.
    fmi2GetReal: READABLE;
    fmi2GetInteger: READABLE;
    fmi2GetBoolean: READABLE;
    fmi2GetString: READABLE;
    /// "fmi2SetReal/Integer/Boolean/String": instantiated and initializationMode (variables
    /// with a start value and inputs), stepComplete (inputs and tunable parameters only);
    /// Model Exchange: Event Mode (inputs, tunable parameters), Continuous-Time Mode (inputs).
    fmi2SetReal: WRITABLE;
    fmi2SetInteger: WRITABLE;
    fmi2SetBoolean: WRITABLE;
    fmi2SetString: WRITABLE;
    /// "fmi2Get/Set/FreeFMUstate, fmi2SerializedFMUstateSize, fmi2(De)SerializeFMUstate":
    /// every state with an instance but fatal.
    fmi2GetFMUstate: ALL_BUT_FATAL;
    fmi2SetFMUstate: ALL_BUT_FATAL;
    fmi2FreeFMUstate: ALL_BUT_FATAL;
    fmi2SerializedFMUstateSize: ALL_BUT_FATAL;
    fmi2SerializeFMUstate: ALL_BUT_FATAL;
    fmi2DeSerializeFMUstate: ALL_BUT_FATAL;
    /// "fmi2GetDirectionalDerivative": as the getters.
    fmi2GetDirectionalDerivative: READABLE;
    /// "fmi2SetRealInputDerivatives": as the setters (Co-Simulation only).
    fmi2SetRealInputDerivatives: States::of(&[Instantiated, InitializationMode, StepComplete]);
    /// "fmi2GetRealOutputDerivatives": stepComplete, stepFailed, stepCanceled, terminated, error.
    fmi2GetRealOutputDerivatives: States::of(&[StepComplete, StepFailed, Terminated, Error]);
    /// "fmi2DoStep": stepComplete.
    fmi2DoStep: States::of(&[StepComplete]);
    /// "fmi2CancelStep": stepInProgress only, which a synchronous doStep never leaves.
    fmi2CancelStep: States::of(&[]);
    /// "fmi2GetStatus and the typed status queries": stepComplete, stepInProgress, stepFailed,
    /// terminated.
    fmi2GetStatus: STATUS;
    fmi2GetRealStatus: STATUS;
    fmi2GetIntegerStatus: STATUS;
    fmi2GetBooleanStatus: STATUS;
    fmi2GetStringStatus: STATUS;
    /// Model Exchange (section 3.2.3). "fmi2EnterEventMode": Event Mode, Continuous-Time Mode.
    fmi2EnterEventMode: States::me(&[EventMode, ContinuousTimeMode]);
    /// "fmi2NewDiscreteStates", "fmi2EnterContinuousTimeMode": Event Mode.
    fmi2NewDiscreteStates: States::me(&[EventMode]);
    fmi2EnterContinuousTimeMode: States::me(&[EventMode]);
    /// "fmi2CompletedIntegratorStep", "fmi2SetContinuousStates": Continuous-Time Mode.
    fmi2CompletedIntegratorStep: States::me(&[ContinuousTimeMode]);
    /// "fmi2SetTime": Event Mode, Continuous-Time Mode.
    fmi2SetTime: States::me(&[EventMode, ContinuousTimeMode]);
    fmi2SetContinuousStates: States::me(&[ContinuousTimeMode]);
    /// "fmi2GetEventIndicators", "fmi2GetContinuousStates": Initialization Mode, Event Mode,
    /// Continuous-Time Mode, terminated, error.
    fmi2GetEventIndicators: EVALUABLE;
    fmi2GetContinuousStates: EVALUABLE;
    /// "fmi2GetDerivatives": Event Mode, Continuous-Time Mode, terminated, error.
    fmi2GetDerivatives: States::me(&[EventMode, ContinuousTimeMode, Terminated, Error]);
    /// "fmi2GetNominalsOfContinuousStates": instantiated, Event Mode, Continuous-Time Mode,
    /// terminated, error.
    fmi2GetNominalsOfContinuousStates: States::me(&[Instantiated, EventMode, ContinuousTimeMode, Terminated, Error]);
}

/// The footnotes of the setters' rows, per variable: a fixed parameter is settable before
/// fmi2ExitInitializationMode ...
pub const SETTABLE_FIXED: States = States::both(&[Instantiated, InitializationMode]);
/// ... a tunable parameter also in stepComplete (Co-Simulation) or Event Mode (Model Exchange) ...
pub const SETTABLE_TUNABLE: States = States::of(&[StepComplete]).with(States::me(&[EventMode])).with(SETTABLE_FIXED);
/// ... an input also in Continuous-Time Mode.
pub const SETTABLE_INPUT: States = WRITABLE;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_row_is_one_function_and_the_masks_are_the_rows() {
        assert_eq!(ALLOWED_STATES.len(), 43);
        for (i, (name, states)) in ALLOWED_STATES.iter().enumerate() {
            assert!(name.starts_with("fmi2"), "{name}");
            assert!(ALLOWED_STATES[..i].iter().all(|(n, _)| n != name), "{name} twice");
            assert!(!states.contains(Fatal) || matches!(*name, "fmi2GetTypesPlatform" | "fmi2GetVersion"), "{name}");
            for interface in [Interface::CoSimulation, Interface::ModelExchange] {
                let outside = states.iter_in(interface).find(|&m| !interface.states().contains_in(interface, m));
                assert_eq!(outside, None, "{name}: a state {interface:?} never is in");
            }
        }
        assert_eq!(allowed::fmi2DoStep.iter().collect::<Vec<_>>(), [StepComplete]);
        assert_eq!(allowed::fmi2CancelStep.iter().count(), 0);
        assert!(allowed::fmi2Terminate.contains(StepFailed) && !allowed::fmi2Terminate.contains(Error));
        assert!(!allowed::fmi2SetTime.any_in(Interface::CoSimulation));
        assert!(!allowed::fmi2DoStep.any_in(Interface::ModelExchange));
        let me = |row: States| row.iter_in(Interface::ModelExchange).collect::<Vec<_>>();
        assert_eq!(me(allowed::fmi2Terminate), [EventMode, ContinuousTimeMode]);
        assert_eq!(me(allowed::fmi2SetContinuousStates), [ContinuousTimeMode]);
    }
}

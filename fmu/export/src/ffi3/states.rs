//! The FMI 3.0 state table, Co-Simulation and Model Exchange: for every fmi3 function but the
//! instantiate ones, the states it may be called in per interface and what it does in these
//! FMUs (or why it is refused; that text is its error message). `docs/fmi3.md` is this table
//! (`functions_markdown`, checked by a test).
//!
//! The states are the shared `Machine`'s: `StepComplete` is FMI 3.0's Step Mode. Model Exchange
//! (FMI 3.0 section 3.3 and chapter 3) has Event Mode and Continuous-Time Mode. Co-Simulation
//! (section 4.2) also has Configuration Mode, Reconfiguration Mode, Event Mode and Intermediate
//! Update Mode; these FMUs never enter them as Co-Simulation instances (no structural
//! parameters, hasEventMode = false, providesIntermediateUpdate = false), so like FMI 2.0's
//! stepInProgress those columns are left out and the functions that need them are refused.

use crate::ffi::states::{Call, Interface, Machine, States, ALL_BUT_FATAL, EVALUABLE, EVERY, READABLE, WRITABLE};
use Machine::*;

/// What a function does here: a short description, or the reason it is refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Support {
    Does(&'static str),
    Refused(&'static str),
}
use Support::*;

const NONE: States = States::of(&[]);

const NO_CLOCKS: &str = "this FMU has no clocks";
const NO_CONFIGURATION: &str = "this FMU has no structural parameters, so it has no Configuration Mode";
const ABSENT: &str = "no variables of this type: nValueReferences = 0 is OK, any value reference is refused \
                      (\"is a Float64, not a ...\" or \"unknown value reference\")";

/// Writes `call3::<name>` (a `Call` per function), `ALLOWED_STATES_FMI3` (the rows, the shape of
/// FMI 2.0's `ALLOWED_STATES`) and `FUNCTIONS_FMI3` (the rows with their `Support`).
macro_rules! fmi3_table {
    ($( $call:ident: $states:expr, $support:expr; )*) => {
        /// One `Call` per fmi3 function: its name and its row.
        #[allow(non_upper_case_globals)]
        pub mod call3 {
            use super::*;
            $( pub const $call: Call = Call { name: stringify!($call), allowed: $states }; )*
        }

        /// The table as rows (function name, allowed states), as FMI 2.0's `ALLOWED_STATES`.
        pub const ALLOWED_STATES_FMI3: &[(&str, States)] = &[$( (stringify!($call), call3::$call.allowed) ),*];

        /// The rows with what each function does here.
        pub const FUNCTIONS_FMI3: &[(&str, States, Support)] = &[$( (stringify!($call), $states, $support) ),*];
    };
}

// FMI 3.0, section 4.2 "Co-Simulation State Machine" (the allowed calls of each state) and
// section 2.3.1 (the states with an instance). As for FMI 2.0, the getters also answer in the
// error state (for diagnostics), and fmi3FreeInstance frees the instance in every state.
fmi3_table! {
    fmi3GetVersion: EVERY, Does("Returns \"3.0\".");
    fmi3SetDebugLogging: ALL_BUT_FATAL, Does("Switches the log categories of modelDescription.xml on or off (none named: all); an unknown category is refused.");
    fmi3FreeInstance: ALL_BUT_FATAL, Does("Frees the instance and every FMU state it still owns.");
    fmi3EnterInitializationMode: States::both(&[Instantiated]), Does("Takes startTime and stopTime (the tolerance is not used: the models have no error control of their own) and enters Initialization Mode.");
    fmi3ExitInitializationMode: States::both(&[InitializationMode]), Does("Checks the parameters against their declared ranges and the model's own checks, initializes the model and enters Step Mode (Co-Simulation: there is no Event Mode) or Event Mode (Model Exchange); a refused parameter is fmi3Error and the error state.");
    fmi3EnterEventMode: States::me(&[ContinuousTimeMode]), Does("Model Exchange: enters Event Mode (a state or time event, or the importer's own). Co-Simulation: hasEventMode=false, never in Event Mode.");
    fmi3Terminate: States::of(&[StepComplete]).with(States::me(&[EventMode, ContinuousTimeMode])), Does("Enters Terminated; the values stay readable.");
    fmi3Reset: ALL_BUT_FATAL, Does("Back to Instantiated with the start values.");
    fmi3GetFloat32: READABLE, Does(ABSENT);
    fmi3GetFloat64: READABLE, Does("Reads Float64 variables (and the independent variable time); outputs are brought up to date with inputs set since.");
    fmi3GetInt8: READABLE, Does(ABSENT);
    fmi3GetUInt8: READABLE, Does(ABSENT);
    fmi3GetInt16: READABLE, Does(ABSENT);
    fmi3GetUInt16: READABLE, Does(ABSENT);
    fmi3GetInt32: READABLE, Does("Reads Int32 variables.");
    fmi3GetUInt32: READABLE, Does(ABSENT);
    fmi3GetInt64: READABLE, Does(ABSENT);
    fmi3GetUInt64: READABLE, Does(ABSENT);
    fmi3GetBoolean: READABLE, Does("Reads Boolean variables.");
    fmi3GetString: READABLE, Does("Reads String variables; the strings stay valid until the next fmi3GetString.");
    fmi3GetBinary: READABLE, Does(ABSENT);
    fmi3GetClock: NONE, Refused(NO_CLOCKS);
    fmi3SetFloat32: WRITABLE, Does(ABSENT);
    fmi3SetFloat64: WRITABLE, Does("Sets Float64 parameters (before fmi3ExitInitializationMode) and inputs; NaN is refused at the next step.");
    fmi3SetInt8: WRITABLE, Does(ABSENT);
    fmi3SetUInt8: WRITABLE, Does(ABSENT);
    fmi3SetInt16: WRITABLE, Does(ABSENT);
    fmi3SetUInt16: WRITABLE, Does(ABSENT);
    fmi3SetInt32: WRITABLE, Does("Sets Int32 parameters and inputs.");
    fmi3SetUInt32: WRITABLE, Does(ABSENT);
    fmi3SetInt64: WRITABLE, Does(ABSENT);
    fmi3SetUInt64: WRITABLE, Does(ABSENT);
    fmi3SetBoolean: WRITABLE, Does("Sets Boolean parameters and inputs.");
    fmi3SetString: WRITABLE, Does("Sets String parameters (a file name in the resources folder, for one FMU).");
    fmi3SetBinary: WRITABLE, Does(ABSENT);
    fmi3SetClock: NONE, Refused(NO_CLOCKS);
    fmi3GetNumberOfVariableDependencies: NONE, Refused("providesPerElementDependencies=false: the dependencies are in modelDescription.xml's ModelStructure");
    fmi3GetVariableDependencies: NONE, Refused("providesPerElementDependencies=false: the dependencies are in modelDescription.xml's ModelStructure");
    fmi3GetFMUState: ALL_BUT_FATAL, Does("Copies the instance's state (model, mode, time) into an FMU state owned by this instance.");
    fmi3SetFMUState: ALL_BUT_FATAL, Does("Restores an FMU state of this instance, also out of the error state.");
    fmi3FreeFMUState: ALL_BUT_FATAL, Does("Frees an FMU state of this instance (NULL: nothing to do).");
    fmi3SerializedFMUStateSize: ALL_BUT_FATAL, Does("The size of the serialized FMU state.");
    fmi3SerializeFMUState: ALL_BUT_FATAL, Does("Writes the versioned encoding (format magic, instantiationToken, the state), the same as fmi2SerializeFMUstate's.");
    fmi3DeserializeFMUState: ALL_BUT_FATAL, Does("Reads a state of this FMU build (FMI 3.0 or FMI 2.0 interface alike); another build's or format's is refused.");
    fmi3GetDirectionalDerivative: READABLE, Does("sensitivity = J seed, J the partial derivatives of the Float64 outputs (unknowns) by the Float64 inputs (knowns) at the current point, from the model (zero where ModelStructure declares no dependency); nSeed must be nKnowns and nSensitivity nUnknowns.");
    fmi3GetAdjointDerivative: NONE, Refused("providesAdjointDerivatives=false");
    fmi3EnterConfigurationMode: NONE, Refused(NO_CONFIGURATION);
    fmi3ExitConfigurationMode: NONE, Refused(NO_CONFIGURATION);
    fmi3GetIntervalDecimal: NONE, Refused(NO_CLOCKS);
    fmi3GetIntervalFraction: NONE, Refused(NO_CLOCKS);
    fmi3GetShiftDecimal: NONE, Refused(NO_CLOCKS);
    fmi3GetShiftFraction: NONE, Refused(NO_CLOCKS);
    fmi3SetIntervalDecimal: NONE, Refused(NO_CLOCKS);
    fmi3SetIntervalFraction: NONE, Refused(NO_CLOCKS);
    fmi3SetShiftDecimal: NONE, Refused(NO_CLOCKS);
    fmi3SetShiftFraction: NONE, Refused(NO_CLOCKS);
    fmi3EvaluateDiscreteStates: NONE, Refused("this FMU has no clocks; Model Exchange's discrete states change in fmi3UpdateDiscreteStates only");
    fmi3UpdateDiscreteStates: States::me(&[EventMode]), Does("Model Exchange: the event update at the current time: each mode re-decided from the states and inputs (a sticking velocity zeroed); valuesOfContinuousStatesChanged, nominalsOfContinuousStatesChanged, terminateSimulation and the next time event as the model says; discreteStatesNeedUpdate is false (the update reaches its fixed point itself). A NaN input is fmi3Error.");
    fmi3EnterContinuousTimeMode: States::me(&[EventMode]), Does("Model Exchange: enters Continuous-Time Mode.");
    fmi3CompletedIntegratorStep: States::me(&[ContinuousTimeMode]), Does("Model Exchange: enterEventMode and terminateSimulation are false (no step events).");
    fmi3SetTime: States::me(&[EventMode, ContinuousTimeMode]), Does("Model Exchange: sets the time (finite) the equations are evaluated at.");
    fmi3SetContinuousStates: States::me(&[ContinuousTimeMode]), Does("Model Exchange: sets the continuous states; nContinuousStates must be the FMU's, a NaN or infinite state is refused.");
    fmi3GetContinuousStateDerivatives: EVALUABLE, Does("Model Exchange: the derivatives of the continuous states at the current time, states, inputs and modes (in Initialization Mode from the initial state).");
    fmi3GetEventIndicators: EVALUABLE, Does("Model Exchange: the event indicators (a change of sign is a state event); nEventIndicators must be the FMU's.");
    fmi3GetContinuousStates: EVALUABLE, Does("Model Exchange: the continuous states.");
    fmi3GetNominalsOfContinuousStates: States::me(&[Instantiated]).with(EVALUABLE), Does("Model Exchange: the nominal magnitude of each continuous state (fixed: nominalsOfContinuousStatesChanged is never true).");
    fmi3GetNumberOfEventIndicators: States::me(&[Instantiated]).with(EVALUABLE), Does("Model Exchange: the number of event indicators (modelDescription.xml's numberOfEventIndicators).");
    fmi3GetNumberOfContinuousStates: States::me(&[Instantiated]).with(EVALUABLE), Does("Model Exchange: the number of continuous states (ModelStructure's ContinuousStateDerivative elements).");
    fmi3EnterStepMode: NONE, Refused("hasEventMode=false: the FMU is in Step Mode from fmi3ExitInitializationMode on and never in Event Mode");
    fmi3GetOutputDerivatives: States::of(&[StepComplete, Terminated, Error]), Does("Time derivatives of Float64 outputs up to the FMU's maxOutputDerivativeOrder; an FMU that declares 0 refuses it (\"not supported: maxOutputDerivativeOrder=0\").");
    fmi3DoStep: States::of(&[StepComplete]), Does("One communication step (any step size > 0 that ends by stopTime); eventHandlingNeeded, terminateSimulation and earlyReturn are always false, lastSuccessfulTime the FMU's time after the call. A NaN input or a model failure is fmi3Error and the error state.");
    fmi3ActivateModelPartition: NONE, Refused("this FMU offers Co-Simulation and Model Exchange; Scheduled Execution is not supported");
}

/// The instantiate functions (no instance, so no row above): name and what it does.
pub const INSTANTIATE_FMI3: &[(&str, Support)] = &[
    (
        "fmi3InstantiateModelExchange",
        Does("Checks the instance name, the instantiationToken (the same as Co-Simulation's) and the resource path. Returns NULL with a message on a bad argument."),
    ),
    (
        "fmi3InstantiateCoSimulation",
        Does("Checks the instance name, the instantiationToken and the resource path; refuses eventModeUsed = true (hasEventMode=false). Returns NULL with a message on a bad argument."),
    ),
    ("fmi3InstantiateScheduledExecution", Refused("this FMU offers Co-Simulation and Model Exchange; Scheduled Execution is not supported")),
];

/// `docs/fmi3.md`'s table: every fmi3 function, its states and what it does.
pub fn functions_markdown() -> String {
    let states = |s: States| {
        let part = |interface: Interface| {
            let names: Vec<&str> = s.iter_in(interface).map(|m| crate::ffi::Api::Fmi3.state_name(m)).collect();
            (!names.is_empty()).then(|| format!("{}: {}", interface.name(), names.join(", ")))
        };
        let parts: Vec<String> =
            [Interface::CoSimulation, Interface::ModelExchange].into_iter().filter_map(part).collect();
        if parts.is_empty() {
            "none".to_string()
        } else {
            parts.join("; ")
        }
    };
    let what = |name: &str, s: Support| match s {
        Does(d) => format!("supported: {d}"),
        Refused(r) => format!("refused with fmi3Error, message \"{name} is not supported: {r}\""),
    };
    let mut out = String::from("| function | allowed in | what it does |\n|---|---|---|\n");
    for &(name, support) in INSTANTIATE_FMI3 {
        let what = match support {
            Does(d) => format!("supported: {d}"),
            Refused(r) => format!("refused: returns NULL, message \"{r}\""),
        };
        out.push_str(&format!("| `{name}` | no instance yet | {what} |\n"));
    }
    for &(name, allowed, support) in FUNCTIONS_FMI3 {
        out.push_str(&format!("| `{name}` | {} | {} |\n", states(allowed), what(name, support)));
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_row_once_and_refused_rows_allow_nothing() {
        assert_eq!(FUNCTIONS_FMI3.len() + INSTANTIATE_FMI3.len(), 75, "FMI 3.0 has 75 functions");
        for (i, &(name, states, support)) in FUNCTIONS_FMI3.iter().enumerate() {
            assert!(name.starts_with("fmi3"), "{name}");
            assert!(FUNCTIONS_FMI3[..i].iter().all(|(n, _, _)| *n != name), "{name} twice");
            assert!(!states.contains(Fatal) || name == "fmi3GetVersion", "{name}");
            if let Refused(_) = support {
                assert_eq!(states, NONE, "{name} is refused but its row allows states");
            }
            assert_eq!(ALLOWED_STATES_FMI3[i], (name, states));
        }
        assert_eq!(call3::fmi3DoStep.allowed.iter().collect::<Vec<_>>(), [StepComplete]);
    }

    /// docs/fmi3.md's table is `functions_markdown()`; UPDATE_FMI3_DOC=1 rewrites it.
    #[test]
    fn fmi3_doc_lists_every_function_as_the_table_says() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../../docs/fmi3.md");
        let doc = std::fs::read_to_string(path).unwrap();
        let (begin, end) = ("<!-- fmi3 functions: begin -->\n", "<!-- fmi3 functions: end -->");
        let (head, rest) = doc.split_once(begin).expect("the begin marker");
        let (table, tail) = rest.split_once(end).expect("the end marker");
        let expected = functions_markdown();
        if table != expected && std::env::var_os("UPDATE_FMI3_DOC").is_some() {
            std::fs::write(path, format!("{head}{begin}{expected}{end}{tail}")).unwrap();
            return;
        }
        assert_eq!(
            table, expected,
            "docs/fmi3.md is not the table; run UPDATE_FMI3_DOC=1 cargo test -p fmi-export fmi3_doc"
        );
    }
}

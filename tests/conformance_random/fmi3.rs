//! The FMI 3.0 side of the random walk: the co-simulation state rules, written here from the
//! standard's text (FMI 3.0.2, sections 3.2 "General Mechanisms", 3.3 "State Machine and
//! Semantics" and 4.2 "State Machine for Co-Simulation"), on purpose apart from the export
//! layer's table, which `the_export_table_agrees_with_the_standard` compares with these rules
//! row by row; and the calls FMI 2.0 does not have (Event Mode, the functions refused in every
//! state of our FMUs).

use super::common::fmi3::{
    instance_functions, layer_row, logger3, Fmu3, Instance3, Options3, State3, CLOCKS, NOT_CO_SIMULATION, VALUE_TYPES,
};
use super::common::*;
use super::{Action, Driver, Model, Walk};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use std::ptr::{null, null_mut};
use Action::*;
use State3::*;

/// Every state of super state "FMU State Settable" that our FMUs reach.
const SETTABLE3: &[State3] = &[Instantiated, InitializationMode, EventMode, StepMode, Terminated];
const READ3: &[State3] = &[InitializationMode, EventMode, StepMode, Terminated];
const WRITE3: &[State3] = &[Instantiated, InitializationMode, EventMode, StepMode];

/// The states in which the standard allows `f` for a co-simulation instance of `fmu`, and
/// whether it leaves the FMU a choice elsewhere (then either answer is accepted):
/// - FMU State Settable: "Allowed Function Calls: fmi3SetDebugLogging, fmi3Reset,
///   fmi3FreeInstance, fmi3Get/Set/FreeFMUState, fmi3SerializedFMUStateSize,
///   fmi3(De)SerializeFMUState" ("may be called only if canGetAndSetFMUState /
///   canSerializeFMUState"), in every state it contains;
/// - Instantiated: fmi3Set{VariableType} (variability != constant, initial exact or approx),
///   fmi3EnterConfigurationMode (only with structural parameters), fmi3EnterInitializationMode.
///   Its table also names fmi3Get{VariableType} ("Get variable start values") although the list
///   of allowed calls does not: the choice is the FMU's;
/// - Initialization Mode: fmi3Set{VariableType} (initial = exact), fmi3Get{VariableType},
///   fmi3GetDirectionalDerivative, fmi3GetAdjointDerivative, the Clock interval/shift
///   functions, fmi3ExitInitializationMode;
/// - Initialized (Event Mode, Step Mode): fmi3Terminate;
/// - Event Mode: fmi3Set{VariableType} (inputs, tunable parameters), fmi3Get{VariableType},
///   the Clock functions, the derivatives, fmi3EvaluateDiscreteStates (if
///   providesEvaluateDiscreteStates), fmi3UpdateDiscreteStates, fmi3EnterStepMode;
/// - Step Mode: fmi3Set{VariableType} (inputs, tunable parameters), fmi3Get{VariableType},
///   fmi3GetOutputDerivatives, the derivatives, fmi3DoStep, fmi3EnterEventMode ("must not be
///   called if eventModeUsed = fmi3False"), fmi3EnterConfigurationMode (structural parameters);
/// - Terminated: fmi3Get{VariableType}, the derivatives, fmi3GetOutputDerivatives.
fn standard_allows(f: &str, fmu: &Fmu3) -> (Vec<State3>, Vec<State3>) {
    let derivatives = |flag: &str| if fmu.cap(flag) { READ3.to_vec() } else { vec![] };
    let only_if = |flag: bool, states: &[State3]| if flag { states.to_vec() } else { vec![] };
    let state_functions = fmu.cap("canGetAndSetFMUState");
    let allowed = match f {
        "fmi3SetDebugLogging" | "fmi3Reset" | "fmi3FreeInstance" => SETTABLE3.to_vec(),
        "fmi3GetFMUState" | "fmi3SetFMUState" | "fmi3FreeFMUState" => only_if(state_functions, SETTABLE3),
        "fmi3SerializedFMUStateSize" | "fmi3SerializeFMUState" | "fmi3DeserializeFMUState" => {
            only_if(state_functions && fmu.cap("canSerializeFMUState"), SETTABLE3)
        }
        "fmi3EnterInitializationMode" => vec![Instantiated],
        "fmi3ExitInitializationMode" => vec![InitializationMode],
        "fmi3EnterEventMode" => only_if(fmu.cap("hasEventMode"), &[StepMode]),
        "fmi3EnterStepMode" | "fmi3UpdateDiscreteStates" => vec![EventMode],
        "fmi3EvaluateDiscreteStates" => only_if(fmu.cap("providesEvaluateDiscreteStates"), &[EventMode]),
        "fmi3Terminate" => vec![EventMode, StepMode],
        "fmi3DoStep" => vec![StepMode],
        "fmi3GetOutputDerivatives" => only_if(fmu.max_output_derivative_order() > 0, &[StepMode, Terminated]),
        "fmi3GetDirectionalDerivative" => derivatives("providesDirectionalDerivatives"),
        "fmi3GetAdjointDerivative" => derivatives("providesAdjointDerivatives"),
        "fmi3GetNumberOfVariableDependencies" | "fmi3GetVariableDependencies" => {
            only_if(fmu.cap("providesPerElementDependencies"), SETTABLE3)
        }
        // No structural parameters: "must not be called if the FMU contains no structural parameter".
        "fmi3EnterConfigurationMode" | "fmi3ExitConfigurationMode" => vec![],
        f if NOT_CO_SIMULATION.contains(&f) || CLOCKS.contains(&f) => vec![],
        f => match f.strip_prefix("fmi3Get").or(f.strip_prefix("fmi3Set")) {
            Some(t) if VALUE_TYPES.contains(&t) && f.starts_with("fmi3Get") => {
                return (READ3.to_vec(), vec![Instantiated]);
            }
            Some(t) if VALUE_TYPES.contains(&t) => WRITE3.to_vec(),
            _ => panic!("{f}: not a function of the FMI 3.0 API"),
        },
    };
    (allowed, vec![])
}

/// The layer's machine states and the standard's states they stand for: Step Mode is
/// `StepComplete`, and the error state a failed call leaves must allow what Terminated allows.
const LAYER_STATES: [(&str, State3); 5] = [
    ("Instantiated", Instantiated),
    ("InitializationMode", InitializationMode),
    ("StepComplete", StepMode),
    ("Terminated", Terminated),
    ("Error", Terminated),
];

#[test]
fn the_export_table_agrees_with_the_standard() {
    let fmus = Fmu3::all();
    let names = instance_functions();
    assert_eq!(names.len(), 71, "71 functions of fmi3Functions.h take an instance");
    let layer_rows = fmi_export::ffi3::ALLOWED_STATES_FMI3.len();
    assert_eq!(layer_rows, 72, "the layer's table: the 71 and fmi3GetVersion");
    let mut disagreements = Vec::new();
    for fmu in &fmus {
        for f in &names {
            let (mut standard, choice) = standard_allows(f, fmu);
            if f == "fmi3GetOutputDerivatives" {
                // The row is the states; an FMU that declares no order refuses the call itself.
                standard = vec![StepMode, Terminated];
            }
            let Some(row) = layer_row(f) else {
                disagreements.push(format!("{}: {f} has no row in the export layer's table", fmu.id));
                continue;
            };
            for (machine, state) in LAYER_STATES {
                let (layer, std) = (row.iter().any(|m| m == machine), standard.contains(&state));
                if layer != std && !choice.contains(&state) {
                    let says = |yes: bool| if yes { "allows" } else { "refuses" };
                    disagreements.push(format!(
                        "{}: {f} in {machine}: the layer {}, the standard {}",
                        fmu.id,
                        says(layer),
                        says(std)
                    ));
                }
            }
        }
    }
    let cells = names.len() * LAYER_STATES.len() * fmus.len();
    println!("state table: {cells} cells compared with the standard, {} disagreements", disagreements.len());
    assert!(disagreements.is_empty(), "{}", disagreements.join("\n"));
}

/// The calls of `Walk::own`.
#[derive(Clone, Copy)]
pub enum Call {
    /// fmi3EnterEventMode, fmi3EnterStepMode, fmi3UpdateDiscreteStates.
    EventMode,
    RefusedEverywhere,
}

impl Walk for Fmu3 {
    type Call = Call;
    const READ: &'static [State3] = READ3;
    const WRITE: &'static [State3] = WRITE3;
    const INITIALIZED: &'static [State3] = &[EventMode, StepMode];
    const SETTABLE: &'static [State3] = SETTABLE3;
    const COMPUTING: &'static [State3] = &[InitializationMode, EventMode, StepMode];
    const ACTIONS: &'static [(u32, Action<Call>)] = &[
        (35, ExitInit),
        (15, Terminate),
        (20, Reset),
        (40, Own(Call::EventMode)),
        (115, FmuState),
        (30, DebugLogging),
        (40, Own(Call::RefusedEverywhere)),
    ];
    /// "Get variable start values" in Instantiated, and Get after Set in Step Mode.
    fn get_is_a_choice(now: &super::Snap<State3>) -> bool {
        now.machine == Instantiated || (now.machine == StepMode && now.set_since_step)
    }
    fn after_init(event_mode_used: bool) -> State3 {
        if event_mode_used {
            EventMode
        } else {
            StepMode
        }
    }
    fn walk_instance<'a>(fmu: &'a Fmu3, rng: &mut ChaCha8Rng) -> (Instance3<'a>, bool) {
        let event_mode_used = fmu.cap("hasEventMode") && rng.gen_bool(0.5);
        let options = Options3 { event_mode_used, ..Options3::default() };
        (Instance3::with(fmu, "random", options), event_mode_used)
    }
    fn null_instance_call(fmu: &Fmu3, k: u32) -> u32 {
        let c = null_mut();
        let l = &fmu.lib;
        unsafe {
            match k {
                0 => l.fmi3DoStep(c, 0.0, 1e-3, true, &mut false, &mut false, &mut false, &mut 0.0),
                1 => l.fmi3GetFloat64(c, [0].as_ptr(), 1, [0.0].as_mut_ptr(), 1),
                2 => l.fmi3Reset(c),
                3 => l.fmi3GetFMUState(c, &mut null_mut()),
                _ => l.fmi3ExitInitializationMode(c),
            }
        }
    }
    /// fmi3InstantiateModelExchange: our FMUs have no <ModelExchange>.
    fn instantiation_refused(inst: &Instance3) -> bool {
        let fmu = inst.fmu;
        let env = &*inst.sink as *const _ as *mut std::ffi::c_void;
        let c = unsafe {
            fmu.lib.fmi3InstantiateModelExchange(
                c"r".as_ptr(),
                fmu.token.as_ptr(),
                null(),
                false,
                false,
                env,
                logger3(),
            )
        };
        c.is_null()
    }
    fn own(d: &mut Driver<Fmu3>, call: Call, r: u32) {
        match (call, r) {
            (Call::EventMode, 0..=14) => {
                let s = d.inst.enter_event_mode();
                let allowed: &[State3] = if d.model.event_mode_used { &[StepMode] } else { &[] };
                if d.expect("EnterEventMode", s, allowed, OK) {
                    d.model.now.machine = EventMode;
                }
            }
            (Call::EventMode, 15..=29) => {
                let s = d.inst.enter_step_mode();
                if d.expect("EnterStepMode", s, &[EventMode], OK) {
                    d.model.now.machine = StepMode;
                    d.model.now.set_since_step = false;
                }
            }
            (Call::EventMode, _) => {
                let mut flags = [true; 5];
                let mut next = f64::NAN;
                let [a, b, c, e, f] = &mut flags;
                let s = unsafe { d.fmu.lib.fmi3UpdateDiscreteStates(d.inst.c, a, b, c, e, f, &mut next) };
                if d.expect("UpdateDiscreteStates", s, &[EventMode], OK) && flags.iter().any(|f| *f) {
                    d.mismatch(format!("UpdateDiscreteStates raised a flag: {flags:?}"));
                }
            }
            (Call::RefusedEverywhere, _) => refused_everywhere(d),
        }
    }
    fn forward(d: &mut Driver<Fmu3>) {
        match d.model.now.machine {
            Instantiated => {
                let s = d.inst.enter_init(0.0, None);
                if d.check("EnterInitializationMode", s, &[OK]) {
                    d.model.now.machine = InitializationMode;
                    d.model.now.time = 0.0;
                    d.model.now.stop = None;
                }
            }
            EventMode => {
                let s = d.inst.enter_step_mode();
                if d.check("EnterStepMode", s, &[OK]) {
                    d.model.now.machine = StepMode;
                }
            }
            Terminated => {
                let s = d.inst.reset();
                if d.check("Reset", s, &[OK]) {
                    d.model.now = Model::fresh_snap(d.fmu);
                }
            }
            InitializationMode | StepMode => {}
        }
    }
}

/// A call the standard refuses in every state of our FMUs, or one with a wrong type.
fn refused_everywhere(d: &mut Driver<Fmu3>) {
    let (fmu, c) = (d.fmu, d.inst.c);
    let vr = [fmu.real_vrs()[0]];
    let l = &fmu.lib;
    let (what, s) = unsafe {
        match d.rng.gen_range(0..12) {
            0 => ("EnterConfigurationMode", l.fmi3EnterConfigurationMode(c)),
            1 => ("ExitConfigurationMode", l.fmi3ExitConfigurationMode(c)),
            2 => ("EnterContinuousTimeMode", l.fmi3EnterContinuousTimeMode(c)),
            3 => ("SetTime(0)", l.fmi3SetTime(c, 0.0)),
            4 => ("GetNumberOfContinuousStates", l.fmi3GetNumberOfContinuousStates(c, &mut 0)),
            5 => ("ActivateModelPartition", l.fmi3ActivateModelPartition(c, vr[0], 0.0)),
            6 => ("GetClock(a Float64)", l.fmi3GetClock(c, vr.as_ptr(), 1, [false].as_mut_ptr())),
            7 => ("SetIntervalDecimal(a Float64)", l.fmi3SetIntervalDecimal(c, vr.as_ptr(), 1, [1.0].as_ptr())),
            8 => ("GetFloat32(a Float64)", l.fmi3GetFloat32(c, vr.as_ptr(), 1, [0.0].as_mut_ptr(), 1)),
            9 => ("GetInt32(a Float64)", l.fmi3GetInt32(c, vr.as_ptr(), 1, [0].as_mut_ptr(), 1)),
            10 => ("SetBoolean(a Float64)", l.fmi3SetBoolean(c, vr.as_ptr(), 1, [true].as_ptr(), 1)),
            _ => ("GetFloat64(nValues 2 for 1 vr)", l.fmi3GetFloat64(c, vr.as_ptr(), 1, [0.0; 2].as_mut_ptr(), 2)),
        }
    };
    d.check(&format!("{what} (refused in every state)"), s, &[ERROR]);
}

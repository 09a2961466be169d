//! The suites' one list of functions per FMI version, written from the standard's headers
//! (`fmi2Functions.h`, `fmi3Functions.h`); free of the harness, so that a suite with its own
//! harness (fmi3_abi.rs) can include it by path.
#![allow(dead_code)]

pub mod fmi2 {
    /// The functions of `fmi2Functions.h` for co-simulation but fmi2Instantiate, in the order of
    /// the standard's sections 2.1 and 4.2.
    pub const FUNCTIONS: [&str; 33] = [
        "fmi2GetTypesPlatform",
        "fmi2GetVersion",
        "fmi2SetDebugLogging",
        "fmi2FreeInstance",
        "fmi2SetupExperiment",
        "fmi2EnterInitializationMode",
        "fmi2ExitInitializationMode",
        "fmi2Terminate",
        "fmi2Reset",
        "fmi2GetReal",
        "fmi2GetInteger",
        "fmi2GetBoolean",
        "fmi2GetString",
        "fmi2SetReal",
        "fmi2SetInteger",
        "fmi2SetBoolean",
        "fmi2SetString",
        "fmi2GetFMUstate",
        "fmi2SetFMUstate",
        "fmi2FreeFMUstate",
        "fmi2SerializedFMUstateSize",
        "fmi2SerializeFMUstate",
        "fmi2DeSerializeFMUstate",
        "fmi2GetDirectionalDerivative",
        "fmi2SetRealInputDerivatives",
        "fmi2GetRealOutputDerivatives",
        "fmi2DoStep",
        "fmi2CancelStep",
        "fmi2GetStatus",
        "fmi2GetRealStatus",
        "fmi2GetIntegerStatus",
        "fmi2GetBooleanStatus",
        "fmi2GetStringStatus",
    ];

    /// Get, Set, Free, SerializedSize, Serialize and Deserialize of the FMU state.
    pub const FMU_STATE: [&str; 6] =
        [FUNCTIONS[17], FUNCTIONS[18], FUNCTIONS[19], FUNCTIONS[20], FUNCTIONS[21], FUNCTIONS[22]];
}

pub mod fmi3 {
    /// Get, Set, Free, SerializedSize, Serialize and Deserialize of the FMU state.
    pub const FMU_STATE: [&str; 6] = [
        "fmi3GetFMUState",
        "fmi3SetFMUState",
        "fmi3FreeFMUState",
        "fmi3SerializedFMUStateSize",
        "fmi3SerializeFMUState",
        "fmi3DeserializeFMUState",
    ];

    /// The three fmi3Instantiate* functions.
    pub const INSTANTIATE: [&str; 3] =
        ["fmi3InstantiateModelExchange", "fmi3InstantiateCoSimulation", "fmi3InstantiateScheduledExecution"];

    /// The value types of fmi3Get/Set{VariableType} but Clock.
    pub const VALUE_TYPES: [&str; 13] = [
        "Float32", "Float64", "Int8", "UInt8", "Int16", "UInt16", "Int32", "UInt32", "Int64", "UInt64", "Boolean",
        "String", "Binary",
    ];

    /// The functions of Model Exchange (chapter 3) and Scheduled Execution (chapter 5): "Not
    /// allowed in Co-Simulation" (or "can only be called in Model Exchange").
    pub const NOT_CO_SIMULATION: [&str; 11] = [
        "fmi3EnterContinuousTimeMode",
        "fmi3CompletedIntegratorStep",
        "fmi3SetTime",
        "fmi3SetContinuousStates",
        "fmi3GetContinuousStateDerivatives",
        "fmi3GetEventIndicators",
        "fmi3GetContinuousStates",
        "fmi3GetNominalsOfContinuousStates",
        "fmi3GetNumberOfEventIndicators",
        "fmi3GetNumberOfContinuousStates",
        "fmi3ActivateModelPartition",
    ];

    /// The Clock functions: "setting and getting of clocked variables is only allowed during Event
    /// Mode when their respective Clocks are active" (and the interval/shift ones in
    /// Initialization Mode); our FMUs have no Clocks, so no call has a Clock to name.
    pub const CLOCKS: [&str; 10] = [
        "fmi3GetClock",
        "fmi3SetClock",
        "fmi3GetIntervalDecimal",
        "fmi3GetIntervalFraction",
        "fmi3GetShiftDecimal",
        "fmi3GetShiftFraction",
        "fmi3SetIntervalDecimal",
        "fmi3SetIntervalFraction",
        "fmi3SetShiftDecimal",
        "fmi3SetShiftFraction",
    ];

    /// Every function of fmi3Functions.h that takes an instance (all but fmi3GetVersion and the
    /// three fmi3Instantiate*).
    pub fn instance_functions() -> Vec<String> {
        let mut names: Vec<String> = [
            "fmi3SetDebugLogging",
            "fmi3FreeInstance",
            "fmi3EnterInitializationMode",
            "fmi3ExitInitializationMode",
            "fmi3EnterEventMode",
            "fmi3Terminate",
            "fmi3Reset",
            "fmi3GetNumberOfVariableDependencies",
            "fmi3GetVariableDependencies",
            FMU_STATE[0],
            FMU_STATE[1],
            FMU_STATE[2],
            FMU_STATE[3],
            FMU_STATE[4],
            FMU_STATE[5],
            "fmi3GetDirectionalDerivative",
            "fmi3GetAdjointDerivative",
            "fmi3EnterConfigurationMode",
            "fmi3ExitConfigurationMode",
            "fmi3EvaluateDiscreteStates",
            "fmi3UpdateDiscreteStates",
            "fmi3EnterStepMode",
            "fmi3GetOutputDerivatives",
            "fmi3DoStep",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        for t in VALUE_TYPES {
            names.push(format!("fmi3Get{t}"));
            names.push(format!("fmi3Set{t}"));
        }
        names.extend(CLOCKS.iter().chain(&NOT_CO_SIMULATION).map(|s| s.to_string()));
        names
    }

    /// Every function of fmi3Functions.h.
    pub fn all_functions() -> Vec<String> {
        let mut names = instance_functions();
        names.push("fmi3GetVersion".into());
        names.extend(INSTANTIATE.map(String::from));
        names
    }
}

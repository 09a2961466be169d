//! The safe trait a model implements. Everything unsafe stays in `ffi`.

use crate::Variables;
use serde::{de::DeserializeOwned, Serialize};
use std::path::PathBuf;

/// Log categories every FMU declares (FMI 2.0 section 2.2.4 names).
pub const LOG_CATEGORIES: &[(&str, &str)] = &[
    ("logEvents", "Model events such as a leg lifting off or a rotor sticking"),
    ("logStatusWarning", "Messages that come with status fmi2Warning"),
    ("logStatusError", "Messages that come with status fmi2Error"),
    ("logStatusFatal", "Messages that come with status fmi2Fatal"),
    ("logAll", "Every message, including each call into the FMU"),
];

/// Static facts about a model, for modelDescription.xml and the documentation.
pub struct ModelInfo {
    /// Also the shared library's name: `binaries/linux64/<id>.so`.
    pub model_identifier: &'static str,
    pub description: &'static str,
    pub default_experiment: DefaultExperiment,
    /// Body of `documentation/index.html`: equations with the paper's numbers, assumptions.
    pub documentation_html: &'static str,
}

#[derive(Clone, Copy, Debug)]
pub struct DefaultExperiment {
    pub start_time: f64,
    pub stop_time: f64,
    pub step_size: f64,
}

/// Where the host put the FMU's unpacked `resources/` folder, if it said.
#[derive(Clone, Debug, Default)]
pub struct InstanceContext {
    pub instance_name: String,
    pub resource_dir: Option<PathBuf>,
}

/// Messages a model sends to the host during a call (routed to the FMI logger by `ffi`).
#[derive(Default)]
pub struct Messages {
    pub(crate) events: Vec<String>,
    pub(crate) warnings: Vec<String>,
}

impl Messages {
    #[inline]
    pub(crate) fn is_empty(&self) -> bool {
        self.events.is_empty() && self.warnings.is_empty()
    }
    /// An event, logged under `logEvents` when the host enabled it.
    pub fn event(&mut self, message: impl Into<String>) {
        self.events.push(message.into());
    }
    /// A warning (status fmi2Warning), logged under `logStatusWarning`.
    pub fn warning(&mut self, message: impl Into<String>) {
        self.warnings.push(message.into());
    }
}

/// One continuous state of a Model Exchange model: the declared Real variable that holds it and
/// the declared Real variable that holds its time derivative (both written by
/// `calculate_outputs`), and its nominal magnitude for the importer's error control.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContinuousState {
    pub state: &'static str,
    pub derivative: &'static str,
    pub nominal: f64,
}

/// What an event update (fmi2NewDiscreteStates, fmi3UpdateDiscreteStates) found: the flags of
/// the standard's event info. The update iterates to a fixed point itself, so no further
/// iteration is ever needed (newDiscreteStatesNeeded = false).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EventUpdate {
    /// A continuous state jumped (re-initialised): the importer must read them again.
    pub values_of_continuous_states_changed: bool,
    /// The nominals changed.
    pub nominals_changed: bool,
    /// The model asks to end the simulation.
    pub terminate_simulation: bool,
    /// The next time event after this instant, if any (the model's time events: a switching
    /// instant of an input-free law, for example).
    pub next_event_time: Option<f64>,
}

/// `FmuModel::Vars`, `vars` and `vars_mut` of a model that keeps its declared variables, of
/// type `$vars`, in the field `$field`: `fmi_export::vars_in_field!(vars: MyVariables);` inside
/// the `impl FmuModel`.
#[macro_export]
macro_rules! vars_in_field {
    ($field:tt: $vars:ty) => {
        type Vars = $vars;
        fn vars(&self) -> &$vars {
            &self.$field
        }
        fn vars_mut(&mut self) -> &mut $vars {
            &mut self.$field
        }
    };
}

/// A co-simulation model: plain data (its declared variables plus internal state) and its
/// equations. The FFI layer owns the FMI state machine; these methods are only called in
/// legal states, with values already checked for type and settability.
pub trait FmuModel: Clone + Send + Serialize + DeserializeOwned + 'static {
    type Vars: Variables;

    fn info() -> ModelInfo;

    /// A fresh instance holding the start values.
    fn new(context: &InstanceContext) -> Self;

    /// The declared variables (`vars_in_field!` writes this, `vars_mut` and `Vars` for a model
    /// that keeps them in one field).
    fn vars(&self) -> &Self::Vars;
    fn vars_mut(&mut self) -> &mut Self::Vars;

    /// Checks the parameters and builds the internal state from them at `start_time`; called
    /// when leaving Initialization Mode (and for outputs requested during it). `Err` names
    /// what is wrong.
    fn initialize(&mut self, start_time: f64, messages: &mut Messages) -> Result<(), String>;

    /// What the FFI layer calls instead of `initialize`: every declared range first
    /// (`Variables::check_ranges`), then the model's own checks and state.
    fn initialize_checked(&mut self, start_time: f64, messages: &mut Messages) -> Result<(), String> {
        self.vars().check_ranges()?;
        self.initialize(start_time, messages)
    }

    /// Recomputes the outputs from the inputs and the internal state, without advancing time:
    /// the direct feedthrough of the outputs' declared dependencies.
    fn calculate_outputs(&mut self);

    /// Called after fmi2SetFMUstate. The state may have been made by another instance (through
    /// fmi2DeSerializeFMUstate), so whatever belongs to this instance, such as its resources
    /// folder, is taken from `context` again rather than from the state.
    fn adopt_context(&mut self, _context: &InstanceContext) {}

    /// Refuses a communication step the model cannot take (the call is then rejected and
    /// nothing changes), e.g. one that would need an unbounded number of internal steps.
    fn check_step(&self, _h: f64) -> Result<(), String> {
        Ok(())
    }

    /// Advances from `time` to `time + h` with the inputs held, then updates the outputs.
    fn do_step(&mut self, time: f64, h: f64, messages: &mut Messages) -> Result<(), String>;

    /// The highest order `output_derivative` gives: modelDescription.xml's
    /// maxOutputDerivativeOrder. 0 (the default): fmi2GetRealOutputDerivatives is not supported.
    const MAX_OUTPUT_DERIVATIVE_ORDER: u32 = 0;

    /// The `order`-th time derivative (1 <= order <= `MAX_OUTPUT_DERIVATIVE_ORDER`) of the Real
    /// output `vr` at the current communication point, for the step that starts there (a
    /// piecewise law gives its right derivative). `None`: this output has none of that order (it
    /// jumps, or is not smooth); the call is then refused with that message. Called with the
    /// outputs up to date, only for Real outputs and orders in range.
    fn output_derivative(&self, _vr: u32, _order: u32) -> Option<f64> {
        None
    }

    /// One fmi2GetRealOutputDerivatives/fmi3GetOutputDerivatives call at once: `out[i]` =
    /// `output_derivative(vrs[i], orders[i])`. Override it where the derivatives come from one
    /// evaluation (such as a set of jets), to evaluate it once per call.
    fn output_derivatives(&self, vrs: &[u32], orders: &[u32], out: &mut [Option<f64>]) {
        for ((o, &vr), &k) in out.iter_mut().zip(vrs).zip(orders) {
            *o = self.output_derivative(vr, k);
        }
    }

    /// The highest order of input derivatives `set_input_derivative` takes. Greater than 0 makes
    /// canInterpolateInputs = true in modelDescription.xml; 0 (the default):
    /// fmi2SetRealInputDerivatives is not supported.
    const MAX_INPUT_DERIVATIVE_ORDER: u32 = 0;

    /// fmi2SetRealInputDerivatives: the `order`-th time derivative of the Real input `vr` at the
    /// current communication point, for the next doStep to evaluate the input as a polynomial in
    /// time. Called only for Real inputs, orders 1 ..= `MAX_INPUT_DERIVATIVE_ORDER` and finite
    /// values. A model that takes them keeps its behaviour with none set.
    fn set_input_derivative(&mut self, _vr: u32, _order: u32, _value: f64) {}

    /// One fmi2SetRealInputDerivatives call at once, `(vr, order, value)` each (all checked).
    fn set_input_derivatives(&mut self, values: &[(u32, u32, f64)]) {
        for &(vr, k, v) in values {
            self.set_input_derivative(vr, k, v);
        }
    }

    /// fmi2GetDirectionalDerivative's entries: the partial derivative d(unknown)/d(known) of the
    /// Real output `unknown` with respect to the Real input `known`, at the current point (inputs
    /// and state as they are now; called with the outputs up to date). The default answers from
    /// the declared dependencies (the ModelStructure): 0 where `unknown` does not depend on
    /// `known`, `None` (the call is refused: not given) where it does, so a model with direct
    /// feedthrough overrides it with analytic partials. At a kink (a clamp, a sign) the partial
    /// of the branch the current point is on.
    fn output_partial(&self, unknown: u32, known: u32) -> Option<f64> {
        let (unknown, known) = (Self::Vars::declaration(unknown)?, Self::Vars::declaration(known)?);
        (!unknown.depends_on.contains(&known.name)).then_some(0.0)
    }

    // Model Exchange (FMI 2.0 chapter 3, FMI 3.0 section 3): the importer's solver integrates
    // the continuous states; the model evaluates its equations at the time, states and inputs
    // it is given, and changes its discrete state (modes) only in an event update.

    /// Whether the FMU offers Model Exchange (false: Co-Simulation only, and the Model Exchange
    /// instantiate functions refuse).
    const MODEL_EXCHANGE: bool = false;

    /// The continuous states, in the order of the state vector x.
    const CONTINUOUS_STATES: &'static [ContinuousState] = &[];

    /// The event indicators: declared Real variables (local) that `calculate_outputs` writes
    /// from the current time, states, inputs and modes. A change of sign of one of them is a
    /// state event: the importer then calls `update_discrete_states`.
    const EVENT_INDICATORS: &'static [&'static str] = &[];

    /// Called once a Model Exchange instance leaves Initialization Mode (after `initialize`):
    /// from here on the model holds its modes (discrete state) between events, where a
    /// Co-Simulation step re-decides them as it goes.
    fn start_model_exchange(&mut self) {}

    /// Sets the model's time (fmi2SetTime); the outputs are recomputed before they are read.
    fn set_time(&mut self, _time: f64) {}

    /// Overwrites the continuous states (fmi2SetContinuousStates), `x.len()` =
    /// `CONTINUOUS_STATES.len()`, finite. The state variables and derivatives are brought up to
    /// date by the next `calculate_outputs`.
    fn set_continuous_states(&mut self, _x: &[f64]) {}

    /// The event update at `time` (Event Mode: after initialization, a state or time event, or
    /// an input change the importer signals): re-decides the discrete state from the current
    /// continuous state and inputs. `Err` is a model failure (the error state).
    fn update_discrete_states(&mut self, _time: f64, _messages: &mut Messages) -> Result<EventUpdate, String> {
        Ok(EventUpdate::default())
    }
}

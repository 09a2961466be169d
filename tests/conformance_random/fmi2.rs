//! The FMI 2.0 side of the random walk: the co-simulation state rules of FMI 2.0 section 4.2.4
//! ("State Machine of Calling Sequence from Master to Slave") and of our error policy (a
//! refused call changes nothing; a failed doStep or ExitInitializationMode leads to Error),
//! written here apart from the export layer's table; and the calls FMI 3.0 does not have
//! (fmi2SetupExperiment, the status queries, the input and output derivatives).

use super::common::*;
use super::{Action, Driver, Model, Walk};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use std::ptr::{null, null_mut};
use Action::*;
use State::*;

const ALL: &[State] = &[Instantiated, InitializationMode, StepComplete, Terminated, Error];
/// fmi2GetRealStatus, fmi2GetBooleanStatus, fmi2GetStatus.
const STATUS: &[State] = &[StepComplete, Terminated];

/// The calls of `Walk::own`.
#[derive(Clone, Copy)]
pub enum Call {
    EnterInit,
    /// fmi2GetRealStatus, fmi2GetBooleanStatus, fmi2GetStatus.
    StatusQueries,
    Derivatives,
}

impl Walk for Fmu {
    type Call = Call;
    const READ: &'static [State] = &[InitializationMode, StepComplete, Terminated, Error];
    const WRITE: &'static [State] = &[Instantiated, InitializationMode, StepComplete];
    const INITIALIZED: &'static [State] = &[StepComplete];
    const SETTABLE: &'static [State] = ALL;
    const COMPUTING: &'static [State] = &[InitializationMode, StepComplete];
    const ACTIONS: &'static [(u32, Action<Call>)] = &[
        (30, Own(Call::EnterInit)),
        (35, ExitInit),
        (15, Terminate),
        (20, Reset),
        (125, FmuState),
        (55, Own(Call::StatusQueries)),
        (20, DebugLogging),
        (20, Own(Call::Derivatives)),
    ];
    fn after_init(_: bool) -> State {
        StepComplete
    }
    fn walk_instance<'a>(fmu: &'a Fmu, _: &mut ChaCha8Rng) -> (Instance<'a>, bool) {
        (Instance::new(fmu, "random"), false)
    }
    fn null_instance_call(fmu: &Fmu, k: u32) -> u32 {
        let c = null_mut();
        let l = &fmu.lib;
        unsafe {
            match k {
                0 => l.fmi2DoStep(c, 0.0, 1e-3, 1),
                1 => l.fmi2GetReal(c, [0].as_ptr(), 1, [0.0].as_mut_ptr()),
                2 => l.fmi2Reset(c),
                3 => l.fmi2GetFMUstate(c, &mut null_mut()),
                _ => l.fmi2ExitInitializationMode(c),
            }
        }
    }
    /// fmi2Instantiate for Model Exchange: our FMUs are co-simulation only.
    fn instantiation_refused(inst: &Instance) -> bool {
        let fmu = inst.fmu;
        let cb = callbacks(&*inst.sink);
        let c =
            unsafe { fmu.lib.fmi2Instantiate(c"r".as_ptr(), MODEL_EXCHANGE, fmu.guid.as_ptr(), null(), &*cb, 0, 0) };
        c.is_null()
    }
    fn own(d: &mut Driver<Fmu>, call: Call, r: u32) {
        match (call, r) {
            (Call::EnterInit, _) => {
                let s = d.inst.enter_init();
                if d.expect("EnterInitializationMode", s, &[Instantiated], OK) {
                    d.model.now.machine = InitializationMode;
                }
            }
            (Call::StatusQueries, 0..=29) => {
                let (s, t) = d.inst.real_status(LAST_SUCCESSFUL_TIME);
                if d.expect("GetRealStatus(LastSuccessfulTime)", s, STATUS, OK) && t != d.model.now.time {
                    let text = format!("fmi2LastSuccessfulTime {t}, model {}", d.model.now.time);
                    d.mismatch(text);
                }
            }
            (Call::StatusQueries, 30..=44) => {
                let (s, v) = d.inst.boolean_status(TERMINATED);
                if d.expect("GetBooleanStatus(Terminated)", s, STATUS, OK) && v != 0 {
                    d.mismatch(format!("fmi2Terminated = {v}"));
                }
            }
            (Call::StatusQueries, _) => {
                let kind = d.rng.gen_range(0..10);
                let s = unsafe { d.fmu.lib.fmi2GetStatus(d.inst.c, kind, &mut 0) };
                d.expect(&format!("GetStatus({kind})"), s, STATUS, DISCARD);
            }
            (Call::Derivatives, _) => derivatives(d),
        }
    }
    fn forward(d: &mut Driver<Fmu>) {
        match d.model.now.machine {
            Instantiated => {
                let s = d.inst.enter_init();
                if d.check("EnterInitializationMode", s, &[OK]) {
                    d.model.now.machine = InitializationMode;
                }
            }
            Terminated | Error => {
                let s = d.inst.reset();
                if d.check("Reset", s, &[OK]) {
                    d.model.now = Model::fresh_snap(d.fmu);
                }
            }
            _ => {}
        }
    }
}

/// OK where `allowed_in` holds the state; where a NaN parameter or input keeps the outputs
/// from being computed (which the derivatives need), Error as well.
fn expect_unless_bad(d: &mut Driver<Fmu>, what: &str, got: u32, allowed_in: &[State]) {
    // The derivative calls refuse a NaN or infinite input in every state (there are no
    // derivatives there), and bad parameters where the outputs are still to be computed.
    let m = &d.model;
    let bad = m.bad_inputs() || (m.is(&[InitializationMode, StepComplete]) && m.bad_params());
    if m.is(allowed_in) && bad {
        d.check(what, got, &[OK, ERROR]);
    } else {
        d.expect(what, got, allowed_in, OK);
    }
}

/// The derivative functions with empty requests where the FMU provides them; refused as not
/// supported (or ill-typed) otherwise.
fn derivatives(d: &mut Driver<Fmu>) {
    let (fmu, c) = (d.fmu, d.inst.c);
    let k = d.rng.gen_range(0..6);
    let derivatives = fmu.md.co_simulation.as_ref().and_then(|c| c.max_output_derivative_order).unwrap_or(0) > 0;
    let directional = fmu.cap(|c| c.provides_directional_derivative);
    let l = &fmu.lib;
    if k == 1 && directional {
        // An empty request: answered where the getters' row allows it.
        let s = unsafe { l.fmi2GetDirectionalDerivative(c, null(), 0, null(), 0, null(), null_mut()) };
        let readable = [InitializationMode, StepComplete, Terminated, Error];
        return expect_unless_bad(d, "GetDirectionalDerivative(n = 0)", s, &readable);
    }
    if k == 2 && fmu.cap(|c| c.can_interpolate_inputs) {
        let s = unsafe { l.fmi2SetRealInputDerivatives(c, null(), 0, null(), null()) };
        let writable = [Instantiated, InitializationMode, StepComplete];
        d.expect("SetRealInputDerivatives(n = 0)", s, &writable, OK);
        return;
    }
    if k == 3 && derivatives {
        // An FMU with output derivatives answers an empty request where its row allows the call.
        let s = unsafe { l.fmi2GetRealOutputDerivatives(c, null(), 0, null(), null_mut()) };
        return expect_unless_bad(d, "GetRealOutputDerivatives(n = 0)", s, &[StepComplete, Terminated, Error]);
    }
    let s = unsafe {
        match k {
            0 => l.fmi2CancelStep(c),
            1 => l.fmi2GetDirectionalDerivative(c, null(), 0, null(), 0, null(), null_mut()),
            2 => l.fmi2SetRealInputDerivatives(c, null(), 0, null(), null()),
            3 => l.fmi2GetRealOutputDerivatives(c, null(), 0, null(), null_mut()),
            4 => l.fmi2GetInteger(c, [fmu.real_vrs()[0]].as_ptr(), 1, [0].as_mut_ptr()),
            _ => l.fmi2SetBoolean(c, [u32::MAX].as_ptr(), 1, [1].as_ptr()),
        }
    };
    d.check("unsupported or ill-typed call", s, &[ERROR]);
}

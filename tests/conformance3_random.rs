//! FMI 3.0 conformance 2: random call sequences, seeded and reproducible, on the FMI 3.0 FMUs.
//! The co-simulation state rules below are written here from the standard's text (FMI 3.0.2,
//! sections 3.2 "General Mechanisms", 3.3 "State Machine and Semantics" and 4.2 "State Machine
//! for Co-Simulation"), on purpose apart from the export layer's table: a reference model of
//! the state machine and of our error policy predicts the status of every call, and
//! `the_export_table_agrees_with_the_standard` compares the layer's table with these rules row
//! by row. Where the standard leaves the FMU a choice the model allows each answer and follows
//! the one taken. Every fmi3OK answer is checked for NaN outputs.
//!
//! CONFORMANCE_CALLS (calls per FMU, default 100000) and CONFORMANCE_SEED set the size and the
//! seed; `scripts/conformance.sh --calls 1000000` runs the full size.

mod common;

use common::fmi3::{
    fmi3FMUState, fmi3Status, instance_functions, layer_row, status_name3, Fmu3, Instance3, Options3, State3, CLOCKS,
    NOT_CO_SIMULATION, VALUE_TYPES,
};
use common::random::{garbage_state, run_every_fmu, Journal, Stats};
use common::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::HashMap;
use std::ptr::{null, null_mut};
use State3::*;

/// Every state of super state "FMU State Settable" that our FMUs reach.
const SETTABLE: &[State3] = &[Instantiated, InitializationMode, EventMode, StepMode, Terminated];
const READ: &[State3] = &[InitializationMode, EventMode, StepMode, Terminated];
const WRITE: &[State3] = &[Instantiated, InitializationMode, EventMode, StepMode];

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
    let derivatives = |flag: &str| if fmu.cap(flag) { READ.to_vec() } else { vec![] };
    let only_if = |flag: bool, states: &[State3]| if flag { states.to_vec() } else { vec![] };
    let state_functions = fmu.cap("canGetAndSetFMUState");
    let allowed = match f {
        "fmi3SetDebugLogging" | "fmi3Reset" | "fmi3FreeInstance" => SETTABLE.to_vec(),
        "fmi3GetFMUState" | "fmi3SetFMUState" | "fmi3FreeFMUState" => only_if(state_functions, SETTABLE),
        "fmi3SerializedFMUStateSize" | "fmi3SerializeFMUState" | "fmi3DeserializeFMUState" => {
            only_if(state_functions && fmu.cap("canSerializeFMUState"), SETTABLE)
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
            only_if(fmu.cap("providesPerElementDependencies"), SETTABLE)
        }
        // No structural parameters: "must not be called if the FMU contains no structural parameter".
        "fmi3EnterConfigurationMode" | "fmi3ExitConfigurationMode" => vec![],
        f if NOT_CO_SIMULATION.contains(&f) || CLOCKS.contains(&f) => vec![],
        f => match f.strip_prefix("fmi3Get").or(f.strip_prefix("fmi3Set")) {
            Some(t) if VALUE_TYPES.contains(&t) && f.starts_with("fmi3Get") => {
                return (READ.to_vec(), vec![Instantiated]);
            }
            Some(t) if VALUE_TYPES.contains(&t) => WRITE.to_vec(),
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

#[derive(Clone, Debug)]
struct Snap {
    machine: State3,
    time: f64,
    stop: Option<f64>,
    values: HashMap<u32, f64>,
    /// fmi3Set{VariableType} in Step Mode since the last doStep: "Calling fmi3Get{VariableType}
    /// is not allowed after fmi3Set{VariableType} without calling fmi3DoStep in between".
    set_since_step: bool,
}

struct Model<'a> {
    fmu: &'a Fmu3,
    now: Snap,
    event_mode_used: bool,
    /// FMU states the instance issued, with what they hold.
    states: Vec<(fmi3FMUState, Snap)>,
    blobs: Vec<(Vec<u8>, Snap)>,
}

impl<'a> Model<'a> {
    fn fresh_snap(fmu: &Fmu3) -> Snap {
        let values = fmu
            .vars
            .iter()
            .filter(|v| v.ty == Ty::Real && (v.is_parameter() || v.causality == Causality::Input))
            .map(|v| (v.vr, v.start_real().unwrap()))
            .collect();
        Snap { machine: Instantiated, time: 0.0, stop: None, values, set_since_step: false }
    }
    fn bad<'v>(&self, mut vrs: impl Iterator<Item = &'v u32>) -> bool {
        vrs.any(|vr| self.now.values.get(vr).is_some_and(|x| !x.is_finite()))
    }
    fn bad_params(&self) -> bool {
        self.bad(self.fmu.parameters().iter().map(|v| &v.vr))
    }
    fn bad_inputs(&self) -> bool {
        self.bad(self.fmu.inputs().iter().map(|v| &v.vr))
    }
    fn bad_feedthrough(&self) -> bool {
        self.bad(self.fmu.feedthrough_inputs.iter())
    }
    fn is(&self, states: &[State3]) -> bool {
        states.contains(&self.now.machine)
    }
}

struct Driver<'a> {
    fmu: &'a Fmu3,
    inst: Instance3<'a>,
    model: Model<'a>,
    rng: ChaCha8Rng,
    journal: Journal,
}

impl<'a> Driver<'a> {
    /// Compares; an fmi3Error leads to Terminated (the standard); on a mismatch that may have
    /// changed the FMU, starts over with a new instance.
    fn check(&mut self, what: &str, got: fmi3Status, allowed: &[fmi3Status]) -> bool {
        self.journal.stats.calls += 1;
        let log = self.inst.take_log();
        self.journal.record(format!("{what} -> {}", status_name3(got)));
        let fatal = log.iter().any(|e| e.status == FATAL) || got == FATAL;
        let ok = allowed.iter().any(|&a| a == got || (a == OK && got == WARNING)) && !fatal;
        if !ok {
            self.mismatch(format!(
                "{what} in {:?} returned {}, the model allows {:?}; log {log:?}",
                self.model.now.machine,
                status_name3(got),
                allowed.iter().map(|&s| status_name3(s)).collect::<Vec<_>>()
            ));
        } else if got == ERROR {
            if !log.iter().any(|e| e.status == ERROR && !e.message.is_empty()) {
                self.mismatch(format!("{what} returned fmi3Error without a message"));
                return false;
            }
            self.model.now.machine = Terminated;
        }
        ok
    }

    fn mismatch(&mut self, text: String) {
        self.journal.mismatch(&self.fmu.id, text);
        self.restart();
    }

    fn restart(&mut self) {
        let event_mode_used = self.fmu.cap("hasEventMode") && self.rng.gen_bool(0.5);
        let options = Options3 { event_mode_used, ..Options3::default() };
        self.inst = Instance3::with(self.fmu, "random", options);
        self.journal.stats.calls += 1;
        self.model = Model::new(self.fmu, event_mode_used);
    }

    /// The call's status where `allowed_in` holds the model's state, fmi3Error elsewhere.
    fn expect(&mut self, what: &str, got: fmi3Status, allowed_in: &[State3], when_allowed: fmi3Status) -> bool {
        let want = if self.model.is(allowed_in) { when_allowed } else { ERROR };
        self.check(what, got, &[want]) && succeeded(got)
    }

    fn pick_real_var(&mut self, c: &[Causality]) -> Option<Var> {
        let vars: Vec<Var> =
            self.fmu.vars.iter().filter(|v| v.ty == Ty::Real && c.contains(&v.causality)).cloned().collect();
        if vars.is_empty() {
            None
        } else {
            Some(vars[self.rng.gen_range(0..vars.len())].clone())
        }
    }

    fn set_value(&mut self, v: &Var, x: f64, allowed: &[State3]) {
        let s = self.inst.set_f64(&[v.vr], &[x]);
        if self.expect(&format!("SetFloat64({} = {x})", v.name), s, allowed, OK) {
            self.model.now.values.insert(v.vr, x);
            if self.model.now.machine == StepMode {
                self.model.now.set_since_step = true;
            }
        }
    }

    fn get_all(&mut self) {
        let fmu = self.fmu;
        let vrs = fmu.real_vrs();
        let (s, values) = self.inst.get_f64(&vrs);
        let m = &self.model;
        let mut allowed = if !m.is(READ) || (m.now.machine == InitializationMode && m.bad_params()) {
            vec![ERROR]
        } else if m.is(&[InitializationMode, EventMode, StepMode]) && m.bad_feedthrough() {
            vec![OK, ERROR]
        } else {
            vec![OK]
        };
        // The standard's choices: Get in Instantiated, Get after Set in Step Mode.
        let choice = m.now.machine == Instantiated || (m.now.machine == StepMode && m.now.set_since_step);
        if choice && !allowed.contains(&OK) {
            allowed.push(OK);
        } else if choice {
            allowed.push(ERROR);
        }
        if !(self.check("GetFloat64(all)", s, &allowed) && succeeded(s)) {
            return;
        }
        for (vr, x) in vrs.iter().zip(&values) {
            let var = fmu.by_vr(*vr, Ty::Real).unwrap();
            if var.causality == Causality::Output && !x.is_finite() {
                self.journal.stats.ok_nan_outputs += 1;
                return self.mismatch(format!("GetFloat64 returned fmi3OK with output {} = {x}", var.name));
            }
            if let Some(want) = self.model.now.values.get(vr) {
                if want.to_bits() != x.to_bits() {
                    return self.mismatch(format!("GetFloat64: {} = {x}, was set to {want}", var.name));
                }
            }
        }
    }

    fn do_step(&mut self) {
        let fmu = self.fmu;
        let t = self.model.now.time;
        let h = (fmu.step_size() * self.rng.gen_range(0.05..3.0)).max(1e-6);
        let (tt, hh, valid) = match self.rng.gen_range(0..20) {
            0 => (t, 0.0, false),
            1 => (t, -h, false),
            2 => (t, f64::NAN, false),
            3 => (t + 1.0, h, false),
            4 => (t - 0.5 - h, h, false),
            5 => (t, f64::INFINITY, false),
            _ => (t, h, true),
        };
        let mut past_stop = false;
        if let (true, Some(stop)) = (valid, self.model.now.stop) {
            let end = tt + hh;
            if end > stop && end <= stop + 1e-8 * t.abs().max(1.0) {
                return; // the FFI's rounding tolerance decides; not this model
            }
            past_stop = end > stop;
        }
        let m = &self.model;
        let want = if valid && m.now.machine == StepMode && !past_stop && !m.bad_inputs() { OK } else { ERROR };
        let out = self.inst.do_step(tt, hh);
        if self.check(&format!("DoStep({tt}, {hh})"), out.status, &[want]) && succeeded(out.status) {
            if out.last_successful_time != tt + hh || out.early_return || out.event_handling_needed {
                return self.mismatch(format!("DoStep({tt}, {hh}) returned {out:?}"));
            }
            self.model.now.time = tt + hh;
            self.model.now.set_since_step = false;
        }
    }

    fn enter_init(&mut self) {
        let start = if self.rng.gen_bool(0.7) { 0.0 } else { 1.5 };
        let (st, stop, valid) = match self.rng.gen_range(0..7) {
            0 => (f64::NAN, None, false),
            1 => (start, Some(start - 1.0), false),
            2 => (f64::NEG_INFINITY, None, false),
            3 | 4 => (start, Some(start + self.rng.gen_range(0.001..0.05)), true),
            _ => (start, None, true),
        };
        let s = self.inst.enter_init(st, stop);
        let want = if valid { OK } else { ERROR };
        if self.expect(&format!("EnterInitializationMode({st}, {stop:?})"), s, &[Instantiated], want) {
            self.model.now.time = st;
            self.model.now.stop = stop;
            self.model.now.machine = InitializationMode;
        }
    }

    fn exit_init(&mut self) {
        let s = self.inst.exit_init();
        let m = &self.model;
        let allowed: &[fmi3Status] = if m.now.machine != InitializationMode || m.bad_params() {
            &[ERROR]
        } else if m.bad_feedthrough() {
            &[OK, ERROR]
        } else {
            &[OK]
        };
        if self.check("ExitInitializationMode", s, allowed) && succeeded(s) {
            self.model.now.machine = if self.model.event_mode_used { EventMode } else { StepMode };
        }
    }

    fn fmu_state(&mut self, r: u32) {
        match r {
            0..=34 => {
                let reuse = !self.model.states.is_empty() && self.rng.gen_bool(0.4);
                let garbage = self.rng.gen_range(0..15) == 0;
                let mut s = if garbage {
                    garbage_state()
                } else if reuse {
                    self.model.states[self.rng.gen_range(0..self.model.states.len())].0
                } else {
                    null_mut()
                };
                let before = s;
                let st = self.inst.get_fmu_state(&mut s);
                let snap = self.model.now.clone();
                if self.expect("GetFMUState", st, SETTABLE, if garbage { ERROR } else { OK }) {
                    if reuse {
                        if s != before {
                            return self.mismatch("GetFMUState did not reuse the state".into());
                        }
                        self.model.states.iter_mut().find(|(p, _)| *p == s).unwrap().1 = snap;
                    } else {
                        self.model.states.push((s, snap));
                    }
                }
                if self.model.states.len() > 8 {
                    let (mut p, _) = self.model.states.remove(0);
                    let st = self.inst.free_fmu_state(&mut p);
                    self.expect("FreeFMUState", st, SETTABLE, OK);
                }
            }
            35..=59 => {
                let pick = if self.model.states.is_empty() || self.rng.gen_range(0..10) == 0 {
                    None
                } else {
                    Some(self.rng.gen_range(0..self.model.states.len()))
                };
                let p = pick.map_or_else(
                    || if self.rng.gen_bool(0.5) { null_mut() } else { garbage_state() },
                    |i| self.model.states[i].0,
                );
                let st = self.inst.set_fmu_state(p);
                if self.expect("SetFMUState", st, SETTABLE, if pick.is_some() { OK } else { ERROR }) {
                    self.model.now = self.model.states[pick.unwrap()].1.clone();
                }
            }
            60..=74 => {
                if self.model.states.is_empty() {
                    let st = self.inst.free_fmu_state(&mut garbage_state());
                    self.check("FreeFMUState(garbage)", st, &[ERROR]);
                    return;
                }
                let i = self.rng.gen_range(0..self.model.states.len());
                let (mut p, _) = self.model.states.remove(i);
                let st = self.inst.free_fmu_state(&mut p);
                if self.expect("FreeFMUState", st, SETTABLE, OK) && !p.is_null() {
                    self.mismatch("FreeFMUState did not set *state to NULL".into());
                }
            }
            75..=99 => {
                if self.model.states.is_empty() {
                    return;
                }
                let (p, snap) = self.model.states[self.rng.gen_range(0..self.model.states.len())].clone();
                let (s, size) = self.inst.serialized_size(p);
                if !self.expect("SerializedFMUStateSize", s, SETTABLE, OK) {
                    return;
                }
                let mut buf = vec![0u8; size];
                let s = unsafe { self.fmu.lib.fmi3SerializeFMUState(self.inst.c, p, buf.as_mut_ptr(), size) };
                if self.expect("SerializeFMUState", s, SETTABLE, OK) {
                    if self.model.blobs.len() >= 6 {
                        self.model.blobs.remove(0);
                    }
                    self.model.blobs.push((buf, snap));
                }
            }
            _ => {
                if self.model.blobs.is_empty() {
                    return;
                }
                let (mut bytes, snap) = self.model.blobs[self.rng.gen_range(0..self.model.blobs.len())].clone();
                let corrupt = self.rng.gen_range(0..4) == 0;
                if corrupt {
                    match self.rng.gen_range(0..3) {
                        0 => bytes.truncate(self.rng.gen_range(0..bytes.len())),
                        1 => bytes.push(self.rng.gen()),
                        _ => bytes[self.rng.gen_range(0..12)] ^= 1 << self.rng.gen_range(0..8),
                    }
                }
                let mut s = null_mut();
                let st = self.inst.deserialize(&bytes, &mut s);
                let what = if corrupt { "DeserializeFMUState(corrupt)" } else { "DeserializeFMUState" };
                if self.expect(what, st, SETTABLE, if corrupt { ERROR } else { OK }) {
                    self.model.states.push((s, snap));
                }
            }
        }
    }

    /// A call the standard refuses in every state of our FMUs, or one with a wrong type.
    fn refused_everywhere(&mut self) {
        let (fmu, c) = (self.fmu, self.inst.c);
        let vr = [fmu.real_vrs()[0]];
        let l = &fmu.lib;
        let (what, s) = unsafe {
            match self.rng.gen_range(0..12) {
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
        self.check(&format!("{what} (refused in every state)"), s, &[ERROR]);
    }

    fn step(&mut self) {
        let r = self.rng.gen_range(0..1000);
        let fmu = self.fmu;
        match r {
            // SetFloat64 of an input: mostly plausible, sometimes NaN or infinite.
            0..=179 => {
                let Some(v) = self.pick_real_var(&[Causality::Input]) else { return };
                let x = match self.rng.gen_range(0..40) {
                    0 => f64::NAN,
                    1 => f64::INFINITY,
                    2 => f64::NEG_INFINITY,
                    _ => fmu.sane_input(&v, self.rng.gen_range(-1.0..1.0)),
                };
                self.set_value(&v, x, WRITE);
            }
            // SetFloat64 of a parameter: its start value, or NaN/Inf before initialisation.
            180..=239 => {
                let Some(v) = self.pick_real_var(&[Causality::Parameter]) else { return };
                let in_setup = self.model.is(&[Instantiated, InitializationMode]);
                let x = match self.rng.gen_range(0..12) {
                    0 if in_setup => f64::NAN,
                    1 if in_setup => f64::INFINITY,
                    _ => v.start_real().unwrap(),
                };
                let allowed: &[State3] =
                    if v.is_fixed_parameter() { &[Instantiated, InitializationMode] } else { WRITE };
                self.set_value(&v, x, allowed);
            }
            240..=249 => {
                let vr = if self.rng.gen_bool(0.5) {
                    fmu.unknown_vr() + self.rng.gen_range(0..1000)
                } else {
                    fmu.output_vrs()[0]
                };
                let s = self.inst.set_f64(&[vr], &[1.0]);
                self.check(&format!("SetFloat64(unsettable vr {vr})"), s, &[ERROR]);
            }
            250..=399 => self.get_all(),
            400..=404 => {
                let s = self.inst.get_f64(&[u32::MAX - self.rng.gen_range(0..5)]).0;
                self.check("GetFloat64(unknown vr)", s, &[ERROR]);
            }
            405..=559 => self.do_step(),
            560..=584 => self.enter_init(),
            585..=619 => self.exit_init(),
            620..=634 => {
                let s = self.inst.terminate();
                if self.expect("Terminate", s, &[EventMode, StepMode], OK) {
                    self.model.now.machine = Terminated;
                }
            }
            635..=654 => {
                let s = self.inst.reset();
                if self.expect("Reset", s, SETTABLE, OK) {
                    self.model.now = Model::fresh_snap(fmu);
                }
            }
            655..=669 => {
                let s = self.inst.enter_event_mode();
                let allowed: &[State3] = if self.model.event_mode_used { &[StepMode] } else { &[] };
                if self.expect("EnterEventMode", s, allowed, OK) {
                    self.model.now.machine = EventMode;
                }
            }
            670..=684 => {
                let s = self.inst.enter_step_mode();
                if self.expect("EnterStepMode", s, &[EventMode], OK) {
                    self.model.now.machine = StepMode;
                    self.model.now.set_since_step = false;
                }
            }
            685..=694 => {
                let mut flags = [true; 5];
                let mut next = f64::NAN;
                let [a, b, c, d, e] = &mut flags;
                let s = unsafe { fmu.lib.fmi3UpdateDiscreteStates(self.inst.c, a, b, c, d, e, &mut next) };
                if self.expect("UpdateDiscreteStates", s, &[EventMode], OK) && flags.iter().any(|f| *f) {
                    self.mismatch(format!("UpdateDiscreteStates raised a flag: {flags:?}"));
                }
            }
            695..=809 => self.fmu_state(r - 695),
            810..=839 => {
                let good = self.rng.gen_bool(0.8);
                let cat = if good {
                    fmu.md.log_categories[self.rng.gen_range(0..fmu.md.log_categories.len())].clone()
                } else {
                    "logNothing".to_string()
                };
                let on = self.rng.gen_bool(0.3);
                let s = self.inst.set_debug_logging(on, &[&cat]);
                self.expect(&format!("SetDebugLogging({cat})"), s, SETTABLE, if good { OK } else { ERROR });
            }
            840..=879 => self.refused_everywhere(),
            880..=899 => {
                let c = null_mut();
                let l = &fmu.lib;
                let s = unsafe {
                    match self.rng.gen_range(0..5) {
                        0 => l.fmi3DoStep(c, 0.0, 1e-3, true, &mut false, &mut false, &mut false, &mut 0.0),
                        1 => l.fmi3GetFloat64(c, [0].as_ptr(), 1, [0.0].as_mut_ptr(), 1),
                        2 => l.fmi3Reset(c),
                        3 => l.fmi3GetFMUState(c, &mut null_mut()),
                        _ => l.fmi3ExitInitializationMode(c),
                    }
                };
                // No instance: nothing to log to, no state to change.
                self.journal.stats.calls += 1;
                if s != ERROR {
                    self.mismatch(format!("a call with a NULL instance returned {}", status_name3(s)));
                }
            }
            900..=909 => {
                // fmi3InstantiateModelExchange: our FMUs have no <ModelExchange>.
                let env = &*self.inst.sink as *const _ as *mut std::ffi::c_void;
                let c = unsafe {
                    fmu.lib.fmi3InstantiateModelExchange(
                        c"r".as_ptr(),
                        fmu.token.as_ptr(),
                        null(),
                        false,
                        false,
                        env,
                        common::fmi3::logger3(),
                    )
                };
                self.journal.stats.calls += 1;
                if !c.is_null() {
                    self.mismatch("fmi3InstantiateModelExchange returned an instance".into());
                }
                self.inst.clear_log();
            }
            910..=914 => {
                // Free with states outstanding, start again.
                unsafe { fmu.lib.fmi3FreeInstance(self.inst.c) };
                self.inst.c = null_mut();
                self.journal.stats.calls += 1;
                self.restart();
            }
            _ => self.forward(),
        }
    }

    /// A legal path forward, so the sequences reach deep states often.
    fn forward(&mut self) {
        match self.model.now.machine {
            Instantiated => {
                let s = self.inst.enter_init(0.0, None);
                if self.check("EnterInitializationMode", s, &[OK]) {
                    self.model.now.machine = InitializationMode;
                    self.model.now.time = 0.0;
                    self.model.now.stop = None;
                }
            }
            EventMode => {
                let s = self.inst.enter_step_mode();
                if self.check("EnterStepMode", s, &[OK]) {
                    self.model.now.machine = StepMode;
                }
            }
            Terminated => {
                let s = self.inst.reset();
                if self.check("Reset", s, &[OK]) {
                    self.model.now = Model::fresh_snap(self.fmu);
                }
            }
            InitializationMode | StepMode => {}
        }
    }
}

impl<'a> Model<'a> {
    fn new(fmu: &'a Fmu3, event_mode_used: bool) -> Self {
        Model { fmu, now: Self::fresh_snap(fmu), event_mode_used, states: Vec::new(), blobs: Vec::new() }
    }
}

fn run(id: &str, seed: u64, calls: u64) -> Stats {
    let fmu = Fmu3::load(id);
    let mut d = Driver {
        fmu: &fmu,
        inst: Instance3::new(&fmu, "random"),
        model: Model::new(&fmu, false),
        rng: ChaCha8Rng::seed_from_u64(seed),
        journal: Journal::default(),
    };
    while d.journal.stats.calls < calls {
        d.step();
    }
    let Driver { journal, .. } = d;
    journal.stats
}

#[test]
fn random_fmi3_call_sequences_agree_with_the_model() {
    run_every_fmu("random FMI 3.0 call sequences", run);
}

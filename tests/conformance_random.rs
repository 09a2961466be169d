//! Conformance 2: random call sequences, seeded and reproducible, through the FMI 2.0 and the
//! FMI 3.0 API (`for_each_version!`). A reference model of each version's co-simulation state
//! machine and of our error policy predicts the status of every call. Each version's state
//! rules are written in `conformance_random/` from the standard's text, on purpose apart from
//! the export layer's table (FMI 3.0's `the_export_table_agrees_with_the_standard` compares
//! the two row by row). Where the standard or the policy leaves the FMU a choice (a NaN input
//! that reaches an output through direct feedthrough may be refused or give finite outputs)
//! the model allows each answer and follows the one taken. Every OK answer is checked for NaN
//! outputs.
//!
//! CONFORMANCE_CALLS (calls per FMU, default 100000) and CONFORMANCE_SEED set the size and the
//! seed; `scripts/conformance.sh --calls 1000000` runs the full size.

mod common;

#[path = "conformance_random/fmi2.rs"]
mod walk2;
#[path = "conformance_random/fmi3.rs"]
mod walk3;

use common::random::{garbage_state, run_every_fmu, Journal, Stats};
use common::*;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::collections::HashMap;
use std::ffi::c_void;
use std::ptr::null_mut;

/// What the model knows of an instance (and of each FMU state it issued).
#[derive(Clone, Debug)]
struct Snap<S> {
    machine: S,
    time: f64,
    stop: Option<f64>,
    values: HashMap<u32, f64>,
    /// Set{VariableType} in Step Mode since the last doStep (FMI 3.0: "Calling
    /// fmi3Get{VariableType} is not allowed after fmi3Set{VariableType} without calling
    /// fmi3DoStep in between").
    set_since_step: bool,
}

struct Model<'a, V: Walk> {
    fmu: &'a V,
    now: Snap<V::State>,
    event_mode_used: bool,
    /// FMU states the instance issued, with what they hold.
    states: Vec<(*mut c_void, Snap<V::State>)>,
    blobs: Vec<(Vec<u8>, Snap<V::State>)>,
}

impl<'a, V: Walk> Model<'a, V> {
    fn fresh_snap(fmu: &V) -> Snap<V::State> {
        let values = fmu
            .vars()
            .iter()
            .filter(|v| v.ty == Ty::Real && (v.is_parameter() || v.causality == Causality::Input))
            .map(|v| (v.vr, v.start_real().unwrap()))
            .collect();
        Snap { machine: V::INSTANTIATED, time: 0.0, stop: None, values, set_since_step: false }
    }
    fn new(fmu: &'a V, event_mode_used: bool) -> Self {
        Model { fmu, now: Self::fresh_snap(fmu), event_mode_used, states: Vec::new(), blobs: Vec::new() }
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
        self.bad(self.fmu.feedthrough_inputs().iter())
    }
    fn is(&self, states: &[V::State]) -> bool {
        states.contains(&self.now.machine)
    }
}

/// The calls of the walk; `Own(c)`: the version's own call c (`Walk::own`).
#[derive(Clone, Copy)]
enum Action<C> {
    SetInput,
    SetParameter,
    SetUnsettable,
    GetAll,
    GetUnknown,
    DoStep,
    StartExperiment,
    ExitInit,
    Terminate,
    Reset,
    FmuState,
    DebugLogging,
    NullInstance,
    InstantiateRefused,
    FreeAndRestart,
    Own(C),
    /// A legal path forward, so the sequences reach deep states often.
    Forward,
}

/// The calls both versions draw first, each with how many of the numbers 0..1000 draw it; the
/// versions' `Walk::ACTIONS` come next, then `shared_tail`, then `Forward` for the rest.
fn shared_head<C>() -> [(u32, Action<C>); 7] {
    use Action::*;
    [
        (180, SetInput),
        (60, SetParameter),
        (10, SetUnsettable),
        (150, GetAll),
        (5, GetUnknown),
        (155, DoStep),
        (25, StartExperiment),
    ]
}

/// The calls both versions draw after their own `Walk::ACTIONS`.
fn shared_tail<C>() -> [(u32, Action<C>); 3] {
    use Action::*;
    [(20, NullInstance), (10, InstantiateRefused), (5, FreeAndRestart)]
}

/// One version's state rules (from the standard's text) and its own calls.
trait Walk: Version {
    /// The version's own calls.
    type Call: Copy;
    /// Where fmiXGet{Real} may be called.
    const READ: &'static [Self::State];
    /// Where inputs and tunable parameters may be set.
    const WRITE: &'static [Self::State];
    /// Where fmiXTerminate may be called.
    const INITIALIZED: &'static [Self::State];
    /// Where the FMU state functions, Reset and SetDebugLogging may be called.
    const SETTABLE: &'static [Self::State];
    /// Where the outputs are computed from the inputs (a NaN feedthrough input may be refused).
    const COMPUTING: &'static [Self::State];
    /// The walk's calls after `shared_head`: each with how many of the numbers 0..1000 draw it.
    const ACTIONS: &'static [(u32, Action<Self::Call>)];
    /// Where the standard leaves Get{Real} of all variables to the FMU (either answer accepted).
    fn get_is_a_choice(_: &Snap<Self::State>) -> bool {
        false
    }
    /// Where a successful ExitInitializationMode leads.
    fn after_init(event_mode_used: bool) -> Self::State;
    /// A fresh instance for a walk, and whether it uses Event Mode.
    fn walk_instance<'a>(fmu: &'a Self, rng: &mut ChaCha8Rng) -> (Self::Inst<'a>, bool);
    /// Call `k` (0..5) of a few with a NULL instance.
    fn null_instance_call(fmu: &Self, k: u32) -> u32;
    /// An instantiation the FMU must refuse, its messages to `inst`'s log; whether it did.
    fn instantiation_refused(inst: &Self::Inst<'_>) -> bool;
    /// The version's own call; `r` is the drawn number less the first that draws `call`.
    fn own(d: &mut Driver<'_, Self>, call: Self::Call, r: u32);
    /// From the model's state, a legal call on towards Step Mode.
    fn forward(d: &mut Driver<'_, Self>);
}

struct Driver<'a, V: Walk> {
    fmu: &'a V,
    inst: V::Inst<'a>,
    model: Model<'a, V>,
    rng: ChaCha8Rng,
    journal: Journal,
}

impl<'a, V: Walk> Driver<'a, V> {
    /// Compares; a refusal leads where the version says, with a message; on a mismatch that
    /// may have changed the FMU, starts over with a new instance.
    fn check(&mut self, what: &str, got: u32, allowed: &[u32]) -> bool {
        self.journal.stats.calls += 1;
        let log = self.inst.take_log();
        self.journal.record(format!("{what} -> {}", V::status_name(got)));
        let fatal = log.iter().any(|e| e.status == FATAL) || got == FATAL;
        let ok = allowed.iter().any(|&a| a == got || (a == OK && got == WARNING)) && !fatal;
        if !ok {
            self.mismatch(format!(
                "{what} in {:?} returned {}, the model allows {:?}; log {log:?}",
                self.model.now.machine,
                V::status_name(got),
                allowed.iter().map(|&s| V::status_name(s)).collect::<Vec<_>>()
            ));
        } else if got == ERROR {
            if !log.iter().any(|e| e.status == ERROR && !e.message.is_empty()) {
                self.mismatch(format!("{what} returned {} without a message", V::status_name(ERROR)));
                return false;
            }
            self.model.now.machine = V::after_refusal(self.model.now.machine);
        }
        ok
    }

    fn mismatch(&mut self, text: String) {
        self.journal.mismatch(self.fmu.id(), text);
        self.restart();
    }

    fn restart(&mut self) {
        let (inst, event_mode_used) = V::walk_instance(self.fmu, &mut self.rng);
        self.inst = inst;
        self.journal.stats.calls += 1;
        self.model = Model::new(self.fmu, event_mode_used);
    }

    /// The call's status where `allowed_in` holds the model's state, Error elsewhere.
    fn expect(&mut self, what: &str, got: u32, allowed_in: &[V::State], when_allowed: u32) -> bool {
        let want = if self.model.is(allowed_in) { when_allowed } else { ERROR };
        self.check(what, got, &[want]) && succeeded(got)
    }

    fn pick_real_var(&mut self, c: &[Causality]) -> Option<Var> {
        let vars: Vec<Var> =
            self.fmu.vars().iter().filter(|v| v.ty == Ty::Real && c.contains(&v.causality)).cloned().collect();
        if vars.is_empty() {
            None
        } else {
            Some(vars[self.rng.gen_range(0..vars.len())].clone())
        }
    }

    fn set_value(&mut self, v: &Var, x: f64, allowed: &[V::State]) {
        let s = self.inst.set_real(&[v.vr], &[x]);
        if self.expect(&format!("Set{}({} = {x})", V::REAL, v.name), s, allowed, OK) {
            self.model.now.values.insert(v.vr, x);
            if self.model.now.machine == V::STEP_MODE {
                self.model.now.set_since_step = true;
            }
        }
    }

    /// Set{Real} of an input: mostly plausible, sometimes NaN or infinite.
    fn set_input(&mut self) {
        let Some(v) = self.pick_real_var(&[Causality::Input]) else { return };
        let x = match self.rng.gen_range(0..40) {
            0 => f64::NAN,
            1 => f64::INFINITY,
            2 => f64::NEG_INFINITY,
            _ => self.fmu.sane_input(&v, self.rng.gen_range(-1.0..1.0)),
        };
        self.set_value(&v, x, V::WRITE);
    }

    /// Set{Real} of a parameter: its start value, or NaN/Inf before initialisation.
    fn set_parameter(&mut self) {
        let Some(v) = self.pick_real_var(&[Causality::Parameter]) else { return };
        let setup = [V::INSTANTIATED, V::INITIALIZATION_MODE];
        let in_setup = self.model.is(&setup);
        let x = match self.rng.gen_range(0..12) {
            0 if in_setup => f64::NAN,
            1 if in_setup => f64::INFINITY,
            _ => v.start_real().unwrap(),
        };
        let allowed: &[V::State] = if v.is_fixed_parameter() { &setup } else { V::WRITE };
        self.set_value(&v, x, allowed);
    }

    fn set_unsettable(&mut self) {
        let fmu = self.fmu;
        let vr =
            if self.rng.gen_bool(0.5) { fmu.unknown_vr() + self.rng.gen_range(0..1000) } else { fmu.output_vrs()[0] };
        let s = self.inst.set_real(&[vr], &[1.0]);
        self.check(&format!("Set{}(unsettable vr {vr})", V::REAL), s, &[ERROR]);
    }

    fn get_all(&mut self) {
        let fmu = self.fmu;
        let vrs = fmu.real_vrs();
        let (s, values) = self.inst.get_real(&vrs);
        let m = &self.model;
        let mut allowed = if !m.is(V::READ) || (m.now.machine == V::INITIALIZATION_MODE && m.bad_params()) {
            vec![ERROR]
        } else if m.is(V::COMPUTING) && m.bad_feedthrough() {
            vec![OK, ERROR]
        } else {
            vec![OK]
        };
        if V::get_is_a_choice(&m.now) {
            allowed.push(if allowed.contains(&OK) { ERROR } else { OK });
        }
        let get = format!("Get{}", V::REAL);
        if !(self.check(&format!("{get}(all)"), s, &allowed) && succeeded(s)) {
            return;
        }
        for (vr, x) in vrs.iter().zip(&values) {
            let var = fmu.by_vr(*vr, Ty::Real).unwrap();
            if var.causality == Causality::Output && !x.is_finite() {
                self.journal.stats.ok_nan_outputs += 1;
                let ok = V::status_name(s);
                return self.mismatch(format!("{get} returned {ok} with output {} = {x}", var.name));
            }
            if let Some(want) = self.model.now.values.get(vr) {
                if want.to_bits() != x.to_bits() {
                    return self.mismatch(format!("{get}: {} = {x}, was set to {want}", var.name));
                }
            }
        }
    }

    fn get_unknown(&mut self) {
        let s = self.inst.get_real(&[u32::MAX - self.rng.gen_range(0..5)]).0;
        self.check(&format!("Get{}(unknown vr)", V::REAL), s, &[ERROR]);
    }

    fn do_step(&mut self) {
        let t = self.model.now.time;
        let h = (self.fmu.step_size() * self.rng.gen_range(0.05..3.0)).max(1e-6);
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
        let legal = valid && m.now.machine == V::STEP_MODE && !past_stop;
        // A NaN or infinite input fails the step: then where a failure leads.
        let fails = legal && m.bad_inputs();
        let want = if legal && !fails { OK } else { ERROR };
        let (s, anomaly) = self.inst.do_step_at(tt, hh);
        if self.check(&format!("DoStep({tt}, {hh})"), s, &[want]) {
            if succeeded(s) {
                if let Err(e) = anomaly {
                    return self.mismatch(e);
                }
                self.model.now.time = tt + hh;
                self.model.now.set_since_step = false;
            } else if fails {
                self.model.now.machine = V::AFTER_FAILURE;
            }
        }
    }

    /// fmiXSetupExperiment or fmi3EnterInitializationMode with a start and a stop time, valid or not.
    fn start_experiment(&mut self) {
        let start = if self.rng.gen_bool(0.7) { 0.0 } else { 1.5 };
        let (st, stop, valid) = match self.rng.gen_range(0..7) {
            0 => (f64::NAN, None, false),
            1 => (start, Some(start - 1.0), false),
            2 => (f64::NEG_INFINITY, None, false),
            3 | 4 => (start, Some(start + self.rng.gen_range(0.001..0.05)), true),
            _ => (start, None, true),
        };
        let s = V::start_experiment(&mut self.inst, st, stop);
        let want = if valid { OK } else { ERROR };
        let what = format!("{}({st}, {stop:?})", &V::EXPERIMENT[4..]);
        if self.expect(&what, s, &[V::INSTANTIATED], want) {
            self.model.now.time = st;
            self.model.now.stop = stop;
            if let Some(next) = V::EXPERIMENT_LEADS_TO {
                self.model.now.machine = next;
            }
        }
    }

    fn exit_init(&mut self) {
        let s = self.inst.exit_init();
        let m = &self.model;
        let in_init = m.now.machine == V::INITIALIZATION_MODE;
        let allowed: &[u32] = if !in_init || m.bad_params() {
            &[ERROR]
        } else if m.bad_feedthrough() {
            &[OK, ERROR]
        } else {
            &[OK]
        };
        if self.check("ExitInitializationMode", s, allowed) && in_init {
            let event_mode_used = self.model.event_mode_used;
            self.model.now.machine = if succeeded(s) { V::after_init(event_mode_used) } else { V::AFTER_FAILURE };
        }
    }

    fn terminate(&mut self) {
        let s = self.inst.terminate();
        if self.expect("Terminate", s, V::INITIALIZED, OK) {
            self.model.now.machine = V::TERMINATED;
        }
    }

    fn reset(&mut self) {
        let s = self.inst.reset();
        if self.expect("Reset", s, V::SETTABLE, OK) {
            self.model.now = Model::fresh_snap(self.fmu);
        }
    }

    /// The FMU-state calls, `r` in 0..115 or more (the rest deserializes).
    fn fmu_state(&mut self, r: u32) {
        let [get, set, free, size, serialize, deserialize] = V::FMU_STATE_FUNCTIONS.map(|f| &f[4..]);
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
                if self.expect(get, st, V::SETTABLE, if garbage { ERROR } else { OK }) {
                    if reuse {
                        if s != before {
                            return self.mismatch(format!("{get} did not reuse the state"));
                        }
                        self.model.states.iter_mut().find(|(p, _)| *p == s).unwrap().1 = snap;
                    } else {
                        self.model.states.push((s, snap));
                    }
                }
                if self.model.states.len() > 8 {
                    let (mut p, _) = self.model.states.remove(0);
                    let st = self.inst.free_fmu_state(&mut p);
                    self.expect(free, st, V::SETTABLE, OK);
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
                if self.expect(set, st, V::SETTABLE, if pick.is_some() { OK } else { ERROR }) {
                    self.model.now = self.model.states[pick.unwrap()].1.clone();
                }
            }
            60..=74 => {
                if self.model.states.is_empty() {
                    let st = self.inst.free_fmu_state(&mut garbage_state());
                    self.check(&format!("{free}(garbage)"), st, &[ERROR]);
                    return;
                }
                let i = self.rng.gen_range(0..self.model.states.len());
                let (mut p, _) = self.model.states.remove(i);
                let st = self.inst.free_fmu_state(&mut p);
                if self.expect(free, st, V::SETTABLE, OK) && !p.is_null() {
                    self.mismatch(format!("{free} did not set *state to NULL"));
                }
            }
            75..=99 => {
                if self.model.states.is_empty() {
                    return;
                }
                let (p, snap) = self.model.states[self.rng.gen_range(0..self.model.states.len())].clone();
                let (s, _) = self.inst.serialized_size(p);
                if !self.expect(size, s, V::SETTABLE, OK) {
                    return;
                }
                let (s, bytes) = match self.inst.serialize(p) {
                    Ok(bytes) => (OK, bytes),
                    Err(s) => (s, Vec::new()),
                };
                if self.expect(serialize, s, V::SETTABLE, OK) {
                    if self.model.blobs.len() >= 6 {
                        self.model.blobs.remove(0);
                    }
                    self.model.blobs.push((bytes, snap));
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
                let what = if corrupt { format!("{deserialize}(corrupt)") } else { deserialize.to_string() };
                if self.expect(&what, st, V::SETTABLE, if corrupt { ERROR } else { OK }) {
                    self.model.states.push((s, snap));
                }
            }
        }
    }

    fn debug_logging(&mut self) {
        let good = self.rng.gen_bool(0.8);
        let cat = if good { CATEGORIES[self.rng.gen_range(0..CATEGORIES.len())] } else { "logNothing" };
        let on = self.rng.gen_bool(0.3);
        let s = self.inst.set_debug_logging(on, &[cat]);
        self.expect(&format!("SetDebugLogging({cat})"), s, V::SETTABLE, if good { OK } else { ERROR });
    }

    fn null_instance(&mut self) {
        let s = V::null_instance_call(self.fmu, self.rng.gen_range(0..5));
        // No instance: nothing to log to, no state to change.
        self.journal.stats.calls += 1;
        if s != ERROR {
            self.mismatch(format!("a call with a NULL instance returned {}", V::status_name(s)));
        }
    }

    fn instantiate_refused(&mut self) {
        self.journal.stats.calls += 1;
        if !V::instantiation_refused(&self.inst) {
            self.mismatch("an instantiation the FMU must refuse returned an instance".into());
        }
        self.inst.clear_log();
    }

    /// Frees the instance with states outstanding, starts again.
    fn free_and_restart(&mut self) {
        self.inst.free_now();
        self.journal.stats.calls += 1;
        self.restart();
    }

    fn step(&mut self) {
        let r = self.rng.gen_range(0..1000);
        let (head, tail) = (shared_head::<V::Call>(), shared_tail::<V::Call>());
        let mut first = 0;
        let mut drawn = (Action::Forward, 0);
        for &(width, action) in head.iter().chain(V::ACTIONS).chain(tail.iter()) {
            if r < first + width {
                drawn = (action, r - first);
                break;
            }
            first += width;
        }
        let (action, offset) = drawn;
        match action {
            Action::SetInput => self.set_input(),
            Action::SetParameter => self.set_parameter(),
            Action::SetUnsettable => self.set_unsettable(),
            Action::GetAll => self.get_all(),
            Action::GetUnknown => self.get_unknown(),
            Action::DoStep => self.do_step(),
            Action::StartExperiment => self.start_experiment(),
            Action::ExitInit => self.exit_init(),
            Action::Terminate => self.terminate(),
            Action::Reset => self.reset(),
            Action::FmuState => self.fmu_state(offset),
            Action::DebugLogging => self.debug_logging(),
            Action::NullInstance => self.null_instance(),
            Action::InstantiateRefused => self.instantiate_refused(),
            Action::FreeAndRestart => self.free_and_restart(),
            Action::Own(call) => V::own(self, call, offset),
            Action::Forward => V::forward(self),
        }
    }
}

fn run<V: Walk>(id: &str, seed: u64, calls: u64) -> Stats {
    let fmu = V::load(id);
    let mut d = Driver {
        fmu: &fmu,
        inst: fmu.instance("random"),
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

fn random_call_sequences_agree_with_the_model<V: Walk>() {
    let widths = shared_head::<V::Call>().iter().chain(V::ACTIONS).chain(&shared_tail()).map(|(w, _)| w).sum::<u32>();
    assert!(widths < 1000, "the calls' shares leave Forward {} of 1000", 1000 - widths as i64);
    run_every_fmu(&format!("random {} call sequences", V::VERSION), run::<V>);
}

for_each_version!(random_call_sequences_agree_with_the_model);

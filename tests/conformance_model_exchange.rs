//! Conformance for Model Exchange as for Co-Simulation, through the FMI 2.0 and the FMI 3.0 API
//! (`for_each_version!`), on dedicated ME instances of every FMU whose modelDescription.xml
//! offers `<ModelExchange>` (so an FMU that gains ME is covered without a list here):
//!
//! - the state x function matrix: every function of the version's one list
//!   (`Version::functions()`) with valid arguments in every ME state (Instantiated,
//!   Initialization Mode, Event Mode, Continuous-Time Mode, Terminated, and after a failed event
//!   update: FMI 2.0's Error, FMI 3.0's Terminated), against the rules of the standard written
//!   in `common/model_exchange.rs` (FMI 2.0 section 3.2.3, FMI 3.0 chapter 3), not the export
//!   layer's table; a refusal leaves the state the version's rule says;
//! - random call sequences against the same rules, with right and wrong array lengths, NULL
//!   arrays and out-arguments, random times and states;
//! - bad values: NaN/inf states and times, wrong nx and nz, NULL pointers, time going
//!   backwards in Continuous-Time Mode (an integrator's rejected step), NaN inputs at the event
//!   update, calls on a freed ME handle.

mod common;

use common::model_exchange::{satisfies, MeCall, MeInstance, MeState, ModelExchange, Rule, Update, ME_STATES};
use common::*;

/// The FMUs that offer ME; at least the three that did when this suite was written.
fn me_fmus<V: ModelExchange>() -> Vec<V> {
    let fmus = V::all_me();
    let ids: Vec<&str> = fmus.iter().map(|f| f.id()).collect();
    for id in ["VibrationMotor", "SpeedController", "TrajectoryGenerator"] {
        assert!(ids.contains(&id), "{}: {id} offers no Model Exchange (the ME FMUs: {ids:?})", V::VERSION);
    }
    fmus
}

fn matrix<V: ModelExchange>() {
    let mut failures = Vec::new();
    let mut cases = 0;
    for fmu in &me_fmus::<V>() {
        for state in ME_STATES {
            for func in V::functions() {
                let rule = V::me_rule(&func, state);
                let mut inst = MeInstance::new(fmu, "matrix");
                if !inst.drive(state) {
                    break; // no input to fail on: no Error row
                }
                inst.messages();
                let s = fmu.call_by_name(&mut inst, &func);
                let messages = inst.messages();
                cases += 1;
                let case = format!("{} {} {func} in {state:?}", V::VERSION, fmu.id());
                if let Err(e) = satisfies(rule, s, &messages) {
                    failures.push(format!("{case}: {e}"));
                    continue;
                }
                // A refusal changes nothing but what the version's rule says.
                if s == ERROR && !inst.c.is_null() {
                    if let Err(e) = inst.verify(V::me_after_refusal(state)) {
                        failures.push(format!("{case}: refused, then {e}: {}", inst.messages()));
                    }
                }
            }
        }
    }
    eprintln!("{}: {cases} ME matrix cases", V::VERSION);
    assert!(cases > 500, "{cases} cases");
    assert!(failures.is_empty(), "{} of {cases} cases fail:\n{}", failures.len(), failures.join("\n"));
}

/// The functions the random sequences call, by their part of [`MeCall`].
#[derive(Clone, Copy, Debug, PartialEq)]
enum Pick {
    EnterInit,
    ExitInit,
    EnterEvent,
    Update,
    EnterCont,
    Completed,
    SetTime,
    SetX,
    GetX,
    GetDx,
    GetZ,
    GetNominals,
    GetReal,
    SetReal,
    Terminate,
    Reset,
    StateRoundTrip,
}

const PICKS: [Pick; 17] = [
    Pick::EnterInit,
    Pick::ExitInit,
    Pick::EnterEvent,
    Pick::Update,
    Pick::EnterCont,
    Pick::Completed,
    Pick::SetTime,
    Pick::SetX,
    Pick::GetX,
    Pick::GetDx,
    Pick::GetZ,
    Pick::GetNominals,
    Pick::GetReal,
    Pick::SetReal,
    Pick::Terminate,
    Pick::Reset,
    Pick::StateRoundTrip,
];

/// xorshift64*: the sequences are the seed's.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        self.0.wrapping_mul(0x2545_f491_4f6c_dd1d)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n as u64) as usize
    }
    fn chance(&mut self, one_in: usize) -> bool {
        self.below(one_in) == 0
    }
}

/// The function of the version's list a pick calls (for its rule).
fn pick_name<V: ModelExchange>(p: Pick) -> String {
    let p2 = V::PREFIX == "fmi2";
    let name = match p {
        Pick::EnterInit => "EnterInitializationMode",
        Pick::ExitInit => "ExitInitializationMode",
        Pick::EnterEvent => "EnterEventMode",
        Pick::Update if p2 => "NewDiscreteStates",
        Pick::Update => "UpdateDiscreteStates",
        Pick::EnterCont => "EnterContinuousTimeMode",
        Pick::Completed => "CompletedIntegratorStep",
        Pick::SetTime => "SetTime",
        Pick::SetX => "SetContinuousStates",
        Pick::GetX => "GetContinuousStates",
        Pick::GetDx if p2 => "GetDerivatives",
        Pick::GetDx => "GetContinuousStateDerivatives",
        Pick::GetZ => "GetEventIndicators",
        Pick::GetNominals => "GetNominalsOfContinuousStates",
        Pick::GetReal | Pick::SetReal => {
            return format!("{}{}{}", V::PREFIX, if p == Pick::GetReal { "Get" } else { "Set" }, V::REAL)
        }
        Pick::Terminate => "Terminate",
        Pick::Reset => "Reset",
        Pick::StateRoundTrip if p2 => "GetFMUstate",
        Pick::StateRoundTrip => "GetFMUState",
    };
    format!("{}{name}", V::PREFIX)
}

/// Where an accepted call leads.
fn next_state(p: Pick, state: MeState) -> MeState {
    match p {
        Pick::EnterInit => MeState::InitializationMode,
        Pick::ExitInit | Pick::EnterEvent => MeState::EventMode,
        Pick::EnterCont => MeState::ContinuousTimeMode,
        Pick::Terminate => MeState::Terminated,
        Pick::Reset => MeState::Instantiated,
        _ => state,
    }
}

/// One random call; (status, whether its arguments were valid, what it was).
fn random_call<V: ModelExchange>(inst: &mut MeInstance<'_, V>, rng: &mut Rng, p: Pick) -> (u32, bool, String) {
    let (nx, nz) = (inst.nx, inst.nz);
    // A length that is wrong one time in eight, a NULL array one time in sixteen.
    let len = |n: usize, rng: &mut Rng| if rng.chance(8) { (n + 1 + rng.below(3), false) } else { (n, true) };
    let null = rng.chance(16);
    let mut buf = vec![f64::NAN; nx.max(nz) + 4];
    let p_out = if null { std::ptr::null_mut() } else { buf.as_mut_ptr() };
    let array = |n: usize, ok: bool| ok && !(null && n > 0);
    match p {
        Pick::SetX => {
            let (n, ok) = len(nx, rng);
            let x: Vec<f64> = (0..n).map(|_| (rng.below(2001) as f64 - 1000.0) * 0.01).collect();
            let ptr = if null { std::ptr::null() } else { x.as_ptr() };
            (inst.call(MeCall::SetX(ptr, n)), array(n, ok), format!("SetX(n = {n}, null = {null})"))
        }
        Pick::GetX | Pick::GetDx | Pick::GetNominals | Pick::GetZ => {
            let (n, ok) = len(if p == Pick::GetZ { nz } else { nx }, rng);
            let call = match p {
                Pick::GetX => MeCall::GetX(p_out, n),
                Pick::GetDx => MeCall::GetDx(p_out, n),
                Pick::GetZ => MeCall::GetZ(p_out, n),
                _ => MeCall::GetNominals(p_out, n),
            };
            let s = inst.call(call);
            if s == OK && !null && ok && buf[..n].iter().any(|v| !v.is_finite()) {
                return (u32::MAX, true, format!("{p:?} returned OK with {:?}", &buf[..n]));
            }
            (s, array(n, ok), format!("{p:?}(n = {n}, null = {null})"))
        }
        Pick::Update => {
            let mut u = Update::default();
            let s = inst.call(MeCall::Update((!null).then_some(&mut u)));
            (s, !null, format!("Update(null = {null})"))
        }
        Pick::Completed => {
            let mut out = (false, false);
            let s = inst.call(MeCall::Completed((!null).then_some(&mut out)));
            (s, !null, format!("Completed(null = {null})"))
        }
        Pick::SetTime => {
            let t = rng.below(1000) as f64 * 1e-4;
            (inst.call(MeCall::SetTime(t)), true, format!("SetTime({t})"))
        }
        Pick::GetReal | Pick::SetReal => {
            let vrs = inst.fmu.real_vrs();
            let vr = vrs[rng.below(vrs.len())];
            let var = inst.fmu.by_vr(vr, Ty::Real).unwrap().clone();
            if p == Pick::GetReal {
                (inst.call(MeCall::GetReal(&[vr], &mut [0.0])), true, format!("GetReal({})", var.name))
            } else {
                // Only inputs: what else may be set depends on the variable, not the state.
                let Some(input) = inst.fmu.inputs().first().map(|v| (v.vr, v.name.clone())) else {
                    return (inst.call(MeCall::SetReal(&[], &[])), true, "SetReal()".into());
                };
                let u = inst.fmu.sane_input(inst.fmu.var(&input.1), rng.below(100) as f64 * 0.01);
                (inst.call(MeCall::SetReal(&[input.0], &[u])), true, format!("SetReal({} = {u})", input.1))
            }
        }
        Pick::StateRoundTrip => {
            let mut state = std::ptr::null_mut();
            let s = inst.call(MeCall::GetState(&mut state));
            if s == OK {
                let set = inst.call(MeCall::SetState(state));
                let free = inst.call(MeCall::FreeState(&mut state));
                if set != OK || free != OK {
                    return (u32::MAX, true, format!("FMU state set {set} free {free}"));
                }
            }
            (s, true, "GetFMUState/Set/Free".into())
        }
        _ => {
            let call = match p {
                Pick::EnterInit => MeCall::EnterInit(0.0),
                Pick::ExitInit => MeCall::ExitInit,
                Pick::EnterEvent => MeCall::EnterEvent,
                Pick::EnterCont => MeCall::EnterCont,
                Pick::Terminate => MeCall::Terminate,
                _ => MeCall::Reset,
            };
            (inst.call(call), true, format!("{p:?}"))
        }
    }
}

fn random_sequences<V: ModelExchange>() {
    let calls = env_usize("CONFORMANCE_ME_CALLS", 20_000);
    let mut report = Vec::new();
    for fmu in &me_fmus::<V>() {
        let mut rng = Rng(random::DEFAULT_SEED ^ fmu.id().len() as u64);
        let mut inst = MeInstance::new(fmu, "random");
        let mut state = MeState::Instantiated;
        let mut history: Vec<String> = Vec::new();
        let mut counts = [0usize; 3];
        for k in 0..calls {
            // Seven times in eight a call the standard allows here, so that every state is visited.
            let allowed: Vec<Pick> =
                PICKS.into_iter().filter(|&p| V::me_rule(&pick_name::<V>(p), state) == Rule::Allowed).collect();
            let p = if rng.below(8) > 0 && !allowed.is_empty() {
                allowed[rng.below(allowed.len())]
            } else {
                PICKS[rng.below(PICKS.len())]
            };
            let rule = V::me_rule(&pick_name::<V>(p), state);
            let (s, valid, what) = random_call(&mut inst, &mut rng, p);
            let messages = inst.messages();
            history.push(format!("{what} in {state:?} -> {s}"));
            if history.len() > 8 {
                history.remove(0);
            }
            let fail = |why: String| -> String {
                format!("{} {} call {k}: {why}\n  last calls: {}", V::VERSION, fmu.id(), history.join("; "))
            };
            assert_ne!(s, u32::MAX, "{}", fail(what.clone()));
            // Arguments that are wrong make an allowed call an Error (and say why).
            let expected = if valid { rule } else { Rule::Either };
            if let Err(e) = satisfies(expected, s, &messages) {
                report.push(fail(e));
                break;
            }
            if !valid && rule == Rule::Allowed && s != ERROR {
                report.push(fail(format!("invalid arguments accepted: {s}")));
                break;
            }
            counts[(s == ERROR) as usize] += 1;
            if s == ERROR {
                // A refused call: the version's rule; a model failure (FMI 2.0) leads to Error.
                state = if messages.contains("illegal call sequence") || V::ME_AFTER_FAILURE == MeState::Terminated {
                    V::me_after_refusal(state)
                } else if matches!(p, Pick::Update | Pick::GetX | Pick::GetDx | Pick::GetZ) && valid {
                    V::ME_AFTER_FAILURE
                } else {
                    state
                };
            } else if s < ERROR {
                state = next_state(p, state);
            }
            if state == MeState::ContinuousTimeMode {
                counts[2] += 1;
            }
        }
        if let Err(e) = inst.verify(state) {
            report.push(format!("{} {}: the model says {state:?}, but {e}", V::VERSION, fmu.id()));
        }
        eprintln!(
            "{} {}: {calls} random ME calls, {} answered, {} refused, {} in Continuous-Time Mode",
            V::VERSION,
            fmu.id(),
            counts[0],
            counts[1],
            counts[2]
        );
        assert!(counts[2] > calls / 50, "{}: Continuous-Time Mode hardly visited: {counts:?}", fmu.id());
    }
    assert!(report.is_empty(), "{}", report.join("\n"));
}

/// An instance in Continuous-Time Mode at t = 0 with its states.
fn continuous<'a, V: ModelExchange>(fmu: &'a V) -> MeInstance<'a, V> {
    let mut inst = MeInstance::new(fmu, "values");
    inst.drive(MeState::ContinuousTimeMode);
    inst.messages();
    inst
}

fn bad_values<V: ModelExchange>() {
    for fmu in &me_fmus::<V>() {
        let id = fmu.id();
        let fresh = || continuous(fmu);
        let inst = fresh();
        let (nx, nz) = (inst.nx, inst.nz);
        let (s, x0) = inst.x();
        assert_eq!(s, OK);
        // NaN and inf states, one at a time: refused naming the state, nothing changed.
        for i in 0..nx {
            for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
                let inst = fresh();
                let mut x = x0.clone();
                x[i] = bad;
                assert_eq!(inst.call(MeCall::SetX(x.as_ptr(), nx)), ERROR, "{id}: x[{i}] = {bad}");
                assert!(inst.messages().contains("not finite"), "{id}: x[{i}] = {bad}");
                if V::ME_AFTER_FAILURE == MeState::Error {
                    assert_eq!(bits(&inst.x().1), bits(&x0), "{id}: the states changed at a refused x[{i}] = {bad}");
                }
            }
        }
        // Wrong lengths: refused, naming the count; the output untouched.
        type Vector = fn(*mut f64, usize) -> MeCall<'static>;
        let vectors: [(&str, Vector, usize); 4] = [
            ("GetX", MeCall::GetX, nx),
            ("GetDx", MeCall::GetDx, nx),
            ("GetNominals", MeCall::GetNominals, nx),
            ("GetZ", MeCall::GetZ, nz),
        ];
        for (name, call, n) in vectors {
            for wrong in [n + 1, n.wrapping_sub(1), 1000] {
                if wrong == n || wrong == usize::MAX {
                    continue;
                }
                let inst = fresh();
                let mut out = vec![-7.0; wrong.max(1)];
                assert_eq!(inst.call(call(out.as_mut_ptr(), wrong)), ERROR, "{id}: {name} with n = {wrong}");
                let m = inst.messages();
                assert!(m.contains(&format!("{wrong}, but this FMU has {n}")), "{id}: {name} n = {wrong}: {m}");
                assert!(out.iter().all(|&v| v == -7.0), "{id}: {name} wrote into a refused call's array");
            }
            if n > 0 {
                // NULL with n > 0.
                let inst = fresh();
                assert_eq!(inst.call(call(std::ptr::null_mut(), n)), ERROR, "{id}: {name}(NULL, {n})");
                assert!(inst.messages().contains("NULL"), "{id}: {name}(NULL)");
            }
        }
        let inst = fresh();
        assert_eq!(inst.call(MeCall::SetX(x0.as_ptr(), nx + 1)), ERROR, "{id}: SetX n + 1");
        if nx > 0 {
            assert_eq!(inst.call(MeCall::SetX(std::ptr::null(), nx)), ERROR, "{id}: SetX NULL");
        }
        // NaN and inf times.
        for t in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let inst = fresh();
            assert_eq!(inst.call(MeCall::SetTime(t)), ERROR, "{id}: SetTime({t})");
            assert!(inst.messages().contains("not finite"), "{id}: SetTime({t})");
        }
        // NULL out-arguments of the event update and CompletedIntegratorStep: refused, state kept.
        let inst = fresh();
        assert_eq!(inst.call(MeCall::Completed(None)), ERROR, "{id}: CompletedIntegratorStep(NULL)");
        if V::ME_AFTER_FAILURE == MeState::Error {
            assert_eq!(inst.completed(), OK, "{id}: Continuous-Time Mode after a refused call");
        }
        let mut ev = MeInstance::new(fmu, "event");
        ev.drive(MeState::EventMode);
        assert_eq!(ev.call(MeCall::Update(None)), ERROR, "{id}: the event update with NULL out-arguments");
        assert!(ev.messages().contains("NULL"), "{id}: the event update(NULL)");
        // Time going backwards in Continuous-Time Mode (a variable-step integrator retries a
        // rejected step from an earlier time): the derivatives at (t1, x1) are the same
        // after a visit to t2 > t1 as before, bit for bit.
        let inst = fresh();
        let at = |t: f64, x: &[f64]| {
            assert_eq!(inst.call(MeCall::SetTime(t)), OK, "{id}: SetTime({t})");
            assert_eq!(inst.call(MeCall::SetX(x.as_ptr(), nx)), OK);
            let (s, dx) = inst.dx();
            assert_eq!(s, OK, "{id}: derivatives at {t}: {}", inst.messages());
            dx
        };
        let x1: Vec<f64> = x0.iter().map(|v| v + 0.25).collect();
        let x2: Vec<f64> = x0.iter().map(|v| v + 2.0).collect();
        let first = at(1e-3, &x1);
        assert_eq!(first.len(), nx);
        at(4e-3, &x2);
        assert_eq!(bits(&at(1e-3, &x1)), bits(&first), "{id}: the derivatives at t = 1 ms after a visit to 4 ms");
        assert!(first.iter().all(|v| v.is_finite()));
        // A NaN input refused at the event update, naming the input.
        if let Some(input) = fmu.inputs().first().map(|v| (v.vr, v.name.clone())) {
            let mut ev = MeInstance::new(fmu, "nan-input");
            ev.drive(MeState::EventMode);
            assert_eq!(ev.call(MeCall::SetReal(&[input.0], &[f64::NAN])), OK, "{id}: setting an input to NaN");
            assert_eq!(ev.update().0, ERROR, "{id}: the event update at {} = NaN", input.1);
            let m = ev.messages();
            assert!(m.contains(&input.1), "{id}: the refusal names the input {}: {m}", input.1);
            assert!(ev.verify(V::ME_AFTER_FAILURE).is_ok(), "{id}: after the failure");
        }
        // A freed ME handle: every call refused (conformance_memory checks this under valgrind).
        let mut gone = fresh();
        let c = gone.c;
        fmu.free_me(c);
        gone.c = std::ptr::null_mut();
        for call in [MeCall::EnterEvent, MeCall::SetTime(0.0), MeCall::Completed(Some(&mut (false, false)))] {
            assert_eq!(fmu.me_call(c, call), ERROR, "{id}: a call on a freed ME handle");
        }
        fmu.free_me(c);
    }
}

/// The counts the FMU answers (FMI 3.0: fmi3GetNumberOf...) and the nominals are those the
/// modelDescription.xml declares; both versions' descriptions agree.
fn counts_match_the_model_description<V: ModelExchange>() {
    for fmu in &me_fmus::<V>() {
        let inst = MeInstance::new(fmu, "counts");
        let (s, nominals) = inst.vector(MeCall::GetNominals, inst.nx);
        assert_eq!(s, OK, "{}: nominals in Instantiated", fmu.id());
        assert!(nominals.iter().all(|v| v.is_finite() && *v > 0.0), "{}: nominals {nominals:?}", fmu.id());
        let fmi2 = Fmu::load(fmu.id());
        assert_eq!(
            ModelExchange::declared_counts(&fmi2),
            (inst.nx, inst.nz),
            "{}: FMI 2.0 and {} counts",
            fmu.id(),
            V::VERSION
        );
    }
}

for_each_version!(matrix, random_sequences, bad_values, counts_match_the_model_description);

//! The paper's closed loop (scenario (c), 0.9 s) under our co-simulation master, through the FMI
//! C ABI of the packaged FMUs, against the same models stepped in-process without FFI, at the
//! default of the scenario file (h = 5e-5 s, order 2, the Platform's hybrid integrator at
//! event_step 2e-5 s: the cheapest setting within 1 % of the converged reference, issue 23), at
//! the held h = 1e-5 s run with the leapfrog (the old held default) and at the previous default
//! (h = 1e-5 s, order 2, leapfrog). Needs `cargo fmus` first. Reports wall time per simulated
//! second and the overhead of FFI plus master over the in-process run.

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use microrobot::master::ssd::Value;
use microrobot::master::{ssd::Scenario, system::System};
use microrobot_models::closed_loop::{ClosedLoop, ClosedLoopConfig};
use microrobot_models::feedforward::scenario_c_platform;
use microrobot_models::platform::PlatformParams;
use std::path::Path;
use std::time::{Duration, Instant};

const STOP: f64 = 0.9;
/// The chosen setting: that of scenarios/fig10_closed_loop (checked).
const H: f64 = 5e-5;
const ORDER: u32 = 2;
const EVENT_STEP: f64 = 2e-5;
/// The settings measured (step, order, Platform event_step; 0 = leapfrog): the default, the old
/// held run, the previous default.
const SETTINGS: [(f64, u32, f64); 3] = [(H, ORDER, EVENT_STEP), (1e-5, 0, 0.0), (1e-5, ORDER, 0.0)];

fn scenario() -> Scenario {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let fmus = root.join("out/fmus");
    assert!(fmus.join("Platform.fmu").exists(), "run `cargo fmus` first");
    let s = Scenario::open(&root.join("scenarios/fig10_closed_loop"), Some(&fmus)).expect("scenario (c) loads");
    assert_eq!((s.spec.experiment.step, s.spec.experiment.interpolation), (Some(H), Some(ORDER)), "the ssd's default");
    assert_eq!(event_step_of(&s), Some(EVENT_STEP), "the ssd's Platform event_step");
    s
}

fn event_step_of(s: &Scenario) -> Option<f64> {
    let platform = s.spec.components.iter().position(|c| c.name == "Platform")?;
    s.spec.parameters.iter().find(|p| p.component == platform && p.variable == "event_step").and_then(|p| {
        match p.value {
            Value::Real(v) => Some(v),
            _ => None,
        }
    })
}

/// A loaded system with interpolation `order` and the Platform's event_step `event_step` (not
/// yet initialized).
fn load(scenario: &Scenario, order: u32, event_step: f64) -> System {
    let mut spec = scenario.spec.clone();
    for p in &mut spec.parameters {
        if p.variable == "event_step" {
            p.value = Value::Real(event_step);
        }
    }
    let mut s = System::load_spec(&spec).expect("loads");
    s.set_interpolation(order).expect("interpolation");
    s
}

fn master_run(system: &mut System, h: f64) {
    system.initialize().expect("initializes");
    system.run_with_step(STOP, h).expect("runs");
}

fn in_process_run(h: f64, order: u32, event_step: f64) {
    let platform = PlatformParams { event_step, ..scenario_c_platform() };
    let config = ClosedLoopConfig { h, interpolation: order, platform, ..ClosedLoopConfig::default() };
    let mut cl = ClosedLoop::new(config).expect("default config is valid");
    let steps = (STOP / h).round() as u64;
    for _ in 0..steps {
        std::hint::black_box(cl.step());
    }
}

/// Wall time of one master run (initialize and step; loading excluded).
fn time_master(scenario: &Scenario, h: f64, order: u32, event_step: f64) -> Duration {
    let mut s = load(scenario, order, event_step);
    let t = Instant::now();
    master_run(&mut s, h);
    t.elapsed()
}

fn time_in_process(h: f64, order: u32, event_step: f64) -> Duration {
    let t = Instant::now();
    in_process_run(h, order, event_step);
    t.elapsed()
}

fn median(mut v: Vec<Duration>) -> Duration {
    v.sort();
    v[v.len() / 2]
}

fn bench(c: &mut Criterion) {
    let scenario = scenario();
    let mut group = c.benchmark_group("closed_loop_0.9s");
    group.sample_size(10).measurement_time(Duration::from_secs(8));
    for (h, order, event_step) in SETTINGS {
        group.bench_function(format!("master_ffi h={h:e} interpolation={order} event_step={event_step:e}"), |b| {
            // The system is returned so that criterion drops it (freeing the instances, deleting
            // the unpacked FMUs) outside the timed part.
            b.iter_batched(
                || load(&scenario, order, event_step),
                |mut s| {
                    master_run(&mut s, h);
                    s
                },
                BatchSize::PerIteration,
            )
        });
        group.bench_function(format!("in_process h={h:e} interpolation={order} event_step={event_step:e}"), |b| {
            b.iter(|| in_process_run(h, order, event_step))
        });
    }
    group.finish();

    // The report: runs of the two alternate, so a busy machine slows both alike; medians.
    const ROUNDS: usize = 9;
    for (h, order, event_step) in SETTINGS {
        let (mut master, mut inproc) = (Vec::new(), Vec::new());
        for _ in 0..ROUNDS {
            master.push(time_master(&scenario, h, order, event_step));
            inproc.push(time_in_process(h, order, event_step));
        }
        let (best_master, best_inproc) = (*master.iter().min().unwrap(), *inproc.iter().min().unwrap());
        let (master, inproc) = (median(master), median(inproc));
        let per_s = |d: Duration| d.as_secs_f64() / STOP;
        let ratio = |m: Duration, i: Duration| m.as_secs_f64() / i.as_secs_f64();
        println!(
            "closed loop, 0.9 s at h = {h:e} s, interpolation {order}, event_step {event_step:e} s, median of {ROUNDS} alternating runs: \
             master+FFI {:.4} s per simulated second, in-process {:.4} s per simulated second, \
             ratio {:.3} (best runs: {:.4} and {:.4}, ratio {:.3})",
            per_s(master),
            per_s(inproc),
            ratio(master, inproc),
            per_s(best_master),
            per_s(best_inproc),
            ratio(best_master, best_inproc),
        );
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);

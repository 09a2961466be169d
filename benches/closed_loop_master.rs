//! The paper's closed loop (scenario (c): 0.9 s at h = 1e-5 s) under our co-simulation master,
//! through the FMI C ABI of the packaged FMUs, against the same models stepped in-process
//! without FFI. Needs `cargo fmus` first. Reports wall time per simulated second and the
//! overhead of FFI plus master over the in-process run.

use criterion::{criterion_group, criterion_main, BatchSize, Criterion};
use microrobot::master::{ssd::Scenario, system::System};
use microrobot_models::closed_loop::{ClosedLoop, ClosedLoopConfig};
use std::path::Path;
use std::time::{Duration, Instant};

const STOP: f64 = 0.9;
const H: f64 = 1e-5;

fn scenario() -> Scenario {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let fmus = root.join("out/fmus");
    assert!(fmus.join("Platform.fmu").exists(), "run `cargo fmus` first");
    Scenario::open(&root.join("scenarios/fig10_closed_loop"), Some(&fmus)).expect("scenario (c) loads")
}

fn master_run(system: &mut System) {
    system.initialize().expect("initializes");
    system.run_with_step(STOP, H).expect("runs");
}

fn in_process_run() {
    let mut cl = ClosedLoop::new(ClosedLoopConfig::default()).expect("default config is valid");
    let steps = (STOP / H).round() as u64;
    for _ in 0..steps {
        std::hint::black_box(cl.step());
    }
}

fn time_it(mut run: impl FnMut() -> Duration, n: u32) -> Duration {
    let mut best = Duration::MAX;
    for _ in 0..n {
        best = best.min(run());
    }
    best
}

fn bench(c: &mut Criterion) {
    let scenario = scenario();
    let mut group = c.benchmark_group("closed_loop_0.9s");
    group.sample_size(10).measurement_time(Duration::from_secs(8));
    group.bench_function("master_ffi", |b| {
        b.iter_batched(|| System::load(&scenario).expect("loads"), |mut s| master_run(&mut s), BatchSize::PerIteration)
    });
    group.bench_function("in_process", |b| b.iter(in_process_run));
    group.finish();

    // A plain summary (best of 5) for the report.
    let master = time_it(
        || {
            let mut s = System::load(&scenario).expect("loads");
            let t = Instant::now();
            master_run(&mut s);
            t.elapsed()
        },
        5,
    );
    let inproc = time_it(
        || {
            let t = Instant::now();
            in_process_run();
            t.elapsed()
        },
        5,
    );
    let per_s = |d: Duration| d.as_secs_f64() / STOP;
    println!(
        "closed loop, 0.9 s at h = 1e-5 s (best of 5): master+FFI {:.3} s per simulated second, in-process {:.3} s per simulated second, overhead {:+.0} %",
        per_s(master),
        per_s(inproc),
        (master.as_secs_f64() / inproc.as_secs_f64() - 1.0) * 100.0
    );
}

criterion_group!(benches, bench);
criterion_main!(benches);

//! Cost of the in-process closed loop (`closed_loop::ClosedLoop`, scenario (c) defaults):
//! 0.9 s simulated at h = 1e-5 s per iteration. Reports the wall time per simulated second too.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use microrobot_models::closed_loop::{summary, ClosedLoop, ClosedLoopConfig};

const STOP: f64 = 0.9;

fn bench_closed_loop(c: &mut Criterion) {
    let config = ClosedLoopConfig::default();
    assert_eq!(config.h, 1e-5);
    let mut group = c.benchmark_group("closed_loop");
    group.bench_function("scenario (c), 0.9 s simulated, h = 1e-5 s", |b| {
        b.iter(|| {
            let mut cl = ClosedLoop::new(black_box(config.clone())).unwrap();
            // Keep every 100th sample: the bench times the physics, not a 9 MB vector.
            black_box(cl.run_every(STOP, 100))
        })
    });
    group.finish();
    // The derived figure: wall time per simulated second (median of a few full runs).
    let mut times: Vec<f64> = (0..5)
        .map(|_| {
            let t = std::time::Instant::now();
            let mut cl = ClosedLoop::new(config.clone()).unwrap();
            let s = cl.run(STOP);
            black_box(summary(&s));
            t.elapsed().as_secs_f64()
        })
        .collect();
    times.sort_by(f64::total_cmp);
    let median = times[times.len() / 2];
    println!(
        "closed loop: {:.1} ms per 0.9 s run (all samples kept), {:.1} ms wall per simulated second, \
         {:.2} us per communication step",
        median * 1e3,
        median / STOP * 1e3,
        median / (STOP / config.h) * 1e6
    );
}

criterion_group!(benches, bench_closed_loop);
criterion_main!(benches);

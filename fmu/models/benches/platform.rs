//! Cost of the platform plant per internal sub-step and per simulated second, default settings.
//! Loads are precomputed (eq 2 via `Motor::forces`) so only the plant is timed.

use criterion::{black_box, criterion_group, criterion_main, Criterion};
use microrobot_models::characterise::PrescribedDrive;
use microrobot_models::platform::{ActuatorLoads, Platform, PlatformParams};

/// Communication step of the benchmark, s.
const H: f64 = 1e-5;
/// Simulated time per iteration, s.
const SPAN: f64 = 1e-3;

fn loads_for(params: &PlatformParams, omega: f64) -> Vec<ActuatorLoads> {
    let mut drive = PrescribedDrive::translation(params, omega);
    let n = (SPAN / H).round() as usize;
    (0..n).map(|k| drive.loads((k as f64 + 0.5) * H)).collect()
}

fn bench_case(c: &mut Criterion, name: &str, omega: f64) {
    let params = PlatformParams::default();
    let loads = loads_for(&params, omega);
    let mut platform = Platform::new(params.clone()).unwrap();
    // Settle into the steady creep (or the stuck state) first.
    for _ in 0..20 {
        for l in &loads {
            platform.advance(l, H);
        }
    }
    let steps_per_span = (SPAN / params.solver_step).round();
    let mut group = c.benchmark_group(name);
    group.bench_function("1 ms simulated", |b| {
        b.iter(|| {
            for l in &loads {
                black_box(platform.advance(black_box(l), H));
            }
        })
    });
    group.finish();
    // Criterion reports time per 1 ms of simulated motion; print the derived figures too.
    let t = std::time::Instant::now();
    let reps = 200;
    for _ in 0..reps {
        for l in &loads {
            black_box(platform.advance(black_box(l), H));
        }
    }
    let per_span = t.elapsed().as_secs_f64() / reps as f64;
    println!(
        "{name}: {:.1} ns per internal step (solver_step {:e} s), {:.4} s wall per simulated second",
        per_span / steps_per_span * 1e9,
        params.solver_step,
        per_span / SPAN
    );
}

fn translation_1200(c: &mut Criterion) {
    bench_case(c, "translation_1200_rad_s", 1200.0);
}

fn all_stuck_700(c: &mut Criterion) {
    bench_case(c, "all_stuck_700_rad_s", 700.0);
}

criterion_group!(benches, translation_1200, all_stuck_700);
criterion_main!(benches);

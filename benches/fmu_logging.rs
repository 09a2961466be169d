//! Cost of one VibrationMotor fmi2DoStep through the C ABI of the packaged FMU, with the
//! instance made by fmi2Instantiate(loggingOn = fmi2False) and (loggingOn = fmi2True), as
//! importers built on FMI Library do (issue 13 item 5). Needs `cargo fmus` first.
//!
//! `cargo bench --bench fmu_logging` (criterion, ns per doStep), or for instruction counts
//! that repeat exactly: `FMU_LOGGING_STEPS=100000 valgrind --tool=callgrind
//! target/release/deps/fmu_logging-<hash> --callgrind` (the run then only steps, no criterion).

#[path = "../tests/common/mod.rs"]
mod common;

use common::{Api, Fmu, Instance, Sim, Variables, OK};
use criterion::{criterion_group, Criterion};
use std::time::{Duration, Instant};

/// An initialised VibrationMotor driven at 3 V, ready to step.
fn motor(fmu: &Fmu, logging_on: bool) -> Instance<'_> {
    let mut inst = Instance::with_logging(fmu, "bench", logging_on);
    inst.init_with(&[(fmu.var("V_s").vr, 3.0)]);
    inst.clear_log();
    inst
}

/// `n` doSteps of `h`; the logger's entries (if any) are dropped afterwards, outside the timing.
fn steps(inst: &mut Instance, n: u64, h: f64) -> Duration {
    let t0 = Instant::now();
    for _ in 0..n {
        let t = inst.t;
        let s = inst.do_step(t, h);
        assert_eq!(s, OK);
    }
    let d = t0.elapsed();
    inst.clear_log();
    d
}

fn bench(c: &mut Criterion) {
    let fmu = Fmu::load("VibrationMotor");
    let h = 1e-5;
    let mut group = c.benchmark_group("VibrationMotor_doStep");
    group.measurement_time(Duration::from_secs(4));
    for logging_on in [false, true] {
        let mut inst = motor(&fmu, logging_on);
        group.bench_function(format!("loggingOn={logging_on}"), |b| {
            b.iter_custom(|iters| {
                // Chunks keep the log of an FMU that traces every call from growing without bound.
                let mut d = Duration::ZERO;
                let mut left = iters;
                while left > 0 {
                    let n = left.min(10_000);
                    d += steps(&mut inst, n, h);
                    left -= n;
                }
                d
            })
        });
        let t = inst.t;
        assert_eq!(inst.do_step(t, h), OK);
        eprintln!("loggingOn={logging_on}: {} log message(s) in one doStep", inst.take_log().len());
    }
    group.finish();
}

criterion_group!(benches, bench);

fn main() {
    if std::env::args().any(|a| a == "--callgrind") {
        // A fixed number of steps per instance, for callgrind: instructions per doStep =
        // (Ir of the run with N steps - Ir with 0 steps) / N.
        let n = std::env::var("FMU_LOGGING_STEPS").ok().and_then(|s| s.parse().ok()).unwrap_or(100_000u64);
        let on = std::env::var("FMU_LOGGING_ON").map(|s| s == "1").unwrap_or(false);
        let fmu = Fmu::load("VibrationMotor");
        let mut inst = motor(&fmu, on);
        let mut left = n;
        while left > 0 {
            let k = left.min(10_000);
            steps(&mut inst, k, 1e-5);
            left -= k;
        }
        return;
    }
    benches();
    Criterion::default().configure_from_args().final_summary();
}

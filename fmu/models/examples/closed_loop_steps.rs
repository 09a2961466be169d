//! Steps the in-process closed loop (scenario (c) defaults) for a given simulated time, for
//! profilers: `valgrind --tool=callgrind target/release/examples/closed_loop_steps 0.9`.

use microrobot_models::closed_loop::{ClosedLoop, ClosedLoopConfig};

fn main() {
    let stop: f64 = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(0.9);
    let mut cl = ClosedLoop::new(ClosedLoopConfig::default()).expect("the default config is valid");
    let steps = (stop / cl.config.h).round() as u64;
    let mut last = Default::default();
    for _ in 0..steps {
        last = std::hint::black_box(cl.step());
    }
    eprintln!("{steps} steps, last sample {last:?}");
}

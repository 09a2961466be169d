//! Conformance 4: 8 instances stepped in 8 threads give results bit-identical to sequential
//! runs of the same inputs, for every FMU.

mod common;

use common::*;

const THREADS: usize = 8;
const STEPS: usize = 2000;

fn run(fmu: &Fmu, i: usize) -> Vec<u64> {
    let mut inst = Instance::new(fmu, &format!("thread{i}"));
    inst.init();
    let h = fmu.step_size() * (1.0 + 0.1 * i as f64);
    let mut rec = run_steps(&mut inst, 0, STEPS, h, i as f64 * 0.7);
    rec.extend(inst.snapshot_bytes().iter().map(|b| *b as u64));
    rec
}

#[test]
fn eight_threads_match_sequential_runs_bit_for_bit() {
    let _t = Timer::start("threads");
    for fmu in Fmu::all() {
        let sequential: Vec<Vec<u64>> = (0..THREADS).map(|i| run(&fmu, i)).collect();
        let shared = &fmu;
        let parallel: Vec<Vec<u64>> = std::thread::scope(|s| {
            let handles: Vec<_> = (0..THREADS).map(|i| s.spawn(move || run(shared, i))).collect();
            handles.into_iter().map(|h| h.join().unwrap()).collect()
        });
        for i in 0..THREADS {
            assert_eq!(parallel[i], sequential[i], "{}: thread {i} differs from its sequential run", fmu.id);
        }
        // The runs differ from one another: the check compares something.
        assert_ne!(sequential[0], sequential[1], "{}: different inputs gave identical runs", fmu.id);
        println!("{}: {THREADS} threads x {STEPS} steps bit-identical to sequential", fmu.id);
    }
}

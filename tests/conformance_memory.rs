//! Conformance 3: memory. Cycles of instantiate -> initialise -> step -> free, with FMU state
//! get (new and reusing), serialize, deserialize and free, calls on the freed handle, through the FMI 2.0 and the FMI 3.0
//! API, run under valgrind memcheck on this very test binary (re-executed with
//! CONFORMANCE_MEMORY_CHILD set): no memory error and 0 bytes definitely lost. CI runs
//! CONFORMANCE_VALGRIND_CYCLES (default 500) cycles per FMU and version (the FMI 2 suite alone ran
//! 1000 per FMU: the same time);
//! `scripts/conformance.sh` runs 10000.

mod common;

use common::fmi3::Fmu3;
use common::*;
use std::ptr::null_mut;

const CHILD: &str = "CONFORMANCE_MEMORY_CHILD";

fn cycle<F: Api>(fmu: &F, k: usize) {
    let mut inst = fmu.instance("mem");
    inst.init();
    let h = fmu.step_size();
    inst.step(h);
    inst.step(h);
    inst.reals(&fmu.output_vrs());
    // FMU states: new, reused, serialized, deserialized, freed; one left to FreeInstance.
    let mut a = null_mut();
    assert_eq!(inst.get_fmu_state(&mut a), OK);
    inst.step(h);
    let kept = a;
    assert_eq!(inst.get_fmu_state(&mut a), OK);
    assert_eq!(a, kept);
    let bytes = inst.serialize(a).unwrap();
    let mut b = null_mut();
    assert_eq!(inst.deserialize(&bytes, &mut b), OK);
    assert_eq!(inst.deserialize(&bytes, &mut a), OK);
    assert_eq!(inst.set_fmu_state(b), OK);
    assert_eq!(inst.free_fmu_state(&mut a), OK);
    if k.is_multiple_of(2) {
        assert_eq!(inst.free_fmu_state(&mut b), OK);
    }
    assert_eq!(inst.terminate(), OK);
    // Refused calls allocate nothing that stays.
    assert_eq!(inst.set_debug_logging(true, &["nope"]), ERROR);
    assert_eq!(inst.deserialize(&bytes[..bytes.len() / 2], &mut null_mut()), ERROR);
    // A freed handle is refused without reading freed memory (valgrind reports any such read).
    let statuses = inst.calls_after_free();
    assert!(statuses.iter().all(|&s| s == ERROR), "{} {}: calls on a freed handle: {statuses:?}", F::VERSION, fmu.id());
    // And an instantiation refused.
    assert!(
        fmu.refused_instantiation_is_null(),
        "{} {}: a bad instantiation returned an instance",
        F::VERSION,
        fmu.id()
    );
}

fn cycles<F: Api>(n: usize) -> usize {
    let fmus = F::all();
    for fmu in &fmus {
        for k in 0..n {
            cycle(fmu, k);
        }
    }
    fmus.len()
}

#[test]
fn memory_cycle_driver() {
    let Ok(n) = std::env::var(CHILD) else {
        // In-process: a short run, so the driver itself is tested.
        cycles::<Fmu>(50);
        cycles::<Fmu3>(50);
        return;
    };
    let n: usize = n.parse().unwrap();
    let fmus = cycles::<Fmu>(n) + cycles::<Fmu3>(n);
    raw_write(1, &format!("<<CYCLES {fmus} x {n}>>"));
    std::process::exit(0);
}

fn number_after(text: &str, key: &str) -> Option<u64> {
    let at = text.find(key)? + key.len();
    let digits: String = text[at..].trim_start().chars().take_while(|c| c.is_ascii_digit() || *c == ',').collect();
    digits.replace(',', "").parse().ok()
}

#[test]
fn valgrind_memcheck_finds_no_leak_and_no_error() {
    let cycles = env_usize("CONFORMANCE_VALGRIND_CYCLES", 500);
    let valgrind = std::path::Path::new("/usr/bin/valgrind");
    assert!(valgrind.exists(), "valgrind is not installed: apt-get install -y valgrind");
    let _t = Timer::start(&format!("valgrind, {cycles} cycles per FMU and FMI version"));
    let log = tempfile::NamedTempFile::new().unwrap();
    let exe = std::env::current_exe().unwrap();
    let out = std::process::Command::new(valgrind)
        .args([
            "--tool=memcheck",
            "--leak-check=full",
            "--errors-for-leak-kinds=definite",
            "--error-exitcode=99",
            "--show-leak-kinds=definite",
        ])
        .arg(format!("--log-file={}", log.path().display()))
        .arg(&exe)
        .args(["memory_cycle_driver", "--exact", "--nocapture", "--test-threads=1"])
        .env(CHILD, cycles.to_string())
        .output()
        .unwrap();
    let report = std::fs::read_to_string(log.path()).unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let done = between(&stdout, "<<CYCLES ", ">>").map(str::to_string);
    let lost = number_after(&report, "definitely lost:").unwrap_or(0);
    let errors = number_after(&report, "ERROR SUMMARY:");
    println!(
        "valgrind: {} cycles ((FMUs x FMI versions) x cycles), definitely lost {lost} bytes, error summary {errors:?}",
        done.as_deref().unwrap_or("?")
    );
    assert!(done.is_some(), "the driver did not finish: {}\n{stdout}\n{report}", out.status);
    assert!(out.status.success(), "valgrind found errors ({}):\n{report}", out.status);
    assert_eq!(lost, 0, "{report}");
    assert_eq!(errors, Some(0), "{report}");
}

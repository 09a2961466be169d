//! Input interpolation in the master (issue 13): the derivatives each connection passes, the
//! hold step the ssd keeps for `--interpolation 0`, and the accuracy rule on scenario (b): at
//! h = 1e-4 s with interpolation it is no further from the fine step (5e-6 s, held) than
//! h = 1e-5 s held is. Needs `cargo fmus`.
#[path = "common/master.rs"]
mod common;
use common::*;
use microrobot::master::accuracy::{self, Case, Setting};
use microrobot::master::ssd::Value;
use microrobot::master::{api, Method, RunOptions, Scenario, System};

const SCENARIO_FMUS: &[&str] = &["SpeedController", "VibrationMotor", "Platform"];

fn open(case: Case) -> Scenario {
    accuracy::open(&root(), case, &fmu_dir(SCENARIO_FMUS)).unwrap()
}

/// The motors' loads and state reach the platform and the speed controllers with two
/// derivatives; order 1 passes one; a source without derivatives or a target that cannot
/// interpolate passes none.
#[test]
fn each_connection_passes_the_derivatives_both_ends_support() {
    let scenario = open(Case::OpenLoop);
    for order in [1, 2] {
        let mut system = System::load(&scenario).unwrap();
        system.set_interpolation(order).unwrap();
        let links = system.interpolated_connections();
        for want in ["MotorD.f_x -> Platform.", "MotorE.n_y -> Platform.", "MotorD.omega -> SpeedD.omega"] {
            let hit = links.iter().find(|l| l.starts_with(want)).unwrap_or_else(|| panic!("{want} in {links:?}"));
            assert!(hit.ends_with(&format!("(order {order})")), "{hit}");
        }
    }
    let mut system = System::load(&scenario).unwrap();
    system.set_interpolation(0).unwrap();
    assert!(system.interpolated_connections().is_empty());
    let e = system.set_interpolation(3).unwrap_err().to_string();
    assert!(e.contains("orders 0 to 2"), "{e}");
}

/// The scenario files default to interpolation; `--interpolation 0` goes back to the hold
/// step of the OSP annotation (the one libcosim uses) even where the master's own step is
/// longer, so today's runs are reproduced.
#[test]
fn interpolation_0_runs_at_the_hold_step_of_the_ssd() {
    let mut scenario = open(Case::OpenLoop);
    let exp = &scenario.spec.experiment;
    assert_eq!((exp.interpolation, exp.step, exp.hold_step), (Some(2), Some(5e-5), Some(1e-5)), "fig6_7's");
    scenario.spec.experiment.step = Some(1e-4); // as mr:Master stepSize="1e-4" would say
    let run = |interpolation| {
        let opts = RunOptions { stop: Some(0.01), interpolation, ..Default::default() };
        api::simulate(&scenario, &opts, &[]).unwrap()
    };
    let (default, held) = (run(None), run(Some(0)));
    assert_eq!((default.step, default.interpolation, default.steps), (1e-4, 2, 100));
    assert_eq!((held.step, held.interpolation, held.steps), (1e-5, 0, 1000));
}

/// The CI check of the default setting (issue 23): the scenarios' own (h = 5e-5 s, order 2, the
/// Platform's hybrid integrator at event_step 2e-5 s) within 1 % of each figure of a converged
/// reference (e_x(0.9 s): 0.05 um). (b) against its converged reference (h = 5e-7 s held, internal
/// step = h, 1.3 s); (c) against h = 2.5e-7 s held (7 s): its converged reference is at 6.25e-8 s
/// (30 s, `cargo microrobot accuracy`), from which 2.5e-7 s is 0.0006 %, 0.002 um and 0.32 % away.
#[test]
fn the_default_setting_is_within_1_percent_of_the_converged_reference() {
    for (case, reference_step) in [(Case::OpenLoop, Case::OpenLoop.reference_step()), (Case::ClosedLoop, 2.5e-7)] {
        let scenario = open(case);
        let (step, interpolation) =
            (scenario.spec.experiment.step.unwrap(), scenario.spec.experiment.interpolation.unwrap());
        assert_eq!((step, interpolation), (5e-5, 2), "{case:?}: the ssd's default");
        let reference = case.reference(&scenario, Method::GaussSeidel, reference_step).unwrap();
        let bound = case.bound(&reference);
        let default = case.figures(&scenario, Method::GaussSeidel, Setting { step, interpolation }).unwrap();
        let d = accuracy::distance(&default, &reference);
        println!("{case:?}: reference {reference:?}, default {default:?}, distance {d:?}, bound {bound:?}");
        assert!(accuracy::within(&d, &bound), "{case:?}: {d:?} beyond {bound:?}");
        // The test can fail: one RK4 step per communication step (event_step = h) is too coarse.
        let coarse = [("Platform.event_step".to_string(), Value::Real(5e-5))];
        let setting = Setting { step, interpolation };
        let coarse = case.figures_with(&scenario, Method::GaussSeidel, setting, &coarse).unwrap();
        let d = accuracy::distance(&coarse, &reference);
        assert!(!accuracy::within(&d, &bound), "{case:?}: event_step 5e-5 s {d:?} within {bound:?}");
    }
}

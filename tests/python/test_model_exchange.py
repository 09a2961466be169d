"""Model Exchange in FMPy (CVode): every FMU that offers Model Exchange runs its default
experiment and its reference input (crosscheck/<Id>/<Id>_in.csv, the documentation's
<Id>_in.csv), FMI 2.0 and 3.0, and agrees with the same FMU's Co-Simulation run at the fine
step (1e-5 s) within the bounds below, away from the instants where the reference input jumps
(there the two runs sample the jump on different sides)."""

import time
import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.util import read_csv

from fmu_helpers import FMU_DIR, REPO

# CVode's relative tolerance for the comparisons: the CS runs are RK4 or exact at 1e-5 s, so the
# ME runs are made accurate enough that what remains is the models' own difference.
RTOL = 1e-8
H = 1e-5

# Per FMU and signal: the largest |ME - CS| allowed, as a fraction of the signal's largest
# magnitude in the CS run, and why.
BOUNDS = {
    "VibrationMotor": {
        # RK4 at 1e-5 s on a 21.7 ms time constant, CVode at 1e-8: both far below 1e-5; the
        # Coulomb stick is located by the event in ME and by the sub-step in CS.
        "theta": 1e-5, "omega": 1e-5, "current": 1e-5,
        # sin(theta) of a theta that agrees to ~1e-5 rad (theta grows to ~300 rad).
        "f_x": 1e-4, "f_z": 1e-4, "n_y": 1e-4,
    },
    "SpeedController": {
        # Sliding along |V| = V_max: CS switches the integral once per step, ME holds it until
        # it is 1 mV inside the limit (RELEASE_BAND): 2 mV of 3.6 V. While it slides, CS's
        # saturation flag also alternates from step to step where ME's holds: the flags may
        # differ in up to 2 % of the samples (1.1 % with the reference input).
        "V_s": 1e-3, "V_unsaturated": 1e-3,
    },
    "PositionController": {
        # Eq (11) is algebraic in the inputs but for int(e_x) (k_ix = 1e8). CS's outputs at t come
        # from the inputs set at t - h (held over the step), ME's from those at t: e_x moves at
        # ~2e-5 m/s, so they differ by ~2e-10 m of 2e-6 (measured 1.0e-4), e_theta by ~2e-8 rad
        # of 1e-4 (2.0e-4). The integral: FMPy sets ME's inputs only at the output points while
        # CVode (CV_NORMAL) steps past them, up to (stop - start)/50, so ME integrates a ramp's
        # e_x late by a fraction of a step: 1.6e-10 m s of 1.9e-6 (8.5e-5, CS's own left sum is
        # 1e-11 off). In the references that is k_ix 1.6e-10 = 0.016 rad/s of 945 (1.8e-5), with
        # the feedthrough's lag k_x 2e-10 + k_theta 2e-8 ~ 7e-3 rad/s. omega_ff only changes at
        # the input's jump: the same value.
        "omega_ref_d": 5e-5, "omega_ref_e": 5e-5, "e_x": 2e-4, "e_theta": 5e-4, "omega_ff": 1e-12,
        "integral_e_x": 2e-4,
    },
    "TrajectoryGenerator": {
        # A function of time: the same value at every instant.
        "x_des": 1e-12, "v_des": 1e-12, "a_des": 1e-12, "theta_des": 1e-12, "blend_time": 1e-12,
    },
}


def offers_me(path):
    with zipfile.ZipFile(path) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    return root.find("ModelExchange") is not None


def me_fmus():
    out = []
    for version, folder in (("2.0", FMU_DIR), ("3.0", FMU_DIR / "fmi3")):
        for path in sorted(folder.glob("*.fmu")):
            if offers_me(path):
                out.append(pytest.param(path, id=f"{version}-{path.stem}"))
    return out


def reference_input(fmu_id):
    path = REPO / "crosscheck" / fmu_id / f"{fmu_id}_in.csv"
    return read_csv(str(path)) if path.is_file() else None


def jump_times(signals):
    """The instants where the input jumps (a time given twice in the CSV)."""
    if signals is None:
        return np.array([])
    t = signals["time"]
    return t[1:][np.diff(t) == 0]


def on_grid(me, times, name):
    """ME's values at the CS times: the last row at or before each (events give two rows)."""
    t = me["time"]
    idx = np.searchsorted(t, times, side="right") - 1
    return np.asarray(me[name], float)[np.clip(idx, 0, len(t) - 1)]


def run(path, kind, signals, **kw):
    start = time.perf_counter()
    result = simulate_fmu(str(path), fmi_type=kind, input=signals, output_interval=H, **kw)
    return result, time.perf_counter() - start


def test_every_fmu_offers_model_exchange_where_the_bounds_say():
    offered = sorted({p.values[0].stem for p in me_fmus()})
    assert offered == sorted(BOUNDS), "the FMUs with <ModelExchange> and the bounds here differ"


@pytest.mark.parametrize("path", me_fmus())
def test_default_experiment_runs_in_model_exchange(path):
    result, _ = run(path, "ModelExchange", None, relative_tolerance=RTOL)
    assert len(result) > 1
    for name in result.dtype.names:
        assert np.all(np.isfinite(np.asarray(result[name], float))), f"{path.stem}: {name}"


@pytest.mark.parametrize("path", me_fmus())
def test_reference_input_agrees_with_fine_co_simulation(path):
    fmu_id = path.stem
    signals = reference_input(fmu_id)
    # The bounded signals (locals such as a continuous state are not recorded by default).
    names = list(BOUNDS[fmu_id]) + (["saturated"] if fmu_id == "SpeedController" else [])
    me, t_me = run(path, "ModelExchange", signals, relative_tolerance=RTOL, output=names)
    cs, t_cs = run(path, "CoSimulation", signals, step_size=H, output=names)
    times = np.asarray(cs["time"])
    # Away from the input's jumps: two samples either side.
    away = np.ones(len(times), bool)
    for t in jump_times(signals):
        away &= np.abs(times - t) > 2.5 * H
    events = int(np.sum(np.diff(me["time"]) == 0))
    report = [f"{fmu_id}: ME {t_me:.2f} s, CS {t_cs:.2f} s, {events} events recorded"]
    for name, bound in BOUNDS[fmu_id].items():
        a, b = on_grid(me, times, name), np.asarray(cs[name], float)
        scale = max(np.max(np.abs(b)), 1e-300)
        worst = np.max(np.abs(a - b)[away]) / scale
        report.append(f"{name}: {worst:.2e} of {scale:.3g} (bound {bound:g})")
        assert worst <= bound, "; ".join(report)
    if "saturated" in me.dtype.names:
        differ = np.mean(on_grid(me, times, "saturated") != np.asarray(cs["saturated"], float))
        assert differ < 0.02, f"saturated differs in {differ:.1%} of the samples"
    print("; ".join(report))


@pytest.mark.parametrize("path", [p for p in me_fmus() if p.values[0].stem == "VibrationMotor"])
def test_motor_sticks_at_a_state_event_and_stays_stuck(path):
    """V_s = 1.2 V for 50 ms, then 0: friction stops the rotor at a state event (the friction
    indicator crossing zero), after which omega is exactly 0 and theta constant."""
    signals = np.array([(0.0, 1.2), (0.05, 1.2), (0.05, 0.0), (0.2, 0.0)],
                       dtype=[("time", "f8"), ("V_s", "f8")])
    me = simulate_fmu(str(path), fmi_type="ModelExchange", input=signals, stop_time=0.2,
                      output_interval=1e-3, relative_tolerance=RTOL)
    late = me["time"] > 0.15
    assert np.all(me["omega"][late] == 0.0), me["omega"][late]
    assert np.ptp(me["theta"][late]) == 0.0
    assert np.max(me["omega"]) > 1000.0


class CVodeSteps:
    """Counts CVode's internal steps over a run: FMPy restarts the solver (CVodeReInit, which
    zeroes the count) after every event, so the count is read after each call and summed."""

    def __init__(self):
        from ctypes import POINTER, byref, c_int, c_long, c_void_p
        import fmpy.sundials as sundials
        from fmpy.sundials.cvode import sundials_cvode
        self.sundials, self.total, self.last = sundials, 0, 0
        get = sundials_cvode.CVodeGetNumSteps
        get.argtypes, get.restype = [c_void_p, POINTER(c_long)], c_int
        counter = self

        def read(solver):
            n = c_long(0)
            get(solver.cvode_mem, byref(n))
            return n.value

        step, reset = sundials.CVodeSolver.step, sundials.CVodeSolver.reset

        def counted_step(solver, t, t_next):
            out = step(solver, t, t_next)
            counter.last = read(solver)
            return out

        def counted_reset(solver, time):
            counter.total += counter.last
            counter.last = 0
            return reset(solver, time)

        self.patched = {"step": counted_step, "reset": counted_reset}
        self.original = {"step": step, "reset": reset}

    def __enter__(self):
        for name, f in self.patched.items():
            setattr(self.sundials.CVodeSolver, name, f)
        return self

    def __exit__(self, *exc):
        for name, f in self.original.items():
            setattr(self.sundials.CVodeSolver, name, f)

    @property
    def steps(self):
        return self.total + self.last


def fmus_named(fmu_id):
    return [p for p in me_fmus() if p.values[0].stem == fmu_id]


@pytest.mark.parametrize("path", fmus_named("PositionController"))
def test_position_controller_reference_input_counts(path):
    """The reference input under ME: the state events (none with the default, equal theta gains:
    only FMPy's two input events at the input's jumps) and CVode's steps."""
    signals = reference_input("PositionController")
    with CVodeSteps() as counter:
        me = simulate_fmu(str(path), fmi_type="ModelExchange", input=signals, output_interval=H,
                          relative_tolerance=RTOL, output=["omega_ref_d"])
    t = np.asarray(me["time"])
    events = t[1:][np.diff(t) == 0]
    print(f"{path.parent.name}/{path.stem}: events at {events} s, {counter.steps} CVode steps")
    assert np.array_equal(events, jump_times(signals)), events
    # 1 s at FMPy's step limit of (stop - start)/50 is 50 steps; the ramps and the restarts need more.
    assert 50 <= counter.steps < 3000, counter.steps


@pytest.mark.parametrize("path", fmus_named("PositionController"))
def test_position_controller_theta_gain_switch_is_a_state_event(path):
    """Unequal theta gains (eq 11's k_theta_d/e for e_theta >= 0 and < 0): theta ramps through
    theta_des at t = 0.05 s, and ME locates the switch as one state event there; the references
    agree with a fine Co-Simulation run before and after."""
    start = {"k_theta_d_neg": 5e5, "k_theta_e_neg": -1e5}
    signals = np.array([(0.0, -1e-4, 1e-4), (0.1, 1e-4, 1e-4)],
                       dtype=[("time", "f8"), ("theta", "f8"), ("v_des", "f8")])
    with CVodeSteps() as counter:
        me = simulate_fmu(str(path), fmi_type="ModelExchange", input=signals, stop_time=0.1, output_interval=1e-4,
                          relative_tolerance=RTOL, start_values=start, record_events=True)
    # FMPy's Co-Simulation communicates at the output interval: 1e-6 s.
    cs = simulate_fmu(str(path), fmi_type="CoSimulation", input=signals, stop_time=0.1, output_interval=1e-6,
                      step_size=1e-6, start_values=start)
    t = np.asarray(me["time"])
    event_times = t[1:][np.diff(t) == 0]
    print(f"{path.parent.name}/{path.stem}: state events at {event_times}, {counter.steps} CVode steps")
    assert len(event_times) == 1 and abs(event_times[0] - 0.05) < 1e-9, event_times
    rows = np.concatenate([[True], np.diff(t) > 0])
    for name in ("omega_ref_d", "omega_ref_e"):
        a, b = np.asarray(me[name], float)[rows], on_grid(cs, t[rows], name)
        # CS lags by its 1e-6 s step: theta moves 2e-3 rad/s, the gains are <= 5e5: 1e-3 rad/s.
        assert np.max(np.abs(a - b)) < 2e-3, (name, np.max(np.abs(a - b)))
    # omega_ref_d = s_d |w_d| with s_d = -1 and |w_d| = ... - k_theta_d e_theta = ... + k_theta_d theta:
    # its slope in theta is -k_theta_d_pos = -2e5 before the switch (e_theta > 0), -5e5 after.
    theta = -1e-4 + 2e-3 * me["time"]
    before, after = me["time"] < 0.049, me["time"] > 0.051
    slope = lambda sel: np.polyfit(theta[sel], me["omega_ref_d"][sel], 1)[0]
    assert abs(slope(before) + 2e5) < 1.0 and abs(slope(after) + 5e5) < 1.0, (slope(before), slope(after))


@pytest.mark.parametrize("path", fmus_named("PositionController"))
def test_phase_law_branch_and_lock_are_state_events_where_the_law_says(path):
    """The phase law (law = 1) with psi = theta_d + theta_e falling at 200 rad/s and the robot at
    rest: psi_ref = psi_0 + psi_slope (omega_ff(0) - omega_psi_0) is constant, and the phase error
    gap = psi_ref - psi grows. State events: its branch at gap = pi + 0.1 rad (mod 2 pi, the
    documented overlap) and the lock at |gap - 2 pi k| = lock_tol (the cap of w_c at omega_hold
    on and off). Away from the overlap (where Co-Simulation has already wrapped and Delta is at
    the other limit) ME agrees with a 1e-6 s Co-Simulation within its step's lag: Delta moves at
    k_psi 200 = 1.2e4 rad/s per s, 0.012 rad/s in 1e-6 s."""
    start = {"law": 1.0, "feedforward_table": "feedforward_phase.csv"}
    signals = np.array([(0.0, 0.0, 0.0), (0.1, 0.0, -20.0)],
                       dtype=[("time", "f8"), ("theta_d", "f8"), ("theta_e", "f8")])
    names = ["omega_ref_d", "omega_ref_e", "omega_ff"]
    with CVodeSteps() as counter:
        me = simulate_fmu(str(path), fmi_type="ModelExchange", input=signals, stop_time=0.1, output_interval=1e-4,
                          relative_tolerance=RTOL, start_values=start, output=names)
    cs = simulate_fmu(str(path), fmi_type="CoSimulation", input=signals, stop_time=0.1, output_interval=1e-6,
                      step_size=1e-6, start_values=start, output=names)
    t = np.asarray(me["time"])
    events = t[1:][np.diff(t) == 0]
    psi_ref = 0.55 + np.clip(0.002 * (me["omega_ff"][0] - 980.0), -0.1, 0.1)
    gap = lambda time: psi_ref + 200.0 * time
    k = np.arange(0, 4)
    expected = np.sort(np.concatenate([(np.pi + 0.1 + 2 * np.pi * k - psi_ref) / 200.0,
                                       (2 * np.pi * (k + 1) - 0.1 - psi_ref) / 200.0,
                                       (2 * np.pi * (k + 1) + 0.1 - psi_ref) / 200.0]))
    expected = expected[expected < 0.1]
    print(f"{path.parent.name}/{path.stem}: events at {events}, {counter.steps} CVode steps")
    assert len(events) == len(expected) and np.max(np.abs(events - expected)) < 1e-8, (events, expected)
    rows = np.concatenate([[True], np.diff(t) > 0])
    wrapped = np.mod(gap(t[rows]), 2 * np.pi)
    away = ~((wrapped > np.pi - 1e-3) & (wrapped < np.pi + 0.1 + 1e-3))
    for e in events:
        away &= np.abs(t[rows] - e) > 2e-6
    assert np.sum(~away) > 0
    for name in ("omega_ref_d", "omega_ref_e"):
        a, b = np.asarray(me[name], float)[rows], on_grid(cs, t[rows], name)
        assert np.max(np.abs(a - b)[away]) < 0.03, (name, np.max(np.abs(a - b)[away]))
        # Inside the overlap ME still pushes the old way: Delta/2 = 75 rad/s from CS's.
        assert np.max(np.abs(a - b)[~away]) > 70.0, name


@pytest.mark.parametrize("path", fmus_named("SpeedController"))
def test_speed_controller_holding_its_speed_gives_no_event_storm(path):
    """omega == omega_ref within 1e-11 rad/s, the error's sign flipping every 0.1 ms, as when a
    loop holds its speed: not saturated, so the error's sign can change no mode and must give
    no event (1095 events here before error_indicator was held at 1 where it changes no mode)."""
    t = np.arange(0.0, 0.1 + 1e-9, 1e-4)
    flicker = 1e-11 * np.where(np.arange(len(t)) % 2 == 0, 1.0, -1.0)
    signals = np.array(list(zip(t, 1000.0 + flicker, np.full(len(t), 1000.0), 1000.0 * t)),
                       dtype=[("time", "f8"), ("omega_ref", "f8"), ("omega", "f8"), ("theta", "f8")])
    with CVodeSteps() as counter:
        me = simulate_fmu(str(path), fmi_type="ModelExchange", input=signals, stop_time=0.1, output_interval=1e-4,
                          relative_tolerance=RTOL, record_events=True, output=["saturated", "integral"])
    events = int(np.sum(np.diff(me["time"]) == 0))
    print(f"{path.parent.name}/{path.stem}: {events} events, {counter.steps} CVode steps")
    assert events == 0, events
    assert np.all(me["saturated"] == 0)
    # The integral stays within the flicker's amplitude times the time (1e-11 rad/s for 0.1 s).
    assert np.max(np.abs(me["integral"])) <= 1e-12


@pytest.mark.parametrize("path", fmus_named("PositionController") + fmus_named("SpeedController"))
def test_the_model_exchange_example_runs_as_written(path, tmp_path):
    """The documentation's Model Exchange example, run as a user runs it, beside the .fmu: it prints
    the state events, which must be the one the page describes."""
    import html
    import re
    import subprocess
    import sys
    with zipfile.ZipFile(path) as z:
        page = z.read("documentation/index.html").decode()
    examples = re.findall(r'<pre class="fmpy-me-example">(.*?)</pre>', page, re.S)
    assert len(examples) == 1, path
    (tmp_path / path.name).symlink_to(path.resolve())
    script = tmp_path / "example.py"
    script.write_text(html.unescape(examples[0]))
    run = subprocess.run([sys.executable, script.name], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr
    events = re.search(r"state events at \[([^\]]*)\]", run.stdout)
    assert events and len(events.group(1).split()) == 1, run.stdout
    print(run.stdout.strip())

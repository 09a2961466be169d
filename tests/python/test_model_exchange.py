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
    me, t_me = run(path, "ModelExchange", signals, relative_tolerance=RTOL)
    cs, t_cs = run(path, "CoSimulation", signals, step_size=H)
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

"""Model Exchange of the plant FMUs (Platform, OneDof) in FMPy (CVode), FMI 2.0 and 3.0: the
default experiment, the reference input (crosscheck/<Id>/<Id>_in.csv, the documentation's
<Id>_in.csv) and, for the Platform, scenario (b)'s motor forces, each compared with the same
FMU's Co-Simulation run at a fine step.

Two things about FMPy's CVode driver (fmpy/sundials/__init__.py, FMPy 0.3) decide how the
comparisons are made:
- it sets the inputs only in the root function and after each output point, not in the
  right-hand side: within a solver step the derivatives see the inputs held at the last root
  evaluation. Scenario (b) therefore runs with the output interval at the forces' sampling step
  (1e-5 s), which keeps the hold short, and as FMPy is (no patch).
- its largest step is (stop - start)/50. While every contact sticks the states do not move, the
  steps grow to that limit, and an indicator that crosses zero and back within one step (the
  holding force passing mu_s N and returning, driven by the inputs alone) is missed. The
  reference-input runs (0.1 s, inputs sampled every 1e-4 s) therefore use `inputs_in_rhs`, which
  applies the inputs in the right-hand side and caps the step at the inputs' sampling interval:
  what an importer that knows its inputs does. fmu/adapters/doc/Platform.html has the numbers.

The Co-Simulation runs hold each input over a 1e-5 s step at its value at the step's midpoint
(the input table shifted by half a step), a second-order hold, so that what remains is the
difference between the integrators, not between the inputs' interpolations."""

import contextlib
import csv
import subprocess
import time
import xml.etree.ElementTree as ET
import zipfile

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmpy.util import read_csv
import fmpy.sundials

from fmu_helpers import FMU_DIR, REPO

H = 1e-5
PLANTS = ("Platform", "OneDof")
STATES = {"Platform": 12, "OneDof": 2}
INDICATORS = {"Platform": 6, "OneDof": 2}

# Reference input: the largest |ME - CS| over the run as a fraction of the CS signal's largest
# magnitude (measured at rtol = 1e-8: OneDof y 4.5e-5, v 3.1e-5; Platform x, y, theta <= 5.7e-6,
# v_x, v_y, omega_z <= 1.1e-4). The bounds leave >= 18x for other libm and CVode builds. N
# jumps with the input at t = 0 (CS shows the start value there) and F at every stick-slip
# transition (the runs sample it on different sides): they are compared away from both.
REFERENCE_RTOL = 1e-8
REFERENCE_BOUNDS = {
    "OneDof": {"y": 1e-3, "v": 1e-3},
    "Platform": {"x": 1e-4, "y": 1e-4, "theta": 1e-4, "v_x": 1e-3, "v_y": 1e-3, "omega_z": 2e-3},
}

# Scenario (b): CVode's relative tolerance. At 1e-6 x(0.4) is 0.7 % and y(0.4) 0.8 % off, at
# 1e-7 both within 0.2 % (the input hold of FMPy's driver, not the model: with the inputs in the
# right-hand side 1e-6 already gives 0.02 %), at 1e-8 within 0.07 % but twice the wall time.
SCENARIO_B_RTOL = 1e-7
SCENARIO_B_STOP = 0.4


def plant_fmus():
    return [pytest.param(folder / f"{name}.fmu", id=f"{version}-{name}")
            for version, folder in (("2.0", FMU_DIR), ("3.0", FMU_DIR / "fmi3")) for name in PLANTS]


@contextlib.contextmanager
def inputs_in_rhs(max_step):
    """FMPy's CVodeSolver with the inputs applied in the right-hand side and steps of at most
    `max_step` (see the module docstring); restored afterwards."""
    original = fmpy.sundials.CVodeSolver

    class Solver(original):
        def __init__(self, *args, **kw):
            kw["maxStep"] = min(kw["maxStep"], max_step)
            super().__init__(*args, **kw)

        def f(self, t, y, ydot, user_data):
            self.input.apply(t)
            return super().f(t, y, ydot, user_data)

    fmpy.sundials.CVodeSolver = Solver
    try:
        yield
    finally:
        fmpy.sundials.CVodeSolver = original


def midpoint_hold(signals, h=H):
    """The table shifted by h/2: a CS step's input, taken at its start, is the midpoint value."""
    shifted = signals.copy()
    shifted["time"][1:] -= 0.5 * h
    return shifted


def on_grid(me, times, name):
    """ME's values at the CS times: the last row at or before each (events give two rows)."""
    idx = np.clip(np.searchsorted(me["time"], times, side="right") - 1, 0, len(me) - 1)
    return np.asarray(me[name], float)[idx]


def run_me(path, signals, rtol, **kw):
    """FMPy's ModelExchange run; with its wall time, state events (a time recorded twice) and
    the number of steps FMPy's loop took (output points and events, via step_finished)."""
    steps = [0]

    def count(_time, _recorder):
        steps[0] += 1
        return True

    start = time.perf_counter()
    result = simulate_fmu(str(path), fmi_type="ModelExchange", input=signals, relative_tolerance=rtol,
                          record_events=True, step_finished=count, **kw)
    wall = time.perf_counter() - start
    return result, wall, int(np.sum(np.diff(result["time"]) == 0)), steps[0]


@pytest.mark.parametrize("path", plant_fmus())
def test_plant_offers_both_interfaces(path):
    with zipfile.ZipFile(path) as z:
        root = ET.fromstring(z.read("modelDescription.xml"))
    name = path.stem
    assert root.find("ModelExchange") is not None and root.find("CoSimulation") is not None
    if root.get("fmiVersion") == "2.0":
        indicators = int(root.get("numberOfEventIndicators"))
        derivatives = root.findall("ModelStructure/Derivatives/Unknown")
    else:
        indicators = len(root.findall("ModelStructure/EventIndicator"))
        derivatives = root.findall("ModelStructure/ContinuousStateDerivative")
    assert indicators == INDICATORS[name]
    assert len(derivatives) == STATES[name]


@pytest.mark.parametrize("path", plant_fmus())
def test_default_experiment_stays_at_rest_in_both_interfaces(path):
    """The default inputs are the motors at rest (weights only): static friction holds every
    contact, so the ME run stays exactly at its start with no state event, as the CS run does."""
    me, _, events, _ = run_me(path, None, 1e-6)
    cs = simulate_fmu(str(path), fmi_type="CoSimulation")
    for name in me.dtype.names:
        assert np.all(np.isfinite(np.asarray(me[name], float))), name
    moved = ("x", "y", "theta") if path.stem == "Platform" else ("y", "v")
    for name in moved:
        assert np.all(me[name] == 0.0) and np.all(cs[name] == 0.0), name
    assert events == 0
    assert np.all(me["stuck_1" if path.stem == "Platform" else "stuck"])


@pytest.mark.parametrize("path", plant_fmus())
def test_reference_input_agrees_with_fine_co_simulation(path):
    fmu_id = path.stem
    signals = read_csv(str(REPO / "crosscheck" / fmu_id / f"{fmu_id}_in.csv"))
    sampling = float(np.min(np.diff(signals["time"])))
    with inputs_in_rhs(sampling):
        me, wall, events, steps = run_me(path, signals, REFERENCE_RTOL, output_interval=H)
    fine = {"event_step": 1e-6} if fmu_id == "Platform" else {}
    cs = simulate_fmu(str(path), fmi_type="CoSimulation", input=midpoint_hold(signals), output_interval=H,
                      start_values=fine)
    times = np.asarray(cs["time"])
    report = [f"{fmu_id}: ME {wall:.2f} s, {events} state events, {steps} FMPy steps"]
    for name, bound in REFERENCE_BOUNDS[fmu_id].items():
        a, b = on_grid(me, times, name), np.asarray(cs[name], float)
        scale = np.max(np.abs(b))
        assert scale > 0.0, f"{name} never moves: the comparison would be empty"
        worst = np.max(np.abs(a - b)) / scale
        report.append(f"{name} {worst:.1e} (bound {bound:g})")
        assert worst <= bound, "; ".join(report)
    if fmu_id == "OneDof":
        # The normal force follows f_z directly; away from t = 0 it is the same function of it.
        n_me, n_cs = on_grid(me, times, "N")[1:], np.asarray(cs["N"], float)[1:]
        assert np.max(np.abs(n_me - n_cs)) <= 2e-3 * np.max(n_cs)
        assert events > 10
    print("; ".join(report))


@pytest.fixture(scope="module")
def scenario_b_forces(tmp_path_factory):
    """Scenario (b)'s motor forces at every 1e-5 s (our master, Co-Simulation), as the
    Platform's inputs."""
    out = tmp_path_factory.mktemp("fig6_7")
    signals = ",".join(f"Motor{m}.{v}" for m in "DE" for v in ("f_x", "f_z", "n_y"))
    cmd = ["cargo", "microrobot", "run", "scenarios/fig6_7_async_open_loop", "--fmus", str(FMU_DIR), "--out",
           str(out), "--step", str(H), "--interval", str(H), "--signals", signals, "--plot", "MotorD.f_x"]
    proc = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    with open(out / "results.csv") as f:
        rows = list(csv.reader(f))
    header, data = rows[0], np.array(rows[1:], float)
    names = [("time", "time")] + [(f"Motor{m}.{v}", f"{v}_{m.lower()}") for m in "DE"
                                  for v in ("f_x", "f_z", "n_y")]
    table = np.zeros(len(data), dtype=[(new, "f8") for _, new in names])
    for old, new in names:
        table[new] = data[:, header.index(old)]
    return table


@pytest.mark.parametrize("path", [p for p in plant_fmus() if p.values[0].stem == "Platform"])
def test_platform_under_scenario_b_agrees_with_fine_co_simulation(path, scenario_b_forces):
    """x, y, theta at 0.4 s within 0.5 % of the CS run (RK4 between located events at 5e-7 s,
    converged: 2e-6 s gives the same to 2e-5), in less than 30 s."""
    start = {"c_x": 0.002, "c_y": 0.002}
    me, wall, events, steps = run_me(path, scenario_b_forces, SCENARIO_B_RTOL, stop_time=SCENARIO_B_STOP,
                                     output_interval=H, start_values=start, output=["x", "y", "theta"])
    cs = simulate_fmu(str(path), fmi_type="CoSimulation", input=midpoint_hold(scenario_b_forces),
                      stop_time=SCENARIO_B_STOP, output_interval=H, start_values={**start, "event_step": 5e-7},
                      output=["x", "y", "theta"])
    report = [f"scenario (b), {path.parent.name}: ME {wall:.1f} s at rtol {SCENARIO_B_RTOL:g}, "
              f"{events} state events, {steps} FMPy steps"]
    for name in ("x", "y", "theta"):
        a, b = float(me[name][-1]), float(cs[name][-1])
        report.append(f"{name}(0.4) ME {a:.6e} CS {b:.6e} ({abs(a - b) / abs(b):.2%})")
    print("; ".join(report))
    for name in ("x", "y", "theta"):
        a, b = float(me[name][-1]), float(cs[name][-1])
        assert abs(a - b) <= 5e-3 * abs(b), "; ".join(report)
    # The robot creeps ~0.15 mm in 0.4 s under these forces: a comparison of something that moved.
    assert abs(float(cs["x"][-1])) > 1e-4
    assert events > 500
    assert wall < 30.0, "; ".join(report)

"""The Python package's `run(method="model-exchange")`: the master's Model Exchange method
(one CVODE solver over every FMU's states) from Python, on scenario (b)'s speed loops without
the Platform (two speed controllers driving two motors, omega and theta fed back), against a
fine Co-Simulation run of the same system through the same package. The package is built by
scripts/python-package.sh, with the method (the default); a wheel built without it
(MICROROBOT_MODEL_EXCHANGE=0) refuses the method with a ConfigError that says how to get it."""

import re
from pathlib import Path

import numpy as np
import pytest

import microrobot
from fmu_helpers import FMU_DIR, REPO

FIG6_7 = REPO / "scenarios" / "fig6_7_async_open_loop" / "SystemStructure.ssd"


def speed_loops(tmp: Path, stop: float) -> Path:
    """Scenario (b) without its Platform: SpeedD/E -> MotorD/E with omega and theta fed back,
    the motors started off their references so that the controllers work."""
    text = FIG6_7.read_text()
    text = re.sub(r'\s*<ssd:Component name="Platform".*?</ssd:Component>', "", text, flags=re.S)
    text = re.sub(r'\s*<ssd:Connection [^>]*endElement="Platform"[^>]*/>', "", text)
    text = text.replace('name="omega_start"><ssv:Real value="1200"', 'name="omega_start"><ssv:Real value="900"')
    text = text.replace('name="omega_start"><ssv:Real value="-1050"', 'name="omega_start"><ssv:Real value="-800"')
    text = re.sub(r'stopTime="[^"]*"', f'stopTime="{stop}"', text)
    text = re.sub(r'plot="[^"]*"', 'plot="MotorD.omega MotorE.omega"', text)
    assert "Platform" not in text.split("<ssd:Elements>")[1].split("</ssd:System>")[0]
    folder = tmp / "speed_loops"
    folder.mkdir()
    (folder / "SystemStructure.ssd").write_text(text)
    return folder


def test_model_exchange_from_python_agrees_with_a_fine_co_simulation(tmp_path):
    assert microrobot.MODEL_EXCHANGE, "this wheel was built without the Model Exchange method"
    scenario = microrobot.Scenario(speed_loops(tmp_path, 0.05), FMU_DIR)
    # step: the solver's largest step; at the default 1e-5 s it, not the tolerances, would set
    # the step count (the speed loops have no Platform whose events it must not step over).
    me = scenario.run(method="model-exchange", step=1e-3, output_interval=1e-3, rtol=1e-8, atol=1e-10)
    assert me.method == "model-exchange"
    assert me.solver is not None and me.solver.startswith("CVODE (BDF): "), me.solver
    np.testing.assert_allclose(me.time, np.linspace(0.0, 0.05, 51), rtol=0, atol=1e-12)
    cs = scenario.run(method="gauss-seidel", step=1e-6, interpolation=0, output_interval=1e-3)
    assert cs.solver is None
    # The controllers' outputs are algebraic in the motors' states: an input left one
    # right-hand-side evaluation behind shows first in V_s.
    for signal in ("MotorD.omega", "MotorE.omega", "MotorD.theta", "MotorE.theta", "SpeedD.V_s", "SpeedE.V_s"):
        a, b = me[signal][-1], cs[signal][-1]
        assert abs(a - b) <= 1e-4 * abs(b), f"{signal}: model exchange {a}, co-simulation {b}"
    # The controllers drive the motors from their start towards the references.
    assert me["MotorD.omega"][-1] - 900 > 0.9 * (1200 - 900)
    assert -800 - me["MotorE.omega"][-1] > 0.9 * (1050 - 800)
    # The tolerances reach the solver: a loose one takes fewer steps.
    loose = scenario.run(method="model-exchange", step=1e-3, output_interval=1e-3, rtol=1e-4, atol=1e-6)
    steps = lambda r: int(re.match(r"CVODE \(BDF\): (\d+) steps", r.solver).group(1))
    assert steps(loose) < steps(me), (loose.solver, me.solver)

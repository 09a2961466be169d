"""Run an .ssp in libcosim (libcosimpy) or ecos (ecospy) through each engine's own SSP loader,
and read signals back every `every` communication steps.

Nothing of the system is passed by hand: the components, connections, parameter values and
(libcosim) the step come from the .ssp. What each engine needs to be told (scenarios/README.md):
libcosim nothing; ecos the step size (its Python API requires one; we pass the ssd's) and the
name of the parameter set to apply at initialisation (ecos applies none by default).

ecospy needs tbb's libtbb.so.12 loaded first (tests/python/conftest.py does it).
"""

from __future__ import annotations

import re
import time as _time
import zipfile
from pathlib import Path

import numpy as np


def ssd_text(ssp: Path) -> str:
    with zipfile.ZipFile(ssp) as z:
        return z.read("SystemStructure.ssd").decode("utf-8")


def osp_step(ssp: Path) -> float:
    """The baseStepSize of the ssd's osp:FixedStepAlgorithm (the step libcosim reads)."""
    m = re.search(r'<osp:FixedStepAlgorithm\s+baseStepSize="([^"]+)"', ssd_text(ssp))
    assert m, f"{ssp}: no osp:FixedStepAlgorithm"
    return float(m.group(1))


def parameter_set_names(ssp: Path) -> set[str]:
    """The names of the component-level parameter sets (ecos applies sets by name)."""
    return set(re.findall(r'<ssv:ParameterSet[^>]*\sname="([^"]+)"', ssd_text(ssp)))


class Run:
    """Samples of `signals` ("Component.variable") after steps every, 2 every, ...; `steps` the
    step numbers, `wall` the engine's wall time (stepping and reading) in s."""

    def __init__(self, signals, steps, values, wall, engine, version):
        self.signals = list(signals)
        self.steps = np.asarray(steps)
        self.values = {s: np.asarray(v, dtype=float) for s, v in zip(self.signals, values)}
        self.wall = wall
        self.engine = engine
        self.version = version

    def __getitem__(self, s):
        return self.values[s]


def libcosim_version() -> str:
    import ctypes
    from libcosimpy.__about__ import __version__
    from libcosimpy._internal import libcosimc

    class V(ctypes.Structure):
        _fields_ = [("major", ctypes.c_int), ("minor", ctypes.c_int), ("patch", ctypes.c_int)]

    f = libcosimc().cosim_libcosim_version
    f.restype = V
    v = f()
    return f"libcosimpy {__version__} (libcosim {v.major}.{v.minor}.{v.patch})"


def run_libcosim(ssp: Path, n_steps: int, every: int, signals) -> Run:
    """libcosim: CosimExecution.from_ssp_file with no step (the ssd's OSP annotation gives it),
    the default parameter set (each component's first one), a last-value observer."""
    from libcosimpy.CosimExecution import CosimExecution
    from libcosimpy.CosimLogging import CosimLogLevel, log_output_level
    from libcosimpy.CosimObserver import CosimObserver

    log_output_level(CosimLogLevel.WARNING)  # its default prints every FMI call
    t0 = _time.perf_counter()
    ex = CosimExecution.from_ssp_file(str(ssp))
    obs = CosimObserver.create_last_value()
    assert ex.add_observer(obs)
    where = []
    for s in signals:
        comp, var = s.split(".", 1)
        idx = ex.slave_index_from_instance_name(comp)
        refs = {v.name.decode(): v.reference for v in ex.slave_variables(idx)}
        assert var in refs, f"{s}: not a variable of {comp} in libcosim"
        where.append((idx, refs[var]))
    steps, values = [], [[] for _ in signals]
    for k in range(every, n_steps + 1, every):
        assert ex.step(every), f"libcosim failed at step {k}"
        steps.append(k)
        for j, (idx, vr) in enumerate(where):
            values[j].append(obs.last_real_values(idx, [vr])[0])
    status = ex.status()
    assert status.current_time == n_steps * round(osp_step(ssp) * 1e9), status
    return Run(signals, steps, values, _time.perf_counter() - t0, "libcosim", libcosim_version())


def ecos_version() -> str:
    import importlib.metadata

    from ecospy import EcosLib
    return f"ecospy {importlib.metadata.version('ecospy')} (ecos {EcosLib.version()})"


def run_ecos(ssp: Path, n_steps: int, every: int, signals, parameter_set: str, step: float) -> Run:
    """ecos: EcosSimulation(ssp_path, step_size) and init(parameter_set=name)."""
    from ecospy import EcosSimulation

    t0 = _time.perf_counter()
    names = [s.replace(".", "::", 1) for s in signals]  # ecos identifiers: instance::variable
    steps, values = [], [[] for _ in signals]
    with EcosSimulation(ssp_path=str(ssp), step_size=step) as sim:
        sim.init(parameter_set=parameter_set)
        for k in range(every, n_steps + 1, every):
            sim.step(every)
            steps.append(k)
            for j, n in enumerate(names):
                values[j].append(sim.get_real(n))
        sim.terminate()
    return Run(signals, steps, values, _time.perf_counter() - t0, "ecos", ecos_version())

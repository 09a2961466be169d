"""Small helpers shared by the Python tests: load an FMU once, drive it through
FMPy's FMU2Slave by variable name, and capture what it logs."""

from __future__ import annotations

import math
import os
from ctypes import byref
from pathlib import Path

import numpy as np
from fmpy import calloc, extract, free, read_model_description
from fmpy.fmi2 import (
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)
from fmpy.logging import addLoggerProxy

REPO = Path(__file__).resolve().parents[2]
# MICROROBOT_FMU_DIR overrides the location (e.g. to test an installed set of FMUs)
FMU_DIR = Path(os.environ.get("MICROROBOT_FMU_DIR", REPO / "out" / "fmus"))
MISSING_FMUS = f"no FMUs in {FMU_DIR}: run cargo fmus first"

H = 1e-5  # communication step used throughout (the FMUs' DefaultExperiment step)
PHI_D = math.pi / 2  # eq (2): motor D at phi = +90 deg
PHI_E = -math.pi / 2  # motor E at phi = -90 deg


def fmu_path(name: str) -> Path:
    path = FMU_DIR / f"{name}.fmu"
    if not path.is_file():
        raise FileNotFoundError(f"{path} is missing: run cargo fmus first")
    return path


class _LogRouter:
    """The one FMI logger callback of this process.

    FMPy's addLoggerProxy (which formats the variadic C message before it
    reaches Python) keeps the Python logger in a single process-wide slot:
    the last registration serves every FMU, including those instantiated with
    FMPy's default callbacks.  A per-test callback would dangle once the test
    is over (a crash at the next message of any FMU), so one router is
    registered for the whole session and dispatches by instance name."""

    def __init__(self):
        self.routes: dict[str, "Log"] = {}
        self.callbacks = fmi2CallbackFunctions()
        self._logger = fmi2CallbackLoggerTYPE(self._log)
        self._alloc = fmi2CallbackAllocateMemoryTYPE(calloc)
        self._free = fmi2CallbackFreeMemoryTYPE(free)
        self.callbacks.logger = self._logger
        self.callbacks.allocateMemory = self._alloc
        self.callbacks.freeMemory = self._free
        addLoggerProxy(byref(self.callbacks))

    def _log(self, component, instance_name, status, category, message):
        name = instance_name.decode("utf-8", "replace") if instance_name else ""
        rec = (int(status), category.decode("utf-8", "replace") if category else "",
               message.decode("utf-8", "replace") if message else "")
        log = self.routes.get(name)
        if log is not None:
            log.records.append(rec)
        elif rec[0] >= 1:
            label = ["OK", "WARNING", "DISCARD", "ERROR", "FATAL", "PENDING"][min(rec[0], 5)]
            print(f"[{label}] {name}: {rec[2]}")


ROUTER = _LogRouter()


class Log:
    """Records (status, category, message) of the instances attached to it."""

    def __init__(self):
        self.records: list[tuple[int, str, str]] = []

    def attach(self, instance_name: str) -> None:
        ROUTER.routes[instance_name] = self

    def errors(self) -> list[str]:
        return [m for s, _, m in self.records if s >= 3]

    def text(self) -> str:
        return "\n".join(f"[{s}] {c}: {m}" for s, c, m in self.records)


_extracted: dict[Path, Path] = {}


class Slave:
    """An FMU2Slave addressed by variable names."""

    def __init__(self, path: Path, instance_name: str, log: Log | None = None,
                 logging_on: bool = False, unzipdir: Path | None = None):
        path = Path(path)
        self.md = read_model_description(str(path))
        if unzipdir is None:
            if path not in _extracted:
                _extracted[path] = Path(extract(str(path)))
            unzipdir = _extracted[path]
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.vars = {v.name: v for v in self.md.modelVariables}
        self.log = log
        self.fmu = FMU2Slave(guid=self.md.guid, unzipDirectory=str(unzipdir),
                             modelIdentifier=self.md.coSimulation.modelIdentifier,
                             instanceName=instance_name)
        if log is not None:
            log.attach(instance_name)
        else:
            ROUTER.routes.pop(instance_name, None)
        self.fmu.instantiate(callbacks=ROUTER.callbacks, loggingOn=logging_on)

    def refs(self, *names: str) -> list[int]:
        return [self.vr[n] for n in names]

    def set(self, **values: float) -> None:
        self.fmu.setReal(self.refs(*values), [float(v) for v in values.values()])

    def get(self, *names: str) -> list[float]:
        return self.fmu.getReal(self.refs(*names))

    def start(self, start_time: float = 0.0, **params: float) -> None:
        """setupExperiment, set parameters/inputs, enter and exit initialization."""
        self.fmu.setupExperiment(startTime=start_time)
        if params:
            self.set(**params)
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def start_value(self, name: str) -> float:
        return float(self.vars[name].start)

    def close(self) -> None:
        try:
            self.fmu.terminate()
        except Exception:
            pass
        self.fmu.freeInstance()


def run_open_loop(v_d: float, v_e: float, duration: float = 0.3, h: float = H,
                  platform_params: dict | None = None):
    """Platform driven by motors D (phi = +pi/2) and E (phi = -pi/2) in a Python loop.

    Order per communication step (matches FMPy's container, see test_platform):
    read the motors' eq (2) loads at t_k, set them on the platform, doStep all
    three from t_k to t_k + h.  The motors take no input from the platform, so
    this Gauss-Seidel loop and the container's Jacobi scheme coincide.
    Returns an array with columns t, x, y, theta, omega_d, omega_e, hopping."""
    mot = fmu_path("VibrationMotor")
    d = Slave(mot, "D")
    e = Slave(mot, "E")
    p = Slave(fmu_path("Platform"), "P")
    try:
        d.start(phi=PHI_D, V_s=v_d)
        e.start(phi=PHI_E, V_s=v_e)
        p.start(**(platform_params or {}))
        loads = d.refs("f_x", "f_z", "n_y")
        in_d = p.refs("f_x_d", "f_z_d", "n_y_d")
        in_e = p.refs("f_x_e", "f_z_e", "n_y_e")
        pose = p.refs("x", "y", "theta")
        w = d.refs("omega")
        hop = p.refs("hopping")
        n = int(round(duration / h))
        out = np.zeros((n + 1, 7))
        out[0, 1:4] = p.fmu.getReal(pose)
        D, E, P = d.fmu, e.fmu, p.fmu
        for k in range(n):
            t = k * h
            P.setReal(in_d, D.getReal(loads))
            P.setReal(in_e, E.getReal(loads))
            D.doStep(t, h)
            E.doStep(t, h)
            P.doStep(t, h)
            row = out[k + 1]
            row[0] = (k + 1) * h
            row[1:4] = P.getReal(pose)
            row[4] = D.getReal(w)[0]
            row[5] = E.getReal(w)[0]
            row[6] = P.getBoolean(hop)[0]
        return out
    finally:
        for s in (d, e, p):
            s.close()


RECORDS = REPO / "out" / "compatibility-records"


def record_result(importer: str, version: str, fmi_version: str, platform: str, model: str,
                  checked: str, names=None, rows=None) -> None:
    """A record for `cargo microrobot compatibility` (src/compatibility.rs): call it only once
    the test's assertions held. `names` and `rows` (time first) are the importer's output at the
    reference's times, written beside it as the result's `_out.csv`."""
    import json

    RECORDS.mkdir(parents=True, exist_ok=True)
    stem = f"{importer}_{fmi_version}_{model}"
    record = dict(importer=importer, version=version, fmi_version=fmi_version, platform=platform,
                  model=model, checked=checked, out_csv=None)
    if rows is not None:
        lines = [",".join(f'"{n}"' for n in names)]
        lines += [",".join(repr(float(v)) for v in row) for row in rows]
        (RECORDS / f"{stem}_out.csv").write_text("\n".join(lines) + "\n")
        record["out_csv"] = f"{stem}_out.csv"
    (RECORDS / f"{stem}.json").write_text(json.dumps(record))

"""Every FMU in out/fmus: FMPy's validator, fmutool's checker, and a run of its
DefaultExperiment with FMPy."""

import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
from fmpy import read_model_description, simulate_fmu
from fmpy.validation import validate_fmu

from fmu_helpers import record_result


def fmutool_version():
    import importlib.metadata
    return importlib.metadata.version("fmu-manipulation-toolbox")


def test_fmpy_validate(any_fmu):
    problems = validate_fmu(str(any_fmu))
    assert problems == [], f"fmpy validate {any_fmu.name}: " + "\n".join(problems)


def _fmutool():
    exe = Path(sys.executable).with_name("fmutool")
    if exe.is_file():
        return [str(exe)]
    found = shutil.which("fmutool")
    assert found, "fmutool (fmu-manipulation-toolbox) is not installed in this venv"
    return [found]


def fmutool_check(fmu, version, semantic_verdict):
    """`fmutool -check` on `fmu` passes: compliant with FMI `version` ("2.0", "3.0"), its
    `semantic_verdict` line, and no finding above INFO."""
    proc = subprocess.run(_fmutool() + ["-input", str(fmu), "-check"],
                          capture_output=True, text=True, timeout=120,
                          env=dict(os.environ, PYTHONIOENCODING="utf-8"))
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out
    assert f"seems to be compliant with FMI-{version}" in out, out
    assert semantic_verdict in out, out
    # fmutool prefixes each line with its level ("INFO     | ..."); anything
    # else than INFO is a finding.
    levels = {line.split("|", 1)[0].strip() for line in out.splitlines() if "|" in line}
    assert levels <= {"INFO"}, out
    platform = {"2.0": "linux64", "3.0": "x86_64-linux"}[version]
    record_result("fmutool", fmutool_version(), version, platform, fmu.stem,
                  f"fmutool -check: compliant with FMI-{version}, no semantic error, nothing above INFO "
                  "(static checks, no simulation)")


def test_fmutool_check(any_fmu):
    fmutool_check(any_fmu, "2.0", "No semantic error")


def test_default_experiment(any_fmu):
    md = read_model_description(str(any_fmu))
    assert md.defaultExperiment is not None and md.defaultExperiment.stopTime
    result = simulate_fmu(str(any_fmu))
    stop = float(md.defaultExperiment.stopTime)
    assert np.isclose(result["time"][-1], stop, rtol=0, atol=1e-9)
    outputs = [v.name for v in md.modelVariables if v.causality == "output"]
    assert outputs, "an FMU without outputs"
    for name in outputs:
        col = np.asarray(result[name], dtype=float)
        assert np.all(np.isfinite(col)), f"{any_fmu.stem}.{name} is not finite"

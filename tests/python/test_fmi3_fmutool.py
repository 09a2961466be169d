"""fmutool's checker (fmu-manipulation-toolbox 2.0 reads FMI 3.0) on every FMI 3.0 FMU in
out/fmus/fmi3 (cargo fmus): the generic conformity checks and the semantic checks against the
FMI 3.0 standard, with no finding above INFO. FMPy's validation and simulation of the same
files: test_fmi3.py."""

import os
import subprocess

import pytest

from conftest import registered_ids
from fmu_helpers import FMU_DIR, record_result
from test_compliance import _fmutool, fmutool_version


@pytest.mark.parametrize("fmu_id", registered_ids())
def test_fmutool_check_fmi3(fmu_id):
    fmu = FMU_DIR / "fmi3" / f"{fmu_id}.fmu"
    assert fmu.is_file(), f"{fmu} is missing: run cargo fmus first"
    proc = subprocess.run(_fmutool() + ["-input", str(fmu), "-check"],
                          capture_output=True, text=True, timeout=120,
                          env=dict(os.environ, PYTHONIOENCODING="utf-8"))
    out = proc.stdout + proc.stderr
    assert proc.returncode == 0, out
    assert "seems to be compliant with FMI-3.0" in out, out
    assert "No semantic error against the FMI-3 standard" in out, out
    levels = {line.split("|", 1)[0].strip() for line in out.splitlines() if "|" in line}
    assert levels <= {"INFO"}, out
    record_result("fmutool", fmutool_version(), "3.0", "x86_64-linux", fmu_id,
                  "fmutool -check: compliant with FMI-3.0, no semantic error, nothing above INFO "
                  "(static checks, no simulation; tests/python/test_fmi3_fmutool.py)")

"""fmutool's checker (fmu-manipulation-toolbox 2.0 reads FMI 3.0) on every FMI 3.0 FMU in
out/fmus/fmi3 (cargo fmus): the generic conformity checks and the semantic checks against the
FMI 3.0 standard, with no finding above INFO. FMPy's validation and simulation of the same
files: test_fmi3.py."""

import pytest

from conftest import registered_ids
from fmu_helpers import FMU_DIR
from test_compliance import fmutool_check


@pytest.mark.parametrize("fmu_id", registered_ids())
def test_fmutool_check_fmi3(fmu_id):
    fmu = FMU_DIR / "fmi3" / f"{fmu_id}.fmu"
    assert fmu.is_file(), f"{fmu} is missing: run cargo fmus first"
    fmutool_check(fmu, "3.0", "No semantic error against the FMI-3 standard")

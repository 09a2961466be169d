"""The FMI Cross-Check files in crosscheck/<Id>/ (docs/compatibility.md): checked in, made by
`cargo microrobot crosscheck --out crosscheck` from the FMUs.

* A fresh run of that command gives the same files: `_in.csv` and `_ref.opt` character for
  character, `_ref.csv` with the same columns and times and values equal to rounding
  (FRESH_REL of each column's max |value|), so a model change that moves the reference fails
  here until the files are regenerated.
* The files follow the rules as FMPy's own validator of the cross-check repository reads them
  (fmpy.cross_check.validate_vendor_repo.validate_test_fmu, in the repository's layout
  fmus/2.0/cs/linux64/<tool>/<version>/<Id>/).
* Another importer reproduces the reference from the files alone: FMPy's simulate_fmu with the
  options of `_ref.opt` and the inputs of `_in.csv`, within FMPY_REL of each column's max
  |value| at every output point (far tighter than the cross-check's own comparison, an
  epsilon band that tolerates 10 % outliers; FMPy's implementation of it needs SciPy).
"""

from __future__ import annotations

import shutil

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmpy.cross_check.validate_vendor_repo import validate_test_fmu
from fmpy.util import read_csv, read_ref_opt_file

import fmpy

from fmu_helpers import FMU_DIR, REPO, record_result

CROSSCHECK = REPO / "crosscheck"
FRESH_REL = 1e-9
# FMPy vs our reference: rounding (its input interpolation's arithmetic differs from ours) is
# amplified only by the Platform's nonsmooth friction, where a stick-slip decision at a
# threshold can flip a step earlier: measured 6.7e-8 with the reference input of issue 26
# (no lift-off; 4.2e-6 before); every other FMU <= 3e-15.
FMPY_REL = 1e-5


@pytest.fixture(scope="module")
def fresh(fresh_crosscheck):
    return fresh_crosscheck


def master_version():
    import tomllib
    return tomllib.loads((REPO / "Cargo.toml").read_text())["workspace"]["package"]["version"]


def ids():
    return sorted(p.stem for p in FMU_DIR.glob("*.fmu"))


def test_every_fmu_has_its_checked_in_files(fresh):
    assert ids(), "no FMUs"
    assert sorted(p.name for p in CROSSCHECK.iterdir() if p.is_dir()) == ids()
    for i in ids():
        want = sorted(p.name for p in (fresh / i).iterdir())
        assert sorted(p.name for p in (CROSSCHECK / i).iterdir()) == want, i
        assert f"{i}_ref.csv" in want and f"{i}_ref.opt" in want
        has_inputs = any(v.causality == "input"
                         for v in read_model_description(str(FMU_DIR / f"{i}.fmu")).modelVariables)
        assert (f"{i}_in.csv" in want) == has_inputs, i


@pytest.mark.parametrize("name", ["_in.csv", "_ref.opt"])
def test_inputs_and_options_equal_a_fresh_run(fresh, name):
    for i in ids():
        f = CROSSCHECK / i / f"{i}{name}"
        if f.exists() or (fresh / i / f"{i}{name}").exists():
            assert f.read_text() == (fresh / i / f"{i}{name}").read_text(), f


def test_reference_equals_a_fresh_run_to_rounding(fresh):
    for i in ids():
        ours, new = (read_csv(str(d / i / f"{i}_ref.csv")) for d in (CROSSCHECK, fresh))
        assert ours.dtype.names == new.dtype.names and len(ours) == len(new), i
        assert np.array_equal(ours["time"], new["time"]), i
        for s in ours.dtype.names[1:]:
            d = float(np.max(np.abs(ours[s] - new[s])))
            assert d <= FRESH_REL * float(np.max(np.abs(new[s]))), (i, s, d)
        record_result("microrobot-master", master_version(), "2.0", "linux64", i,
                      f"a fresh cargo microrobot crosscheck reproduces {i}_ref.csv to {FRESH_REL:g} of each "
                      "column's peak (tests/python/test_crosscheck.py)",
                      new.dtype.names, [tuple(r) for r in new])


def test_files_pass_fmpys_cross_check_validator(fresh, tmp_path):
    for i in ids():
        d = tmp_path / "fmus" / "2.0" / "cs" / "linux64" / "microrobot" / "0.1.0" / i
        d.mkdir(parents=True)
        shutil.copy(FMU_DIR / f"{i}.fmu", d)
        for f in (CROSSCHECK / i).iterdir():
            shutil.copy(f, d)
        assert validate_test_fmu(str(d)) == [], i
        ref = read_csv(str(d / f"{i}_ref.csv"))
        assert len(ref.dtype.names) - 1 <= 10, i


def test_fmpy_reproduces_the_reference_from_the_files(any_fmu):
    i = any_fmu.stem
    opt = read_ref_opt_file(str(CROSSCHECK / i / f"{i}_ref.opt"))
    ref = read_csv(str(CROSSCHECK / i / f"{i}_ref.csv"))
    inp = CROSSCHECK / i / f"{i}_in.csv"
    # FMPy's co-simulation loop steps by output_interval: make it the StepSize, then take the
    # rows at the reference's times (the last one where an input step repeats a time)
    h = opt["StepSize"]
    res = simulate_fmu(str(any_fmu), start_time=opt["StartTime"], stop_time=opt["StopTime"],
                       step_size=h, output_interval=h,
                       input=read_csv(str(inp)) if inp.exists() else None,
                       output=list(ref.dtype.names[1:]))
    rows = np.searchsorted(res["time"], ref["time"] + h / 100) - 1
    assert np.allclose(res["time"][rows], ref["time"], rtol=0, atol=h / 100)
    res = res[rows]
    worst = {}
    for s in ref.dtype.names[1:]:
        scale = float(np.max(np.abs(ref[s]))) or 1.0
        worst[s] = float(np.max(np.abs(res[s].astype(float) - ref[s]))) / scale
    print(f"\n{i}: FMPy vs _ref.csv, max |d| / max |ref| per column: "
          + ", ".join(f"{s} {v:.1e}" for s, v in worst.items()))
    assert all(v <= FMPY_REL for v in worst.values()), worst
    record_result("FMPy", fmpy.__version__, "2.0", "linux64", i,
                  f"simulate_fmu with {i}_ref.opt and {i}_in.csv reproduces {i}_ref.csv: largest difference "
                  f"{max(worst.values()):.1e} of the column's peak, bound {FMPY_REL:g} (tests/python/test_crosscheck.py)",
                  ref.dtype.names, [tuple(float(r[n]) for n in ref.dtype.names) for r in res])

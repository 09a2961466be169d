"""The compatibility folder (`cargo microrobot compatibility`, src/compatibility.rs), run by
scripts/test-all.sh after the other tests, whose records it is made from (so not collected with
them: its name does not start with test_).

* FMPy's validator of the FMI project's cross-check repositories accepts it: every FMI 2.0 FMU
  folder (fmus/2.0/cs/<platform>/microrobot/<version>/<Id>/) and every result folder
  (results/2.0/...: `passed`, `<Id>_out.csv` compared with `_ref.csv` in FMPy's band). The
  validator skips the FMI 3.0 folders (it knows FMI 1.0 and 2.0 only).
* Every FMU of both versions has a result of fmi-rs, and every FMI 2.0 one of FMPy and of our
  master, as the tests recorded them; each FMU's ReadMe.txt names every importer.
"""

import subprocess
from pathlib import Path

from fmpy.cross_check.validate_vendor_repo import validate_repo

from conftest import registered_ids
from fmu_helpers import FMU_DIR, REPO

IMPORTERS = ["fmi-rs", "FMPy", "microrobot-master", "fmutool", "libcosim", "ecos", "wine"]


def test_compatibility_folder(tmp_path):
    out = tmp_path / "compatibility"
    proc = subprocess.run(["cargo", "microrobot", "compatibility", "--fmus", str(FMU_DIR), "--out", str(out)],
                          cwd=REPO, capture_output=True, text=True, timeout=900)
    assert proc.returncode == 0, proc.stderr
    fmu_count, result_count, problems = validate_repo(str(out))
    assert problems == [], problems
    ids = registered_ids()
    assert fmu_count >= 2 * len(ids) and result_count >= 3 * len(ids), (fmu_count, result_count)
    for version, platform, importers in [("2.0", "linux64", ["fmi-rs", "FMPy", "microrobot-master"]),
                                         ("3.0", "x86_64-linux", ["fmi-rs"])]:
        for i in ids:
            readme = next((out / "fmus" / version / "cs" / platform / "microrobot").glob(f"*/{i}/ReadMe.txt"))
            text = readme.read_text()
            assert all(f"- {name}" in text for name in IMPORTERS), text
            for importer in importers:
                passed = list((out / "results" / version / "cs" / platform / importer).glob(f"*/microrobot/*/{i}/passed"))
                assert len(passed) == 1, (version, importer, i)
                assert (passed[0].parent / f"{i}_out.csv").is_file()
                assert f"- {importer} " in text and "passed:" in text, text

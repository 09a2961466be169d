"""Results must not depend on the host's locale (decimal comma in de_DE)."""

import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

HERE = Path(__file__).resolve().parent

# The child adopts the environment's locale for every category, as a host
# application (a GUI tool, an importer written in C) would with
# setlocale(LC_ALL, ""); Python itself only adopts LC_CTYPE.
CHILD = textwrap.dedent("""
    import locale, sys
    import numpy as np
    sys.path.insert(0, sys.argv[2])
    want = sys.argv[3]
    got = locale.setlocale(locale.LC_ALL, "")
    if want != "C":
        assert locale.localeconv()["decimal_point"] == ",", locale.localeconv()
    from fmpy import simulate_fmu
    from fmu_helpers import fmu_path
    v = np.array([(0.0, 1.2), (1.0, 1.2)], dtype=[("time", "f8"), ("V_s", "f8")])
    motor = simulate_fmu(str(fmu_path("VibrationMotor")), input=v, stop_time=0.05,
                         step_size=1e-5, output_interval=1e-4,
                         start_values={"m": 0.00021, "r": 0.00177, "theta_start": 0.3})
    # exercises the CSV feed-forward table (a decimal-point file) and a String parameter
    vd = np.array([(0.0, 0.0), (0.1, 1.5e-3)], dtype=[("time", "f8"), ("v_des", "f8")])
    pc = simulate_fmu(str(fmu_path("PositionController")), input=vd, stop_time=0.1,
                      step_size=1e-3, output_interval=1e-3,
                      start_values={"feedforward_table": "feedforward.csv", "offset": 150.5})
    np.savez(sys.argv[1], motor=motor, pc=pc, loc=np.array(got))
""")


def _run(tmp_path, loc):
    env = dict(os.environ, LC_ALL=loc, LANG=loc, LANGUAGE="")
    out = tmp_path / f"{loc}.npz"
    proc = subprocess.run([sys.executable, "-c", CHILD, str(out), str(HERE), loc],
                          env=env, capture_output=True, text=True, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return np.load(out)


def test_results_identical_under_german_locale(tmp_path):
    avail = subprocess.run(["locale", "-a"], capture_output=True, text=True).stdout.lower()
    if "de_de.utf8" not in avail and "de_de.utf-8" not in avail:
        pytest.fail("locale de_DE.UTF-8 is not installed; install it with: apt-get install -y "
                    "locales && sed -i 's/^# *de_DE.UTF-8/de_DE.UTF-8/' /etc/locale.gen && locale-gen")
    c = _run(tmp_path, "C")
    de = _run(tmp_path, "de_DE.UTF-8")
    assert str(de["loc"]).startswith("de_DE")
    for key in ("motor", "pc"):
        assert c[key].dtype == de[key].dtype
        assert c[key].tobytes() == de[key].tobytes(), f"{key} differs between C and de_DE"
    # and the runs did something
    assert c["motor"]["omega"][-1] > 800
    assert np.ptp(c["pc"]["omega_ff"]) > 100

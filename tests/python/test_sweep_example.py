"""examples/sweep_platform_mass.py on a tiny sweep: 2 points on a one-worker
LocalCluster (threads, no extra processes), so the second point runs on the
same FMU instances after fmi2Reset."""

import csv

import numpy as np

import sweep_platform_mass as sweep
from fmu_helpers import FMU_DIR, H, run_open_loop


def test_tiny_sweep_writes_csv_and_reset_reproduces_a_fresh_run(tmp_path):
    out = tmp_path / "sweep.csv"
    rows = sweep.main(["--masses", "0.06", "0.12", "--voltages", "1.2",
                       "--workers", "1", "--no-processes", "--csv", str(out),
                       "--fmus", str(FMU_DIR)])
    with open(out, newline="") as f:
        table = list(csv.DictReader(f))
    assert len(table) == 2 == len(rows)
    assert list(table[0].keys()) == sweep.COLUMNS
    masses = sorted(float(r["M_kg"]) for r in table)
    assert masses == [0.06, 0.12]
    for r in table:
        v = float(r["creep_speed_m_per_s"])
        assert float(r["V_d_V"]) == 1.2
        assert -20e-3 < v < -0.5e-3, r         # positive spin creeps in -x
        assert abs(float(r["y_end_m"])) < 1e-12 and abs(float(r["theta_end_rad"])) < 1e-9
        assert 0.0 <= float(r["hop_fraction"]) <= 1.0
    # one worker: both points on the same instances, the second after fmi2Reset
    assert sorted(int(r["run_on_worker"]) for r in table) == [1, 2]
    assert len({r["worker"] for r in table}) == 1
    second = next(r for r in table if int(r["run_on_worker"]) == 2)
    mass = float(second["M_kg"])
    fresh = run_open_loop(1.2, -1.2, 0.3, platform_params={"M": mass})
    k = int(round(0.1 / H))
    v_fresh = (fresh[-1, 1] - fresh[-1 - k, 1]) / 0.1
    print(f"\nsweep: " + ", ".join(f"M={float(r['M_kg'])} kg: {float(r['creep_speed_m_per_s']) * 1e3:.4f} mm/s"
                              for r in table) + f"; fresh run at M={mass}: {v_fresh * 1e3:.4f} mm/s")
    # after reset the instances reproduce a freshly instantiated run exactly
    assert float(second["creep_speed_m_per_s"]) == v_fresh
    assert float(second["x_end_m"]) == fresh[-1, 1]
    assert np.isclose(float(second["hop_fraction"]), fresh[1:, 6].mean(), rtol=0, atol=1e-12)

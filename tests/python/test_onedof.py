"""OneDof (the paper's Figs. 1-2 block) driven by one VibrationMotor in FMPy."""

import numpy as np
import pytest

from fmu_helpers import H, Slave, fmu_path

V = 1.1  # ~1144 rad/s: above the block's slip threshold (~770), below lift-off (~1260)


def run(v, duration=0.25):
    m = Slave(fmu_path("VibrationMotor"), "motor")
    b = Slave(fmu_path("OneDof"), "block")
    try:
        m.start(V_s=v)
        b.start()
        loads, inputs = m.refs("f_x", "f_z"), b.refs("f_x", "f_z")
        th_ref, y_ref, lift_ref = m.refs("theta"), b.refs("y"), b.refs("lifted")
        n = int(round(duration / H))
        theta, y, lifted = np.empty(n + 1), np.empty(n + 1), 0
        for k in range(n + 1):
            theta[k] = m.fmu.getReal(th_ref)[0]
            y[k] = b.fmu.getReal(y_ref)[0]
            if k == n:
                break
            b.fmu.setReal(inputs, m.fmu.getReal(loads))
            m.fmu.doStep(k * H, H)
            b.fmu.doStep(k * H, H)
            lifted += b.fmu.getBoolean(lift_ref)[0]
        return theta, y, lifted
    finally:
        m.close()
        b.close()


def per_revolution(theta, y):
    rev = np.floor(np.abs(theta) / (2 * np.pi)).astype(int)
    starts = np.flatnonzero(np.diff(rev)) + 1
    return np.diff(y[starts])


@pytest.mark.parametrize("v", [V])
def test_displacement_per_revolution_reverses_with_spin(v):
    th_f, y_f, lift_f = run(+v)
    th_b, y_b, lift_b = run(-v)
    assert th_f[-1] > 200 and th_b[-1] < -200          # spins both ways
    assert lift_f == 0 and lift_b == 0                   # no hopping at this speed
    dy_f, dy_b = per_revolution(th_f, y_f)[-10:], per_revolution(th_b, y_b)[-10:]
    assert len(dy_f) == 10 and len(dy_b) == 10
    print(f"\nOneDof at +-{v} V: displacement per revolution (last 10 revs) "
          f"{dy_f.mean() * 1e6:+.4f} um / {dy_b.mean() * 1e6:+.4f} um; "
          f"y(0.25 s) = {y_f[-1] * 1e6:+.3f} / {y_b[-1] * 1e6:+.3f} um")
    # positive spin with phi = +90 deg moves the block in -y (documented convention)
    assert np.all(dy_f < -1e-6) and np.all(dy_b > 1e-6)
    # steady state: revolutions repeat to within 0.1 %
    assert np.ptp(dy_f) < 1e-3 * abs(dy_f.mean())
    # one eccentric on a line is symmetric under theta -> -theta: exact reversal
    assert np.allclose(dy_b, -dy_f, rtol=1e-9, atol=0)

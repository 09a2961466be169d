"""SpeedController + VibrationMotor loop, and the refusals of bad parameters at
fmi2ExitInitializationMode (PositionController's table, TrajectoryGenerator's v_c)."""

import re
import zipfile

import numpy as np
import pytest
from fmpy.fmi1 import FMICallException

from fmu_helpers import H, Log, Slave, fmu_path


def test_speed_step_settles_within_20ms():
    m = Slave(fmu_path("VibrationMotor"), "motor")
    c = Slave(fmu_path("SpeedController"), "speed")
    t_step, duration, w0, w1 = 0.02, 0.08, 1200.0, 1000.0
    try:
        m.start(omega_start=w0)   # start on the 1200 rad/s reference
        c.start()
        w_ref, th_ref, v_ref = m.refs("omega"), m.refs("theta"), m.refs("V_s")
        c_in, c_out = c.refs("omega_ref", "omega", "theta"), c.refs("V_s")
        sat_ref = c.refs("saturated")
        n = int(round(duration / H))
        k_step = int(round(t_step / H))
        w = np.empty(n + 1)
        saturated = 0
        for k in range(n + 1):
            # Gauss-Seidel: motor outputs -> controller inputs -> V_s (direct
            # feed-through) -> motor input, then step both
            om = m.fmu.getReal(w_ref)[0]
            th = m.fmu.getReal(th_ref)[0]
            w[k] = om
            if k == n:
                break
            ref = w0 if k < k_step else w1
            c.fmu.setReal(c_in, [ref, om, th])
            m.fmu.setReal(v_ref, c.fmu.getReal(c_out))
            saturated += c.fmu.getBoolean(sat_ref)[0]
            m.fmu.doStep(k * H, H)
            c.fmu.doStep(k * H, H)
    finally:
        m.close()
        c.close()
    t = np.arange(n + 1) * H
    assert abs(w[k_step] - w0) < 0.02 * w0            # held 1200 before the step
    outside = np.flatnonzero((t >= t_step) & (np.abs(w - w1) > 0.02 * w1))
    settle = (t[outside[-1]] + H - t_step) if len(outside) else 0.0
    undershoot = w1 - w[k_step:].min()
    print(f"\nspeed step {w0:.0f} -> {w1:.0f} rad/s: enters and stays in +-2 % after "
          f"{settle * 1e3:.2f} ms, undershoot {undershoot:.1f} rad/s, final {w[-1]:.3f} rad/s, "
          f"saturated steps {saturated}")
    assert settle <= 0.020
    assert settle > 0.002                              # a real transient, not a jump
    assert abs(w[-1] - w1) < 0.005 * w1


def _garble(src, dst, member, data):
    with zipfile.ZipFile(src) as zin, zipfile.ZipFile(dst, "w", zipfile.ZIP_DEFLATED) as zout:
        names = zin.namelist()
        assert member in names, names
        for info in zin.infolist():
            zout.writestr(info, data if info.filename == member else zin.read(info.filename))


def _exit_init_error(slave, log):
    slave.fmu.setupExperiment(startTime=0.0)
    slave.fmu.enterInitializationMode()
    with pytest.raises(FMICallException) as exc:
        slave.fmu.exitInitializationMode()
    assert exc.value.status == 3, exc.value          # fmi2Error
    assert "fmi2ExitInitializationMode" in str(exc.value)
    errors = log.errors()
    assert errors, log.text()
    return " ".join(errors)


@pytest.mark.parametrize("garbage", [
    b"\x00\xff\xfe not text at all",
    b"omega_rad_per_s,velocity_m_per_s\nfast,slow\n1,2,3\n",
])
def test_position_controller_refuses_garbled_table(tmp_path, garbage):
    bad = tmp_path / "PositionController.fmu"
    _garble(fmu_path("PositionController"), bad, "resources/feedforward.csv", garbage)
    log = Log()
    pc = Slave(bad, "pc", log=log, unzipdir=None)
    try:
        message = _exit_init_error(pc, log)
    finally:
        pc.fmu.freeInstance()
    print(f"\n{message}")
    assert "feedforward.csv" in message and "resources" in message


def test_position_controller_refuses_missing_table(tmp_path):
    missing = tmp_path / "no-such-dir" / "ff.csv"
    log = Log()
    pc = Slave(fmu_path("PositionController"), "pc", log=log)
    try:
        pc.fmu.setString(pc.refs("feedforward_table"), [str(missing)])
        message = _exit_init_error(pc, log)
    finally:
        pc.fmu.freeInstance()
    print(f"\n{message}")
    assert str(missing) in message


def test_trajectory_generator_refuses_infeasible_cruise_velocity():
    log = Log()
    tg = Slave(fmu_path("TrajectoryGenerator"), "tg", log=log)
    try:
        tg.set(v_c=1e-3)  # 100 um in 0.9 s needs 1.11e-4 < |v_c| <= 2.22e-4 m/s
        message = _exit_init_error(tg, log)
    finally:
        tg.fmu.freeInstance()
    print(f"\n{message}")
    assert "v_c" in message
    bounds = [float(x) for x in re.findall(r"\d+(?:\.\d+)?e-?\d+", message)]
    assert any(abs(b - 1e-4 / 0.9) < 1e-12 for b in bounds), message
    assert any(abs(b - 2e-4 / 0.9) < 1e-12 for b in bounds), message

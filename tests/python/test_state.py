"""FMU-state round trip through FMPy: get, serialize, deserialize, set, continue."""

import numpy as np
import pytest

from fmu_helpers import H, Slave, fmu_path


def _continue(fmu, refs, k0, n):
    out = []
    for k in range(k0, k0 + n):
        fmu.doStep(k * H, H)
        out.append(fmu.getReal(refs))
    return np.array(out)


@pytest.mark.parametrize("name,inputs,outputs", [
    ("VibrationMotor", {"V_s": 1.2}, ["theta", "omega", "f_x", "f_z", "n_y", "current"]),
    ("Platform", {"f_x_d": 0.3, "f_x_e": 0.3, "f_z_d": -0.05, "f_z_e": -0.05},
     ["x", "y", "theta", "v_x", "N_1", "N_2", "N_3", "F_1x", "F_2x"]),
])
def test_state_round_trip_is_bit_identical(name, inputs, outputs):
    a = Slave(fmu_path(name), "a")
    b = Slave(fmu_path(name), "b")
    try:
        a.start(**inputs)
        refs = a.refs(*outputs)
        _continue(a.fmu, refs, 0, 1000)
        state = a.fmu.getFMUstate()
        blob = a.fmu.serializeFMUstate(state)
        a.fmu.freeFMUstate(state)
        assert isinstance(blob, bytes) and len(blob) > 0
        first = _continue(a.fmu, refs, 1000, 500)
        # same instance, back in time from the serialized bytes
        s1 = a.fmu.deSerializeFMUstate(blob)
        a.fmu.setFMUstate(s1)
        a.fmu.freeFMUstate(s1)
        again = _continue(a.fmu, refs, 1000, 500)
        # a fresh instance that never saw the inputs: the state carries them
        b.start()
        s2 = b.fmu.deSerializeFMUstate(blob)
        b.fmu.setFMUstate(s2)
        b.fmu.freeFMUstate(s2)
        other = _continue(b.fmu, refs, 1000, 500)
    finally:
        a.close()
        b.close()
    print(f"\n{name}: serialized state {len(blob)} bytes")
    assert np.any(first != first[0])            # it is really moving
    assert first.tobytes() == again.tobytes()   # bit for bit
    assert first.tobytes() == other.tobytes()

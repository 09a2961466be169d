"""The Python package of the master (python/, `import microrobot`) against the CLI
(`microrobot run`) on the same .ssp: identical arrays, identical error messages, parameters
applied as an ssd binding would apply them; the GIL released; the Dask sweep example on a
LocalCluster. The package is built and installed by scripts/python-package.sh."""

import csv
import pickle
import re
import subprocess
import threading
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pytest

import microrobot
from fmu_helpers import FMU_DIR

REPO = Path(__file__).resolve().parents[2]
CLI = REPO / "target" / "release" / "microrobot"
FIG10 = REPO / "scenarios" / "fig10_closed_loop"


@pytest.fixture(scope="module")
def ssp():
    """The closed loop as the wheel bundles it (scripts/python-package.sh packs it from
    scenarios/fig10_closed_loop with `microrobot ssp`)."""
    path = microrobot.bundled_scenarios().get("fig10_closed_loop")
    assert path is not None and path.is_file(), "the wheel has no fig10_closed_loop.ssp: run scripts/python-package.sh"
    return path


def cli(*args, check=True):
    assert CLI.is_file(), f"{CLI} is missing: cargo fmus builds it"
    p = subprocess.run([str(CLI), *map(str, args)], capture_output=True, text=True, cwd=REPO)
    if check:
        assert p.returncode == 0, p.stderr
    return p


def read_csv(path):
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    names = rows[0]
    data = np.array([[float(x) for x in r] for r in rows[1:]])
    return names, {n: data[:, i] for i, n in enumerate(names)}


def assert_same(result, names, columns):
    assert list(result.names) == names
    for n in names:
        assert np.array_equal(result[n], columns[n]), n


def cli_error(*args):
    p = cli(*args, check=False)
    assert p.returncode != 0, (p.stdout, p.stderr)
    line = [l for l in p.stderr.splitlines() if l.startswith("error: ")]
    assert line, p.stderr
    return line[0][len("error: "):]


def ssd_with(extra_parameters: str, tmp: Path) -> Path:
    """scenarios/fig10_closed_loop with extra system-level ssv:Parameter lines (names
    Component.variable; the system level overrides the component level): added to the system's
    ParameterSet if it has one, else as a new system-level ParameterBinding."""
    text = (FIG10 / "SystemStructure.ssd").read_text()
    system = re.search(r"<ssd:System\b[^>]*>", text)
    elements = text.index("<ssd:Elements>")
    end = text.find("</ssv:Parameters>", system.end(), elements)
    if end >= 0:
        text = text[:end] + extra_parameters + text[end:]
    else:
        block = ('<ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>'
                 '<ssv:ParameterSet version="1.0" name="test"><ssv:Parameters>' + extra_parameters +
                 '</ssv:Parameters></ssv:ParameterSet></ssd:ParameterValues></ssd:ParameterBinding>'
                 '</ssd:ParameterBindings>')
        text = text[:system.end()] + block + text[system.end():]
    folder = tmp / "fig10_modified"
    folder.mkdir()
    (folder / "SystemStructure.ssd").write_text(text)
    return folder


# ------------------------------------------------------------------ same arrays as the CLI

def test_default_run_is_the_cli_run_array_for_array(ssp, tmp_path):
    cli("run", ssp, "--out", tmp_path)
    names, cols = read_csv(tmp_path / "results.csv")
    r = microrobot.run(ssp)
    assert_same(r, names, cols)
    # the ssd default since issue 23: h = 5e-5 s, order 2 (18,000 steps of 0.9 s)
    assert len(r) == 9001 and r.steps == 18000 and r.method == "gauss-seidel" and r.interpolation == 2
    # the summary is what numpy computes from the CLI's CSV
    s = r.summary()
    assert s.max_abs_e_x == np.max(np.abs(cols["PositionController.e_x"]))
    assert s.e_x_end == cols["PositionController.e_x"][-1]
    assert s.max_abs_theta == np.max(np.abs(cols["Platform.theta"]))
    assert s.hop_fraction == np.mean(cols["Platform.hopping"] != 0)
    assert s.end_time == 0.9
    print(f"\nfig10: {s}; load {r.load_time:.3f} s, run {r.wall_time:.3f} s")


def test_options_as_on_the_command_line(ssp, tmp_path):
    sig = ["Platform.x", "PositionController.e_x", "MotorD.omega", "SpeedD.V_s"]
    cli("run", ssp, "--out", tmp_path, "--method", "jacobi", "--step", "2e-5", "--stop", "0.2",
        "--interval", "1e-3", "--signals", ",".join(sig), "--plot", "Platform.x")
    names, cols = read_csv(tmp_path / "results.csv")
    r = microrobot.run(ssp, method="jacobi", step=2e-5, stop=0.2, output_interval=1e-3, signals=sig)
    assert_same(r, names, cols)
    assert r.method == "jacobi" and r.step == 2e-5 and len(r) == 201


def test_parameters_act_as_an_ssd_binding(ssp, tmp_path):
    folder = ssd_with('<ssv:Parameter name="Platform.M"><ssv:Real value="0.15"/></ssv:Parameter>'
                      '<ssv:Parameter name="PositionController.k_theta_d_pos"><ssv:Real value="1e5"/></ssv:Parameter>',
                      tmp_path)
    cli("run", folder, "--fmus", FMU_DIR, "--out", tmp_path / "out", "--stop", "0.4")
    names, cols = read_csv(tmp_path / "out" / "results.csv")
    params = {"Platform.M": 0.15, "PositionController.k_theta_d_pos": 1e5}
    r = microrobot.run(ssp, params, stop=0.4)
    assert_same(r, names, cols)
    default = microrobot.run(ssp, stop=0.4)
    assert not np.array_equal(default["Platform.x"], r["Platform.x"])  # the values took effect
    # An int is taken as Real for a Real variable; numpy scalars work too.
    a = microrobot.run(ssp, {"Trajectory.t_f": 1}, stop=0.3, signals=["Trajectory.x_des"])
    b = microrobot.run(ssp, {"Trajectory.t_f": np.float64(1.0)}, stop=0.3, signals=["Trajectory.x_des"])
    assert np.array_equal(a["Trajectory.x_des"], b["Trajectory.x_des"])
    assert not np.array_equal(a["Trajectory.x_des"], default["Trajectory.x_des"][:len(a)])


def test_scenario_object_runs_repeatedly_and_reports_the_ssd(ssp):
    sc = microrobot.Scenario(ssp)
    assert sc.name == "fig10_closed_loop"
    assert sc.components[0] == "Trajectory" and "Platform" in sc.components
    assert sc.parameters["Platform.c_x"] == 0.002
    exp = sc.experiment
    assert exp["start"] == 0.0 and exp["stop"] == 0.9
    assert "Platform.hopping" in sc.outputs
    one = sc.run({"Platform.M": 0.1}, stop=0.1)
    two = sc.run({"Platform.M": 0.1}, stop=0.1)
    assert all(np.array_equal(one[n], two[n]) for n in one.names)
    # the run used the ssd's settings
    assert one.step == exp["step"] and one.method == exp["method"]
    assert np.allclose(np.diff(one.time), exp["output_interval"], rtol=1e-9, atol=0)


def test_dataframe_has_the_csv_columns(ssp):
    r = microrobot.run(ssp, stop=0.05)
    df = r.to_pandas()
    assert list(df.columns) == list(r.names)
    assert np.array_equal(df["Platform.x"].to_numpy(), r["Platform.x"])
    assert len(df) == len(r) == 501


# ------------------------------------------------------------------ errors, as the CLI's

def test_unknown_parameter_is_refused_with_the_cli_message(ssp, tmp_path):
    folder = ssd_with('<ssv:Parameter name="Platform.Mass"><ssv:Real value="0.1"/></ssv:Parameter>', tmp_path)
    cli_msg = cli_error("run", folder, "--fmus", FMU_DIR, "--out", tmp_path / "out")
    with pytest.raises(microrobot.ConfigError) as e:
        microrobot.run(ssp, {"Platform.Mass": 0.1})
    tail = ': unknown parameter Platform.Mass: FMU Platform has no variable "Mass"'
    assert str(e.value) == "invalid system: parameters" + tail
    assert cli_msg.endswith(tail), cli_msg
    assert isinstance(e.value, ValueError) and isinstance(e.value, microrobot.MicrorobotError)
    assert not (tmp_path / "out").exists()  # the CLI wrote nothing either
    with pytest.raises(microrobot.ConfigError, match='there is no component "Chassis"'):
        microrobot.run(ssp, {"Chassis.M": 0.1})
    with pytest.raises(microrobot.ConfigError, match="must be named Component.variable"):
        microrobot.run(ssp, {"M": 0.1})


def test_type_mismatch_is_refused_with_the_cli_message(ssp, tmp_path):
    folder = ssd_with('<ssv:Parameter name="Platform.M"><ssv:String value="heavy"/></ssv:Parameter>', tmp_path)
    cli_msg = cli_error("run", folder, "--fmus", FMU_DIR, "--out", tmp_path / "out")
    with pytest.raises(microrobot.ConfigError) as e:
        microrobot.run(ssp, {"Platform.M": "heavy"})
    tail = ": type mismatch: Platform.M is Real in FMU Platform but the parameter value is String"
    assert str(e.value).endswith(tail) and cli_msg.endswith(tail), (str(e.value), cli_msg)
    with pytest.raises(microrobot.ConfigError, match="Platform.M is Real .* value is Boolean"):
        microrobot.run(ssp, {"Platform.M": True})
    with pytest.raises(TypeError, match="Platform.M: a value of type list"):
        microrobot.run(ssp, {"Platform.M": [0.1]})


def test_option_errors_are_the_cli_messages(ssp, tmp_path):
    cases = [
        (dict(signals=["Platform.xx"]), ["--signals", "Platform.xx"]),
        (dict(step=-1e-5), ["--step=-1e-5"]),
        (dict(stop=float("inf")), ["--stop", "inf"]),
        (dict(set_at=[(0.1, "Platform.x_in", 1.0)]), ["--set-at", "0.1:Platform.x_in=1"]),
        (dict(set_at=[(0.1, "SpeedD.omega_ref", 1.0)]), ["--set-at", "0.1:SpeedD.omega_ref=1"]),
    ]
    for kwargs, args in cases:
        with pytest.raises(microrobot.ConfigError) as e:
            microrobot.run(ssp, **kwargs)
        assert str(e.value) == cli_error("run", ssp, "--out", tmp_path / "o", *args), kwargs
    with pytest.raises(microrobot.ConfigError, match='unknown method "rk4"'):
        microrobot.run(ssp, method="rk4")
    with pytest.raises(microrobot.ConfigError, match="no such .ssp file or scenario folder"):
        microrobot.run(tmp_path / "nothing.ssp")


def test_fmu_refusing_a_parameter_at_initialization(ssp, tmp_path):
    folder = ssd_with('<ssv:Parameter name="Platform.M"><ssv:Real value="-1"/></ssv:Parameter>', tmp_path)
    cli_msg = cli_error("run", folder, "--fmus", FMU_DIR, "--out", tmp_path / "out")
    with pytest.raises(microrobot.FmuError) as e:
        microrobot.run(ssp, {"Platform.M": -1.0})
    assert str(e.value) == cli_msg
    assert e.value.instance == "Platform" and e.value.status == 3 and e.value.result is None
    assert f"FMU instance Platform failed: {e.value.call} returned fmi2Error at t = 0" in cli_msg
    assert e.value.messages and all(m in cli_msg for m in e.value.messages)


MOTORS = """<?xml version="1.0" encoding="UTF-8"?>
<ssd:SystemStructureDescription version="1.0" name="motors"
    xmlns:ssd="http://ssp-standard.org/SSP1/SystemStructureDescription"
    xmlns:ssc="http://ssp-standard.org/SSP1/SystemStructureCommon"
    xmlns:ssv="http://ssp-standard.org/SSP1/SystemStructureParameterValues">
  <ssd:System name="Motors">
    <ssd:ParameterBindings><ssd:ParameterBinding><ssd:ParameterValues>
      <ssv:ParameterSet version="1.0" name="p"><ssv:Parameters>
        <ssv:Parameter name="MotorD.V_s"><ssv:Real value="1.2"/></ssv:Parameter>
        <ssv:Parameter name="MotorE.V_s"><ssv:Real value="-1.2"/></ssv:Parameter>
      </ssv:Parameters></ssv:ParameterSet>
    </ssd:ParameterValues></ssd:ParameterBinding></ssd:ParameterBindings>
    <ssd:Elements>
      <ssd:Component name="MotorD" source="resources/VibrationMotor.fmu"><ssd:Connectors>
        <ssd:Connector name="omega" kind="output"><ssc:Real/></ssd:Connector></ssd:Connectors></ssd:Component>
      <ssd:Component name="MotorE" source="resources/VibrationMotor.fmu"><ssd:Connectors>
        <ssd:Connector name="omega" kind="output"><ssc:Real/></ssd:Connector></ssd:Connectors></ssd:Component>
    </ssd:Elements>
  </ssd:System>
  <ssd:DefaultExperiment startTime="0" stopTime="0.05">
    <ssd:Annotations><ssc:Annotation type="org.microrobot.master">
      <mr:Master xmlns:mr="urn:microrobot:master" stepSize="1e-5" outputInterval="1e-3"/>
    </ssc:Annotation></ssd:Annotations>
  </ssd:DefaultExperiment>
</ssd:SystemStructureDescription>
"""


def test_fmu_failing_mid_run_keeps_the_rows_like_the_cli_csv(tmp_path):
    folder = tmp_path / "motors"
    folder.mkdir()
    (folder / "SystemStructure.ssd").write_text(MOTORS)
    p = cli("run", folder, "--fmus", FMU_DIR, "--out", tmp_path / "out", "--set-at", "0.01:MotorE.V_s=NaN",
            check=False)
    assert p.returncode != 0
    names, cols = read_csv(tmp_path / "out" / "results.csv")
    with pytest.raises(microrobot.FmuError) as e:
        microrobot.run(folder, fmus=FMU_DIR, set_at=[(0.01, "MotorE.V_s", float("nan"))])
    err = e.value
    assert f"error: {err}" in p.stderr
    assert (err.instance, err.call, err.status) == ("MotorE", "fmi2DoStep", 3)
    assert abs(err.time - 0.01) < 1e-9 and any("NaN" in m for m in err.messages), err.messages
    assert len(err.result) == 11 == len(cols["time"])  # rows at t = 0 .. 0.01
    assert_same(err.result, names, cols)
    # picklable with its rows, as a Dask worker sends it to the client
    back = pickle.loads(pickle.dumps(err))
    assert (str(back), back.instance, back.call, back.time, back.messages) == \
        (str(err), err.instance, err.call, err.time, err.messages)
    assert_same(back.result, names, cols)


def test_nothing_is_printed(ssp, capfd):
    microrobot.run(ssp, stop=0.05)
    with pytest.raises(microrobot.FmuError):
        microrobot.run(ssp, {"Platform.M": -1.0})
    with pytest.raises(microrobot.ConfigError):
        microrobot.run(ssp, {"Platform.Mass": 1.0})
    out, err = capfd.readouterr()
    assert out == "" and err == ""


# ------------------------------------------------------------------ threads

def test_gil_is_released_while_the_master_runs(ssp):
    """While one thread is inside microrobot.run, another thread keeps running Python code
    (it could not while the GIL was held): the main thread's ticks fall inside the run."""
    sc = microrobot.Scenario(ssp)
    window = {}

    def worker():
        window["enter"] = time.perf_counter()
        sc.run(stop=0.9, signals=["Platform.x"])
        window["exit"] = time.perf_counter()

    t = threading.Thread(target=worker)
    ticks = []
    t.start()
    while t.is_alive():
        ticks.append(time.perf_counter())
    t.join()
    lo, hi = window["enter"], window["exit"]
    middle = [x for x in ticks if lo + 0.25 * (hi - lo) < x < hi - 0.25 * (hi - lo)]
    assert middle, f"no tick of the main thread during the middle half of a {hi - lo:.3f} s run"


def test_threads_give_the_sequential_results(ssp):
    sc = microrobot.Scenario(ssp)
    masses = [0.09, 0.12, 0.15, 0.18]
    seq = [sc.run({"Platform.M": m}, stop=0.2)["Platform.x"] for m in masses]
    with ThreadPoolExecutor(4) as pool:
        par = list(pool.map(lambda m: sc.run({"Platform.M": m}, stop=0.2)["Platform.x"], masses))
    assert all(np.array_equal(a, b) for a, b in zip(seq, par))
    assert not np.array_equal(seq[0], seq[-1])


# ------------------------------------------------------------------ the Dask sweep

def test_sweep_on_a_local_cluster(ssp, tmp_path):
    import sweep_closed_loop as sweep

    out_csv, out_png = tmp_path / "sweep.csv", tmp_path / "sweep.png"
    rows = sweep.main(["--gains", "1e5", "2e5", "--masses", "0.12", "0.15", "--stop", "0.3",
                       "--workers", "2", "--csv", str(out_csv), "--png", str(out_png), "--no-progress"])
    with open(out_csv, newline="") as f:
        table = list(csv.DictReader(f))
    assert len(table) == 4 == len(rows) and list(table[0]) == sweep.COLUMNS
    assert sorted((float(r["k_theta"]), float(r["M_kg"])) for r in table) == \
        [(1e5, 0.12), (1e5, 0.15), (2e5, 0.12), (2e5, 0.15)]
    assert out_png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    # each point is exactly a microrobot.run with those parameters
    for r in table:
        k, m = float(r["k_theta"]), float(r["M_kg"])
        params = {f"PositionController.{g}": k for g in sweep.THETA_GAINS}
        params["Platform.M"] = m
        s = microrobot.run("fig10_closed_loop", params, stop=0.3).summary()
        assert float(r["max_abs_theta_rad"]) == s.max_abs_theta
        assert float(r["max_abs_e_x_m"]) == s.max_abs_e_x
        assert float(r["e_x_end_m"]) == s.e_x_end and float(r["hop_fraction"]) == s.hop_fraction
    assert len({r["max_abs_theta_rad"] for r in table}) == 4  # the parameters reach the runs

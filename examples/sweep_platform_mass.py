#!/usr/bin/env python3
"""Open-loop creep speed of the micro-robot against platform mass and motor voltage,
swept with FMPy on a Dask cluster.

README
======

What it does
------------
Each sweep point co-simulates the open-loop robot: the Platform FMU driven by two
VibrationMotor FMUs, motor D (phi = +pi/2) and motor E (phi = -pi/2), in
translation phase (V_e = -V_d, both eccentrics starting at theta = 0).  Under the
project's sign convention (eq (2) as printed) positive spin, V_d > 0, moves the
robot in -x.  The loop steps the three FMUs with FMPy's FMU2Slave at a fixed
communication step (default 1e-5 s): read the motors' eq (2) loads f_x, f_z, n_y,
set them on the platform, doStep all three.  The creep speed is the mean v_x over
the last `--window` seconds of `--duration` (defaults 0.1 of 0.3 s; the motors
spin up with tau = 21.7 ms).

Each Dask worker thread instantiates the three FMUs once and re-uses them for all
its points with fmi2Reset (FMU2Slave.reset()); the CSV's `run_on_worker` column
counts the runs per instance (1 = freshly instantiated, > 1 = after a reset).
The FMU files are sent to the workers with the tasks (scattered once), so the
workers need no shared file system, only the same Python packages and a
platform that can load the linux64 binaries.

Usage
-----
    scripts/python-env.sh                       # creates .venv with fmpy, dask, ...
    cargo fmus                                  # builds out/fmus/*.fmu
    .venv/bin/python examples/sweep_platform_mass.py            # LocalCluster, all cores
    .venv/bin/python examples/sweep_platform_mass.py \\
        --masses 0.06 0.09 0.12 0.18 0.24 --voltages 1.0 1.2 --csv out/sweep.csv
    .venv/bin/python examples/sweep_platform_mass.py --scheduler tcp://host:8786

Options: --masses (kg, default 0.06..0.24 in 7 points), --voltages (V_d in volts,
default 1.2), --duration, --window, --step, --workers/--threads/--no-processes for
the LocalCluster, --scheduler to use an existing distributed scheduler, --csv
(default out/sweep_platform_mass.csv), --fmus (default out/fmus).

Output: a CSV with one row per point (M_kg, V_d_V, creep_speed_m_per_s,
x_end_m, y_end_m, theta_end_rad, omega_d_end_rad_per_s, hop_fraction, worker,
run_on_worker, wall_s) and the same as a table on stdout.

Expect about 2 s of CPU per point (30 000 steps of three FMUs in a Python loop).
At 1.2 V the default robot (M = 0.12 kg) creeps at about -2.2 mm/s in -x and
hops part of the time (hop_fraction); lighter platforms hop more.
"""

from __future__ import annotations

import argparse
import hashlib
import math
import os
import sys
import tempfile
import threading
import time
import zipfile
from pathlib import Path

from sweep_dask import dask_client, write_csv

REPO = Path(__file__).resolve().parents[1]
DEFAULT_MASSES = [0.06, 0.09, 0.12, 0.15, 0.18, 0.21, 0.24]
COLUMNS = ["M_kg", "V_d_V", "creep_speed_m_per_s", "x_end_m", "y_end_m", "theta_end_rad",
           "omega_d_end_rad_per_s", "hop_fraction", "worker", "run_on_worker", "wall_s"]


# ----------------------------------------------------------------- worker side

def _worker_state():
    """Per-process state of a worker, kept in a synthetic module.

    The task functions are shipped to the workers by value (cloudpickle), so
    their module globals are copied with every task; state that must persist
    between tasks lives in sys.modules of the worker process instead."""
    import types
    state = sys.modules.get("_microrobot_sweep_state")
    if state is None:
        fresh = types.ModuleType("_microrobot_sweep_state")
        fresh.lock = threading.Lock()
        fresh.unpacked = {}          # FMU bundle digest -> extracted FMUs (per process)
        fresh.local = threading.local()  # FMU instances per thread (not thread-safe)
        state = sys.modules.setdefault("_microrobot_sweep_state", fresh)
    return state


def _unpack(bundle: dict[str, bytes], digest: str) -> Path:
    """Extract the FMUs once per worker process."""
    state = _worker_state()
    with state.lock:
        if digest not in state.unpacked:
            root = Path(tempfile.mkdtemp(prefix=f"sweep-{digest[:8]}-"))
            for name, data in bundle.items():
                target = root / name
                target.mkdir()
                fmu = root / f"{name}.fmu"
                fmu.write_bytes(data)
                with zipfile.ZipFile(fmu) as z:
                    z.extractall(target)
            state.unpacked[digest] = root
        return state.unpacked[digest]


class OpenLoopRobot:
    """Two VibrationMotor instances and one Platform, instantiated once."""

    def __init__(self, root: Path, name: str):
        from fmpy import read_model_description
        from fmpy.fmi2 import FMU2Slave

        self.md_m = read_model_description(str(root / "VibrationMotor.fmu"))
        self.md_p = read_model_description(str(root / "Platform.fmu"))
        self.vm = {v.name: v.valueReference for v in self.md_m.modelVariables}
        self.vp = {v.name: v.valueReference for v in self.md_p.modelVariables}

        def slave(md, sub, inst):
            s = FMU2Slave(guid=md.guid, unzipDirectory=str(root / sub),
                          modelIdentifier=md.coSimulation.modelIdentifier,
                          instanceName=f"{name}.{inst}")
            s.instantiate()
            return s

        self.d = slave(self.md_m, "VibrationMotor", "D")
        self.e = slave(self.md_m, "VibrationMotor", "E")
        self.p = slave(self.md_p, "Platform", "P")
        self.runs = 0

    def run(self, mass: float, v_d: float, duration: float, window: float, h: float) -> dict:
        d, e, p, vm, vp = self.d, self.e, self.p, self.vm, self.vp
        if self.runs:
            for s in (d, e, p):
                s.terminate()
                s.reset()            # fmi2Reset: back to the start values
        self.runs += 1
        for s in (d, e, p):
            s.setupExperiment(startTime=0.0)
        d.setReal([vm["phi"]], [math.pi / 2])
        e.setReal([vm["phi"]], [-math.pi / 2])
        p.setReal([vp["M"]], [mass])
        d.setReal([vm["V_s"]], [v_d])
        e.setReal([vm["V_s"]], [-v_d])     # translation phase
        for s in (d, e, p):
            s.enterInitializationMode()
        for s in (d, e, p):
            s.exitInitializationMode()

        loads = [vm["f_x"], vm["f_z"], vm["n_y"]]
        in_d = [vp["f_x_d"], vp["f_z_d"], vp["n_y_d"]]
        in_e = [vp["f_x_e"], vp["f_z_e"], vp["n_y_e"]]
        x_ref, hop_ref = [vp["x"]], [vp["hopping"]]
        n = int(round(duration / h))
        k_window = n - int(round(window / h))
        x_window = 0.0
        hops = 0
        for k in range(n):
            t = k * h
            p.setReal(in_d, d.getReal(loads))
            p.setReal(in_e, e.getReal(loads))
            d.doStep(t, h)
            e.doStep(t, h)
            p.doStep(t, h)
            hops += p.getBoolean(hop_ref)[0]
            if k + 1 == k_window:
                x_window = p.getReal(x_ref)[0]
        x, y, theta = p.getReal([vp["x"], vp["y"], vp["theta"]])
        omega_d = d.getReal([vm["omega"]])[0]
        return {"creep_speed_m_per_s": (x - x_window) / window, "x_end_m": x, "y_end_m": y,
                "theta_end_rad": theta, "omega_d_end_rad_per_s": omega_d,
                "hop_fraction": hops / n}


def simulate_point(bundle: dict[str, bytes], digest: str, mass: float, v_d: float,
                   duration: float, window: float, h: float) -> dict:
    """Dask task: one sweep point on this worker thread's FMU instances."""
    t0 = time.perf_counter()
    local = _worker_state().local
    robots = getattr(local, "robots", None)
    if robots is None:
        robots = local.robots = {}
    if digest not in robots:
        name = f"w{os.getpid()}-{threading.get_ident() % 10000}"
        robots[digest] = OpenLoopRobot(_unpack(bundle, digest), name)
    robot = robots[digest]
    row = {"M_kg": mass, "V_d_V": v_d}
    row.update(robot.run(mass, v_d, duration, window, h))
    try:
        from distributed import get_worker
        worker = get_worker().name
    except Exception:
        worker = f"pid{os.getpid()}"
    row.update(worker=str(worker), run_on_worker=robot.runs,
               wall_s=time.perf_counter() - t0)
    return row


# ----------------------------------------------------------------- client side

def parse_args(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--masses", type=float, nargs="+", default=DEFAULT_MASSES,
                    help="platform masses M in kg")
    ap.add_argument("--voltages", type=float, nargs="+", default=[1.2],
                    help="motor D voltages in V (motor E gets -V)")
    ap.add_argument("--duration", type=float, default=0.3, help="simulated time, s")
    ap.add_argument("--window", type=float, default=0.1,
                    help="creep speed = mean v_x over this final window, s")
    ap.add_argument("--step", type=float, default=1e-5, help="communication step, s")
    ap.add_argument("--fmus", type=Path, default=REPO / "out" / "fmus")
    ap.add_argument("--csv", type=Path, default=REPO / "out" / "sweep_platform_mass.csv")
    ap.add_argument("--scheduler", help="address of a dask.distributed scheduler, "
                    "e.g. tcp://host:8786 (default: start a LocalCluster)")
    ap.add_argument("--workers", type=int, default=None, help="LocalCluster workers")
    ap.add_argument("--threads", type=int, default=1, help="threads per LocalCluster worker")
    ap.add_argument("--no-processes", dest="processes", action="store_false",
                    help="LocalCluster workers as threads of this process")
    return ap.parse_args(argv)


def load_bundle(fmu_dir: Path) -> tuple[dict[str, bytes], str]:
    bundle = {}
    for name in ("VibrationMotor", "Platform"):
        path = fmu_dir / f"{name}.fmu"
        if not path.is_file():
            sys.exit(f"{path} is missing: run cargo fmus first")
        bundle[name] = path.read_bytes()
    digest = hashlib.sha256(b"".join(bundle[k] for k in sorted(bundle))).hexdigest()
    return bundle, digest


def format_table(rows: list[dict]) -> str:
    head = (f"{'M [kg]':>8} {'V_d [V]':>8} {'creep [mm/s]':>13} {'y_end [m]':>10} "
            f"{'theta_end':>10} {'omega_d':>9} {'hop %':>6} {'worker':>10} {'run':>4}")
    lines = [head, "-" * len(head)]
    for r in rows:
        lines.append(f"{r['M_kg']:8.3f} {r['V_d_V']:8.3f} {r['creep_speed_m_per_s'] * 1e3:13.5f} "
                     f"{r['y_end_m']:10.2e} {r['theta_end_rad']:10.2e} "
                     f"{r['omega_d_end_rad_per_s']:9.2f} {r['hop_fraction'] * 100:6.1f} "
                     f"{str(r['worker'])[-10:]:>10} {r['run_on_worker']:4d}")
    return "\n".join(lines)


def main(argv=None) -> list[dict]:
    args = parse_args(argv)

    if __name__ != "__main__":
        # imported (e.g. by the tests): ship this module's functions by value
        # so that worker processes need not import it
        import cloudpickle
        cloudpickle.register_pickle_by_value(sys.modules[__name__])

    bundle, digest = load_bundle(args.fmus)
    points = [(m, v) for v in args.voltages for m in args.masses]

    n_workers = args.workers or min(len(points), os.cpu_count() or 1)
    with dask_client(args.scheduler, n_workers=n_workers, threads_per_worker=args.threads,
                     processes=args.processes) as client:
        t0 = time.perf_counter()
        bundle_f = client.scatter(bundle, broadcast=True)
        futures = [client.submit(simulate_point, bundle_f, digest, m, v, args.duration,
                                 args.window, args.step, pure=False)
                   for m, v in points]
        rows = client.gather(futures)
        wall = time.perf_counter() - t0

    rows.sort(key=lambda r: (r["V_d_V"], r["M_kg"]))
    write_csv(args.csv, rows, COLUMNS)
    print(format_table(rows))
    print(f"{len(rows)} points in {wall:.1f} s wall; CSV: {args.csv}")
    return rows


if __name__ == "__main__":
    main()

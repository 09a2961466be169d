#!/usr/bin/env python3
"""Closed-loop sweep of scenario (c) (paper Fig. 10) over the PositionController's theta gain
and the platform mass, each point a run of the Rust co-simulation master (`microrobot.run`)
on a Dask worker.

What it does
------------
Every grid point runs scenarios/fig10_closed_loop (LSPB to 100 um in 0.9 s, theta held at 0)
with two parameters changed: the four theta gains of eq (11) (PositionController.k_theta_d_pos,
k_theta_d_neg, k_theta_e_pos, k_theta_e_neg, all set to --gains' value; the scenario's default
is 2e5 rad/s per rad) and Platform.M (--masses; default 0.12 kg). It records only the signals
of the summary (PositionController.e_x, Platform.theta, Platform.hopping) and keeps its figures:
max |e_x|, e_x at the end, max |theta|, the hop fraction (of the output points).

The scenario is the `.ssp` bundled in the `microrobot` wheel (name fig10_closed_loop), so a
worker needs the wheel installed and nothing else: no shared file system, no repository.
Give --ssp PATH to run another .ssp (then it must be readable on the workers).

Usage
-----
    bash scripts/python-package.sh          # once: .venv, FMUs, the microrobot wheel installed
    .venv/bin/python examples/sweep_closed_loop.py                     # LocalCluster
    .venv/bin/python examples/sweep_closed_loop.py --workers 2 --gains 1e5 2e5 4e5 --masses 0.09 0.12 0.15
    .venv/bin/dask scheduler &  .venv/bin/dask worker tcp://127.0.0.1:8786 --nworkers 2 --nthreads 1 &
    .venv/bin/python examples/sweep_closed_loop.py --scheduler tcp://127.0.0.1:8786

Output: a CSV (default out/sweep_closed_loop.csv) with one row per point (k_theta, M_kg,
max_abs_e_x_m, e_x_end_m, max_abs_theta_rad, hop_fraction, wall_s, cpu_s, worker), a PNG with two
heat maps, max |theta| and max |e_x| over the grid (default out/sweep_closed_loop.png), and
on stdout the wall time and points per second. Dask's progress bar is drawn on the terminal.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

from sweep_dask import dask_client, write_csv

REPO = Path(__file__).resolve().parents[1]
DEFAULT_GAINS = [5e4, 1e5, 2e5, 4e5]
DEFAULT_MASSES = [0.09, 0.12, 0.15, 0.18]
THETA_GAINS = ("k_theta_d_pos", "k_theta_d_neg", "k_theta_e_pos", "k_theta_e_neg")
COLUMNS = ["k_theta", "M_kg", "max_abs_e_x_m", "e_x_end_m", "max_abs_theta_rad", "hop_fraction",
           "wall_s", "cpu_s", "worker"]


def simulate_point(ssp: str, k_theta: float, mass: float, stop: float | None,
                   step: float | None, method: str | None) -> dict:
    """Dask task: one closed-loop run of the master, its summary figures."""
    import microrobot

    t0, c0 = time.perf_counter(), time.thread_time()
    parameters = {f"PositionController.{g}": k_theta for g in THETA_GAINS}
    parameters["Platform.M"] = mass
    r = microrobot.run(ssp, parameters, stop=stop, step=step, method=method,
                       signals=list(microrobot.SUMMARY_SIGNALS))
    s = r.summary()
    try:
        from distributed import get_worker
        worker = str(get_worker().name)
    except ValueError:  # not on a worker (called directly)
        worker = f"pid{os.getpid()}"
    return {"k_theta": k_theta, "M_kg": mass, "max_abs_e_x_m": s.max_abs_e_x, "e_x_end_m": s.e_x_end,
            "max_abs_theta_rad": s.max_abs_theta, "hop_fraction": s.hop_fraction,
            "wall_s": time.perf_counter() - t0, "cpu_s": time.thread_time() - c0, "worker": worker}


def warm_up() -> str:
    """Run on every worker before the timing starts: imports the package (NumPy with it)."""
    import microrobot
    return microrobot.__version__


def parse_args(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--gains", type=float, nargs="+", default=DEFAULT_GAINS,
                    help="theta gain k_theta of eq (11), rad/s per rad (all four gains)")
    ap.add_argument("--masses", type=float, nargs="+", default=DEFAULT_MASSES, help="platform mass M, kg")
    ap.add_argument("--ssp", default="fig10_closed_loop",
                    help="an .ssp path or a scenario bundled in the wheel (default fig10_closed_loop)")
    ap.add_argument("--stop", type=float, default=None, help="stop time, s (default: the ssd's, 0.9 s)")
    ap.add_argument("--step", type=float, default=None, help="communication step, s (default: the ssd's)")
    ap.add_argument("--method", choices=["gauss-seidel", "jacobi"], default=None)
    ap.add_argument("--scheduler", help="address of a dask.distributed scheduler, e.g. tcp://host:8786 "
                    "(default: start a LocalCluster)")
    ap.add_argument("--workers", type=int, default=None,
                    help="LocalCluster worker processes (default: the number of cores)")
    ap.add_argument("--threads", type=int, default=1, help="threads per LocalCluster worker")
    ap.add_argument("--csv", type=Path, default=REPO / "out" / "sweep_closed_loop.csv")
    ap.add_argument("--png", type=Path, default=REPO / "out" / "sweep_closed_loop.png")
    ap.add_argument("--no-progress", dest="progress", action="store_false", help="no progress bar")
    return ap.parse_args(argv)


def heat_maps(rows: list[dict], gains: list[float], masses: list[float], png: Path, title: str) -> Path:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np
    from matplotlib.colors import LogNorm

    index = {(r["k_theta"], r["M_kg"]): r for r in rows}
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.4), constrained_layout=True)
    panels = [("max_abs_theta_rad", "max |theta| [mrad]", 1e3), ("max_abs_e_x_m", "max |e_x| [um]", 1e6)]
    for ax, (key, label, scale) in zip(axes, panels):
        z = np.array([[index[(g, m)][key] * scale for g in gains] for m in masses])
        lo, hi = float(z.min()), float(z.max())
        norm = LogNorm(lo, hi) if lo > 0 and hi > lo else None  # the values span decades
        im = ax.imshow(z, origin="lower", aspect="auto", cmap="viridis", norm=norm)
        ax.set_xticks(range(len(gains)), [f"{g:.3g}" for g in gains])
        ax.set_yticks(range(len(masses)), [f"{m:.3g}" for m in masses])
        ax.set_xlabel("theta gain k_theta [rad/s per rad]")
        ax.set_ylabel("platform mass M [kg]")
        ax.set_title(label)
        for i in range(len(masses)):
            for j in range(len(gains)):
                light = norm is not None and norm(z[i, j]) < 0.5
                ax.text(j, i, f"{z[i, j]:.3g}", ha="center", va="center", fontsize=8,
                        color="white" if light else "black")
        fig.colorbar(im, ax=ax, label=label + " (log scale)" if norm is not None else label)
    fig.suptitle(title)
    png.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(png, dpi=110)
    plt.close(fig)
    return png


def main(argv=None) -> list[dict]:
    args = parse_args(argv)
    from distributed import progress

    if __name__ != "__main__":
        # imported (e.g. by the tests): ship simulate_point by value, so that the workers
        # need not import this file (as a script, __main__ is shipped by value anyway)
        import sys
        import cloudpickle
        cloudpickle.register_pickle_by_value(sys.modules[__name__])

    points = [(g, m) for m in args.masses for g in args.gains]
    n = args.workers or min(len(points), os.cpu_count() or 1)
    with dask_client(args.scheduler, n_workers=n, threads_per_worker=args.threads,
                     processes=True) as client:
        client.run(warm_up)
        n_workers = len(client.scheduler_info()["workers"])
        t0 = time.perf_counter()
        futures = [client.submit(simulate_point, args.ssp, g, m, args.stop, args.step, args.method,
                                 pure=False) for g, m in points]
        if args.progress:
            progress(futures)
        rows = client.gather(futures)
        wall = time.perf_counter() - t0

    rows.sort(key=lambda r: (r["M_kg"], r["k_theta"]))
    write_csv(args.csv, rows, COLUMNS)
    title = f"scenario (c) fig10_closed_loop: {len(points)} runs of the Rust master on {n_workers} Dask worker(s)"
    heat_maps(rows, args.gains, args.masses, args.png, title)
    print()
    print(f"{'k_theta':>9} {'M [kg]':>7} {'max|e_x| [um]':>14} {'e_x end [um]':>13} "
          f"{'max|theta| [mrad]':>18} {'hop %':>6}")
    for r in rows:
        print(f"{r['k_theta']:9.3g} {r['M_kg']:7.3f} {r['max_abs_e_x_m'] * 1e6:14.3f} "
              f"{r['e_x_end_m'] * 1e6:13.3f} {r['max_abs_theta_rad'] * 1e3:18.4f} {r['hop_fraction'] * 100:6.1f}")
    busy, cpu = (sum(r[k] for r in rows) / len(rows) for k in ("wall_s", "cpu_s"))
    print(f"{len(rows)} points on {n_workers} worker(s) in {wall:.2f} s wall: {len(rows) / wall:.2f} points/s "
          f"(per point on a worker: {busy:.3f} s wall, {cpu:.3f} s CPU)")
    print(f"CSV: {args.csv}\nPNG: {args.png}")
    return rows


if __name__ == "__main__":
    main()

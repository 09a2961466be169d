"""What the two Dask sweep examples share: the client (of a given scheduler, or of a
LocalCluster started and closed here) and the results CSV."""

from __future__ import annotations

import csv
from contextlib import contextmanager
from pathlib import Path


@contextmanager
def dask_client(scheduler: str | None, **local_cluster):
    """A distributed Client of `scheduler`, or of a LocalCluster(**local_cluster) without a
    dashboard; closes the client and the cluster it started."""
    from distributed import Client, LocalCluster

    cluster = None if scheduler else LocalCluster(dashboard_address=None, **local_cluster)
    client = Client(scheduler or cluster)
    try:
        yield client
    finally:
        client.close()
        if cluster is not None:
            cluster.close()


def write_csv(path: Path, rows: list[dict], columns: list[str]) -> None:
    """`rows` under the header `columns`, floats in shortest round-trip form (repr)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=columns)
        w.writeheader()
        for r in rows:
            w.writerow({k: (repr(r[k]) if isinstance(r[k], float) else r[k]) for k in columns})

"""Sweeps on Dask: the arch-threshold sweep at 1 and 2 workers, and the overhead per task.

    .venv/bin/python benchmarks/explore.py [--voussoirs 8 10 12 14 16 18 20 24]

The overhead per task is a sweep of tasks that do nothing (the scheduler's round trip, the
pickling of the parameters and the row) divided by their number; the cluster's start is
timed apart. Speed-up = time at 1 worker / time at 2 workers on this machine's cores.
"""
from __future__ import annotations

import argparse
import os
import pathlib
import sys
import time

ROOT = pathlib.Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from lib.explore import local_cluster, sweep  # noqa: E402
from lib.explore.tasks import arch_threshold  # noqa: E402


def nothing(k: int) -> dict:
    """A task with no work: what a sweep costs per design beyond the design's own time."""
    return {"k": k}


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--voussoirs", type=int, nargs="+", default=[8, 10, 12, 14, 16, 18, 20, 24])
    ap.add_argument("--empty-tasks", type=int, default=500)
    args = ap.parse_args(argv)
    from distributed import Client
    params = [{"voussoirs": n} for n in args.voussoirs]
    rows = []
    serial = time.perf_counter()
    for p in params:
        arch_threshold(**p)
    serial = time.perf_counter() - serial
    for workers in (1, 2):
        t0 = time.perf_counter()
        cluster = local_cluster(workers)
        client = Client(cluster)
        start_s = time.perf_counter() - t0
        try:
            res = sweep(arch_threshold, params, client=client)
            empty = sweep(nothing, [{"k": k} for k in range(args.empty_tasks)], client=client)
        finally:
            client.close()
            cluster.close()
        task_s = sum(r["task_seconds"] for r in res.rows)
        rows.append((workers, start_s, res.seconds, task_s, empty.seconds / args.empty_tasks, len(res.failures)))

    print(f"\n## Arch-threshold sweep on Dask ({len(params)} designs, N = {' '.join(map(str, args.voussoirs))}; "
          f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f})\n")
    print("| workers | cluster start | sweep | sum of task times | speed-up | overhead per task | failed |")
    print("|---:|---:|---:|---:|---:|---:|---:|")
    for workers, start_s, sweep_s, task_s, per_task, failed in rows:
        print(f"| {workers} | {start_s:.2f} s | {sweep_s:.2f} s | {task_s:.2f} s | {rows[0][2] / sweep_s:.2f}× "
              f"| {per_task * 1000:.1f} ms | {failed} |")
    print(f"| in-process, no Dask | — | {serial:.2f} s | — | — | — | — |")
    return 0


if __name__ == "__main__":
    sys.exit(main())

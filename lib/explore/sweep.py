"""Parameter sweeps on ``dask.distributed``: one function over many designs, one row per design.

A sweep maps a module-level function over a list of keyword dicts on a Dask cluster: a
``LocalCluster`` of worker processes on this machine by default (nothing to set up), or any
running cluster given by its scheduler address (``tcp://host:8786`` from ``dask scheduler``,
dask-jobqueue, dask-kubernetes or a hosted Dask). Each row of the result is the task's keyword
arguments merged with what it returned; a task that raises keeps its row, with ``status``
``"failed"`` and the error in plain words, and the other rows are not lost.

The function must be a module-level function of ``lib``. A cluster given by its address needs only
the environment (the packages of ``requirements.txt``), not the project: before the first task the
sweep ships this version of ``lib`` to its scheduler and workers (:mod:`lib.explore.ship`).
"""
from __future__ import annotations

import logging
import os
import threading
import time
from contextlib import contextmanager
from dataclasses import dataclass, field
from typing import Callable, Iterable, Optional

STATUS_DONE = "done"
STATUS_CANCELLED = "cancelled"
STATUS_TIME_LIMIT = "time_limit"


@dataclass(frozen=True)
class SweepResult:
    """The rows of a sweep, in the order of the parameters given.

    ``rows``: one dict per finished task (its parameters, its outputs, ``status`` "ok" or
    "failed", and ``error`` for a failed one). ``status``: "done", "cancelled" or
    "time_limit" (then ``rows`` holds what had finished). ``workers``: the cluster's worker
    count; ``seconds``: wall-clock time of the sweep, s (cluster start excluded).
    """

    rows: tuple
    status: str
    workers: int
    seconds: float
    total: int
    failures: tuple = field(default=())

    @property
    def message(self) -> str:
        """One plain sentence: how many tasks finished, failed, and why the sweep stopped."""
        done = len(self.rows)
        failed = len(self.failures)
        why = {STATUS_DONE: "", STATUS_CANCELLED: " (cancelled)",
               STATUS_TIME_LIMIT: " (stopped at the time limit)"}[self.status]
        text = f"{done} of {self.total} designs computed on {self.workers} workers in {self.seconds:.1f} s{why}"
        return text + (f"; {failed} failed: {self.failures[0]['error']}" if failed else "")

    def table(self):
        """The rows as a pandas DataFrame when pandas is installed, else the list of dicts."""
        try:
            import pandas as pd
        except ImportError:
            return [dict(r) for r in self.rows]
        return pd.DataFrame([dict(r) for r in self.rows])


def _call(fn, params, common=None):
    """Run one task on a worker; an exception becomes a failed row with the parameters kept."""
    t0 = time.perf_counter()
    try:
        out = fn(**params, **(common or {}))
    except Exception as exc:   # any failure of one design must not lose the others
        return {**params, "status": "failed", "error": f"{type(exc).__name__}: {exc}",
                "task_seconds": time.perf_counter() - t0}
    row = {**params, **out}
    row.setdefault("status", "ok")
    row["task_seconds"] = time.perf_counter() - t0
    return row


def local_cluster(workers: Optional[int] = None):
    """A ``LocalCluster`` of ``workers`` single-threaded processes on 127.0.0.1, no dashboard.

    One thread per process: the solvers hold the GIL in Python loops, so processes, not
    threads, use the cores. ``distributed`` already sets ``OPENBLAS_NUM_THREADS=1`` (and the
    OMP/MKL equivalents) in its worker processes.
    """
    from distributed import LocalCluster
    n = workers if workers is not None else (os.cpu_count() or 1)
    if n < 1:
        raise ValueError(f"expected at least 1 worker, got {n}")
    return LocalCluster(n_workers=n, threads_per_worker=1, processes=True, host="127.0.0.1",
                        dashboard_address=None, silence_logs=logging.ERROR)


def _is_local(client) -> bool:
    """True for a client of a ``LocalCluster`` of this process: its workers share our ``sys.path``."""
    from distributed import LocalCluster
    return isinstance(getattr(client, "cluster", None), LocalCluster)


@contextmanager
def connect(scheduler: Optional[str] = None, workers: Optional[int] = None, client=None,
            ship_code: Optional[bool] = None):
    """A ``distributed.Client``: the one given, one on ``scheduler``, or on a new local cluster.

    The project's code is shipped to the cluster (:func:`lib.explore.ship.ship`) unless it is a
    ``LocalCluster`` of this process, whose workers import ``lib`` as we do.

    Parameters
    ----------
    scheduler : str, optional
        Address of a running scheduler (``tcp://127.0.0.1:8786``); its own workers are used.
    workers : int, optional
        Worker processes of the local cluster (default: the machine's cores). Refused with
        ``scheduler``: a remote cluster is sized where it runs.
    client : distributed.Client, optional
        An existing client (a notebook's): used as is and left open.
    ship_code : bool, optional
        Ship ``lib`` to the cluster; default: unless the cluster is a local one of this process.
    """
    def shipped(c):
        if ship_code or (ship_code is None and not _is_local(c)):
            from .ship import ship
            ship(c)
        return c

    if client is not None:
        yield shipped(client)
        return
    from distributed import Client
    if scheduler:
        if workers is not None:
            raise ValueError("--workers sizes a local cluster; a cluster given by --scheduler keeps its own workers")
        try:
            c = Client(scheduler, timeout="10s")
        except OSError as e:   # includes TimeoutError: nothing answers at that address
            raise OSError(f"cannot reach a Dask scheduler at {scheduler} ({type(e).__name__})") from None
        try:
            yield shipped(c)
        finally:
            c.close()
        return
    cluster = local_cluster(workers)
    c = Client(cluster)
    try:
        yield c
    finally:
        c.close()
        cluster.close()


def worker_count(client) -> int:
    return len(client.scheduler_info().get("workers", {}))


def sweep(fn: Callable, params: Iterable[dict], *, client=None, scheduler: Optional[str] = None,
          workers: Optional[int] = None, progress: Optional[Callable[[float, str], None]] = None,
          cancel: Optional[threading.Event] = None, time_limit_s: Optional[float] = None,
          common: Optional[dict] = None, poll_s: float = 0.2, ship_code: Optional[bool] = None) -> SweepResult:
    """Run ``fn(**p)`` for every ``p`` of ``params`` on a Dask cluster.

    Parameters
    ----------
    fn : callable
        A module-level function (picklable by reference) returning a dict of outputs.
    params : iterable of dict
        Keyword arguments, one dict per design.
    client, scheduler, workers
        Where to run (see :func:`connect`); default a local cluster with one process per core.
    progress : callable, optional
        ``progress(fraction, message)`` after each finished task (e.g. :func:`notebook_progress`).
    cancel : threading.Event, optional
        Set it to stop: the tasks not yet finished are cancelled on the cluster, and the rows
        already finished are returned with status "cancelled".
    time_limit_s : float, optional
        Wall-clock budget of the whole sweep, s; then the rest is cancelled ("time_limit").
    common : dict, optional
        Keyword arguments given to every task and left out of the rows (e.g. a document's
        JSON text: workers of a remote cluster need no shared file system).
    ship_code : bool, optional
        Ship ``lib`` to the cluster first (see :func:`connect`; default: unless it is local).

    Returns
    -------
    SweepResult
        Rows in the order of ``params``; failed tasks keep their row (``status`` "failed").
    """
    params = [dict(p) for p in params]
    with connect(scheduler, workers, client, ship_code) as c:
        return _run(c, fn, params, common, progress, cancel, time_limit_s, poll_s)


def _run(client, fn, params, common, progress, cancel, time_limit_s, poll_s):
    from distributed import wait
    t0 = time.perf_counter()
    n = len(params)
    if progress:
        progress(0.0, f"0 of {n} designs")
    # pure=False: the same parameters twice are two runs (time-limited solvers need not repeat).
    futures = [client.submit(_call, fn, p, common, pure=False) for p in params]
    index = {f.key: i for i, f in enumerate(futures)}
    rows: dict[int, dict] = {}
    pending = set(futures)
    status = STATUS_DONE
    deadline = None if time_limit_s is None else t0 + time_limit_s
    while pending:
        if cancel is not None and cancel.is_set():
            status = STATUS_CANCELLED
            break
        if deadline is not None and time.perf_counter() >= deadline:
            status = STATUS_TIME_LIMIT
            break
        try:
            done, pending = wait(list(pending), timeout=poll_s, return_when="FIRST_COMPLETED")
        except TimeoutError:
            continue
        pending = set(pending)
        for f in done:
            i = index[f.key]
            if f.status == "finished":
                rows[i] = f.result()
            else:   # the worker died or the task could not run: keep the design and say why
                try:
                    exc = f.exception()
                except Exception as e:   # a future cancelled on the cluster has no exception to give
                    exc = e
                rows[i] = {**params[i], "status": "failed", "error": f"{type(exc).__name__}: {exc}"}
        if progress and done:
            progress(len(rows) / n, f"{len(rows)} of {n} designs")
    if pending:
        client.cancel(list(pending))
    ordered = tuple(rows[i] for i in sorted(rows))
    failures = tuple(r for r in ordered if r.get("status") == "failed")
    res = SweepResult(ordered, status, worker_count(client), time.perf_counter() - t0, n, failures)
    if progress:
        progress(len(rows) / n if n else 1.0, res.message)
    return res


def notebook_progress(description: str = "sweep"):
    """A ``progress(fraction, message)`` that draws an ipywidgets bar and a label in the notebook.

    ipywidgets is loaded when this is called, through ``importlib``: ``lib.explore`` imports no
    UI package (the layer rule; the CLI and the Dask workers never load ipywidgets), and a
    notebook that asks for a bar has ipywidgets anyway. Raises ImportError without it.
    """
    import importlib
    w = importlib.import_module("ipywidgets")
    display = importlib.import_module("IPython.display").display
    bar = w.FloatProgress(value=0.0, min=0.0, max=1.0, description=description)
    label = w.Label("")
    display(w.HBox([bar, label]))

    def progress(fraction, message):
        bar.value = max(0.0, min(1.0, float(fraction)))
        label.value = message
    return progress

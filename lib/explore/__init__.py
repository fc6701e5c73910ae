"""Design sweeps on Dask: many designs, one table.

>>> from lib.explore import sweep
>>> from lib.explore.tasks import arch_threshold
>>> res = sweep(arch_threshold, [{"voussoirs": n} for n in (12, 20, 40)])   # doctest: +SKIP
>>> res.table()                                                              # doctest: +SKIP

``sweep`` runs on a ``LocalCluster`` by default, or on any cluster by ``scheduler=ADDRESS``
(see :mod:`lib.explore.sweep`); ``python -m lib.explore`` is the command line.
"""
from .sweep import SweepResult, connect, local_cluster, notebook_progress, sweep

__all__ = ["SweepResult", "connect", "local_cluster", "notebook_progress", "sweep"]

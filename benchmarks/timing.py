"""The one timing helper of the benchmarks (run as scripts, so this folder is on sys.path)."""
from __future__ import annotations

import statistics
import time


def median_time(fn, repeat: int = 5):
    """(median s, best s, what the last call returned) of ``repeat`` calls of ``fn()``.

    The machine is shared: the best run is the cleaner figure, the median the typical one.
    """
    times, out = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times), min(times), out

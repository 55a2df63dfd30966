"""Shared by the benchmarks that time a call: its median over repeated runs."""

from __future__ import annotations

import statistics
import time


def median_ms(fn, n: int = 30) -> float:
    """The median wall time of ``n`` calls of ``fn()``, in ms."""
    times = []
    for _ in range(n):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return 1e3 * statistics.median(times)

"""Wall-clock timing shared by the benchmark scripts (run as ``python tools/bench_*.py``,
so this folder is on ``sys.path``)."""

from __future__ import annotations

import time


def best_of(runs: int, fn):
    """``(best wall time in s, fn's last result)`` over ``runs`` calls of ``fn()``."""
    best, out = float("inf"), None
    for _ in range(runs):
        began = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - began)
    return best, out


def best_time(fn, repeat: int, *, warm_up: bool = False) -> float:
    """The best wall time (s) of ``repeat`` calls of ``fn()`` (after one untimed call with
    ``warm_up``)."""
    if warm_up:
        fn()
    return best_of(repeat, fn)[0]

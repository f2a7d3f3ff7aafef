"""BLAS held at one thread around many small dense calls (`single_blas_thread`).

OpenBLAS at its default 2 threads made small `eigh`/solve calls take 12–15 ms instead of
0.18 ms, intermittently: the MJTO solvers (`planner.mj.optimal_times`) and the transition
optimizer of `planner.compose` run at one thread.
"""

from __future__ import annotations

_CONTROLLER: list = []


def single_blas_thread():
    """A context manager holding BLAS at one thread. The controller is made once:
    `threadpoolctl.threadpool_limits` alone rescans the loaded libraries at every call
    (0.7–3 ms)."""
    if not _CONTROLLER:
        from threadpoolctl import ThreadpoolController

        _CONTROLLER.append(ThreadpoolController())
    return _CONTROLLER[0].limit(limits=1, user_api="blas")

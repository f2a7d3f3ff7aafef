#!/usr/bin/env python3
"""Benchmarks of the minimum-jerk core, as ratios against references measured in this run.

    python tools/bench_mj.py            # everything (a few minutes: the SCP reference is slow)
    python tools/bench_mj.py --quick    # smaller SCP budget

Prints, never asserts. Timings are the minimum over repetitions, reference and ours
interleaved, so machine noise hits both alike.

1. MJTF, banded solver vs scipy's ``make_interp_spline(k=5)`` (the same function) at
   n = 10 … 10,000 via points in 3-D: time, ratio, growth and the largest difference.
2. MJTF as a MathematicalProgram QP (Clarabel, OSQP) at n = 100 against the banded path.
3. MJTO at n = 5, 20, 50, 200 (random and "planted" via points: samples of one
   point-to-point motion, whose optimal times are known): SNOPT (default), IPOPT and the
   exact-Hessian Newton method against the seed's alternation (SCP), with costs.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from _timing import best_time
from scipy.interpolate import make_interp_spline

from planner.mj import mjtf, mjto, point_to_point
from planner.mj.optimal_times import scp
from planner.mj.optimal_times.strategy import Problem, initial_guesses


def interleaved(funcs, repeat: int):
    """Minimum time of each function, calls interleaved."""
    for f in funcs:
        f()
    best = [np.inf] * len(funcs)
    for _ in range(repeat):
        for i, f in enumerate(funcs):
            began = time.perf_counter()
            f()
            best[i] = min(best[i], time.perf_counter() - began)
    return best


def bench_mjtf(rng):
    print("1. MJTF (3-D) banded solver vs scipy make_interp_spline(k=5)")
    print(f"{'n':>7} {'ours ms':>9} {'scipy ms':>9} {'ratio':>6} {'max diff':>9}")
    zero = np.zeros(3)
    bc = ([(1, zero), (2, zero)], [(1, zero), (2, zero)])
    times_ours = {}
    for n in (10, 100, 1000, 10000):
        pts = np.cumsum(rng.normal(size=(n, 3)), axis=0)
        t = np.concatenate([[0.0], np.cumsum(rng.uniform(0.5, 1.5, n - 1))])
        repeat = 200 if n <= 1000 else 60
        ours, ref = interleaved(
            [lambda t=t, p=pts: mjtf(t, p),
             lambda t=t, p=pts: make_interp_spline(t, p, k=5, bc_type=bc)], repeat)
        tt = np.linspace(t[0], t[-1], 20 * n)
        diff = np.max(np.abs(mjtf(t, pts).eval(tt)
                             - make_interp_spline(t, pts, k=5, bc_type=bc)(tt)))
        times_ours[n] = ours
        print(f"{n:>7} {ours * 1e3:>9.3f} {ref * 1e3:>9.3f} {ours / ref:>6.2f} {diff:>9.1e}")
    print(f"growth 1,000 → 10,000 via points: ×{times_ours[10000] / times_ours[1000]:.1f} "
          "(linear = ×10)")


def bench_qp(rng):
    print("\n2. MJTF as a MathematicalProgram QP, n = 100 (3-D), build + solve")
    n = 100
    pts = np.cumsum(rng.normal(size=(n, 3)), axis=0)
    t = np.concatenate([[0.0], np.cumsum(rng.uniform(0.5, 1.5, n - 1))])
    ref = mjtf(t, pts)
    tt = np.linspace(t[0], t[-1], 5000)
    banded = best_time(lambda: mjtf(t, pts), 50)
    print(f"{'solver':>9} {'ms':>8} {'vs banded':>10} {'max rel diff':>13}")
    print(f"{'banded':>9} {banded * 1e3:>8.3f} {1.0:>10.1f}")
    for solver in ("clarabel", "osqp"):
        elapsed = best_time(lambda s=solver: mjtf(t, pts, solver=s), 5)
        traj = mjtf(t, pts, solver=solver)
        rel = np.max(np.abs(traj.eval(tt) - ref.eval(tt))) / np.max(np.abs(ref.eval(tt)))
        print(f"{solver:>9} {elapsed * 1e3:>8.2f} {elapsed / banded:>10.0f} {rel:>13.1e}")


def planted(rng, n, d=3):
    p2p = point_to_point(np.zeros(d), rng.normal(size=d), 1.0)
    gaps = rng.uniform(0.2, 1.8, n - 1)
    times = np.concatenate([[0.0], np.cumsum(gaps)]) / gaps.sum()
    return p2p.eval(times), times, p2p.jerk_cost()


def bench_mjto(rng, scp_budget: float):
    print("\n3. MJTO (3-D): total time of mjto(...), ms; cost relative to the best found")
    print(f"   SCP (the seed's alternation) runs until it converges or for {scp_budget:g} s")
    header = (f"{'case':>8} {'n':>4} {'snopt':>8} {'newton':>8} {'ipopt':>8} {'scp':>10} "
              f"{'scp/snopt':>9} {'snopt J/best-1':>14} {'scp J/best-1':>12}")
    print(header)
    zero = (np.zeros(3), np.zeros(3))
    for case in ("random", "planted"):
        for n in (5, 20, 50, 200):
            if case == "random":
                pts = np.cumsum(rng.normal(size=(n, 3)), axis=0)
                duration = 0.25 * n
            else:
                pts, _, _ = planted(rng, n)
                duration = 1.0
            row = {}
            costs = {}
            for method in ("snopt", "newton", "ipopt"):
                try:
                    mjto(pts, duration, method=method)  # warm (library loading)
                    row[method] = best_time(
                        lambda m=method, p=pts, d=duration: mjto(p, d, method=m), 3)
                    costs[method] = mjto(pts, duration, method=method).info.cost
                except Exception as exc:  # noqa: BLE001 - report, don't stop the benchmark
                    row[method], costs[method] = np.nan, np.nan
                    print(f"   {method} failed at n={n} ({case}): {str(exc)[:80]}")
            problem = Problem(pts, zero, zero, duration, duration / (n - 1) * 1e-3)
            h0 = min(initial_guesses(problem), key=lambda g: g[2])[1]  # mjto's start
            began = time.perf_counter()
            scp_cost, capped = _scp_with_budget(problem, h0, scp_budget)
            scp_time = time.perf_counter() - began
            best = np.nanmin([costs["snopt"], costs["newton"], costs["ipopt"], scp_cost])
            scp_text = f"{scp_time * 1e3:>9.0f}{'+' if capped else ' '}"
            print(f"{case:>8} {n:>4} {row['snopt'] * 1e3:>8.1f} {row['newton'] * 1e3:>8.1f} "
                  f"{row['ipopt'] * 1e3:>8.1f} {scp_text} "
                  f"{scp_time / row['snopt']:>8.0f}{'+' if capped else ' '} "
                  f"{costs['snopt'] / best - 1:>14.1e} {scp_cost / best - 1:>12.1e}")
    print("   '+': SCP stopped at the time budget before converging (ratio is a lower bound)")


def _scp_with_budget(problem, h0, budget):
    """Runs the SCP reference in chunks until it converges or the budget is spent."""
    began = time.perf_counter()
    h = h0
    while True:
        out = scp.solve(problem, h, 1e-9, 20)
        h = out.h
        if out.success:
            return out.history[-1], False
        if time.perf_counter() - began > budget:
            return out.history[-1], True


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="SCP budget of 10 s")
    parser.add_argument("--scp-budget", type=float, default=120.0,
                        help="seconds per SCP reference run (default 120)")
    args = parser.parse_args()
    rng = np.random.default_rng(20261213)
    bench_mjtf(rng)
    bench_qp(rng)
    bench_mjto(rng, 10.0 if args.quick else args.scp_budget)


if __name__ == "__main__":
    main()

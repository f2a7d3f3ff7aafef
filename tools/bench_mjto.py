#!/usr/bin/env python3
"""MJTO at scale: the default (banded Newton) against the reference methods, one run.

    python tools/bench_mjto.py            # n = 20 … 10,000 (a few minutes)
    python tools/bench_mjto.py --quick    # n ≤ 1,000, references capped lower

Prints, never asserts. For each case (3-D random walk, rest to rest; "planted": samples of
one rest-to-rest point-to-point motion at gaps uniform in 0.5–1.5 × the mean, whose
optimal cost is known; "moving": random walk with random end velocity and acceleration)
and each n: wall time of `mjto(...)` per method (minimum of repetitions for the fast
ones), the ratio reference / default, the cost relative to the best found, and whether
optimality was certified (``info.success``). References run only below a size cap (they
take minutes beyond: SNOPT 18 s / 96 s at n = 1,000 random / planted, the dense Newton
method O(n³) per iteration); a capped entry prints '—'.

Then the cost of the global strategy on moving ends: the default (every starting guess)
against one start from the cheapest guess, time ratio and how often one start ends
above the best.
"""

from __future__ import annotations

import argparse
import time
import warnings

import numpy as np

from planner.mj import MjtoStallWarning, mjto, point_to_point

#: Largest n each reference runs at (SNOPT at 1,000 costs 18–96 s per solve).
CAPS = {"snopt": 200, "newton": 200, "ipopt": 50, "scp": 50}
QUICK_CAPS = {"snopt": 50, "newton": 50, "ipopt": 20, "scp": 20}

#: Seconds the SCP reference may run per case (it never certifies optimality: its
#: relative-decrease stop is not a first-order condition; "certified" reads "no").
SCP_BUDGET = 10.0


def problem(case, n, rng):
    """(points, duration, start, end, known optimal cost or None)."""
    if case in ("planted", "planted-moving"):
        x0, xf = rng.normal(size=(2, 3))
        ends = {}
        if case == "planted-moving":
            ends = {"start": (rng.normal(size=3), rng.normal(size=3)),
                    "end": (rng.normal(size=3), rng.normal(size=3))}
        motion = point_to_point(x0, xf, 1.0, **ends)
        gaps = rng.uniform(0.5, 1.5, n - 1)
        times = np.concatenate([[0.0], np.cumsum(gaps)]) / gaps.sum()
        return (motion.eval(times), 1.0, ends.get("start"), ends.get("end"),
                motion.jerk_cost())
    points = np.cumsum(rng.normal(size=(n, 3)), axis=0)
    if case == "moving":
        return (points, 0.25 * n, (rng.normal(size=3), rng.normal(size=3)),
                (rng.normal(size=3), rng.normal(size=3)), None)
    return points, 0.25 * n, None, None, None


#: CPU seconds of the last `timed` call's best repetition (the machine is shared: CPU
#: time is what the solve costs without the other processes).
LAST_CPU = [0.0]


def timed(func, repeat):
    best, out = np.inf, None
    for _ in range(repeat):
        began, cpu = time.perf_counter(), time.process_time()
        out = func()
        elapsed = time.perf_counter() - began
        if elapsed < best:
            best, LAST_CPU[0] = elapsed, time.process_time() - cpu
    return best, out


def run_scp(points, duration, start, end, budget):
    """The seed's alternation from mjto's own start, in chunks until it converges or the
    time budget (s) is spent: (seconds, cost, converged)."""
    from planner.mj.optimal_times import scp
    from planner.mj.optimal_times.strategy import Problem, initial_guesses

    d = points.shape[1]
    rest = (np.zeros(d), np.zeros(d))
    problem = Problem(points, start or rest, end or rest, duration,
                       duration / (points.shape[0] - 1) * 1e-3)
    began, cpu = time.perf_counter(), time.process_time()
    h = min(initial_guesses(problem), key=lambda g: g[2])[1]
    while True:
        out = scp.solve(problem, h, 1e-9, 20)
        h = out.h
        elapsed = time.perf_counter() - began
        if out.success or elapsed > budget:
            return elapsed, out.history[-1], False, time.process_time() - cpu


def run(points, duration, start, end, method, repeat, **kwargs):
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", MjtoStallWarning)
        try:
            elapsed, traj = timed(lambda: mjto(points, duration, start=start, end=end,
                                               method=method, **kwargs), repeat)
        except Exception as exc:  # noqa: BLE001 - report, don't stop the benchmark
            print(f"   {method} failed: {str(exc)[:90]}")
            return np.nan, np.nan, False, np.nan
    stalled = any(issubclass(w.category, MjtoStallWarning) for w in caught)
    return elapsed, traj.info.cost, traj.info.success and not stalled, LAST_CPU[0]


def bench_methods(sizes, caps, rng):
    methods = ["banded", "snopt", "newton", "ipopt", "scp"]
    print("1. MJTO (3-D), total time of mjto(...); reference / default in the same run")
    print(f"{'case':>8} {'n':>5} {'method':>7} {'ms':>10} {'cpu ms':>9} {'× default':>10} "
          f"{'J/best − 1':>11} {'certified':>9}")
    mjto(np.random.default_rng(0).normal(size=(6, 3)), 1.0, method="snopt")  # load SNOPT
    for case in ("random", "planted", "moving"):
        for n in sizes:
            points, duration, start, end, known = problem(case, n, rng)
            results = {}
            for method in methods:
                if method != "banded" and n > caps[method]:
                    continue
                repeat = 3 if (method == "banded" or n <= 50) else 1
                if method == "scp":
                    results[method] = run_scp(points, duration, start, end, SCP_BUDGET)
                else:
                    results[method] = run(points, duration, start, end, method, repeat)
            costs = [r[1] for r in results.values()] + ([known] if known else [])
            best = np.nanmin(costs)
            base = results["banded"][0]
            for method in methods:
                if method not in results:
                    print(f"{case:>8} {n:>5} {method:>7} {'— (capped)':>10}")
                    continue
                t, c, ok, cpu = results[method]
                print(f"{case:>8} {n:>5} {method:>7} {t * 1e3:>10.1f} {cpu * 1e3:>9.1f} "
                      f"{t / base:>10.1f} "
                      f"{c / best - 1:>11.1e} {'yes' if ok else 'no':>9}")
    print("   best = the lowest cost found by any method (planted: the known optimum)")


def bench_global(sizes, seeds, rng):
    print("\n2. Global strategy on moving ends: default (every guess) / one start "
          "(the cheapest guess), mean over seeds")
    print(f"{'case':>15} {'n':>6} {'default ms':>11} {'one start ms':>13} {'ratio':>6} "
          f"{'one start above best':>21} {'worst J/best':>13}")
    for case in ("moving", "planted-moving"):
        for n in sizes:
            t_all = t_one = 0.0
            above, worst = 0, 1.0
            for _ in range(seeds):
                points, duration, start, end, _ = problem(case, n, rng)
                ta, ca, _, _ = run(points, duration, start, end, "banded", 1)
                to, co, _, _ = run(points, duration, start, end, "banded", 1,
                                   starts="best")
                t_all += ta
                t_one += to
                if co > ca * (1 + 1e-9):
                    above += 1
                    worst = max(worst, co / ca)
            print(f"{case:>15} {n:>6} {t_all / seeds * 1e3:>11.1f} "
                  f"{t_one / seeds * 1e3:>13.1f} {t_all / t_one:>6.1f} "
                  f"{above:>13d} of {seeds:<5d} {worst:>13.3g}")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="n ≤ 1,000, lower caps")
    args = parser.parse_args()
    rng = np.random.default_rng(20261215)
    sizes = [20, 50, 200, 1000] if args.quick else [20, 50, 200, 1000, 5000, 10000]
    bench_methods(sizes, QUICK_CAPS if args.quick else CAPS, rng)
    bench_global([30, 200] if args.quick else [30, 200, 1000], 10 if args.quick else 20,
                 rng)


if __name__ == "__main__":
    main()

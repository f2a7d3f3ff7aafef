#!/usr/bin/env python3
"""Benchmark of sequential composition (Ch. 4): every method at 5 and 60 primitives.

    python tools/bench_compose.py           # 5 and 60 primitives, all four methods
    python tools/bench_compose.py --quick   # 5 primitives only

then letters (examples/libraries/scripts at 5 cm, `expand_text`): "hey" and "the quick
brown fox" with every method: jerk, duration, CPU time, the lowest point of the pen
(z, below the sheet when negative) and the shortest transition segment.

Prints, never asserts. Synthetic, seeded primitives: smooth random curves (a few
harmonics, 0.1 m across) through 20 via points over about 1 s, at rest at both ends, with
their own MJTO via times (as a library stores them, §4.1); placed 0.15 m apart along x.
For each method: the solve time (wall and process CPU time, minimum over repetitions,
methods interleaved; MJTO once), the duration, the jerk cost and its ratio to ``"mjto"``
(computed in the same run; the seed's reference of §4.4). On a shared machine the CPU
time is the figure to read: the wall time adds the waits for a core.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from planner.compose import METHODS, Item, Placement, compose
from planner.mj import chord_times, mjto
from planner.primitives import Primitive


def synthetic_primitive(rng, name: str, n: int = 20) -> Primitive:
    s = np.linspace(0.0, 1.0, n)
    pts = np.zeros((n, 3))
    for axis in range(2):
        for k in range(1, 4):
            pts[:, axis] += rng.normal() * 0.05 / k * np.sin(k * np.pi * s + rng.uniform(0, 6))
    pts[:, 2] = 0.01 * rng.normal() * np.sin(np.pi * s)
    pts[:, 0] += 0.1 * s
    duration = rng.uniform(0.8, 1.2)
    times = mjto(pts, duration, times=chord_times(pts, duration)).breaks
    return Primitive(name=name, times=times, points=pts, frame="writing_plane")


def show(rng, count: int) -> list[Item]:
    return [Item(primitive=synthetic_primitive(rng, f"p{i}"),
                 placement=Placement(translation=[0.15 * i, 0.0, 0.0]))
            for i in range(count)]


def bench(count: int, repeat: int, rng, mjto_method: str) -> None:
    items = show(rng, count)
    n = sum(it.primitive.num_via_points for it in items)
    print(f"\n{count} primitives, {n} via points")
    fast = [m for m in METHODS if m != "mjto"]
    results = {m: compose(items, method=m) for m in fast}  # warm-up and results
    best = dict.fromkeys(fast, np.inf)
    cpu = dict.fromkeys(fast, np.inf)
    for _ in range(repeat):
        for m in fast:
            began, began_cpu = time.perf_counter(), time.process_time()
            compose(items, method=m)
            best[m] = min(best[m], time.perf_counter() - began)
            cpu[m] = min(cpu[m], time.process_time() - began_cpu)
    # MJTO once: it is the slow reference.
    began_cpu = time.process_time()
    results["mjto"] = compose(items, method="mjto", mjto_method=mjto_method)
    cpu["mjto"] = time.process_time() - began_cpu
    best["mjto"] = results["mjto"].solve_seconds
    ref = results["mjto"]
    print(f"{'method':>13} {'ms':>10} {'CPU ms':>8} {'duration s':>11} {'jerk m²/s⁵':>12} "
          f"{'÷ mjto':>7} {'J·T⁵ ÷ mjto':>12}")
    for m in METHODS:
        c = results[m]
        scale_free = c.jerk_cost * c.duration**5 / (ref.jerk_cost * ref.duration**5)
        print(f"{m:>13} {best[m] * 1e3:10.2f} {cpu[m] * 1e3:8.2f} {c.duration:11.4f} "
              f"{c.jerk_cost:12.5g} {c.jerk_cost / ref.jerk_cost:7.3f} {scale_free:12.3f}")
    opt = results["optimized"].info
    print(f"optimized: {opt['iterations']} Newton iterations, {opt['evaluations']} "
          f"evaluations ({opt['status']}); mjto: {ref.info['mjto'].method}, "
          f"{ref.info['mjto_seconds']:.3f} s of the {best['mjto']:.3f} s")


def bench_letters() -> None:
    from pathlib import Path

    from planner.compose import expand_text
    from planner.primitives import load_library

    library = load_library(Path(__file__).resolve().parents[1] / "examples" / "libraries"
                           / "scripts")
    for text in ("hey", "the quick brown fox"):
        items = expand_text(text, library, height=0.05)
        print(f"\nletters {text!r} ({len(items)} letters, 5 cm)")
        print(f"{'method':>13} {'CPU ms':>8} {'duration s':>11} {'jerk m²/s⁵':>12} "
              f"{'lowest z mm':>12} {'shortest transition ms':>23}")
        for m in METHODS:
            began = time.process_time()
            c = compose(items, method=m)
            cpu = time.process_time() - began
            z = c.trajectory.eval(np.linspace(0.0, c.duration, 40_000))[:, 2]
            h = np.diff(c.via_times)[c.segment_kind == "transition"]
            print(f"{m:>13} {cpu * 1e3:8.2f} {c.duration:11.4f} {c.jerk_cost:12.5g} "
                  f"{np.min(z) * 1e3:12.3f} {np.min(h) * 1e3:23.1f}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="5 primitives only")
    parser.add_argument("--mjto-method", default="banded",
                        help="planner.mj.mjto method of the reference (default banded)")
    args = parser.parse_args()
    rng = np.random.default_rng(20261215)
    bench(5, 5, rng, args.mjto_method)
    if not args.quick:
        bench(60, 3, rng, args.mjto_method)
    bench_letters()


if __name__ == "__main__":
    main()

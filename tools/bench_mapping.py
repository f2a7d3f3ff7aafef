"""Benchmark: Cartesian → joint mapping of a 60 s trajectory at 1 kHz, on both arms.

    python tools/bench_mapping.py [--duration 60] [--dt 0.001] [--rmr-seconds 10] [--seed 0]

For each arm: a minimum-jerk position trajectory (MJTF through one random via point per
second, within a 16 cm cube in front of the arm) with minimum-jerk key orientations at the
via times (tool tilted by up to 0.3 rad about each axis) is mapped to joints
(`planner.robots.mapping.map_trajectory`: analytic IK with the offline branch choice,
q̇ = J⁻¹ẋ, q̈ = J⁻¹(ẍ − J̇q̇), RNEA torques, limit report). Prints the total and per-stage wall
time (best of 3 runs after a warm-up), then, measured in the same run, the same mapping with
the mixed IK (§5.3) and full-pose RMR on the first ``--rmr-seconds`` seconds, as µs per
sample and as ratios to the analytic IK stages. Prints only; asserts nothing.
"""

from __future__ import annotations

import argparse

import numpy as np
from _timing import best_of

CENTRE = {"fanuc_lrmate200ic": (0.42, 0.0, 0.35), "abb_irb120": (0.35, 0.0, 0.40)}


def build(name: str, duration: float, seed: int):
    from pydrake.math import RollPitchYaw

    from planner.mj import mjtf
    from planner.robots.kinematics.orientation import KeyOrientations

    rng = np.random.default_rng(seed)
    n = int(round(duration)) + 1
    times = np.linspace(0.0, duration, n)
    points = np.asarray(CENTRE[name]) + rng.uniform(-0.08, 0.08, (n, 3))
    keys = [RollPitchYaw(rng.uniform(-0.3, 0.3), np.pi / 2 + rng.uniform(-0.3, 0.3),
                         rng.uniform(-0.3, 0.3)) for _ in range(n)]
    return mjtf(times, points), KeyOrientations(times, keys)


def bench(name: str, duration: float, dt: float, rmr_seconds: float, seed: int) -> None:
    from planner import robots
    from planner.robots.mapping import rmr
    from planner.robots.mapping.map import map_trajectory

    robot = robots.load(name)
    position, orientation = build(name, duration, seed)
    warm, _ = build(name, 2.0, seed)
    map_trajectory(robot, warm, orientation, dt=dt)  # warm-up (allocations, imports)

    total, jt = best_of(3, lambda: map_trajectory(robot, position, orientation, dt=dt))
    N = jt.times.size
    print(f"\n{name}: {N} samples ({duration:g} s at {1 / dt:g} Hz), analytic IK, "
          f"start branch {jt.start_branch}")
    print(f"  total {total:.3f} s ({total / N * 1e6:.2f} µs/sample)")
    for stage, sec in jt.timings.items():
        print(f"    {stage:<32s} {sec * 1e3:8.1f} ms")
    print(f"  max TCP error {jt.position_error.max():.1e} m, {jt.rotation_error.max():.1e} rad;"
          f" max condition {jt.condition.max():.1f}; limits: "
          f"{'none exceeded' if jt.report.ok else f'{len(jt.report.violations)} exceeded'}")

    mixed_t, jm = best_of(1, lambda: map_trajectory(robot, position, orientation, dt=dt,
                                                    ik="mixed"))
    ik_an = jt.timings["IK closed form (8 branches)"] + jt.timings[
        "IK branch choice and tracking"]
    ik_mixed = jm.timings["mixed IK"]
    share = 100 * jm.rmr_active.mean()
    print(f"  mixed IK (condition > ω_max/2 -> RMR on {share:.1f}% of the samples): mapping "
          f"{mixed_t:.3f} s, IK stage {ik_mixed:.3f} s = {ik_mixed / ik_an:.1f}x the analytic"
          f" IK stage ({ik_an:.3f} s); max |q_mixed - q_analytic| "
          f"{np.abs(jm.q - jt.q).max():.1e} rad")

    M = min(N, int(round(rmr_seconds / dt)) + 1)
    X = np.asarray(jt.X_BT[:M])
    rmr_t, res = best_of(1, lambda: rmr.track(robot, jt.times[:M], X, jt.q[0]))
    per_rmr = rmr_t / M * 1e6
    per_an = ik_an / N * 1e6
    per_mixed = ik_mixed / N * 1e6
    print(f"  RMR (full pose, {M} samples): {per_rmr:.1f} µs/sample = "
          f"{per_rmr / per_an:.0f}x the analytic IK ({per_an:.2f} µs/sample), "
          f"{per_rmr / per_mixed:.1f}x the mixed IK ({per_mixed:.2f} µs/sample); "
          f"{res.iterations[1:].mean():.2f} iterations/sample, max |q_rmr - q_analytic| "
          f"{np.abs(res.q - jt.q[:M]).max():.1e} rad")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=60.0, help="trajectory length, s")
    parser.add_argument("--dt", type=float, default=1e-3, help="sampling step, s")
    parser.add_argument("--rmr-seconds", type=float, default=10.0,
                        help="length of the RMR-only run, s")
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    for name in ("fanuc_lrmate200ic", "abb_irb120"):
        bench(name, args.duration, args.dt, args.rmr_seconds, args.seed)


if __name__ == "__main__":
    main()

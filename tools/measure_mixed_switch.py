"""Where should the mixed IK (§5.3) hand over to RMR? Both switching rules, measured.

    python tools/measure_mixed_switch.py [--duration 10] [--seed 0]

For each arm, on the benchmark path of `tools/bench_mapping.py` (random via points in
front of the arm, tool tilted by up to 0.3 rad: well conditioned) and on a joint path that
passes 1 mrad from the wrist singularity q5 = 0 (`tests/robots/_paths.py`-like): the share
of samples solved by RMR, the mapping's wall time, the largest TCP error, and the joint
difference from the analytic solution, under the seed's rule (ω_ps > 50) and the default
(ω_cond > ω_max / 2). Also prints where the analytic joints' rates degrade: the largest
|q̇| of the analytic solution against ω_cond. Prints only; asserts nothing.
"""

from __future__ import annotations

import argparse
import time

import numpy as np
from bench_mapping import build


def wrist_path(q5_min, duration=4.0, n=4001):
    t = np.linspace(0, duration, n)
    q = np.stack([0.5 * np.sin(0.5 * t), 0.3 + 0.2 * np.sin(0.3 * t), 0.2 * np.cos(0.25 * t),
                  0.3 + 0.1 * t, q5_min + 0.15 * (t - 2.0) ** 2, 0.5 * t], axis=1)
    return t, q


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--duration", type=float, default=10.0)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()

    from planner import robots
    from planner.robots.mapping.dls import singularity_measures
    from planner.robots.mapping.map import map_trajectory
    from planner.robots.mapping.mixed_ik import mixed_ik

    for name in ("abb_irb120", "fanuc_lrmate200ic"):
        robot = robots.load(name)
        position, orientation = build(name, args.duration, args.seed)
        analytic = map_trajectory(robot, position, orientation, ik="analytic")
        cond = analytic.condition
        print(f"{name}: benchmark path {args.duration:g} s at 1 kHz, ω_cond "
              f"{cond.min():.3g}…{cond.max():.3g}")
        for switch in ("omega_ps", "condition"):
            began = time.perf_counter()
            jt = map_trajectory(robot, position, orientation, ik="mixed", switch=switch)
            wall = time.perf_counter() - began
            print(f"  {switch:9s}: RMR on {100 * jt.rmr_active.mean():5.1f}% of the samples, "
                  f"{wall:.2f} s (analytic only: {sum(analytic.timings.values()):.2f} s), "
                  f"max TCP error {jt.position_error.max():.1e} m, max |q − q_analytic| "
                  f"{np.abs(jt.q - analytic.q).max():.1e} rad")
        t, q = wrist_path(1e-3)
        X = robot.fk(q)
        m_cond = singularity_measures(robot.jacobian(q)).condition
        dt = t[1] - t[0]
        speed = np.abs(np.gradient(q, dt, axis=0)).max(axis=1)
        print(f"  wrist path (1 mrad from q5 = 0): ω_cond up to {m_cond.max():.3g}; the "
              f"joint path itself moves at ≤ {speed.max():.2f} rad/s")
        for switch in ("omega_ps", "condition"):
            began = time.perf_counter()
            m = mixed_ik(robot, t, X, q_start=q[0], switch=switch)
            wall = time.perf_counter() - began
            print(f"  {switch:9s}: RMR on {100 * m.rmr_fraction:5.1f}%, damped on "
                  f"{int(m.damped.sum())} samples, {wall:.2f} s, max TCP error "
                  f"{m.position_error.max():.1e} m, max |Δq| from the exact path "
                  f"{np.abs(m.q - q).max():.1e} rad")


if __name__ == "__main__":
    main()

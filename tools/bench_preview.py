"""Benchmark: MeshCat preview files and collision checking.

    python tools/bench_preview.py [--rate 1000] [--collision-samples 1000]

Preview: writes the static HTML of a 10 s and a 60 s joint path sampled at ``--rate`` Hz
(FANUC, pen, sheet, table; the TCP path drawn as a line, 40 via points), and prints the time
and the file size, against the same run's reference: the file of a one-pose preview (the
viewer's code and the scene alone). Collisions: `check_collisions` on random joint vectors
(µs per sample), against the plant's forward kinematics of the flange per sample in the
same run, and with ``max_distance`` = 5 cm. Prints only; asserts nothing.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np

ROBOT = "fanuc_lrmate200ic"


def joint_path(duration: float, rate: float) -> tuple[np.ndarray, np.ndarray]:
    t = np.arange(0.0, duration + 0.5 / rate, 1.0 / rate)
    q = np.zeros((t.size, 6))
    q[:, 0] = 0.5 * np.sin(2 * np.pi * t / 5.0)
    q[:, 1] = 0.3 + 0.1 * np.sin(2 * np.pi * t / 3.0)
    q[:, 2] = -0.2 + 0.1 * np.cos(2 * np.pi * t / 4.0)
    q[:, 4] = -1.2 + 0.2 * np.sin(2 * np.pi * t / 2.0)
    return t, q


def bench_preview(rate: float) -> None:
    from planner import robots
    from planner.robots.cell.scene import CellBox, Pen, Sheet, translation
    from planner.viz.meshcat import write_preview_html

    pen = Pen()
    robot = robots.load(ROBOT).with_tcp(pen.X_FT)
    cell = dict(tool=pen, sheet=Sheet(X_BS=translation([0.45, 0.0, 0.052])),
                boxes=[CellBox.at("table", (0.6, 0.8, 0.05), (0.45, 0.0, 0.025))])
    with tempfile.TemporaryDirectory() as tmp:
        out = Path(tmp) / "reference.html"
        t0 = time.perf_counter()
        write_preview_html(out, ROBOT, [0.0], np.zeros((1, 6)), **cell)
        ref_s, ref_mb = time.perf_counter() - t0, out.stat().st_size / 1e6
        print(f"reference (one pose): {ref_s:.2f} s, {ref_mb:.2f} MB")
        for duration in (10.0, 60.0):
            t, q = joint_path(duration, rate)
            p = robot.fk(q)[:, :3, 3]
            via = p[:: max(1, t.size // 40)]
            labels = ["primitive" if i % 2 == 0 else "transition" for i in range(len(via))]
            out = Path(tmp) / f"preview_{duration:g}.html"
            t0 = time.perf_counter()
            write_preview_html(out, ROBOT, t, q, path_points=p, via_points=via,
                               via_labels=labels, **cell)
            elapsed = time.perf_counter() - t0
            mb = out.stat().st_size / 1e6
            print(f"{duration:4.0f} s path, {t.size} samples at {rate:g} Hz: "
                  f"{elapsed:.2f} s ({elapsed / ref_s:.1f}× the reference), {mb:.2f} MB "
                  f"(+{mb - ref_mb:.2f} MB: {(mb - ref_mb) / duration * 1e3:.0f} kB per "
                  f"second of motion)")


def bench_collisions(n: int) -> None:
    from planner import robots
    from planner.robots.cell.collision import check_collisions
    from planner.robots.cell.scene import CellBox, Pen, Sheet, build_scene, translation

    robot = robots.load(ROBOT)
    lower, upper = robot.joint_limits
    q = np.random.default_rng(0).uniform(lower, upper, size=(n, 6))
    t = np.arange(n) * 1e-3
    for label, kwargs in [
        ("arm only", {}),
        ("arm, pen, sheet, table", dict(
            tool=Pen(), sheet=Sheet(X_BS=translation([0.45, 0.0, 0.052])),
            boxes=[CellBox.at("table", (0.6, 0.8, 0.05), (0.45, 0.0, 0.025))])),
    ]:
        scene = build_scene(ROBOT, **kwargs)
        check_collisions(scene, t[:10], q[:10])   # warm up
        t0 = time.perf_counter()
        report = check_collisions(scene, t, q)
        elapsed = time.perf_counter() - t0
        t0 = time.perf_counter()
        robot.fk_plant(q)
        fk = time.perf_counter() - t0
        t0 = time.perf_counter()
        capped = check_collisions(scene, t, q, max_distance=0.05)
        fast = time.perf_counter() - t0
        assert np.array_equal(capped.colliding, report.colliding)
        print(f"collisions, {label}: {len(report.pairs)} pairs, {n} samples in "
              f"{elapsed:.3f} s = {elapsed / n * 1e6:.0f} µs per sample "
              f"({elapsed / fk:.1f}× the plant's FK per sample, {fk / n * 1e6:.0f} µs); "
              f"max_distance 5 cm: {fast / n * 1e6:.0f} µs per sample "
              f"({elapsed / fast:.1f}× faster); "
              f"{report.colliding.mean():.1%} of random poses collide")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rate", type=float, default=1000.0, help="joint samples per s")
    parser.add_argument("--collision-samples", type=int, default=1000)
    args = parser.parse_args()
    bench_preview(args.rate)
    bench_collisions(args.collision_samples)


if __name__ == "__main__":
    main()

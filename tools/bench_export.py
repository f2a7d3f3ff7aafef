"""Benchmark: the export pipeline on a 60 s plan sampled at 1 kHz, on both arms.

    python tools/bench_export.py [--duration 60] [--dt 0.001] [--min-step 0.01] [--seed 0]

For each arm, the plan of tools/bench_mapping.py (MJTF through one random via point per
second, MJ key orientations) is mapped to joints once (`map_trajectory`, analytic IK), then
each export stage is timed (best of 3): the limit gate, the instruction list (decimated to
``--min-step``; also the error-driven decimation at 0.05 deg), the controller program
(FANUC TP ``.ls`` or ABB RAPID ``.mod``, one page/module and split), the XML of Fig. 7.10
and joints.csv over every sample, and the atomic write of all files. Prints wall times,
ratios to the mapping (measured in the same run), file sizes and the straight-interpolation
deviation of the decimation. Prints only; asserts nothing.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
import time
from pathlib import Path

from _timing import best_of

sys.path.insert(0, str(Path(__file__).resolve().parent))

from bench_mapping import build  # noqa: E402 - the same plan as the mapping benchmark


def size(value) -> int:
    if isinstance(value, dict):
        return sum(size(v) for v in value.values())
    return len(value.encode("utf-8") if isinstance(value, str) else value)


def bench(name, duration, dt, min_step, seed):
    from planner import export, robots
    from planner.errors import LimitError
    from planner.robots.mapping.map import map_trajectory

    robot = robots.load(name)
    position, orientation = build(name, duration, seed)
    t0 = time.perf_counter()
    jt = map_trajectory(robot, position, orientation, dt=dt)
    mapping = time.perf_counter() - t0
    print(f"\n{name}: {jt.times.size} samples over {duration:g} s; mapping {mapping:.3f} s "
          f"(the reference)")
    rows = []

    def stage(label, fn, runs=3):
        sec, out = best_of(runs, fn)
        rows.append((label, sec, out))
        return out

    def gate():
        try:
            export.check_exportable(jt)
            return "passes"
        except LimitError as exc:
            return f"refuses it: {str(exc).splitlines()[1].strip()}"

    verdict = stage("limit gate (check_exportable)", gate)
    instr = stage(f"instruction list (uniform ≥ {min_step:g} s)",
                  lambda: export.instructions(jt.times, jt.q, robot_name=name,
                                              min_step=min_step))
    err = stage("instruction list (error-driven, 0.05 deg)",
                lambda: export.instructions(jt.times, jt.q, robot_name=name,
                                            min_step=min_step, method="error",
                                            tolerance=0.05, max_step=0.5))
    if instr.kind == "fanuc":
        prog = stage("format_tp (one program)",
                     lambda: export.format_tp(instr, "BENCH", moves_per_page=10 ** 4 - 1))
        stage("format_tp (pages of 1000)", lambda: export.format_tp(instr, "BENCH"))
    else:
        prog = stage("format_rapid (one module)",
                     lambda: export.format_rapid(instr, "BENCH", moves_per_module=10 ** 6))
        stage("format_rapid (modules of 1000)",
              lambda: export.format_rapid(instr, "BENCH", moves_per_module=1000))
    xml = stage("format_xml (every sample)", lambda: export.format_xml(jt.times, jt.q))
    csv = stage("format_joints_csv (every sample)",
                lambda: export.format_joints_csv(jt.times, jt.q, robot_name=name))
    with tempfile.TemporaryDirectory() as tmp:
        files = {"BENCH.prog": prog, "trajectory.xml": xml, "joints.csv": csv}
        stage("write_outputs (3 files, atomic)",
              lambda: export.write_outputs(Path(tmp) / "out", files, force=True))
    for label, sec, out in rows:
        print(f"  {label:<42s} {1e3 * sec:8.1f} ms  ({sec / mapping:6.3f}× mapping)"
              + (f"  {size(out) / 1e6:6.2f} MB" if isinstance(out, bytes | dict) or
                 (isinstance(out, str) and label.startswith("format")) else ""))
    print(f"  the gate {verdict} (the formatters are timed all the same)")
    print(f"  moves: {len(instr)} uniform (steps {instr.durations_ms[1:].min()}…"
          f"{instr.durations_ms[1:].max()} ms, sum {instr.durations_ms.sum()} ms), deviation "
          f"≤ {instr.max_deviation:.4f} deg; {len(err)} error-driven (≤ "
          f"{err.max_deviation:.4f} deg, {len(instr) / len(err):.1f}× fewer)")


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--duration", type=float, default=60.0)
    ap.add_argument("--dt", type=float, default=1e-3)
    ap.add_argument("--min-step", type=float, default=0.01)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    for name in ("fanuc_lrmate200ic", "abb_irb120"):
        bench(name, args.duration, args.dt, args.min_step, args.seed)


if __name__ == "__main__":
    main()

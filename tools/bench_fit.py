"""Benchmark: fitting recordings with minimum-jerk via points (`planner.primitives.fit`).

    python tools/bench_fit.py [--seed 0] [--noise 0.0003] [--naive-max 30] [--data DIR]

Cases: a synthetic minimum-jerk-like motion (MJTF through one random via point per
second in a 0.6 m cube, plus seeded Gaussian noise of ``--noise`` m) sampled at 100 Hz for
10 s, 30 s and 60 s; and, when the real data is present (``--data``, default
``../shared/data`` next to the repository, or $PLANNER_DATA), the RFIN marker of the
tennis-serve CSV (50 Hz): its first serve (0–5.5 s) and the whole 21.8 s.

For each: the fit at the default tolerance (max(2 mm, 1 % of the extent)) with the time
refinement off (the via-point loop alone) and on (plus MJTO), wall time (best of 3 below
2 s), via points, errors; then the same loop with a naive reference measured in the same
run — every solve a full rebuild, `planner.mj.mjtf` through the via points (with the
four end-condition columns) and `Trajectory.eval` over all samples — making the same
decisions (the via points must come out identical), and the ratio of the times. The
naive reference runs up to ``--naive-max`` seconds of recording. Prints only.
"""

from __future__ import annotations

import argparse
import os
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]


def synthetic(duration: float, rate: float, noise: float, seed: int):
    from planner.mj import mjtf

    rng = np.random.default_rng(seed)
    n = int(round(duration)) + 1
    via_t = np.linspace(0.0, duration, n)
    via_t[1:-1] += rng.uniform(-0.3, 0.3, n - 2)
    times = np.arange(int(round(duration * rate)) + 1) / rate
    samples = mjtf(via_t, rng.uniform(-0.3, 0.3, (n, 3))).eval(times)
    return times, samples + rng.normal(0.0, noise, samples.shape)


def tennis(data: Path):
    file = data / "mocap" / "csv" / "ktk__kinematics_tennis_serve.csv"
    if not file.is_file():
        return None
    header = file.read_text(encoding="utf-8").splitlines()[0].split(",")
    table = np.loadtxt(file, delimiter=",", skiprows=1)
    i = header.index("RFIN[0]")
    return table[:, 0], table[:, i:i + 3]


def naive_fitter_class():
    """A `_Fitter` whose every solve rebuilds the trajectory and evaluates it everywhere."""
    from planner.mj import mjtf
    from planner.primitives import fit as fit_module

    unit_start, unit_end = fit_module._UNIT_START, fit_module._UNIT_END

    class NaiveFitter(fit_module._Fitter):
        def __init__(self, t, x, fit_ends):
            self.t, self.x, self.fit_ends = t, x, fit_ends
            self.start, self.end = fit_module._rest(), fit_module._rest()
            self.via = [0, t.size - 1]

        def insert(self, j):
            import bisect

            k = bisect.bisect_right(self.via, j)
            self.via.insert(k, j)
            return k

        def move(self, k, j):
            self.via[k] = j

        def remove(self, k):
            self.via.pop(k)

        def solve(self):
            via = np.asarray(self.via)
            if self.fit_ends:
                points = np.hstack([self.x[via], np.zeros((via.size, 4))])
                rep = mjtf(self.t[via], points, start=unit_start, end=unit_end).eval(self.t)
                base, response = rep[:, :3], rep[:, 3:]
                self.start, self.end = fit_module._best_ends(response, self.x - base)
                rep = base + response @ np.vstack([*self.start, *self.end])
            else:
                rep = mjtf(self.t[via], self.x[via], start=self.start,
                           end=self.end).eval(self.t)
            err = np.linalg.norm(rep - self.x, axis=1)
            err[via] = 0.0
            return err

        def local(self, lo, hi):
            if self.fit_ends:
                return self.solve()[lo:hi]
            via = np.asarray(self.via)
            rep = mjtf(self.t[via], self.x[via], start=self.start,
                       end=self.end).eval(self.t)
            return np.linalg.norm(rep - self.x, axis=1)[lo:hi]

    return NaiveFitter


def timed(fn, repeat: int):
    best, out = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def run_case(label: str, times, samples, *, cap: int, naive: bool) -> None:
    from planner.primitives import fit as fit_module
    from planner.primitives import fit_recording

    def loop():
        return fit_recording(times, samples, name="bench", max_via_points=cap,
                             refine_times=False)

    seconds, res = timed(loop, 1)
    if seconds < 2.0:
        seconds, res = timed(loop, 3)
    full_seconds, full = timed(lambda: fit_recording(times, samples, name="bench",
                                                     max_via_points=cap), 1)
    print(f"{label:<26} N={times.size:5d}  via={res.via_indices.size:4d}  "
          f"iterations={res.iterations:4d}  tol={res.tolerance * 1e3:6.2f} mm  "
          f"max={res.max_error * 1e3:6.2f} mm  rms={res.rms_error * 1e3:5.2f} mm  "
          f"capped={str(res.capped):5}  fit={seconds:7.3f} s  "
          f"+MJTO={full_seconds:7.3f} s ({full.refinement.split(':')[0]})")
    if not naive:
        return
    original = fit_module._Fitter
    fit_module._Fitter = naive_fitter_class()
    try:
        naive_seconds, ref = timed(loop, 1)
    finally:
        fit_module._Fitter = original
    same = np.array_equal(ref.via_indices, res.via_indices)
    print(f"{'':<26} naive rebuild: {naive_seconds:7.3f} s   ratio naive/incremental = "
          f"{naive_seconds / seconds:5.1f}x   same via points: {'yes' if same else 'NO'}")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--noise", type=float, default=3e-4, help="m (standard deviation)")
    parser.add_argument("--naive-max", type=float, default=30.0,
                        help="longest recording (s) to time the naive reference on")
    parser.add_argument("--data", type=Path, default=Path(
        os.environ.get("PLANNER_DATA", ROOT.parent / "shared" / "data")))
    args = parser.parse_args()

    from planner.primitives import fit_recording

    warm_t, warm_x = synthetic(2.0, 100.0, args.noise, args.seed)
    fit_recording(warm_t, warm_x, name="warm")  # imports, allocations

    print("synthetic minimum-jerk-like motion, 100 Hz, noise "
          f"{args.noise * 1e3:.2f} mm, seed {args.seed}:")
    for duration in (10.0, 30.0, 60.0):
        t, x = synthetic(duration, 100.0, args.noise, args.seed)
        run_case(f"  {duration:4.0f} s", t, x, cap=400,
                 naive=duration <= args.naive_max)
    real = tennis(args.data)
    if real is None:
        print(f"real recording: not found under {args.data} (skipped)")
        return
    t, x = real
    print("tennis serve CSV, marker RFIN, 50 Hz:")
    run_case("  first serve 0–5.5 s", t[:276], x[:276], cap=400, naive=True)
    run_case(f"  whole {t[-1] - t[0]:.1f} s", t, x, cap=400,
             naive=t[-1] - t[0] <= args.naive_max)


if __name__ == "__main__":
    main()

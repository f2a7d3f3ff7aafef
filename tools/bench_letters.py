#!/usr/bin/env python3
"""Benchmark of the letter builder, and the two-thirds power-law figures of the README.

    python tools/bench_letters.py            # a–z and A–Z of `scripts`, 3 repetitions
    python tools/bench_letters.py --quick    # a–z, 1 repetition
    python tools/bench_letters.py --data DIR # recordings elsewhere than
                                             # ${PLANNER_DATA:-../shared/data}/handwriting

Prints, never asserts.

1. Build time per glyph and in total (font → de-quantized, thinned via points → MJTO
   timing → Primitive), against a reference built in the same run: the same via points
   timed by distance (chord times, Eq. 3.8, one MJTF solve, no optimization). Also the
   jerk cost of MJTO against that reference (MJTO ≤ chord by construction).
2. The exponent β of v ∝ κ^(−β) on the letters (pen-down samples of the MJTO
   trajectories; inside strokes: 20 % of each stroke's duration left out at both ends)
   and on the pen recordings when they are present (../shared/data/handwriting).
"""

from __future__ import annotations

import argparse
import os
import string
from pathlib import Path

import numpy as np
from _timing import best_time

from planner.letters import letter_primitive, load_font
from planner.letters.build import glyph_strokes, via_points
from planner.letters.power_law import contact_mask, power_law_exponent, smoothed_derivatives
from planner.mj import chord_times, mjtf

ROOT = Path(__file__).resolve().parents[1]
DATA = Path(os.environ.get("PLANNER_DATA", ROOT.parent / "shared" / "data")) / "handwriting"
HEIGHT = 0.04  # m
SPEED = 0.1    # m/s


def chord_reference(font, char):
    """The same via points, chord times, one MJTF solve (no MJTO)."""
    points, _ = via_points(glyph_strokes(font, font.glyph(char), HEIGHT), height=HEIGHT,
                           lift=0.005)
    length = np.linalg.norm(np.diff(points, axis=0), axis=1).sum()
    return mjtf(chord_times(points, length / SPEED), points)


def bench_build(chars: str, repeat: int):
    font = load_font("scripts")
    print(f"1. Building {len(chars)} glyphs of 'scripts' (cap height {HEIGHT} m), "
          f"best of {repeat}")
    print(f"{'glyph':>5} {'vias':>5} {'MJTO ms':>8} {'chord ms':>9} {'ratio':>6} "
          f"{'J MJTO/chord':>13}")
    total_ours = total_ref = 0.0
    ratios, costs = [], []
    for char in chars:
        prims = []

        def ours(char=char, prims=prims):
            prims.append(letter_primitive(font, char, height=HEIGHT, speed=SPEED))

        t_ours = best_time(ours, repeat)
        t_ref = best_time(lambda char=char: chord_reference(font, char), repeat)
        prim = prims[-1]
        cost = prim.trajectory().jerk_cost() / chord_reference(font, char).jerk_cost()
        total_ours += t_ours
        total_ref += t_ref
        ratios.append(t_ours / t_ref)
        costs.append(cost)
        print(f"{char!r:>5} {prim.num_via_points:>5d} {t_ours * 1e3:>8.1f} "
              f"{t_ref * 1e3:>9.2f} {t_ours / t_ref:>6.0f} {cost:>13.3f}")
    print(f"total: {total_ours:.2f} s for {len(chars)} glyphs "
          f"({total_ours / len(chars) * 1e3:.1f} ms per glyph); chord-time reference "
          f"{total_ref * 1e3:.0f} ms; median ratio {np.median(ratios):.0f}×; "
          f"jerk cost MJTO/chord median {np.median(costs):.3f} (max {max(costs):.3f})")


def letters_beta(smoothing: float, trim: float):
    font = load_font("scripts")
    vel, acc, each = [], [], []
    for char in string.ascii_lowercase:
        prim = letter_primitive(font, char, height=HEIGHT, smoothing=smoothing)
        t, values = prim.trajectory().sample(1e-3, derivatives=2)
        mask = contact_mask(prim, t, trim=trim)
        vel.append(values[1][mask])
        acc.append(values[2][mask])
        each.append(power_law_exponent(values[1][mask], values[2][mask]).beta)
    fit = power_law_exponent(np.vstack(vel), np.vstack(acc))
    return fit, np.array(each)


def recordings_beta(data: Path):
    from scipy.signal import savgol_filter

    from planner.letters.reference import pen_strokes, read_character_trajectories, read_svc

    out = {}
    for name, unit in (("bdalab__jack_18-07-2014_M_0006_Doe_12-10-2020.svc", "ms"),
                       ("bdalab__signal.svc", "s")):
        rec = read_svc(data / name, time_unit=unit, length_unit=1e-3)
        parts = [smoothed_derivatives(t, xy) for t, xy in pen_strokes(rec)]
        out["BDALab cursive" if "jack" in name else "BDALab drawing"] = power_law_exponent(
            np.vstack([p[0] for p in parts]), np.vstack([p[1] for p in parts]))
    vel, acc = [], []
    for s in read_character_trajectories(data / "uciCT_CharTrajMV.csv").values():
        v = s.velocity * s.rate
        a = savgol_filter(v, 7, 3, deriv=1, delta=1 / s.rate, axis=0)
        down = (s.force > 0) & (np.hypot(v[:, 0], v[:, 1]) > 0)
        vel.append(v[down])
        acc.append(a[down])
    out["UCI"] = power_law_exponent(np.vstack(vel), np.vstack(acc))
    return out


def bench_power_law(data: Path):
    print("\n2. Two-thirds power law: β of v ∝ κ^(−β) (1/3 expected)")
    for smoothing in (1.0, 0.0):
        for trim in (0.2, 0.0):
            fit, each = letters_beta(smoothing, trim)
            q1, q3 = np.percentile(each, [25, 75])
            print(f"letters a–z, smoothing {smoothing:g}, trim {trim:g}: pooled β = "
                  f"{fit.beta:.3f} (r² {fit.r2:.2f}, {fit.samples} samples); per letter "
                  f"median {np.median(each):.3f} (quartiles {q1:.2f}–{q3:.2f})")
    if not data.is_dir():
        print(f"recordings: absent ({data})")
        return
    for name, fit in recordings_beta(data).items():
        print(f"recording {name}: β = {fit.beta:.3f} (r² {fit.r2:.2f}, {fit.samples} "
              f"samples)")


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="a–z only, one repetition")
    parser.add_argument("--data", type=Path, default=DATA,
                        help="folder of the handwriting recordings")
    args = parser.parse_args()
    chars = string.ascii_lowercase if args.quick else \
        string.ascii_lowercase + string.ascii_uppercase
    bench_build(chars, 1 if args.quick else 3)
    bench_power_law(args.data)


if __name__ == "__main__":
    main()

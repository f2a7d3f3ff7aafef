#!/usr/bin/env python3
"""Writes the flag library of ``examples/flag.yaml`` (§7.3.4 of the seed: a robot waving a
flag to music, from a small library of movements, Fig. 7.7).

    python tools/make_flag_library.py [--out examples/libraries/flag] [--force]

Five primitives generated from the minimum-jerk model (§3.3: via points, MJTO times,
at rest at both ends), in the recording frame (x toward the audience, y to the robot's
left, z up; metres, seconds). Each is anchored at the flag's home position, the origin,
so that a show places them all by one point:

- ``raise``: from 12 cm below home up to it, 0.8 s;
- ``wave``: side to side twice, ±8 cm, 1.6 s;
- ``circle``: a circle of 6 cm radius in the y–z plane from its lowest point (home), 2.5 s;
- ``figure_eight``: a lemniscate 16 cm wide and 8 cm tall through home, 3.2 s;
- ``lower``: from home down 12 cm (``raise`` backwards), 0.8 s.

The durations are deliberately not whole beats of a tempo: the show time-scales each
primitive to a whole number of beats (§4.5, §7.3.3 "mise à l'échelle des temps").
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from planner.mj import chord_times, mjto  # noqa: E402
from planner.primitives import Primitive, Source, save_library  # noqa: E402

OUT = ROOT / "examples" / "libraries" / "flag"
DESCRIPTION = ("flag gestures generated from the minimum-jerk model (MJTO via times) by "
               "tools/make_flag_library.py")

RAISE_M = np.array([[0.0, 0.0, -0.12], [0.02, 0.01, -0.06], [0.0, 0.0, 0.0]])  # m
WAVE_M = np.array([[0.0, 0.0, 0.0], [0.0, 0.08, 0.02], [0.0, -0.08, 0.02],
                   [0.0, 0.08, 0.02], [0.0, -0.08, 0.02], [0.0, 0.0, 0.0]])  # m
CIRCLE_RADIUS_M = 0.06
EIGHT_HALF_WIDTH_M = 0.08
EIGHT_HALF_HEIGHT_M = 0.04
DURATIONS_S = {"raise": 0.8, "wave": 1.6, "circle": 2.5, "figure_eight": 3.2,
               "lower": 0.8}


def shapes() -> dict[str, np.ndarray]:
    """Each primitive's via points, (n, 3) m."""
    a = np.linspace(0.0, 2.0 * np.pi, 13)
    circle = np.column_stack([0.0 * a, CIRCLE_RADIUS_M * np.sin(a),
                              CIRCLE_RADIUS_M * (1.0 - np.cos(a))])
    s = np.linspace(0.0, 1.0, 17)
    eight = np.column_stack([0.0 * s, EIGHT_HALF_WIDTH_M * np.sin(2 * np.pi * s),
                             EIGHT_HALF_HEIGHT_M * np.sin(4 * np.pi * s)])
    return {"raise": RAISE_M, "wave": WAVE_M, "circle": circle, "figure_eight": eight,
            "lower": RAISE_M[::-1].copy()}


def primitive(name: str, points_m: np.ndarray, duration_s: float) -> Primitive:
    """Minimum jerk through ``points_m`` in ``duration_s`` with MJTO via times."""
    times = mjto(points_m, duration_s, times=chord_times(points_m, duration_s)).breaks
    return Primitive(name=name, times=times, points=points_m, anchor=np.zeros(3),
                     description=f"flag {name.replace('_', ' ')}, {duration_s:g} s",
                     source=Source(kind="generated"))


def library() -> dict[str, Primitive]:
    return {name: primitive(name, pts, DURATIONS_S[name]) for name, pts in shapes().items()}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=OUT, help="library folder")
    parser.add_argument("--force", action="store_true", help="replace an existing library")
    args = parser.parse_args(argv)
    if (args.out / "library.json").exists() and not args.force:
        print(f"{args.out} exists (use --force to replace it)", file=sys.stderr)
        return 2
    lib = library()
    save_library(lib, args.out, description=DESCRIPTION)
    for p in lib.values():
        print(f"{p.name:<13} {p.duration:5.2f} s  {p.num_via_points:>2} via points")
    print(f"wrote {len(lib)} primitives to {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

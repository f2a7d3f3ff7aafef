"""Benchmark: import of each real motion-capture file end to end (read, fill gaps,
filter, segment at pauses, fit, save), time per file and per second of recording.

Reference computed in the same run: the plain parse of the same file (ezc3d for C3D,
``numpy.loadtxt``-style float parsing of the data rows for the text formats), so the
"read" ratio is our reader's overhead (unit/axis handling, BVH forward kinematics, checks).

    python tools/bench_mocap.py [--quick] [--data DIR]
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

from _timing import best_time

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

# file, marker, extra import options
FILES = [
    ("c3d/pyomeca__markers_analogs.c3d", "Daphnee:INDEX", []),
    ("c3d/ktk__kinematics_tennis_serve.c3d", "Derrick:RFIN", ["--up", "z"]),
    ("c3d/ktk__kinematics_racing_propulsion.c3d", "GloveR2", ["--up", "y", "--threshold",
                                                              "0.3"]),
    ("c3d/ezc3d-testFiles__read_NOTworking2.c3d", "RPALA1", []),
    ("csv/ktk__kinematics_tennis_serve.csv", "RFIN", ["--units", "m", "--up", "z"]),
    ("trc/rmr-solver__FLX01.trc", "EpL", []),
    ("trc/rmr-solver__ABD01.trc", "EpL", []),
    ("bvh/bvh11__131_01.bvh", "RFingers", ["--units", "cmu"]),
    ("bvh/bvh11__131_03.bvh", "RFingers", ["--units", "cmu"]),
    ("bvh/webxr-playground__60_10_scaled.bvh", "rHand", ["--units", "m", "--start", "0.03"]),
]


def plain_parse(path: Path) -> None:
    """The reference: parse the numbers only, no checks or geometry."""
    import numpy as np

    if path.suffix == ".c3d":
        import ezc3d

        ezc3d.c3d(str(path))
        return
    lines = path.read_text(encoding="utf-8", errors="replace").splitlines()
    if path.suffix == ".bvh":
        start = next(i for i, line in enumerate(lines) if line.startswith("Frame Time")) + 1
        rows, sep = lines[start:], None
    elif path.suffix == ".trc":
        rows, sep = lines[6:], "\t"
    else:
        rows, sep = lines[1:], ","
    for row in rows:
        if row.strip():
            np.array([float(c) if c.strip() else np.nan for c in row.split(sep)])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="one repetition, 4 files")
    default = Path(os.environ.get("PLANNER_DATA", ROOT.parent / "shared" / "data"))
    parser.add_argument("--data", type=Path, default=default)
    args = parser.parse_args()
    from click.testing import CliRunner

    from planner.cli import main as cli
    from planner.mocap import read_recording
    from planner.primitives import load_library

    files = FILES[::3] if args.quick else FILES
    repeat = 1 if args.quick else 3
    found = [(args.data / "mocap" / rel, marker, extra) for rel, marker, extra in files
             if (args.data / "mocap" / rel).is_file()]
    if not found:
        print(f"no mocap data under {args.data / 'mocap'}")
        return 1
    print(f"{'file':<42} {'dur s':>6} {'read ms':>8} {'ref ms':>7} {'ratio':>6} "
          f"{'import s':>9} {'s per s':>8} {'prims':>5} {'via':>5} {'max mm':>7}")
    total_import = total_duration = 0.0
    for path, marker, extra in found:
        opts = dict(zip(extra[::2], extra[1::2], strict=True))
        rec_kwargs = {"units": opts.get("--units"), "up": opts.get("--up")}
        read = best_time(lambda p=path, k=rec_kwargs: read_recording(p, **k), repeat)
        ref = best_time(lambda p=path: plain_parse(p), repeat)
        duration = read_recording(path, **rec_kwargs).duration
        with tempfile.TemporaryDirectory() as tmp:
            lib = Path(tmp) / "lib"
            began = time.perf_counter()
            result = CliRunner().invoke(cli, ["mocap", "import", str(path), "--marker", marker,
                                              "--out", str(lib), "--split", "auto", *extra])
            elapsed = time.perf_counter() - began
            if result.exit_code != 0:
                print(f"{path.name}: import failed: {result.output.strip()}")
                continue
            library = load_library(lib)
        via = sum(p.num_via_points for p in library.values())
        worst = max(p.source.max_error for p in library.values())
        total_import += elapsed
        total_duration += duration
        print(f"{path.name:<42} {duration:6.2f} {read * 1e3:8.1f} {ref * 1e3:7.1f} "
              f"{read / ref:6.2f} {elapsed:9.2f} {elapsed / duration:8.3f} {len(library):>5} "
              f"{via:>5} {worst * 1e3:7.2f}")
    print(f"all files: {total_import:.1f} s of import for {total_duration:.1f} s of recording "
          f"({total_import / total_duration:.3f} s per recorded second)")
    return 0


if __name__ == "__main__":
    sys.exit(main())

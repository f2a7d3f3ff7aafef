"""Reading a motion-capture file: the format is chosen by the file's suffix.

`read_raw(path)` returns what the format's reader found (`RawRecording`, file units and
axes); `read_recording(path, *, units=None, up=None)` converts it with
`planner.mocap.recording.finish` to a `Recording` in metres, z up.
"""

from __future__ import annotations

from pathlib import Path

from planner.errors import InputError
from planner.mocap.formats import bvh, c3d, marker_csv, trc
from planner.mocap.recording import RawRecording, Recording, finish

#: File suffix (lower case) → the format module whose ``read_raw`` reads it.
READERS = {".c3d": c3d, ".bvh": bvh, ".trc": trc, ".csv": marker_csv}
SUFFIXES = tuple(READERS)


def read_raw(path) -> RawRecording:
    """The file as read (file units and axes; ``units``/``up`` ``None`` when unstated)."""
    suffix = Path(path).suffix.lower()
    try:
        module = READERS[suffix]
    except KeyError:
        raise InputError("unknown motion-capture file type", name="suffix",
                         value=Path(path).suffix, valid=", ".join(SUFFIXES),
                         source=str(path)) from None
    return module.read_raw(path)


def read_recording(path, *, units=None, up=None) -> Recording:
    """Reads a C3D, BVH, TRC or marker CSV file as a `Recording` (metres, z up).

    Args:
        path: the file; the reader is chosen by its suffix.
        units: the file's length unit when the file does not state it: a name of
            `UNIT_SCALES` or metres per unit.
        up: ``"x"``, ``"y"`` or ``"z"``: the file's up axis, turned into z.
    """
    return finish(read_raw(path), units=units, up=up)

"""Synthetic primitive libraries and show files for the show and CLI tests (imported by
module name: the tests folders have no __init__.py)."""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np

from planner.primitives import Primitive, Source, save_library


def _letter(name: str, width: float, phase: float) -> Primitive:
    """A letter-like stroke in the writing plane: a wave over ``width`` m, 3 cm tall."""
    s = np.linspace(0.0, 1.0, 7)
    x = width * s
    y = 0.015 * (1 - np.cos(2 * np.pi * s + phase))
    times = 0.6 * s
    points = np.column_stack([x, y, np.zeros_like(s)])
    return Primitive(name=name, times=times, points=points, frame="writing_plane",
                     contact=np.ones(6, dtype=bool),
                     entry=[0.0, 0.0, 0.0], exit=[width, 0.0, 0.0],
                     source=Source(kind="generated"))


def _gesture(name: str, seed: int) -> Primitive:
    rng = np.random.default_rng(seed)
    points = np.cumsum(rng.uniform(-0.03, 0.03, size=(6, 3)), axis=0)
    points -= points[0]
    times = np.cumsum(np.r_[0.0, rng.uniform(0.15, 0.3, size=5)])
    return Primitive(name=name, times=times, points=points, source=Source(kind="generated"))


def write_library(folder: Path) -> Path:
    """A library with gestures 'a', 'b' (recording frame) and letters 'h', 'e', 'y'."""
    library = {"a": _gesture("a", 1), "b": _gesture("b", 2)}
    for k, ch in enumerate("hey"):
        library[ch] = _letter(ch, 0.02 + 0.004 * k, 0.5 * k)
    save_library(library, folder)
    return folder


#: A valid show over the library 'lib' (lines 1–3 are the header every case shares).
HEAD = """\
robot: fanuc_lrmate200ic
libraries:
  lib: lib
"""

#: A small show that builds in well under a second: two gestures, one text.
SMALL = HEAD + """\
workspace: {translation: [0.40, 0.0, 0.10]}
tempo: 120
sequence:
  - primitive: lib/a
  - primitive: lib/b
    transition: {beats: 1}
    place: {translation: [0.05, 0.0, 0.0]}
  - text: hey
    height: 0.03
    place: {translation: [-0.05, 0.05, 0.0]}
    transition: {seconds: 0.5}
"""


def write_show(folder: Path, text: str, name: str = "show.yaml") -> Path:
    path = folder / name
    path.write_text(textwrap.dedent(text), encoding="utf-8")
    return path

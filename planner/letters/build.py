"""Letters as minimum-jerk primitives, traced from a Hershey stroke font (§7.1, Fig. 7.1).

The seed traced its alphabet by hand from an image and timed it with MJTO (§3.3); here
the via points are the vertices of a real stroke font's polylines and the times come from
`planner.mj.mjto`.

One glyph becomes one `Primitive` in the writing plane (frame ``"writing_plane"``: x along
the baseline to the right, y up the sheet, z out of the sheet, metres):

- **Scale**: the font's cap height (baseline to cap line; 21 units in the script fonts)
  maps to ``height`` metres, so a lowercase x-height is 9/21 of it and descenders reach
  12/21 of it below the baseline. x and y are scaled alike.
- **Origin and anchor**: the left side of the glyph's advance box on the baseline,
  (0, 0, 0).
- **Entry and exit**: the left and right sides of the advance box projected on the
  baseline, (0, 0, 0) and (advance width, 0, 0). In Hershey's script fonts most letters
  begin and end their join strokes on those sides (at 5/21 of the cap height), so placing
  each letter's entry on the previous letter's exit reproduces the font's spacing and its
  cursive joins; for letters whose first stroke starts inside the box (a, c, d, e, g, o, q,
  i, j, w) the composition's transition carries the pen there. The anchor equals the entry.
- **Via points**: each stroke's vertices at z = 0 (pen down), de-quantized by `dequantize`
  (Hershey vertices are rounded to an integer grid; the rounding, not the design, would
  set the curvature that MJTO's timing follows), then thinned by `thin_stroke`
  (near-duplicates closer than 1 % of ``height`` dropped, then Douglas–Peucker at 0.5 % of
  ``height``, which drops collinear vertices) so that no two consecutive via points nearly
  coincide (MJTO would be ill posed) and none is wasted on a straight run.
- **Pen lifts**: between two strokes the pen rises ``lift`` metres (+z) above the end of
  one stroke, moves above the start of the next and comes down: two or three segments
  with ``contact`` False (one raised via point when the two ends nearly coincide). Pen-down
  segments have ``contact`` True. z is one quintic spline through 0 at the pen-down via
  points and ``lift`` at the raised ones, so next to a lift it rings below the sheet
  between pen-down via points (1.8 mm with a 5 mm lift on a–z of ``scripts``). Each
  stroke therefore gets a touch-down and a lift-off point: one more pen-down via point
  2 % of ``height`` from each end, on its end segment. With two zeros of z so close
  together the spline's z' is nearly 0 where the pen meets the sheet (a near-double
  knot): on pen-down segments z stays within −0.34 … +0.53 mm (−7 … +11 % of the
  lift). The lifts themselves overshoot to at most twice ``lift``.
- **Timing**: `planner.mj.mjto` through all via points of the glyph, strokes and lifts in
  one problem (at rest at both ends), with the total duration = length of the via-point
  polyline / ``speed``. MJTO distributes that time as a minimum-jerk writer would: slower
  in tight curves, faster on straight runs (the two-thirds power law of handwriting
  follows from it: inside strokes β = 0.30 per letter, median over a–z, against 0.28–0.31
  on pen recordings; `planner.letters.power_law`). The default mean speed, 0.1 m/s, is a brisk
  hand on letters a few centimetres tall (pen recordings of cursive of that size run at
  0.1–0.2 m/s) and leaves a robot's limits far away. The stored via times are MJTO's, so
  `Primitive.trajectory()` (MJTF at those times) is the MJTO trajectory.
- **Glyphs without strokes** (space): a pen-up glide at z = ``lift`` across the advance
  width (two via points, ``contact`` [False]), timed at the same speed, so a word keeps its
  spaces.

Library names (`glyph_name`): a–z and 0–9 are their own names; an uppercase letter X is
``"upper_X"`` (so "a" and "A" never collide on a case-insensitive file system); the space is
``"space"``; any other character c is ``"u"`` + four hex digits of ord(c) (``"!"`` →
``"u0021"``). `glyph_char` inverts it. The character itself is in ``source.channel``.
"""

from __future__ import annotations

import string
from collections.abc import Callable, Iterable

import numpy as np

from planner._checks import positive
from planner.errors import InputError
from planner.letters.hershey import Font, Glyph
from planner.primitives import Primitive, Source
from planner.primitives.primitive import FRAME_WRITING

#: Default pen lift above the sheet between strokes, metres.
DEFAULT_LIFT = 0.005
#: Default mean writing speed along the via-point polyline, m/s.
DEFAULT_SPEED = 0.1
#: Vertices closer than this fraction of ``height`` to the previous kept one are dropped.
MIN_SPACING_FRACTION = 0.01
#: A vertex within this fraction of ``height`` of the segment joining its neighbours (and
#: between them) is dropped as collinear.
COLLINEAR_FRACTION = 0.005
#: Touch-down and lift-off points: this fraction of ``height`` from each stroke end.
CONTACT_FRACTION = 0.02
#: Residual budget of the de-quantizing spline, in units of the fonts' rounding noise.
DEFAULT_SMOOTHING = 1.0
#: Vertices turning by more than this (degrees) are corners: never smoothed.
CORNER_ANGLE = 90.0
#: Largest shift of a de-quantized vertex, font units per coordinate (the rounding error
#: is up to ½; the spline's own error adds to it).
MAX_SHIFT = 1.0


# --------------------------------------------------------------------------- names
def glyph_name(char: str) -> str:
    """The library name of the glyph of ``char`` (see the module docstring)."""
    if not isinstance(char, str) or len(char) != 1:
        raise InputError("must be one character", name="char", value=char)
    if char in string.ascii_lowercase or char in string.digits:
        return char
    if char in string.ascii_uppercase:
        return f"upper_{char}"
    if char == " ":
        return "space"
    return f"u{ord(char):04x}"


def glyph_char(name: str) -> str:
    """The character whose library name is ``name`` (inverse of `glyph_name`)."""
    if isinstance(name, str):
        if len(name) == 1 and (name in string.ascii_lowercase or name in string.digits):
            return name
        if name.startswith("upper_") and len(name) == 7 and name[6] in string.ascii_uppercase:
            return name[6]
        if name == "space":
            return " "
        if len(name) == 5 and name[0] == "u":
            try:
                char = chr(int(name[1:], 16))
            except ValueError:
                char = None
            if char is not None and glyph_name(char) == name:
                return char
    raise InputError("not a glyph name", name="name", value=name,
                     valid="a-z, 0-9, upper_A…upper_Z, space, or uXXXX")


# ------------------------------------------------------------------------ thinning
def thin_stroke(points, *, min_spacing: float, collinear_tolerance: float) -> np.ndarray:
    """The vertices of a polyline worth keeping as via points.

    1. Near-duplicates: every vertex within ``min_spacing`` of the previously kept one is
       dropped; the stroke's last vertex is always kept and replaces kept vertices too
       close to it.
    2. Collinear vertices: Douglas–Peucker simplification with ``collinear_tolerance``
       (a vertex is kept when it lies farther than the tolerance from the chord of its
       span; a straight run keeps only its ends, a reversal of direction is kept). Every
       vertex of step 1 lies within ``collinear_tolerance`` of the result.
    3. Vertices that came within ``min_spacing`` of the previous kept one (a loop closing
       on itself) are dropped again, so consecutive via points never nearly coincide.

    Units: those of ``points`` (k, d). Returns an array (m, d), m ≥ 1 (m = 1: the stroke
    is a dot shorter than ``min_spacing``).
    """
    pts = np.asarray(points, dtype=float)
    if pts.ndim != 2 or pts.shape[0] < 1:
        raise InputError("must have shape (k, d) with k >= 1", name="points", value=pts.shape)
    kept = _spaced(pts, min_spacing)
    if len(kept) > 2:
        kept = kept[_douglas_peucker(kept, collinear_tolerance)]
        kept = _spaced(kept, min_spacing)
    return kept


def _spaced(pts: np.ndarray, min_spacing: float) -> np.ndarray:
    kept = [pts[0]]
    for p in pts[1:-1]:
        if np.linalg.norm(p - kept[-1]) >= min_spacing:
            kept.append(p)
    if pts.shape[0] > 1:  # the stroke's true end replaces kept vertices too close to it
        end = pts[-1]
        while len(kept) > 1 and np.linalg.norm(end - kept[-1]) < min_spacing:
            kept.pop()
        if np.linalg.norm(end - kept[-1]) >= min_spacing:
            kept.append(end)
    return np.array(kept)


def _douglas_peucker(pts: np.ndarray, tolerance: float) -> np.ndarray:
    """Indices of the vertices Douglas–Peucker keeps (the ends always)."""
    keep = np.zeros(len(pts), dtype=bool)
    keep[[0, -1]] = True
    stack = [(0, len(pts) - 1)]
    while stack:
        i, j = stack.pop()
        if j - i < 2:
            continue
        a, b = pts[i], pts[j]
        ab = b - a
        rel = pts[i + 1:j] - a
        length2 = float(ab @ ab)
        s = np.clip(rel @ ab / length2, 0.0, 1.0) if length2 > 0 else np.zeros(len(rel))
        dist = np.linalg.norm(rel - s[:, None] * ab, axis=1)
        k = int(np.argmax(dist))
        if dist[k] > tolerance:
            keep[i + 1 + k] = True
            stack.extend([(i, i + 1 + k), (i + 1 + k, j)])
    return np.flatnonzero(keep)


# ----------------------------------------------------------------------- geometry
def dequantize(stroke, *, smoothing: float = DEFAULT_SMOOTHING,
               corner_angle: float = CORNER_ANGLE) -> np.ndarray:
    """A Hershey stroke with the integer rounding of its vertices smoothed out.

    Hershey vertices are samples of designed curves rounded to an integer grid: each
    coordinate carries a rounding error uniform in ±½ unit (variance 1/12). That error is
    small in position but large in curvature, and minimum-jerk timing through it loses the
    speed–curvature coupling of handwriting (on an ellipse rounded to the grid, 20 vertices
    per turn, β fell from 1/3 to 0.12; smoothed as here it came back to 0.32).

    The stroke is cut at its corners (vertices turning by more than ``corner_angle``
    degrees: cusps such as the bottom of an 'a' stay sharp); each piece of five or more
    vertices gets a parametric cubic smoothing spline (scipy ``splprep``) whose residual
    budget is ``smoothing`` × the rounding noise (Σ residual² = smoothing · k · 2/12), and
    its vertices move to the spline at their own parameters, by at most `MAX_SHIFT` (one
    font unit) per coordinate: they stay next to the font's vertex (a ½-unit cap, the
    rounding cell, would put back a rounding of its own: β 0.24 on that ellipse). Corners
    and stroke ends do not move. ``smoothing`` = 0 returns the vertices unchanged (repeats dropped).
    Units: font units, (k, 2) in, (k', 2) out.
    """
    from scipy.interpolate import splev, splprep

    pts = np.asarray(stroke, dtype=float)
    if pts.shape[0] > 1:
        pts = pts[np.concatenate([[True], np.any(np.diff(pts, axis=0) != 0, axis=1)])]
    if smoothing <= 0 or pts.shape[0] < 5:
        return pts
    d = np.diff(pts, axis=0)
    unit = d / np.linalg.norm(d, axis=1)[:, None]
    turn = np.degrees(np.arccos(np.clip(np.sum(unit[:-1] * unit[1:], axis=1), -1, 1)))
    cuts = np.concatenate([[0], np.flatnonzero(turn > corner_angle) + 1, [len(pts) - 1]])
    out = pts.copy()
    for a, b in zip(cuts[:-1], cuts[1:], strict=True):
        piece = pts[a:b + 1]
        if len(piece) < 5:
            continue
        weights = np.ones(len(piece))
        weights[[0, -1]] = 100.0
        tck, u = splprep(piece.T, w=weights, s=smoothing * len(piece) * 2 / 12, k=3)
        fitted = np.array(splev(u, tck)).T
        moved = piece + np.clip(fitted - piece, -MAX_SHIFT, MAX_SHIFT)
        out[a + 1:b] = moved[1:-1]
    return out


def glyph_strokes(font: Font, glyph: Glyph, height: float, *,
                  smoothing: float = DEFAULT_SMOOTHING) -> list[np.ndarray]:
    """The glyph's strokes in the writing plane, metres: a list of (k, 2) arrays (x right
    from the glyph's left side, y up from the baseline), cap height scaled to ``height``,
    vertices de-quantized by `dequantize` (``smoothing`` 0: the font's vertices as they
    are)."""
    scale = height / font.cap_height
    strokes = [dequantize(s, smoothing=smoothing) for s in glyph.strokes]
    return [np.column_stack([(s[:, 0] - glyph.left) * scale, (font.base_line - s[:, 1]) * scale])
            for s in strokes]


def via_points(strokes: Iterable[np.ndarray], *, height: float, lift: float
               ) -> tuple[np.ndarray, np.ndarray]:
    """Via points (n, 3) and contact flags (n-1,) of strokes joined by pen lifts.

    Args:
        strokes: polylines (k, 2) in the writing plane, metres, in drawing order.
        height: the letter height, metres (sets the thinning tolerances).
        lift: pen lift between strokes, metres (> 0).

    Returns:
        ``(points, contact)``; an empty input gives ``(np.zeros((0, 3)), np.zeros(0))``.
    """
    min_spacing = MIN_SPACING_FRACTION * height
    tolerance = COLLINEAR_FRACTION * height
    rows: list[np.ndarray] = []
    contact: list[bool] = []
    up = np.array([0.0, 0.0, lift])
    for stroke in strokes:
        thin = thin_stroke(stroke, min_spacing=min_spacing, collinear_tolerance=tolerance)
        thin = _with_contact_points(thin, CONTACT_FRACTION * height, min_spacing)
        pts = np.column_stack([thin, np.zeros(len(thin))])
        if rows:
            end = rows[-1]
            start = pts[0]
            if np.linalg.norm(start[:2] - end[:2]) < min_spacing:
                rows.append((end + start) / 2 + up)
                contact.append(False)
            else:
                rows.extend([end + up, start + up])
                contact.extend([False, False])
            contact.append(False)
        rows.append(pts[0])
        for p in pts[1:]:
            rows.append(p)
            contact.append(True)
    if not rows:
        return np.zeros((0, 3)), np.zeros(0, dtype=bool)
    if len(rows) == 1:  # a single dot: touch the sheet, then lift off
        rows.append(rows[0] + up)
        contact.append(False)
    return np.array(rows), np.array(contact, dtype=bool)


def _with_contact_points(pts: np.ndarray, distance: float, min_spacing: float) -> np.ndarray:
    """``pts`` with one more vertex ``distance`` from each end along its end segment (when
    that segment is longer than 2·distance + min_spacing): the touch-down and lift-off
    points (see the module docstring). ``distance`` 0: none."""
    if len(pts) < 2 or distance <= 0:
        return pts
    out = [pts[0]]
    first = pts[1] - pts[0]
    length = np.linalg.norm(first)
    if length > 2 * distance + min_spacing:
        out.append(pts[0] + first * (distance / length))
    out.extend(pts[1:-1])
    last = pts[-1] - pts[-2]
    length = np.linalg.norm(last)
    if length > 2 * distance + min_spacing:
        out.append(pts[-1] - last * (distance / length))
    out.append(pts[-1])
    return np.array(out)


# ---------------------------------------------------------------------- primitives
def letter_primitive(font: Font, char: str, *, height: float, lift: float = DEFAULT_LIFT,
                     speed: float = DEFAULT_SPEED, smoothing: float = DEFAULT_SMOOTHING,
                     method: str = "snopt") -> Primitive:
    """The primitive of one glyph of ``font`` (see the module docstring).

    Args:
        font: a `planner.letters.hershey.Font`.
        char: the character.
        height: cap height in the writing plane, metres (> 0).
        lift: pen lift between strokes, metres (> 0).
        speed: mean writing speed along the via-point polyline, m/s (> 0).
        smoothing: de-quantization of the font's vertices (`dequantize`; 0: none).
        method: the `planner.mj.mjto` solver.

    Raises:
        InputError: non-positive height, lift or speed; a character the font lacks.
        SolverError: MJTO did not converge.
    """
    from planner.mj import mjto

    height = positive(height, "height")
    lift = positive(lift, "lift")
    speed = positive(speed, "speed")
    smoothing = _non_negative(smoothing, "smoothing")
    glyph = font.glyph(char)
    name = glyph_name(char)
    width = glyph.width * height / font.cap_height
    points, contact = via_points(glyph_strokes(font, glyph, height, smoothing=smoothing),
                                 height=height, lift=lift)
    source = Source(kind="font", file=font.name, channel=char)
    entry = np.zeros(3)
    exit_ = np.array([width, 0.0, 0.0])
    if points.shape[0] == 0:
        if width <= 0:
            raise InputError("glyph has neither strokes nor width", name="char", value=char)
        points = np.array([[0.0, 0.0, lift], [width, 0.0, lift]])
        contact = np.array([False])
        description = (f"{char!r} of Hershey font {font.name}: no strokes, a pen-up glide "
                       f"of {width:.4g} m at z = {lift:.4g} m")
    else:
        strokes = len(glyph.strokes)
        description = (f"{char!r} of Hershey font {font.name}: {strokes} stroke"
                       f"{'s' if strokes != 1 else ''}, cap height {height:.4g} m, "
                       f"lift {lift:.4g} m, mean speed {speed:.4g} m/s, MJTO timing")
    length = float(np.linalg.norm(np.diff(points, axis=0), axis=1).sum())
    duration = length / speed
    if points.shape[0] == 2:
        times = np.array([0.0, duration])
    else:
        traj = mjto(points, duration, method=method)
        times = np.array(traj.breaks, dtype=float)
        times[0] = 0.0
    return Primitive(name=name, times=times, points=points, entry=entry, exit=exit_,
                     anchor=entry, contact=contact, frame=FRAME_WRITING,
                     description=description, source=source)


def build_letters(font: Font, chars: Iterable[str], *, height: float,
                  lift: float = DEFAULT_LIFT, speed: float = DEFAULT_SPEED,
                  smoothing: float = DEFAULT_SMOOTHING, method: str = "snopt",
                  progress: Callable[[str, Primitive], None] | None = None
                  ) -> dict[str, Primitive]:
    """Primitives of ``chars`` (duplicates once each, in order of appearance): a dict
    library name → `Primitive`, ready for `planner.primitives.save_library`. ``progress``
    is called with (char, primitive) after each glyph."""
    library: dict[str, Primitive] = {}
    for char in dict.fromkeys(chars):
        prim = letter_primitive(font, char, height=height, lift=lift, speed=speed,
                                smoothing=smoothing, method=method)
        library[prim.name] = prim
        if progress is not None:
            progress(char, prim)
    return library


def _non_negative(value, name: str) -> float:
    try:
        value = float(value)
    except (TypeError, ValueError):
        raise InputError("not a number", name=name, value=value) from None
    if not np.isfinite(value) or value < 0:
        raise InputError("must be finite and >= 0", name=name, value=value, valid=">= 0")
    return value

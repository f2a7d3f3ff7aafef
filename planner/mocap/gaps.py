"""Gaps in a marker channel: found, short ones filled, long ones split the channel.

A gap is a run of frames where any coordinate is NaN. The gap policy (§4.1 fits need
contiguous samples):

- an interior gap of at most ``max_gap`` seconds (default 0.1 s; its duration is the
  number of missing frames × the frame period) is filled by a cubic spline
  (`scipy.interpolate.CubicSpline`, not-a-knot) through up to ``context`` valid samples
  on each side (default: as many as the gap is long, at least 4);
- a longer gap is left NaN and splits the channel into pieces;
- gaps at the start or the end are never extrapolated: the pieces begin after / end
  before them.

`GapFill` says which gaps were filled and which pieces remain. A channel that is all NaN
or all zeros (a marker never seen, or one some exporters write as 0, 0, 0) is an
`InputError` naming it.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner._checks import finite, float_array, increasing
from planner.errors import InputError

#: Default longest gap filled, seconds.
MAX_GAP = 0.1


@dataclass(frozen=True)
class Gap:
    """Missing frames ``start`` … ``stop − 1`` (indices), ``duration`` s; ``filled`` when
    the spline filled it; ``edge`` when it touches the first or last frame."""

    start: int
    stop: int
    duration: float
    filled: bool
    edge: bool


@dataclass(frozen=True, eq=False)
class GapFill:
    """Result of `fill_gaps`.

    Attributes:
        samples: shape (N, 3), the channel with short gaps filled (NaN left in the others).
        gaps: every gap found, in order.
        pieces: (start, stop) index ranges (stop exclusive) of the contiguous valid
            samples left, in order; more than one means long gaps split the channel.
        max_gap: the longest gap filled, s.
    """

    samples: np.ndarray
    gaps: tuple
    pieces: tuple
    max_gap: float

    @property
    def split(self) -> bool:
        return len(self.pieces) > 1

    @property
    def filled(self) -> tuple:
        return tuple(g for g in self.gaps if g.filled)

    @property
    def unfilled(self) -> tuple:
        return tuple(g for g in self.gaps if not g.filled)


def _samples(samples, name: str) -> np.ndarray:
    x = float_array(samples, name)
    if x.ndim != 2 or x.shape[1] != 3 or x.shape[0] < 2:
        raise InputError("must have shape (N, 3) with N >= 2", name=name, value=x.shape)
    if np.isinf(x).any():
        index = tuple(int(i) for i in np.argwhere(np.isinf(x))[0])
        raise InputError("must be finite or NaN (a gap)", name=name, index=index,
                         value=x[index])
    return x


def check_channel(samples, name: str = "samples", *, source: str | None = None) -> np.ndarray:
    """``samples`` as an (N, 3) float array; an `InputError` naming ``name`` when the
    channel is all NaN (never seen) or all zeros (a placeholder, not a motion)."""
    x = _samples(samples, name)
    valid = ~np.isnan(x).any(axis=1)
    if not valid.any():
        raise InputError("the channel has no valid sample (all NaN)", name=name,
                         source=source)
    if np.all(x[valid] == 0):
        raise InputError("the channel is all zeros (a placeholder, not a motion)",
                         name=name, source=source)
    return x


def runs(mask) -> list[tuple[int, int]]:
    """(start, stop) index ranges (stop exclusive) of the runs of True in a 1-D ``mask``."""
    edges = np.diff(np.concatenate([[0], np.asarray(mask).astype(np.int8), [0]]))
    starts = np.flatnonzero(edges == 1)
    stops = np.flatnonzero(edges == -1)
    return [(int(a), int(b)) for a, b in zip(starts, stops, strict=True)]


def find_gaps(samples) -> list[tuple[int, int]]:
    """(start, stop) index ranges of the runs of frames with a NaN coordinate."""
    return runs(np.isnan(np.asarray(samples, dtype=float)).any(axis=1))


def fill_gaps(times, samples, *, max_gap: float = MAX_GAP, context: int | None = None,
              name: str = "samples", source: str | None = None) -> GapFill:
    """Fills the short gaps of one channel and splits it at the long ones.

    Args:
        times: shape (N,), seconds, increasing (uniform sampling expected).
        samples: shape (N, 3), NaN in gaps (any unit).
        max_gap: longest gap filled, seconds (≥ 0; 0 fills nothing).
        context: valid samples used on each side of a gap (default max(4, gap length)).
        name, source: named in errors.
    """
    from scipy.interpolate import CubicSpline

    t = float_array(times, "times")
    x = check_channel(samples, name, source=source)
    if t.shape != (x.shape[0],):
        raise InputError("must have one time per sample", name="times", value=t.shape,
                         valid=f"shape ({x.shape[0]},)")
    finite(t, "times")
    increasing(t, "times")
    if not np.isfinite(max_gap) or max_gap < 0:
        raise InputError("must be a non-negative duration in seconds", name="max_gap",
                         value=max_gap)
    if context is not None and (int(context) != context or context < 1):
        raise InputError("must be a positive integer", name="context", value=context)
    dt = float(np.median(np.diff(t)))
    n = x.shape[0]
    filled = x.copy()
    valid = ~np.isnan(x).any(axis=1)
    gaps = []
    for start, stop in find_gaps(x):
        duration = (stop - start) * dt
        edge = start == 0 or stop == n
        fill = (not edge) and duration <= max_gap * (1 + 1e-9)
        if fill:
            k = context or max(4, stop - start)
            lo, hi = max(0, start - k), min(n, stop + k)
            window = np.arange(lo, hi)
            use = window[valid[window]]
            spline = CubicSpline(t[use], x[use], axis=0)
            filled[start:stop] = spline(t[start:stop])
        gaps.append(Gap(start=start, stop=stop, duration=duration, filled=fill, edge=edge))
    filled.setflags(write=False)
    pieces = runs(~np.isnan(filled).any(axis=1))
    return GapFill(samples=filled, gaps=tuple(gaps), pieces=tuple(pieces),
                   max_gap=float(max_gap))


def despike(times, samples, max_speed: float, *, name: str = "samples") -> np.ndarray:
    """Marks as gaps (NaN) both samples of every step faster than ``max_speed``.

    A marker swap, a reconstruction glitch or a pose jump shows as a step that no hand
    makes in one frame; the samples on either side of it become a gap, which
    `fill_gaps` then fills (if short) or splits at. ``max_speed`` is in the samples'
    unit per second (m/s for a `Recording`). Returns a new (N, 3) array.
    """
    t = float_array(times, "times")
    x = _samples(samples, name)
    if t.shape != (x.shape[0],):
        raise InputError("must have one time per sample", name="times", value=t.shape,
                         valid=f"shape ({x.shape[0]},)")
    increasing(t, "times")
    if not np.isfinite(max_speed) or max_speed <= 0:
        raise InputError("must be a positive speed", name="max_speed", value=max_speed)
    step = np.linalg.norm(np.diff(x, axis=0), axis=1) / np.diff(t)
    fast = step > max_speed            # NaN steps compare False
    out = x.copy()
    out[:-1][fast] = np.nan
    out[1:][fast] = np.nan
    return out


def relative_to(samples, reference, *, name: str = "samples",
                reference_name: str = "reference") -> np.ndarray:
    """Motion relative to a reference marker: ``samples − reference`` per frame (a
    translation only; the reference's rotation is not removed). NaN where either is
    missing. Both shape (N, 3), the same unit."""
    x = _samples(samples, name)
    r = _samples(reference, reference_name)
    if r.shape != x.shape:
        raise InputError("must have the samples' shape", name=reference_name,
                         value=r.shape, valid=str(x.shape))
    return x - r

"""Cutting a recording into primitives: at speed minima, or at given times.

Automatic segmentation (`segment_at_speed_minima`): the hand speed |ẋ| (central
differences, `numpy.gradient`) is compared with ``threshold`` × its peak; every run of
frames below it that does not touch either end is a pause between two movements and the
recording is cut at the slowest frame of the run. Then, while a segment is shorter than
``min_duration``, the cut beside it with the higher speed is dropped (its neighbours
merge). Pauses at the very start and end stay inside the first and last segments. A
sub-movement model in the spirit of §4.1: each primitive is one or a few bell-shaped
speed profiles between rests.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner._checks import float_array
from planner.errors import InputError
from planner.mocap.gaps import runs

MIN_DURATION = 0.3   # s
THRESHOLD = 0.1      # fraction of the peak speed


@dataclass(frozen=True)
class Segment:
    """Samples ``start`` … ``stop − 1`` (indices into the arrays given), times
    ``t0`` … ``t1`` (s, those of the first and last sample)."""

    start: int
    stop: int
    t0: float
    t1: float

    @property
    def duration(self) -> float:
        return self.t1 - self.t0


def speed(times, samples) -> np.ndarray:
    """|ẋ| per sample (central differences; one-sided at the ends), unit/s."""
    t = float_array(times, "times")
    x = float_array(samples, "samples")
    if x.ndim != 2 or t.shape != (x.shape[0],) or x.shape[0] < 2:
        raise InputError("must be (N,) times and (N, d) samples, N >= 2", name="samples",
                         value=(t.shape, x.shape))
    return np.linalg.norm(np.gradient(x, t, axis=0), axis=1)


def _segment(t, a, b) -> Segment:
    return Segment(start=int(a), stop=int(b), t0=float(t[a]), t1=float(t[b - 1]))


def segment_at_speed_minima(times, samples, *, min_duration: float = MIN_DURATION,
                            threshold: float = THRESHOLD) -> list[Segment]:
    """Segments between pauses (see the module docstring). Consecutive segments share
    their cut sample (one ends and the next starts there).

    Args:
        times: shape (N,), s, increasing.
        samples: shape (N, d), finite (fill or split gaps first).
        min_duration: shortest segment kept, s (> 0).
        threshold: pause speed as a fraction of the peak speed, 0 < threshold < 1.
    """
    t = float_array(times, "times")
    x = float_array(samples, "samples")
    if not np.all(np.isfinite(x)):
        raise InputError("must be finite: fill or split the gaps first", name="samples")
    if not np.isfinite(min_duration) or min_duration <= 0:
        raise InputError("must be a positive duration in seconds", name="min_duration",
                         value=min_duration)
    if not np.isfinite(threshold) or not 0 < threshold < 1:
        raise InputError("must be a fraction of the peak speed", name="threshold",
                         value=threshold, valid="0 < threshold < 1")
    v = speed(t, x)
    n = t.size
    peak = float(v.max())
    if peak == 0:
        raise InputError("the samples do not move (zero speed throughout)", name="samples")
    quiet = v < threshold * peak
    cuts = []
    for a, b in runs(quiet):
        if a == 0 or b == n:
            continue
        cuts.append(int(a + np.argmin(v[a:b])))
    bounds = [0] + cuts + [n - 1]
    while len(bounds) > 2:
        lengths = [t[bounds[i + 1]] - t[bounds[i]] for i in range(len(bounds) - 1)]
        shortest = int(np.argmin(lengths))
        if lengths[shortest] >= min_duration:
            break
        # the interior bounds beside the shortest segment; drop the faster one
        candidates = [k for k in (shortest, shortest + 1) if 0 < k < len(bounds) - 1]
        drop = max(candidates, key=lambda k: v[bounds[k]])
        del bounds[drop]
    return [_segment(t, bounds[i], bounds[i + 1] + 1) for i in range(len(bounds) - 1)]


def segments_from_ranges(times, ranges, *, pieces=None) -> list[Segment]:
    """Segments for given (start, end) time ranges, seconds on ``times``' clock.

    Each range keeps the samples with start ≤ t ≤ end (at least 2). With ``pieces``
    ((start, stop) index ranges of valid samples, as `planner.mocap.gaps.GapFill.pieces`
    gives), a range must lie inside one piece: one that spans a long gap is an
    `InputError` saying where the gap is.
    """
    t = float_array(times, "times")
    out = []
    for k, (start, end) in enumerate(ranges):
        if not (np.isfinite(start) and np.isfinite(end)) or not end > start:
            raise InputError("must be a range with end > start", name="ranges", index=k,
                             value=(start, end))
        if start < t[0] - 1e-9 or end > t[-1] + 1e-9:
            raise InputError("lies outside the recording", name="ranges", index=k,
                             value=(start, end), valid=f"{t[0]:.6g} … {t[-1]:.6g} s")
        inside = np.flatnonzero((t >= start - 1e-9) & (t <= end + 1e-9))
        if inside.size < 2:
            raise InputError("holds fewer than 2 samples", name="ranges", index=k,
                             value=(start, end))
        a, b = int(inside[0]), int(inside[-1]) + 1
        if pieces is not None:
            holder = [p for p in pieces if p[0] <= a and b <= p[1]]
            if not holder:
                gap = next(((p1[1], p2[0]) for p1, p2 in zip(pieces, pieces[1:],
                                                              strict=False)
                            if p1[1] < b and p2[0] > a), None)
                where = (f"a gap from {t[gap[0]]:.4g} s to {t[gap[1] - 1]:.4g} s"
                         if gap else "missing samples at an end")
                raise InputError(f"crosses {where} longer than the gap-filling limit",
                                 name="ranges", index=k, value=(start, end))
        out.append(_segment(t, a, b))
    return out

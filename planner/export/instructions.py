"""The instruction list: a sampled joint trajectory decimated into controller moves.

A controller takes points, not a trajectory (Ch. 6): each move is a joint target, the
time to reach it and a termination zone (FANUC ``CNT0``…``CNT100``/``FINE``, ABB
``zonedata``). Points closer than about 0.01 s are not followed (§7.3.3: the IRC5's
resolution; the seed skipped every point within 0.01 s of the last kept one), so the
samples are decimated to at least ``min_step`` between kept points.

Timing is in integer milliseconds, and no move is faster than planned: the kept points
are chosen on the millisecond grid t_0 + k ms (k = 0, 1, …), so every move lasts exactly
its planned duration, a whole number of ms. Where a grid time falls between two samples
(the samples are not on the grid, e.g. ``outputs.step`` 0.0125 s maps every 0.96 ms), the
joints there are the plan's samples interpolated by a cubic spline (error of order dt⁴,
below 1e-6 deg at the mapping's 1 kHz); where a sample is on the grid (within 1 ns) it is
used as it is. The last point is the plan's last sample: when the plan's duration T is not
a whole number of ms, the last move is rounded up, so the program lasts ceil(1000·T) ms,
less than 1 ms more than the plan (``stretch_ms``). Rounding the durations of moves between
off-grid samples instead (the cumulative rounding of earlier versions) shortened moves by
up to 0.5 ms: a 2.88 ms move written as 2 ms ran 44 % too fast.

Joint targets are in controller units and convention (degrees; FANUC J3 = q3 − q2, see
`planner.export.conventions`). The deviation of straight joint interpolation between kept
points from the dropped samples is measured (controller degrees): it tells how much the
decimation alone changes the path, before the controller's own blending.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from planner import _checks
from planner.errors import InputError
from planner.export.controllers import CONTROLLERS, RAPID_ZONES, controller
from planner.export.conventions import to_controller

#: Default least time between kept points, s (§7.3.3).
MIN_STEP = 0.01

#: Default zone of the timed moves: CNT100 on FANUC (timing kept best, Fig. 6.5), z50 on
#: ABB (the seed's MoveAbsJ of Fig. 7.14) (`Controller.default_zone`).
DEFAULT_ZONE = {kind: c.default_zone for kind, c in CONTROLLERS.items()}
FINE = {kind: c.fine for kind, c in CONTROLLERS.items()}

_CNT = re.compile(r"CNT(\d{1,3})")


@dataclass(frozen=True, eq=False)
class InstructionList:
    """Moves for one controller, immutable (arrays are read-only).

    Move 0 is the approach to the start point (no plan duration; terminated ``FINE``/
    ``fine``); move k ≥ 1 goes from point k−1 to point k in ``durations_ms[k]`` ms.

    Attributes:
        robot_name: the planner's model name; ``controller``: its controller (``"R-30iA"``,
            ``"IRC5"``); ``kind``: ``"fanuc"`` or ``"abb"``.
        times: plan time of each kept point, (M,), s (on the ms grid from the first sample,
            except the last point, the last sample).
        time_ms: the same on the integer grid, (M,), ms from the first point (the last:
            rounded up).
        durations_ms: (M,) int, ms; ``durations_ms[0] = 0``; ``durations_ms[1:].sum()``
            equals ``duration_ms``; each equals the move's planned duration (the last: its
            planned duration rounded up).
        joints: joint targets, (M, 6), degrees, controller convention.
        zones: termination per move, (M,) strings (controller syntax).
        custom_zones: zonedata the RAPID module must declare, ((name, mm), …).
        indices: index of each kept point among the input samples, (M,), or −1 where the
            point is interpolated between two samples (a grid time between samples).
        duration_ms: ceil(1000·T), ms (T the plan's duration, within 1e-6 ms).
        min_step: the least step asked for, s.
        deviation: max |straight joint interpolation − samples| per joint, (6,), degrees.
    """

    robot_name: str
    controller: str
    kind: str
    times: np.ndarray
    time_ms: np.ndarray
    durations_ms: np.ndarray
    joints: np.ndarray
    zones: tuple[str, ...]
    custom_zones: tuple[tuple[str, float], ...]
    indices: np.ndarray
    duration_ms: int
    min_step: float
    deviation: np.ndarray

    UNIT = "deg"

    def __len__(self) -> int:
        return int(self.joints.shape[0])

    @property
    def max_deviation(self) -> float:
        """Largest joint deviation of straight interpolation, degrees."""
        return float(self.deviation.max())

    @property
    def stretch_ms(self) -> float:
        """How much longer the program is than the plan, ms (0 ≤ stretch < 1)."""
        return float(self.duration_ms - 1000.0 * (self.times[-1] - self.times[0]))

    def summary(self) -> str:
        steps = self.durations_ms[1:]
        return (f"{len(self)} points for the {self.controller} ({self.robot_name}) over "
                f"{self.duration_ms} ms (the plan's {1000 * (self.times[-1] - self.times[0]):.6g}"
                f" ms, no move faster than planned): steps {steps.min()}…{steps.max()} ms, zone "
                f"{self.zones[1] if len(self) > 1 else self.zones[0]}, straight-"
                f"interpolation deviation ≤ {self.max_deviation:.3g} deg")


def instructions(times, q, *, robot_name: str, min_step: float = MIN_STEP,
                 zone: str | None = None, end_zone: str | None = None,
                 method: str = "uniform", tolerance: float | None = None,
                 max_step: float | None = None, custom_zones=None) -> InstructionList:
    """Decimate a sampled joint trajectory into an `InstructionList`.

    Args:
        times: (N,) s, strictly increasing.
        q: (N, 6) model joints, rad.
        robot_name: ``"fanuc_lrmate200ic"`` or ``"abb_irb120"`` (sets the convention).
        min_step: least time between kept points, s (≥ 0.001; default 0.01, §7.3.3).
        zone: termination of the timed moves (default ``"CNT100"`` / ``"z50"``).
        end_zone: termination of the last move (default ``"FINE"`` / ``"fine"``: the
            program ends on the last point).
        method: ``"uniform"``: the first sample at least ``min_step`` after the last kept
            one; ``"error"``: the furthest sample (within ``max_step``) whose straight
            interpolation from the last kept point stays within ``tolerance`` degrees of
            every sample in between (never closer than ``min_step``).
        tolerance: ``"error"`` only, degrees (controller units), > 0.
        max_step: ``"error"`` only, s (default 0.5 s).
        custom_zones: ABB only: {name: radius mm} zonedata the module declares.

    The last sample is always kept; if it falls within ``min_step`` of the previous kept
    point, that point is dropped instead (the last step is then < 2·min_step, or
    < max_step + min_step).

    Raises:
        InputError: NaN or non-increasing times, wrong shapes, a plan shorter than
            ``min_step``, an unknown robot, method or zone.
    """
    ctl = controller(robot_name)
    t = _checks.float_array(times, "times")
    q = _checks.float_array(q, "q")
    if t.ndim != 1 or t.size < 2:
        raise InputError("must be a 1-D array of at least 2 times", name="times",
                         value=t.shape)
    if q.shape != (t.size, 6):
        raise InputError(f"must have shape ({t.size}, 6) (one row of 6 joints per time)",
                         name="q", value=q.shape)
    _checks.finite(t, "times")
    _checks.finite(q, "q")
    _checks.increasing(t, "times")
    min_step = _positive(min_step, "min_step", 1e-3)
    if t[-1] - t[0] < min_step:
        raise InputError("the plan is shorter than min_step", name="times",
                         value=float(t[-1] - t[0]), valid=f">= {min_step:g} s")
    custom = _custom_zones(ctl.kind, custom_zones)
    zone = _zone(ctl.kind, DEFAULT_ZONE[ctl.kind] if zone is None else zone, "zone", custom)
    end_zone = _zone(ctl.kind, FINE[ctl.kind] if end_zone is None else end_zone, "end_zone",
                     custom)
    joints = to_controller(robot_name, q)
    gt, ms, gj, index = _grid(t, joints)
    min_ms = int(np.ceil(min_step * 1000.0 - 1e-6))
    if method == "uniform":
        kept = _uniform(ms, min_ms)
    elif method == "error":
        tol = _positive(tolerance, "tolerance", 0.0)
        max_ms = int(np.floor(_positive(0.5 if max_step is None else max_step,
                                        "max_step", min_step) * 1000.0 + 1e-6))
        kept = _error_driven(gt, ms, gj, min_ms, max_ms, tol)
    else:
        raise InputError("unknown decimation method", name="method", value=method,
                         valid="'uniform' or 'error'")
    kept = _close(kept, ms, min_ms)
    deviation = np.array([np.abs(np.interp(t, gt[kept], gj[kept, j]) - joints[:, j]).max()
                          for j in range(6)])
    M = kept.size
    durations = np.zeros(M, dtype=np.int64)
    durations[1:] = np.diff(ms[kept])
    zones = (FINE[ctl.kind],) + (zone,) * (M - 2) + (end_zone,)
    out = InstructionList(robot_name=robot_name, controller=ctl.name, kind=ctl.kind,
                          times=gt[kept].copy(), time_ms=ms[kept].copy(),
                          durations_ms=durations, joints=gj[kept].copy(), zones=zones,
                          custom_zones=custom, indices=index[kept].copy(),
                          duration_ms=int(ms[-1]),
                          min_step=min_step, deviation=deviation)
    for arr in (out.times, out.time_ms, out.durations_ms, out.joints, out.indices,
                out.deviation):
        arr.setflags(write=False)
    return out


def straight_deviation(times, joints, kept) -> np.ndarray:
    """Max over the samples of |straight interpolation between the kept points − joints|,
    per joint, (6,), in the units of ``joints`` (times (N,) s, joints (N, 6), kept indices
    (M,) increasing, first 0 and last N−1)."""
    t = np.asarray(times, dtype=float)
    j = np.asarray(joints, dtype=float)
    seg = np.clip(np.searchsorted(kept, np.arange(t.size), side="right") - 1, 0,
                  kept.size - 2)
    a, b = kept[seg], kept[seg + 1]
    w = ((t - t[a]) / (t[b] - t[a]))[:, None]
    line = j[a] + w * (j[b] - j[a])
    return np.abs(line - j).max(axis=0)


# Internals ------------------------------------------------------------------------------
#: A sample within this of a grid time (s) is on the grid.
_ON_GRID = 1e-9


def _grid(t, joints):
    """The plan on the ms grid: (times (G,) s, ms (G,) int, joints (G, 6), sample index (G,)
    or −1): t_0 + k ms for every whole ms within the plan (a sample where one lies within
    `_ON_GRID`, else the cubic spline of the samples), then the last sample (at ceil ms)
    if it is not on the grid."""
    rel = t - t[0]
    total = rel[-1] * 1000.0
    last = int(np.floor(total + 1e-6))
    g = np.arange(last + 1) / 1000.0
    i = np.clip(np.searchsorted(rel, g), 1, t.size - 1)
    near = np.where(g - rel[i - 1] <= rel[i] - g, i - 1, i)
    on = np.abs(rel[near] - g) <= _ON_GRID
    index = np.where(on, near, -1)
    gj = np.empty((g.size, 6))
    gj[on] = joints[near[on]]
    if not on.all():
        from scipy.interpolate import CubicSpline

        gj[~on] = CubicSpline(rel, joints, axis=0)(g[~on])
    gt = np.where(on, t[near], t[0] + g)
    ms = np.arange(last + 1, dtype=np.int64)
    if index[-1] != t.size - 1:
        if abs(total - last) <= 1e-6:      # the last sample is the last grid time
            index[-1], gt[-1], gj[-1] = t.size - 1, t[-1], joints[-1]
        else:                               # a last move of less than 1 ms, rounded up
            index = np.append(index, t.size - 1)
            gt = np.append(gt, t[-1])
            gj = np.vstack([gj, joints[-1]])
            ms = np.append(ms, last + 1)
    return gt, ms, gj, index.astype(np.int64)


def _positive(value, name, least):
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InputError("must be a number", name=name, value=value) from None
    if not np.isfinite(v) or v <= 0 or v < least:
        raise InputError("out of range", name=name, value=v,
                         valid=f">= {least:g}" if least > 0 else "> 0")
    return v


def _uniform(ms, min_ms):
    """Every first grid point at least ``min_ms`` (int) after the last kept one (bisect
    on a list of the ms: searchsorted's per-call overhead was most of it)."""
    from bisect import bisect_left

    grid = ms.tolist()
    kept = [0]
    n = len(grid)
    while True:
        i = bisect_left(grid, grid[kept[-1]] + min_ms)
        if i >= n:
            break
        kept.append(i)
    return np.array(kept, dtype=np.int64)


def _error_driven(t, ms, joints, min_ms, max_ms, tol):
    n = ms.size
    kept = [0]
    while True:
        a = kept[-1]
        lo = int(np.searchsorted(ms, ms[a] + min_ms, side="left"))
        if lo >= n:
            break
        hi = int(np.searchsorted(ms, ms[a] + max_ms, side="right")) - 1
        hi = max(min(hi, n - 1), lo)

        def ok(b, a=a):
            if b - a < 2:
                return True
            w = ((t[a + 1:b] - t[a]) / (t[b] - t[a]))[:, None]
            line = joints[a] + w * (joints[b] - joints[a])
            return float(np.abs(line - joints[a + 1:b]).max()) <= tol

        if ok(hi):
            best = hi
        elif not ok(lo):
            best = lo                      # the floor: never closer than min_step
        else:
            good, bad = lo, hi             # bisection: ok(good), not ok(bad)
            while bad - good > 1:
                mid = (good + bad) // 2
                if ok(mid):
                    good = mid
                else:
                    bad = mid
            best = good
        kept.append(best)
        if best == n - 1:
            break
    return np.array(kept, dtype=np.int64)


def _close(kept, ms, min_ms):
    last = ms.size - 1
    if kept[-1] == last:
        return kept
    if ms[last] - ms[kept[-1]] >= min_ms or kept.size == 1:
        return np.append(kept, last)
    kept = kept.copy()
    kept[-1] = last
    return kept


def _zone(kind, value, name, custom):
    if not isinstance(value, str):
        raise InputError("must be a string", name=name, value=value)
    if kind == "fanuc":
        m = _CNT.fullmatch(value)
        if value == "FINE" or (m and 0 <= int(m.group(1)) <= 100 and
                               str(int(m.group(1))) == m.group(1)):
            return value
        raise InputError("not a FANUC termination", name=name, value=value,
                         valid="FINE or CNT0 … CNT100")
    if value in RAPID_ZONES or value in dict(custom):
        return value
    raise InputError("not a zone RAPID predefines, nor one declared in custom_zones",
                     name=name, value=value, valid=", ".join(RAPID_ZONES))


def _custom_zones(kind, custom):
    if not custom:
        return ()
    if kind != "abb":
        raise InputError("custom zonedata are for ABB RAPID only", name="custom_zones",
                         value=dict(custom))
    out = []
    for name, radius in sorted(dict(custom).items()):
        if not isinstance(name, str) or not CONTROLLERS["abb"].is_name(name) or name in RAPID_ZONES:
            raise InputError("not a new RAPID identifier (letter, then letters, digits or _, "
                             "≤ 32 characters, not a predefined zone)", name="custom_zones",
                             value=name)
        r = _positive(radius, f"custom_zones[{name}]", 0.0)
        out.append((name, r))
    return tuple(out)

"""Sequential composition (Ch. 4 of the seed): placed primitives joined by transitions,
solved as *one* minimum-jerk problem through all via points (§4.2).

Semantics (the choices the seed leaves open):

- Via points of an item: its primitive's via points, placed (`Placement`); when the
  primitive's ``entry`` (``exit``) differs from its first (last) via point it is added
  before (after) them, joined in the primitive's mean speed (path length / duration) —
  except for letters (frame ``"writing_plane"`` with contact flags), whose entry and exit
  only place them: a connector there would drag the pen across the sheet.
- Transitions, from the last via point of an item to the first of the next:
  a *join* when the two are within JOIN_TOLERANCE and the transition's duration is not
  fixed (they merge into one via point, the primitives run into each other through it; no
  segment, duration 0; a fixed duration is kept, a hold in place); a *lift* between
  letters when not in contact (up ``lift`` along the sheet's normal, across, down: three
  segments through two raised via points, the up and down ones lasting
  LIFT_TIME_FACTOR · lift / s̄); otherwise one segment. Between letters a transition is
  in contact only when it joins (a gap holds no stroke); otherwise when both
  neighbouring segments are. `Transition.contact` overrides the inference.
- Minimum duration: no transition (its segment; a lift's glide) lasts less than
  max(MIN_TRANSITION = 10 ms, the neighbours' shorter mean segment duration), whatever
  its mode: Eq. 4.3 durations are raised to it, optimized ones bounded by it, fixed ones
  below it (a lift: below it + 2 · 10 ms) refused with an InputError naming the item.
  Under ``"mjto"`` MJTO re-times every segment without bounds: the minimum holds for its
  start, not for its result (on the letters its shortest transition segment is 92 ms).
- Durations: inside an item its stored via durations times ``placement.time_scale``
  (never re-optimized except by ``"mjto"``); transitions per `Transition`.
- End conditions: the show starts with ``start`` and ends with ``end``; ``None`` takes the
  first / last primitive's own (placed) condition — rest for primitives stored at rest.
  Interior primitives' own end conditions are dropped: they join through the transitions
  and the composed MJTF chooses the states there (§4.2).
- v̄ of Eq. 4.1 is computed on the primitives' *own* (placed, time-scaled) trajectories:
  it is the speed the transition should blend, and it then does not depend on the
  transition durations being optimized. J_V (Eq. 4.2) is evaluated on the transition
  segment of the *composed* trajectory, normalized by max(|v̄|, s̄/20, |Δx|/τ₀)² (s̄ the
  mean speed over the same halves: guards loops, whose mean velocity can vanish; τ₀ the
  Eq. 4.3 duration: guards holds, primitives that do not move). A transition with
  nothing moving around it (two holds at one point) keeps its Eq. 4.3 duration.
- Eq. 4.3 uses the velocities of the primitives' own trajectories at the two ends of the
  transition. When their mean is below s̄/10 (ends at rest: Eq. 4.3 would divide by ~0),
  the mean speed s̄ replaces it.

Methods (§4.4, Fig. 4.8–4.13): ``"assembly"`` (the primitives' own trajectories, placed,
joined by point-to-point transitions with their neighbours' end states; non-fixed
transition durations by Eq. 4.3), ``"approximated"`` (one MJTF, Eq. 4.3 durations),
``"optimized"`` (one MJTF, Eq. 4.1–4.2 durations solved for together by Newton's method
on log durations with the exact adjoint gradient, the exact Hessian then BFGS updates)
and ``"mjto"`` (every via time free, `planner.mj.mjto`, with the total duration of
``"optimized"`` and its times as the start). The optimized criterion is Eq. 4.2 summed
over every transition, fixed and approximated ones included: their J_V depends on the
free durations through the states.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np

from planner._blas import single_blas_thread
from planner.compose._solve import Factored, transition_criterion
from planner.compose.items import Item, Transition, Variability
from planner.errors import InputError, SolverError
from planner.mj import mjtf, mjto, point_to_point
from planner.mj._validate import boundary
from planner.mj.banded import trajectory_from_states
from planner.mj.trajectory import Trajectory
from planner.primitives.primitive import FRAME_WRITING

METHODS = ("assembly", "approximated", "optimized", "mjto")

#: Transition durations stay within this factor of their Eq. 4.3 start when optimized.
OPTIMIZED_RANGE = 100.0

#: Fallback thresholds of Eq. 4.1/4.3 (fractions of the neighbours' mean speed s̄).
APPROX_SPEED_FLOOR = 0.1

#: Optimized transitions above which BLAS is held at one thread during the solve.
SINGLE_THREAD_ABOVE = 8

#: Iteration limit of the transition optimization (Newton).
OPTIMIZE_MAX_ITERATIONS = 100
VBAR_FLOOR = 0.05

#: Shortest transition a controller can follow, seconds (with 10 ms interpolation): no
#: transition lasts less than max(MIN_TRANSITION, the neighbours' shorter mean segment).
MIN_TRANSITION = 0.01

#: An exit and the next entry closer than this (m) are one via point: a *join*.
JOIN_TOLERANCE = 1e-5

#: Pen lift of letters when neither the transition nor its neighbours give one, metres.
DEFAULT_LIFT = 0.005

#: A pen lift's up and down segments each last LIFT_TIME_FACTOR · lift / s̄ (s̄ the
#: neighbours' mean speed; at least MIN_TRANSITION): the pen rises and lands at half
#: the writing speed. Faster (1), the composed spline rings through the sheet after a
#: touch-down (−1.1 mm on "the quick brown fox" with a 6.25 mm lift, against −0.33 mm);
#: slower (3–4), the pen glides further along the sheet before it is clear of it.
LIFT_TIME_FACTOR = 2.0


@dataclass(frozen=True)
class TransitionInfo:
    """Diagnostics of the transition into item ``item``.

    Attributes:
        item: index of the item the transition leads into (≥ 1).
        mode: the mode applied (``"fixed"``, ``"approximated"``, ``"optimized"``).
        duration: the duration used, seconds (for ``"mjto"``: before re-timing).
        approximated: Eq. 4.3's duration (with the fallbacks of the module doc), seconds.
        mean_velocity: v̄ of Eq. 4.1, shape (3,), m/s.
        mean_speed: s̄, the mean speed over the same halves, m/s.
        jv: J_V of Eq. 4.2 on the composed transition segment, seconds.
        distance: |x_entry − x_exit|, metres.
        shape: ``"join"`` (exit and entry merged into one via point, no segment),
            ``"segment"`` (one segment) or ``"lift"`` (pen up, across, down: three
            segments through two raised via points).
        lift: the pen lift of a ``"lift"``, metres (0 otherwise).
        minimum: the shortest duration allowed, seconds.
    """

    item: int
    mode: str
    duration: float
    approximated: float
    mean_velocity: np.ndarray
    mean_speed: float
    jv: float
    distance: float
    shape: str = "segment"
    lift: float = 0.0
    minimum: float = 0.0


@dataclass(frozen=True, eq=False)
class Composition:
    """A composed show (all in the workspace frame W, metres, seconds from 0).

    Attributes:
        trajectory: the composed `planner.mj.Trajectory`.
        via_times: (n,) s; via_points: (n, 3) m; via_item: (n,) item index of each point
            (a join's point is the earlier item's; a lift's raised points the later's).
        segment_kind: (n−1,) ``"primitive"`` or ``"transition"`` (a lift: three).
        contact: (n−1,) bool, segment touches the work surface (pen down).
        item_spans: (t0, t1) of each item, seconds.
        transition_durations: (K−1,) s, from an item's last via point to the next one's
            first (0 for a join).
        jerk_cost: ½∫‖x⃛‖² dt, m²/s⁵.
        method: the method used; solve_seconds: wall time of the solve.
        labels: the items' labels.
        transitions: per-transition `TransitionInfo`.
        info: solver diagnostics (dict: iterations, status, criterion, ...).
    """

    trajectory: Trajectory
    via_times: np.ndarray
    via_points: np.ndarray
    via_item: np.ndarray
    segment_kind: np.ndarray
    contact: np.ndarray
    item_spans: list
    transition_durations: np.ndarray
    jerk_cost: float
    method: str
    solve_seconds: float
    labels: tuple = ()
    transitions: tuple = ()
    info: dict = field(default_factory=dict)

    @property
    def duration(self) -> float:
        """Total duration, seconds."""
        return self.trajectory.duration

    def scaled(self, speed: float) -> Composition:
        """The same show performed ``speed`` times as fast (§4.5; exact): times divide by
        ``speed``, derivative r multiplies by speedʳ, the jerk cost by speed⁵."""
        try:
            speed = float(speed)
        except (TypeError, ValueError):
            raise InputError("not a number", name="speed", value=speed) from None
        if not np.isfinite(speed) or speed <= 0:
            raise InputError("must be positive and finite", name="speed", value=speed,
                             valid="> 0 (2 = twice as fast)")
        tr = self.trajectory.scaled(self.trajectory.duration / speed)
        return Composition(
            trajectory=tr, via_times=self.via_times / speed, via_points=self.via_points,
            via_item=self.via_item, segment_kind=self.segment_kind, contact=self.contact,
            item_spans=[(a / speed, b / speed) for a, b in self.item_spans],
            transition_durations=self.transition_durations / speed,
            jerk_cost=tr.jerk_cost(), method=self.method,
            solve_seconds=self.solve_seconds, labels=self.labels,
            transitions=tuple(replace(
                t, duration=t.duration / speed, approximated=t.approximated / speed,
                mean_velocity=t.mean_velocity * speed, mean_speed=t.mean_speed * speed,
                jv=t.jv / speed) for t in self.transitions),
            info={**self.info, "speed": self.info.get("speed", 1.0) * speed})


# --------------------------------------------------------------------- placing
@dataclass
class _Placed:
    points: np.ndarray      # (n, 3) m, W
    durations: np.ndarray   # (n-1,) s
    contact: np.ndarray     # (n-1,) bool
    start: tuple            # (v, a) in W
    end: tuple
    lettered: bool = False  # writing plane with contact flags: a letter
    lift: float = 0.0       # its highest raised via point above the sheet, m in W
    normal: np.ndarray = None  # the sheet's normal (writing-plane +z) in W
    trajectory: Trajectory = None  # the primitive's own placed trajectory


def _place(item: Item) -> _Placed:
    """The item's via points, durations and contact in W. A letter (writing plane, with
    contact flags) is its strokes and lifts only: its entry and exit place it (they set
    the spacing), and the transitions carry the pen between strokes."""
    prim, pl = item.primitive, item.placement
    pts = np.asarray(prim.points)
    h = np.diff(prim.times)
    lettered = prim.frame == FRAME_WRITING and prim.contact is not None
    contact = (np.zeros(h.size, bool) if prim.contact is None
               else np.asarray(prim.contact, bool))
    length = float(np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1)))
    speed = length / prim.duration
    scale_pts = max(float(np.max(np.abs(pts))), 1e-3)

    def connector(a, b):
        dist = float(np.linalg.norm(b - a))
        return dist / speed if speed > 0 else float(np.mean(h))

    if not lettered and np.linalg.norm(prim.entry - pts[0]) > 1e-9 * scale_pts:
        h = np.concatenate([[connector(prim.entry, pts[0])], h])
        pts = np.vstack([prim.entry, pts])
        contact = np.concatenate([[False], contact])
    if not lettered and np.linalg.norm(prim.exit - pts[-1]) > 1e-9 * scale_pts:
        h = np.concatenate([h, [connector(pts[-1], prim.exit)]])
        pts = np.vstack([pts, prim.exit])
        contact = np.concatenate([contact, [False]])
    placed = pl.points(prim, pts)
    h = h * pl.time_scale
    start = (pl.vectors(prim.start[0], 1), pl.vectors(prim.start[1], 2))
    end = (pl.vectors(prim.end[0], 1), pl.vectors(prim.end[1], 2))
    lift = (max(float(np.max(pts[:, 2] - prim.anchor[2])), 0.0) * pl.scale
            if lettered else 0.0)
    return _Placed(placed, h, contact, start, end, lettered, lift, pl.rotation[:, 2].copy())


def _vary(p: _Placed, rng, variability: Variability | None) -> None:
    """Person-like variation of the via points and durations (`Variability`), in place."""
    if variability is None:
        return
    if variability.points > 0:
        direction = rng.standard_normal(p.points.shape)
        direction /= np.linalg.norm(direction, axis=1, keepdims=True)
        radius = variability.points * rng.uniform(size=(p.points.shape[0], 1)) ** (1 / 3)
        p.points = p.points + radius * direction
    if variability.times > 0:
        total = p.durations.sum()
        h = p.durations * (1.0 + rng.uniform(-variability.times, variability.times,
                                             p.durations.size))
        p.durations = h * (total / h.sum())


def _own_trajectory(p: _Placed) -> Trajectory:
    """The item's MJTF at its own via times (the banded system of `Factored`)."""
    times = np.concatenate([[0.0], np.cumsum(p.durations)])
    return trajectory_from_states(times, Factored(p.durations, p.points, p.start,
                                                  p.end).z, "banded")


_GAUSS = np.polynomial.legendre.leggauss(8)


def _halves(trajectories: Sequence[Trajectory]):
    """Displacements and path lengths over the first and second halves of each
    trajectory: (d (k, 2, 3) m, l (k, 2) m). Path lengths by 8-point Gauss–Legendre on
    every piece, the piece holding the midpoint split there; all pieces of all
    trajectories at once, in the pieces' normalized time s (∫|ẋ| dt = ∫|x'(s)| ds)."""
    nodes, weights = _GAUSS
    coeffs = np.concatenate([tr.coefficients for tr in trajectories])  # (P, 6, d)
    counts = np.array([tr.num_segments for tr in trajectories])
    offset = np.concatenate([[0], np.cumsum(counts)[:-1]])
    owner = np.repeat(np.arange(counts.size), counts)
    breaks = [tr.breaks for tr in trajectories]
    mid = np.array([0.5 * (b[0] + b[-1]) for b in breaks])
    local = np.array([min(int(np.searchsorted(b, m, side="right")) - 1, b.size - 2)
                      for b, m in zip(breaks, mid, strict=True)])
    s_mid = np.array([(m - b[i]) / (b[i + 1] - b[i])
                      for b, m, i in zip(breaks, mid, local, strict=True)])
    mid_piece = offset + local
    # Intervals in s: every piece [0, 1], the midpoint's piece split into two.
    piece = np.concatenate([np.arange(coeffs.shape[0]), mid_piece])
    lo = np.zeros(piece.size)
    hi = np.ones(piece.size)
    hi[mid_piece] = s_mid
    lo[coeffs.shape[0]:] = s_mid
    second = np.concatenate([np.arange(coeffs.shape[0]) > mid_piece[owner],
                             np.ones(mid_piece.size, bool)])
    s = lo[:, None] + (hi - lo)[:, None] * 0.5 * (nodes[None, :] + 1.0)  # (I, 8)
    w = 0.5 * (hi - lo)[:, None] * weights[None, :]
    deg = coeffs.shape[1] - 1
    dc = coeffs[:, 1:, :] * np.arange(1, deg + 1)[None, :, None]  # x'(s) coefficients
    c = dc[piece]  # (I, deg, d)
    vel = c[:, -1, None, :] * np.ones((1, s.shape[1], 1))
    for j in range(deg - 2, -1, -1):
        vel = vel * s[:, :, None] + c[:, j, None, :]
    seg_len = np.sum(w * np.linalg.norm(vel, axis=2), axis=1)
    lengths = np.zeros((counts.size, 2))
    np.add.at(lengths, (owner[piece], second.astype(int)), seg_len)
    powers = s_mid[:, None] ** np.arange(deg + 1)[None, :]
    x_mid = np.einsum("kj,kjd->kd", powers, coeffs[mid_piece])
    x0 = coeffs[offset, 0, :]
    x1 = np.sum(coeffs[offset + counts - 1], axis=1)
    disp = np.stack([x_mid - x0, x1 - x_mid], axis=1)
    return disp, lengths


# ------------------------------------------------------------------ validation
def _check_items(items) -> list[Item]:
    if isinstance(items, Item):
        items = [items]
    if not isinstance(items, Sequence) or isinstance(items, str):
        raise InputError("must be a list of Item", name="items",
                         value=type(items).__name__)
    if len(items) == 0:
        raise InputError("nothing to compose", name="items", value=0,
                         valid="at least one Item")
    for i, it in enumerate(items):
        if not isinstance(it, Item):
            raise InputError("must be an Item", name="items", index=i,
                             value=type(it).__name__)
    return list(items)


# ------------------------------------------------------------------ the solve
def compose(items, *, method: str = "optimized", start=None, end=None,
            variability: Variability | None = None, seed=None,
            mjto_method: str = "banded") -> Composition:
    """Composes placed primitives into one trajectory (Ch. 4; semantics in the module doc).

    Args:
        items: the `Item` sequence, in order of performance.
        method: ``"assembly"``, ``"approximated"``, ``"optimized"`` or ``"mjto"``.
        start, end: ``None`` (the first / last primitive's own placed condition) or a
            ``(velocity, acceleration)`` pair (m/s, m/s²) at the show's first / last point.
        variability: optional `Variability`; ``seed`` (int) makes it reproducible.
        mjto_method: the `planner.mj.mjto` method of ``"mjto"`` (started from the
            optimized composition's via times, ``starts="given"``).

    Returns:
        The `Composition`.

    Raises:
        InputError: bad items, method, end conditions (named, with the index).
        SolverError: the transition optimization or MJTO failed.
    """
    items = _check_items(items)
    if method not in METHODS:
        raise InputError("unknown method", name="method", value=method,
                         valid=", ".join(METHODS))
    if variability is not None and not isinstance(variability, Variability):
        raise InputError("must be a Variability or None", name="variability",
                         value=type(variability).__name__)
    began = time.perf_counter()
    rng = np.random.default_rng(seed)
    placed = [_place(it) for it in items]
    count = len(items)
    # Joins: an exit and the next entry that (nearly) coincide become one via point —
    # unless the user fixed the transition's duration (seconds or beats): then it is kept,
    # a hold in place, never silently dropped.
    gaps = [float(np.linalg.norm(placed[k].points[0] - placed[k - 1].points[-1]))
            for k in range(1, count)]
    fixed = [items[k].transition is not None and items[k].transition.mode == "fixed"
             for k in range(1, count)]
    join = np.array([g <= JOIN_TOLERANCE and not f for g, f in zip(gaps, fixed, strict=True)],
                    dtype=bool)
    for p in placed:
        _vary(p, rng, variability)
    for k in np.flatnonzero(join) + 1:
        placed[k].points[0] = placed[k - 1].points[-1]
    show_start = placed[0].start if start is None else boundary(start, 3, "start")
    show_end = placed[-1].end if end is None else boundary(end, 3, "end")
    if method == "assembly":
        for name, given, own in (("start", start, placed[0].start),
                                 ("end", end, placed[-1].end)):
            if given is not None and any(
                    np.max(np.abs(np.asarray(g) - o)) > 1e-12 for g, o in
                    zip(boundary(given, 3, name), own, strict=True)):
                raise InputError("'assembly' keeps the primitives' own end conditions; "
                                 "this one differs from the primitive's", name=name,
                                 value=given)
    for p in placed:
        p.trajectory = _own_trajectory(p)
    # Transition modes, contact and pen lifts.
    modes, alphas, contacts, lifts = [], [], [], []
    for k in range(1, count):
        tr = items[k].transition or Transition(
            mode="optimized" if method in ("optimized", "mjto") else "approximated")
        mode = tr.mode
        if mode == "optimized" and method in ("assembly", "approximated"):
            mode = "approximated"
        modes.append(mode)
        alphas.append(tr.alpha)
        p1, p2 = placed[k - 1], placed[k]
        lettered = p1.lettered and p2.lettered
        if tr.contact is not None:
            touch = bool(tr.contact)
        elif lettered and not join[k - 1]:
            touch = False  # a gap between letters: no stroke there
        else:
            touch = bool(p1.contact[-1] and p2.contact[0])
        contacts.append(touch)
        if lettered and not touch and not join[k - 1]:
            height = tr.lift if tr.lift is not None else max(p1.lift, p2.lift)
            lifts.append(height if height > 0 else DEFAULT_LIFT)
        else:
            lifts.append(0.0)
    lifts = np.array(lifts)
    # Eq. 4.1 and 4.3 from the primitives' own trajectories; the minimum durations.
    vbar, sbar, approx, dist, minimum, lift_h = [], [], [], [], [], []
    disp, lengths = _halves([p.trajectory for p in placed]) if count > 1 else (None, None)
    for k in range(1, count):
        p1, p2 = placed[k - 1], placed[k]
        d1, l1 = disp[k - 1, 1], lengths[k - 1, 1]
        d2, l2 = disp[k, 0], lengths[k, 0]
        half = 0.5 * (p1.trajectory.duration + p2.trajectory.duration)
        v = (d1 + d2) / half
        s = (l1 + l2) / half
        vbar.append(v)
        sbar.append(s)
        gap = float(np.linalg.norm(p2.points[0] - p1.points[-1]))
        dist.append(gap)
        ends = 0.5 * float(np.linalg.norm(p1.trajectory.info.velocities[-1]
                                          + p2.trajectory.info.velocities[0]))
        speed = ends if ends >= APPROX_SPEED_FLOOR * s else s
        floor = max(MIN_TRANSITION,
                    min(float(np.mean(p1.durations)), float(np.mean(p2.durations))))
        minimum.append(floor)
        approx.append(max(gap / speed, floor) if speed > 0 else floor)
        # Pen up and down of a lift (LIFT_TIME_FACTOR), at least MIN_TRANSITION.
        up = LIFT_TIME_FACTOR * lifts[k - 1] / s if lifts[k - 1] > 0 and s > 0 else 0.0
        lift_h.append(max(MIN_TRANSITION, up))
    tau = np.zeros(count - 1)
    for k in range(1, count):
        j = k - 1
        if join[j]:
            continue
        if modes[j] != "fixed":
            tau[j] = approx[j]
            continue
        total = items[k].transition.duration
        need = minimum[j] + (2 * MIN_TRANSITION if lifts[j] > 0 else 0.0)
        if total < need:
            what = "a pen lift (up, across, down)" if lifts[j] > 0 else "a transition"
            raise InputError(
                f"fixed transition into item {k} ({items[k].label or 'unlabelled'!r}) "
                f"is shorter than {what} may last", name="items", index=k,
                value=total, valid=f">= {need:.6g} s")
        if lifts[j] > 0:
            lift_h[j] = min(lift_h[j], 0.5 * (total - minimum[j]))
            tau[j] = total - 2 * lift_h[j]
        else:
            tau[j] = total
    vbar = np.array(vbar).reshape(-1, 3)
    sbar = np.array(sbar)
    minimum = np.array(minimum)
    # Normalizer of J_V: |v̄|, at least s̄/20, at least the transition's own mean speed
    # at its Eq. 4.3 duration. Zero only when nothing moves around the transition (two
    # holds at one point): J_V is then undefined, and the transition keeps Eq. 4.3.
    norm = np.maximum.reduce([np.linalg.norm(vbar, axis=1) if count > 1 else np.zeros(0),
                              VBAR_FLOOR * sbar, np.array(dist) / np.array(approx)
                              if count > 1 else np.zeros(0)])
    still = norm <= 0
    for k in np.flatnonzero(still):
        if modes[k] == "optimized":
            modes[k] = "approximated"
    norm2 = np.where(still, 1.0, norm) ** 2
    alphas = np.array(alphas)
    # Global via points: items' own, less the first of an item joined to the previous
    # one, plus the raised points of pen lifts.
    pts_parts, item_parts, seg_kind, seg_contact, h_parts = [], [], [], [], []
    tseg = np.full(count - 1, -1, dtype=int)
    first, last = [], []
    n_points = 0
    for i, p in enumerate(placed):
        own, h_own, c_own = p.points, p.durations, list(p.contact)
        if i > 0:
            j = i - 1
            if join[j]:
                own = own[1:]
            else:
                if lifts[j] > 0:
                    up = lifts[j] * p.normal
                    pts_parts.append(np.vstack([placed[j].points[-1] + up, own[0] + up]))
                    item_parts.append(np.full(2, i))
                    h_parts += [np.array([lift_h[j]]), j, np.array([lift_h[j]])]
                    seg_kind += ["transition"] * 3
                    seg_contact += [False] * 3
                    tseg[j] = n_points
                    n_points += 2
                else:
                    h_parts.append(j)
                    seg_kind.append("transition")
                    seg_contact.append(contacts[j])
                    tseg[j] = n_points - 1
        first.append(n_points - 1 if i > 0 and join[i - 1] else n_points)
        pts_parts.append(own)
        item_parts.append(np.full(own.shape[0], i))
        h_parts.append(h_own)
        seg_kind += ["primitive"] * h_own.size
        seg_contact += c_own
        n_points += own.shape[0]
        last.append(n_points - 1)
    points = np.vstack(pts_parts)
    via_item = np.concatenate(item_parts)
    segment_kind = np.array(seg_kind)
    contact = np.array(seg_contact, dtype=bool)
    active = np.flatnonzero(~join)  # transitions with a segment of duration τ

    def durations(t_active):
        """Segment durations (n−1,) from the active transitions' durations."""
        full = np.zeros(count - 1)
        full[active] = t_active
        return np.concatenate([np.array([full[part]]) if isinstance(part, int | np.integer)
                               else part for part in h_parts])

    info: dict = {}
    tau_a = tau[active]
    free = np.array([modes[j] == "optimized" for j in active], dtype=bool)
    seg_a, vbar_a, norm2_a, alphas_a = tseg[active], vbar[active], norm2[active], \
        alphas[active]
    if method in ("optimized", "mjto") and free.any():
        # One BLAS thread: the dense calls are small, and threads only add contention
        # (below a few transitions the limit costs more than it saves).
        limit = (single_blas_thread() if free.sum() > SINGLE_THREAD_ABOVE
                 else contextlib.nullcontext())
        with limit:
            tau_a, info = _optimize(tau_a, free, durations, points, show_start, show_end,
                                    seg_a, vbar_a, norm2_a, alphas_a, minimum[active])
        tau[active] = tau_a
    h = durations(tau_a)
    times = np.concatenate([[0.0], np.cumsum(h)])
    if method == "assembly":
        trajectory = _assemble(placed, tau, join, lifts, lift_h)
    else:
        fac = Factored(h, points, show_start, show_end)
        trajectory = trajectory_from_states(times, fac.z, "banded")
    if method == "mjto" and np.all(points == points[0]) and np.all(
            np.concatenate([*show_start, *show_end]) == 0):
        info = {**info, "mjto": "skipped: nothing moves, every timing is optimal"}
    elif method == "mjto":
        t_mjto = time.perf_counter()
        trajectory = mjto(points, times[-1], start=show_start, end=show_end, times=times,
                          method=mjto_method, starts="given")
        info = {**info, "mjto": trajectory.info, "mjto_seconds":
                time.perf_counter() - t_mjto}
        times = trajectory.breaks.copy()
    jv = np.zeros(count - 1)
    if active.size and method != "assembly":
        fac_final = Factored(np.diff(times), points, show_start, show_end)
        _, jv_a, _ = transition_criterion(fac_final, seg_a, vbar_a, norm2_a, alphas_a,
                                          gradient=False)
        jv[active] = jv_a
    spans = [(float(times[first[i]]), float(times[last[i]])) for i in range(count)]
    tdur = np.array([times[first[k]] - times[last[k - 1]] for k in range(1, count)])
    shapes = ["join" if join[j] else "lift" if lifts[j] > 0 else "segment"
              for j in range(count - 1)]
    transitions = tuple(
        TransitionInfo(item=k, mode=modes[k - 1], duration=float(tdur[k - 1]),
                       approximated=float(approx[k - 1]), mean_velocity=vbar[k - 1],
                       mean_speed=float(sbar[k - 1]), jv=float(jv[k - 1]),
                       distance=float(dist[k - 1]), shape=shapes[k - 1],
                       lift=float(lifts[k - 1]), minimum=float(minimum[k - 1]))
        for k in range(1, count))
    elapsed = time.perf_counter() - began
    return Composition(
        trajectory=trajectory, via_times=times, via_points=points, via_item=via_item,
        segment_kind=segment_kind, contact=contact, item_spans=spans,
        transition_durations=tdur, jerk_cost=trajectory.jerk_cost(), method=method,
        solve_seconds=elapsed, labels=tuple(it.label for it in items),
        transitions=transitions, info=info)


def _assemble(placed: list[_Placed], tau, join, lifts, lift_h) -> Trajectory:
    """Pure assembly: own trajectories joined by point-to-point transitions (through the
    raised points of a pen lift); joined items follow each other directly."""
    parts = []
    t = 0.0
    for i, p in enumerate(placed):
        own = p.trajectory
        if i > 0 and not join[i - 1]:
            j = i - 1
            prev = placed[j].trajectory
            a, b = prev.info.positions[-1], own.info.positions[0]
            bound = dict(start=(prev.info.velocities[-1], prev.info.accelerations[-1]),
                         end=(own.info.velocities[0], own.info.accelerations[0]))
            if lifts[j] > 0:
                up = lifts[j] * p.normal
                h = np.array([lift_h[j], tau[j], lift_h[j]])
                bridge = mjtf(np.concatenate([[0.0], np.cumsum(h)]),
                              np.vstack([a, a + up, b + up, b]), **bound)
            else:
                bridge = point_to_point(a, b, tau[j], **bound)
            parts.append(bridge.shifted(t))
            t += bridge.duration
        parts.append(own.shifted(t))
        t += own.duration
    breaks = np.concatenate([parts[0].breaks] + [q.breaks[1:] for q in parts[1:]])
    coeffs = np.concatenate([q.coefficients for q in parts])
    return Trajectory(breaks, coeffs)


def _optimize(tau0, free, durations, points, start, end, tseg, vbar, norm2, alphas,
              minimum):
    """Eq. 4.2 summed over the transitions, minimized over the log durations u = log τ of
    the ``free`` ones together: Newton's method with the exact Hessian (`_solve._hessian`)
    at the start, then BFGS updates of it (a fresh exact Hessian after a refused step or
    a failed curvature condition, and to confirm a stop predicted by an updated model
    unless the gradient is already below 1e-7 Φ: at 60 transitions one exact Hessian
    costs ~4 gradient evaluations), Levenberg–Marquardt damping when the model is not
    positive definite or a step fails, steps
    capped at 2 in log duration (×7.4), and u kept within ±log(OPTIMIZED_RANGE) of its
    Eq. 4.3 start and above log ``minimum`` (variables at a bound with the gradient
    pushing outwards are held)."""
    tau = tau0.copy()
    u = np.log(tau0[free])
    lo = np.maximum(u - np.log(OPTIMIZED_RANGE), np.log(minimum[free]))
    hi = u + np.log(OPTIMIZED_RANGE)
    evaluations = 0

    def fun(u):
        """Φ, its gradient in u, and a function giving its Hessian in u (computed only
        for the points a Newton step is taken from)."""
        nonlocal evaluations
        evaluations += 1
        tau[free] = np.exp(u)
        fac = Factored(durations(tau), points, start, end)
        phi, _, grad, hess_tau = transition_criterion(fac, tseg, vbar, norm2, alphas,
                                                      hessian="lazy")
        tf = tau[free].copy()
        g = (grad * tau)[free]

        cache = []

        def hess():
            if not cache:
                cache.append(hess_tau()[np.ix_(free, free)] * np.outer(tf, tf) + np.diag(g))
            return cache[0]

        return phi, g, hess

    phi, g, hess = fun(u)
    phi0 = phi
    damping = 0.0
    model, refresh, exact, exact_model = None, True, 0, False
    status, success, it = "iteration limit", False, 0
    # Φ is a sum of durations in seconds: converged when the projected gradient of every
    # log duration is below 1e-10 Φ, or Newton's predicted decrease below 1e-15 Φ.
    while it < OPTIMIZE_MAX_ITERATIONS:
        it += 1
        held = ((u <= lo) & (g > 0)) | ((u >= hi) & (g < 0))
        act = ~held
        ga = g[act]
        if ga.size == 0 or np.max(np.abs(ga)) <= 1e-10 * phi:
            status, success = "gradient below tolerance", True
            break
        if refresh:
            model, refresh, exact_model = hess(), False, True
            exact += 1
        ha = model[np.ix_(act, act)]
        scale = float(np.mean(np.abs(np.diag(ha)))) or 1.0
        while True:
            try:
                chol = np.linalg.cholesky(ha + damping * scale * np.eye(ga.size))
                break
            except np.linalg.LinAlgError:
                damping = max(4 * damping, 1e-8)
        step_a = -np.linalg.solve(chol.T, np.linalg.solve(chol, ga))
        decrease = -0.5 * float(ga @ step_a)
        if decrease <= 1e-15 * phi:
            if exact_model or np.max(np.abs(ga)) <= 1e-7 * phi:
                status, success = "predicted decrease below tolerance", True
                break
            refresh = True  # a BFGS model's prediction: confirm with the exact Hessian
            continue
        step_a *= min(1.0, 2.0 / np.max(np.abs(step_a)))
        step = np.zeros_like(u)
        step[act] = step_a
        u_new = np.clip(u + step, lo, hi)
        phi_new, g_new, hess_new = fun(u_new)
        if phi_new < phi or (phi_new <= phi and np.max(np.abs(g_new)) < np.max(np.abs(g))):
            # BFGS update of the model from the exact Hessian; a fresh exact one when
            # the curvature condition fails or a step is refused.
            s_u, y_g = u_new - u, g_new - g
            sy = float(s_u @ y_g)
            if sy > 1e-12 * np.linalg.norm(s_u) * np.linalg.norm(y_g):
                bs = model @ s_u
                model = model - np.outer(bs, bs) / float(s_u @ bs) + np.outer(y_g, y_g) / sy
                exact_model = False
            else:
                refresh = True
            u, phi, g, hess = u_new, phi_new, g_new, hess_new
            damping = damping / 4 if damping > 1e-8 else 0.0
        else:
            refresh = True
            damping = max(4 * damping, 1e-4)
            if damping > 1e12:
                status, success = "no step decreases the criterion", True
                break
    tau[free] = np.exp(u)
    at_bound = np.flatnonzero((u <= lo) | (u >= hi)).tolist()
    info = {"iterations": it, "evaluations": evaluations, "hessians": exact,
            "status": status,
            "success": success, "criterion": float(phi), "initial_criterion": float(phi0),
            "gradient": g.copy(), "at_bound": at_bound}
    if not success:
        raise SolverError(f"the transition optimization did not converge in {it} "
                          f"iterations (Φ {phi0:.6g} → {phi:.6g} s)", result=info)
    return tau, info

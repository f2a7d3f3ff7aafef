"""Collision checking along a sampled joint path, with Drake's SceneGraph queries.

At every sample the arm is set to q and SceneGraph computes the signed distance of every
collision candidate pair (`QueryObject.ComputeSignedDistancePairwiseClosestPoints`):
self-collision between links that no joint connects, and collision of the arm and its tool
with the cell (sheet, boxes). Pairs that Drake filters — bodies joined by a joint
(adjacent links), bodies welded together (the base and the cell, all welded to the world;
the tool and the last link) — are never candidates. Contact the task needs (the pen on
the sheet) is not filtered: the caller declares it in ``allowed``.

Signed distances are in metres, negative when two bodies penetrate (minus the depth).
The check is on samples: a contact shorter than the step can be missed; sample at the
show's step (1–10 ms) or below. Works on any object with ``diagram``, ``plant``,
``scene_graph``, ``body_names`` and ``positions(q)`` — `planner.viz.scene.Scene`. No
MeshCat here.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner._checks import finite, float_array
from planner.errors import CollisionError, InputError
from planner.robots import _validate


@dataclass(frozen=True, eq=False, kw_only=True)
class CollisionReport:
    """Clearances along a joint path.

    Attributes:
        times: sample times, (N,) s.
        clearance: the smallest signed distance over the checked pairs at each sample,
            (N,) m (negative: penetration depth); +inf where no pair is checked.
        nearest: index into ``pairs`` of the pair achieving it, (N,) int (−1 if none).
        pairs: the checked body pairs (names, each pair sorted), allowed ones excluded.
        allowed: the allowed pairs, as declared (sorted).
        margin: a sample collides when its clearance is below this (m).
    """

    times: np.ndarray
    clearance: np.ndarray
    nearest: np.ndarray
    pairs: tuple[tuple[str, str], ...]
    allowed: tuple[tuple[str, str], ...]
    margin: float

    @property
    def colliding(self) -> np.ndarray:
        """Samples whose clearance is below the margin, (N,) bool."""
        return self.clearance < self.margin

    @property
    def collides(self) -> bool:
        """Whether any sample collides."""
        return bool(self.colliding.any())

    @property
    def first_index(self) -> int | None:
        """Index of the first colliding sample, or ``None`` when the path is free."""
        hits = np.flatnonzero(self.colliding)
        return int(hits[0]) if hits.size else None

    @property
    def first_time(self) -> float | None:
        """Time of the first colliding sample (s), or ``None`` when the path is free."""
        i = self.first_index
        return None if i is None else float(self.times[i])

    @property
    def first_pair(self) -> tuple[str, str] | None:
        """The pair of bodies of the first collision, or ``None`` when the path is free."""
        i = self.first_index
        return None if i is None else self.pairs[self.nearest[i]]

    @property
    def min_index(self) -> int:
        """Index of the sample of smallest clearance."""
        return int(np.argmin(self.clearance))

    @property
    def min_clearance(self) -> float:
        """The smallest clearance over the path (m; negative: deepest penetration)."""
        return float(self.clearance[self.min_index])

    @property
    def min_clearance_time(self) -> float:
        """When the smallest clearance occurs (s)."""
        return float(self.times[self.min_index])

    @property
    def min_clearance_pair(self) -> tuple[str, str] | None:
        """The pair of bodies at the smallest clearance (``None`` if no pair is checked)."""
        k = int(self.nearest[self.min_index])
        return self.pairs[k] if k >= 0 else None

    def raise_if_colliding(self) -> CollisionReport:
        """Raise `CollisionError` (time and pair of the first collision) if any sample
        collides; otherwise return the report."""
        i = self.first_index
        if i is not None:
            raise CollisionError(
                "collision" if self.margin <= 0 else
                f"closer than the {self.margin * 1e3:g} mm margin",
                time=float(self.times[i]), pair=self.pairs[self.nearest[i]],
                distance=float(self.clearance[i]), report=self)
        return self

    def summary(self) -> str:
        """One line: free or the first collision, and the smallest clearance."""
        if self.min_clearance_pair is None:
            return "no collision pair to check"
        a, b = self.min_clearance_pair
        head = "no collision" if not self.collides else \
            f"first collision at t={self.first_time:.3f} s: {' and '.join(self.first_pair)}"
        return (f"{head}; smallest clearance {self.min_clearance * 1e3:.1f} mm at "
                f"t={self.min_clearance_time:.3f} s ({a} and {b})")


def candidate_pairs(scene) -> tuple[tuple[str, str], ...]:
    """The body pairs SceneGraph checks in this scene (filtered pairs excluded), sorted."""
    inspector = scene.scene_graph.model_inspector()
    return tuple(sorted({_pair(scene, inspector, a, b)
                         for a, b in inspector.GetCollisionCandidates()}))


def check_collisions(scene, times, q, *, allowed=(), margin: float = 0.0) -> CollisionReport:
    """Signed distances of every collision candidate pair along the joint path q(t).

    Args:
        scene: a `planner.viz.scene.Scene` (robot, tool, sheet, boxes).
        times: sample times, (N,) s.
        q: joint positions at those times, (N, 6) rad, in the model's convention.
        allowed: body pairs whose contact the task needs, e.g. ``[("pen", "sheet")]``;
            they are neither collisions nor clearances. Names must be bodies of the scene.
        margin: a sample collides when a checked pair is closer than this (m, ≥ 0).

    Returns:
        a `CollisionReport` (call ``.raise_if_colliding()`` to turn a collision into a
        `CollisionError`).

    Raises:
        InputError: bad shapes or values, or an allowed pair naming an unknown body.
    """
    t = float_array(times, "times")
    if t.ndim != 1 or t.size == 0:
        raise InputError("must be a non-empty 1-D array (s)", name="times",
                         value=np.asarray(t.shape))
    finite(t, "times")
    arr, _ = _validate.joints(q)
    if arr.shape[0] != t.size:
        raise InputError("must have one row per time", name="q", value=np.asarray(arr.shape),
                         valid=f"shape ({t.size}, 6)")
    margin = float(margin)
    if not np.isfinite(margin) or margin < 0:
        raise InputError("must be a distance ≥ 0 (m)", name="margin", value=margin)
    allowed_set = _allowed(scene, allowed)

    plant, scene_graph = scene.plant, scene.scene_graph
    context = scene.diagram.CreateDefaultContext()
    plant_context = plant.GetMyContextFromRoot(context)
    sg_context = scene_graph.GetMyContextFromRoot(context)
    port = scene_graph.get_query_output_port()
    inspector = scene_graph.model_inspector()

    pairs = tuple(p for p in candidate_pairs(scene) if p not in allowed_set)
    index = {p: k for k, p in enumerate(pairs)}
    by_ids: dict[tuple, int] = {}
    for a, b in inspector.GetCollisionCandidates():
        k = index.get(_pair(scene, inspector, a, b), -1)
        by_ids[(a, b)] = by_ids[(b, a)] = k

    clearance = np.full(t.size, np.inf)
    nearest = np.full(t.size, -1, dtype=int)
    positions = scene.plant_positions(arr)
    for i in range(t.size):
        plant.SetPositions(plant_context, positions[i])
        query = port.Eval(sg_context)
        best, best_k = np.inf, -1
        for r in query.ComputeSignedDistancePairwiseClosestPoints(np.inf):
            k = by_ids[(r.id_A, r.id_B)]
            if k >= 0 and r.distance < best:
                best, best_k = r.distance, k
        clearance[i], nearest[i] = best, best_k
    return CollisionReport(times=t.copy(), clearance=clearance, nearest=nearest, pairs=pairs,
                           allowed=tuple(sorted(allowed_set)), margin=margin)


def _pair(scene, inspector, a, b) -> tuple[str, str]:
    plant = scene.plant
    names = (plant.GetBodyFromFrameId(inspector.GetFrameId(a)).name(),
             plant.GetBodyFromFrameId(inspector.GetFrameId(b)).name())
    return tuple(sorted(names))


def _allowed(scene, allowed) -> set[tuple[str, str]]:
    known = set(scene.body_names)
    out = set()
    for i, pair in enumerate(allowed):
        try:
            a, b = pair
        except (TypeError, ValueError):
            raise InputError("each allowed pair must be two body names", name="allowed",
                             index=i, value=pair) from None
        for name in (a, b):
            if name not in known:
                raise InputError("not a body of the scene", name="allowed", index=i,
                                 value=name, valid=f"one of {sorted(known)}")
        out.add(tuple(sorted((a, b))))
    return out


__all__ = ["CollisionReport", "check_collisions", "candidate_pairs"]

"""A palette's items prepared for the all-pairs transitions: placed, their own
trajectories, mapped to joints and checked, and what the workers need (`PairContext`).

Each item is placed as a sequence item is (`planner.show.items.palette_items`), its own
trajectory is its placed primitive's MJTF with its own end conditions
(`planner.compose.assemble.own_trajectory`: method ``"pairwise"``'s), mapped to joints with
the show's IK mode and start branch rule (`planner.build.stages.joints`: the build's
mapping, every `planner.build.stages.joints.map_step` s), checked against the limits and,
every `planner.build.stages.collisions.COLLISION_DT` s, the cell (as ``planner build``
checks a show). Its key hashes its primitive's data, its placement and the options that
shape its trajectory and checks (`item_keys`).
"""

from __future__ import annotations

import hashlib
import json
import math
from dataclasses import dataclass, field

import numpy as np

from planner.errors import InputError, PlannerError

#: The palette's format (palette.json's ``format``; a palette of another is rebuilt).
#: 2: the swept collision check reads the items' end clearances by group in one order
#: (format 1 could pair a group's clearance with another group's motion bound).
FORMAT = 2


@dataclass
class ItemData:
    """One palette item prepared (see the module docstring).

    Attributes:
        name, label, primitive: as in the show; key: its content hash (hex).
        feasible, reason: its own trajectory maps and passes the checks, or why not.
        duration: its own trajectory's, s; times, q, qd, qdd: its joints every ``step``
            s (rad, rad/s, rad/s²); q_entry, q_exit: (6,) its first and last joints.
        peak: peak |value|/limit per checked kind (the largest joint's); clearance: the
            smallest clearance along it, m (``inf``: no pair within reach).
        coefficients, breaks: its own Cartesian trajectory in W (`planner.mj.Trajectory`).
    """

    name: str
    label: str
    primitive: str
    key: str
    feasible: bool
    reason: str
    duration: float
    times: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    q_entry: np.ndarray
    q_exit: np.ndarray
    peak: dict
    clearance: float
    breaks: np.ndarray
    coefficients: np.ndarray
    entry_clearance: tuple = ()   # the clearance groups at its first
    exit_clearance: tuple = ()    # and last pose, m (`pairs.Distances` groups)


@dataclass
class PairContext:
    """What a worker needs for a palette's pairs (picklable; no show file, no library).

    Attributes:
        token: identifies the context (a worker keeps one robot and cell per token).
        robot, X_FT, X_BW, R_BT: the robot (registered name or model path), its TCP in the
            flange, W in B, the tool's fixed orientation in B.
        limits, payload: the limits checked (`planner.robots.Limits`), the tool's mass.
        scene: (pen, sheet, boxes) of `planner.robots.cell.scene.build_scene`; allowed:
            the contact_allowed body-name pairs as the show gives them.
        step: the joint samples' step, s; alpha: Eq. 4.2's α.
        ends: `planner.compose.pairwise.Ends` of the items; q_entry, q_exit: (K, 6);
            item_ok: (K,) bool; entry_clear, exit_clear: (K, G) the items' clearances
            at their first and last pose per group of `pairs.Distances`, m.
        groups: the groups' keys (`pairs.Distances.groups`), in the columns' order.
    """

    token: str
    robot: str
    X_FT: np.ndarray
    X_BW: np.ndarray
    R_BT: np.ndarray
    limits: object
    payload: object
    scene: tuple
    allowed: tuple
    step: float
    alpha: float
    ends: object
    q_entry: np.ndarray
    q_exit: np.ndarray
    item_ok: np.ndarray
    entry_clear: np.ndarray
    exit_clear: np.ndarray
    contact_allowed: tuple = field(default=())
    groups: tuple = field(default=())


def _digest(value) -> str:
    return hashlib.sha256(json.dumps(value, sort_keys=True, separators=(",", ":"))
                          .encode("utf-8")).hexdigest()


def _arr(x):
    return None if x is None else np.asarray(x, dtype=float).round(15).tolist()


def options_of(show) -> dict:
    """The options that shape every item's and transition's result (hashed into the
    keys): robot, frames, tool, orientation, IK, limits, cell, step, format."""
    import dataclasses

    from planner import __version__

    def plain(obj):
        return json.loads(json.dumps(dataclasses.asdict(obj), default=str))

    robot = show.robot
    return {"format": FORMAT, "planner": __version__, "robot": robot,
            "workspace": plain(show.workspace), "tool": plain(show.tool),
            "orientation": plain(show.orientation), "ik": plain(show.ik),
            "limits": plain(show.limits), "cell": plain(show.cell),
            "step": show.outputs.step}


def primitive_data(prim) -> dict:
    """A primitive's data as plain numbers (what its trajectory depends on)."""
    return {"points": _arr(prim.points), "times": _arr(prim.times),
            "entry": _arr(prim.entry), "exit": _arr(prim.exit), "anchor": _arr(prim.anchor),
            "start": [_arr(x) for x in prim.start], "end": [_arr(x) for x in prim.end],
            "contact": None if prim.contact is None else [bool(c) for c in prim.contact],
            "frame": prim.frame}


def item_keys(show, items, options) -> list[str]:
    """Each item's key: the hash of its primitive's data, its placement, its soft weight
    and ``options``."""
    opts = _digest(options)
    keys = []
    for it in items:
        pl = it.placement
        keys.append(_digest({"primitive": primitive_data(it.primitive),
                             "placement": [_arr(pl.translation), _arr(pl.rotation),
                                           float(pl.scale), float(pl.time_scale)],
                             "soft": it.soft, "options": opts})[:32])
    return keys


def pair_key(key_a: str, key_b: str) -> str:
    """The key of the transition A→B."""
    return f"{key_a}-{key_b}"


def check_palette_show(show) -> None:
    """The show defines a palette (``palette:`` a list) whose items the palette can join
    pair-locally: orientation 'fixed' (keys follow the show's clock; the primitives'
    own orientations are not supported by palettes yet), no variability, and samples
    no coarser than the build's collision step."""
    from planner.build.context import at

    if not isinstance(show.palette, tuple):
        raise InputError("the show defines no palette (palette: a list of items)",
                         name="palette", value=show.palette, source=show.file,
                         valid="palette: a list of {name, primitive, place}")
    if show.orientation.mode != "fixed":
        raise InputError("a palette's transitions need orientation mode 'fixed' (keys "
                         "follow the show's clock, not a pair's)",
                         name="orientation.mode", value=show.orientation.mode,
                         valid="'fixed'", source=at(show, "orientation.mode"))
    if show.variability is not None:
        raise InputError("a palette's items are composed as they are (pair-local "
                         "transitions): no variability", name="variability",
                         value="given", source=at(show, "variability"))
    from planner.build.stages.collisions import COLLISION_DT

    if show.outputs.step > COLLISION_DT + 1e-12:
        # the pairs are checked at their stored samples: coarser than the build's
        # collision sampling, a graze the build would see could pass between them
        raise InputError(f"a palette's transitions are checked at their samples, every "
                         f"outputs.step: it must be at most the build's collision step "
                         f"({COLLISION_DT} s)", name="outputs.step", value=show.outputs.step,
                         valid=f"≤ {COLLISION_DT} s", source=at(show, "outputs.step"))


def prepare(show, progress=None):
    """The palette's items prepared: (items (`planner.compose.Item`), `ItemData` list,
    `PairContext`). Raises `InputError` for a show that does not define a palette."""
    import uuid

    from planner.build.context import transform_trajectory
    from planner.build.stages.collisions import (
        COLLISION_DT,
        COLLISION_REACH,
        allowed_pairs,
        scene_parts,
    )
    from planner.build.stages.joints import (
        ik_options,
        limits_of,
        load_robot,
        map_step,
        payload_of,
    )
    from planner.compose.assemble import own_trajectory, place
    from planner.compose.items import DEFAULT_ALPHA
    from planner.compose.pairwise import item_ends
    from planner.export import subsample
    from planner.palette.pairs import REACH, Distances
    from planner.robots import map_trajectory
    from planner.robots.cell.collision import check_nearest
    from planner.robots.cell.scene import build_scene
    from planner.show.items import palette_items

    check_palette_show(show)
    items = palette_items(show)
    options = options_of(show)
    keys = item_keys(show, items, options)
    placed = [place(it) for it in items]
    for p, it in zip(placed, items, strict=True):
        p.trajectory = own_trajectory(p, it.soft)
    ends = item_ends(placed)
    robot = load_robot(show)
    limits = limits_of(show, robot)
    X_BW = show.workspace.X_BW
    R_BT = X_BW[:3, :3] @ show.orientation.R_WT
    step = float(show.outputs.step)
    pen, sheet, boxes, _ = scene_parts(show, X_BW, collision=True)
    scene = build_scene(show.robot, tool=pen, sheet=sheet, boxes=boxes)
    allowed = allowed_pairs(show, scene)
    distances = Distances(scene, allowed, REACH)
    data = []
    for k, (p, entry) in enumerate(zip(placed, show.palette, strict=True)):
        if progress is not None:
            progress(f"item {k + 1}/{len(items)}: {entry.name}")
        own = p.trajectory
        base = dict(name=entry.name, label=entry.label or entry.name,
                    primitive=entry.primitive, key=keys[k], duration=float(own.duration),
                    breaks=np.asarray(own.breaks), coefficients=np.asarray(own.coefficients))
        try:
            jt = map_trajectory(robot, transform_trajectory(own, X_BW), R_BT,
                                dt=map_step(step), limits=limits, payload=payload_of(show),
                                **ik_options(show))
        except PlannerError as exc:
            nan = np.full(6, np.nan)
            data.append(ItemData(**base, feasible=False, reason=f"mapping: {exc}",
                                 times=np.zeros(0), q=np.zeros((0, 6)), qd=np.zeros((0, 6)),
                                 qdd=np.zeros((0, 6)), q_entry=nan, q_exit=nan, peak={},
                                 clearance=math.nan))
            continue
        idx = subsample(jt.times, step)
        cidx = subsample(jt.times, COLLISION_DT)
        report = check_nearest(scene, jt.times[cidx], jt.q[cidx], allowed=allowed,
                               reach=COLLISION_REACH)
        reason = ""
        if not jt.report.ok:
            reason = "limits: " + jt.report.first().describe()
        try:
            report.raise_if_colliding()
        except PlannerError as exc:
            reason = reason or f"collision: {exc}"
        near = report.nearest_approach()
        data.append(ItemData(
            **base, feasible=not reason, reason=reason, times=jt.times[idx],
            q=jt.q[idx], qd=jt.qd[idx], qdd=jt.qdd[idx], q_entry=jt.q[0].copy(),
            q_exit=jt.q[-1].copy(),
            peak={kind: float(np.max(v)) for kind, v in jt.report.peak_ratio.items()},
            clearance=float(near.distance),
            entry_clearance=tuple(distances(jt.q[:1])[0].tolist()),
            exit_clearance=tuple(distances(jt.q[-1:])[0].tolist())))
    nan6 = np.full(6, np.nan)
    groups = distances.masks.shape[0]
    context = PairContext(
        token=uuid.uuid4().hex, robot=show.robot, X_FT=show.tool.X_FT, X_BW=X_BW, R_BT=R_BT,
        limits=limits, payload=payload_of(show), scene=(pen, sheet, boxes),
        allowed=tuple(tuple(p) for p in show.cell.contact_allowed), step=step,
        alpha=DEFAULT_ALPHA, ends=ends,
        q_entry=np.array([d.q_entry if d.feasible else nan6 for d in data]),
        q_exit=np.array([d.q_exit if d.feasible else nan6 for d in data]),
        item_ok=np.array([d.feasible for d in data], dtype=bool),
        entry_clear=np.array([d.entry_clearance or (math.inf,) * groups for d in data],
                             dtype=float),
        exit_clear=np.array([d.exit_clearance or (math.inf,) * groups for d in data],
                            dtype=float),
        contact_allowed=tuple(allowed), groups=distances.groups)
    return items, data, context, options

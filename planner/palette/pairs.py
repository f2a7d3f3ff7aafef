"""The work of one chunk of palette pairs (what a Dask task runs): vectorized over the
chunk's pairs.

For each pair (A, B): the pair-local transition of method ``"pairwise"``
(`planner.compose.pairwise`: Eq. 4.1–4.2 on the pair alone, a pen lift between letters)
from A's exit to B's entry, sampled every ``step`` s (end included), in B; the joints
followed from A's mapped exit configuration along the analytic IK's nearest solution
(the branch the items are on: a step above `planner.tolerances.JUMP_THRESHOLD` breaks
it), which must arrive at B's mapped entry configuration (within `ARRIVAL_TOLERANCE`);
q̇, q̈ exact at the samples (J⁻¹ of the TCP's rates), the torques, the Jacobian's
condition (above the mapping's ω_max: singular), the limits
(`planner.robots.mapping.limits.check_limits` over the chunk's samples) and the cell:
the collision stage's distances (within `REACH`, the allowed contacts excepted;
`Distances`) at every sample, which must all be clear (the collision stage's sampled
criterion; the items' end poses are measured with the items). Most samples need no
distance query: `planner.palette.clearance` bounds every group's clearance from below at
every sample at once (a moving body against a cell box: the box's face normals and the
body's bounding sphere; the arm's own pairs: Drake's distance at the centre of a cell of
a grid in the group's joints less how far the joints inside the cell can move the bodies
apart, `sweep_radii`; a run of samples by its joints' box), and Drake measures only the
samples where a bound is negative. A pair is refused when a sample's measured clearance
is negative, as the swept bisection of Drake queries this replaced refused it (its swept
intervals proved samples clear without measuring them; a negative sample could not lie
in one): no less strict, and as continuous: not more.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from planner.errors import PlannerError

#: A transition's last joints must equal B's entry joints within this, rad.
ARRIVAL_TOLERANCE = 1e-6

_CACHE: dict = {}
#: The clearance bounds of the context in _CACHE (`planner.palette.clearance`).
_BOUNDS: dict = {}
#: Pairs farther apart than this are not measured (m); a distance beyond reads as this.
#: Twice the collision stage's `COLLISION_REACH`: fewer poses need measuring (at 50
#: letters 3.2 ms of CPU a pair against 3.8 ms at 0.05 m, 5.7 ms at 0.02 m, 3.5 ms at
#: 0.2 m: each pose then measures more pairs).
REACH = 0.1


@dataclass
class ChunkResult:
    """The results of a chunk's pairs (arrays over its P pairs; samples concatenated).

    Attributes:
        a, b: (P,) item indices; feasible: (P,) bool; reason: (P,) str.
        shape: (P,) ``"join"``, ``"segment"`` or ``"lift"``; tau: (P,) the optimized
            duration (a lift's middle segment), s; duration: (P,) the whole bridge's, s;
            lift, lift_h: (P,) m, s; jerk: (P,) ½∫|x⃛|² dt, m²/s⁵; jv: (P,) J_V, s.
        start, end: (P, 3, 3) the exit and entry states in W (position, velocity,
            acceleration): with tau, lift, lift_h and the normal they define the bridge
            exactly (resampled at any step).
        normal: (P, 3) the sheet normal of a lift, in W.
        offsets: (P + 1,) each pair's samples are times[offsets[p]:offsets[p + 1]].
        times, q, qd, qdd: the joint samples (s from the bridge's start; rad, rad/s,
            rad/s²).
        peak: (P, 5) peak |value|/limit of position (the share of the range used is not
            a ratio: NaN), velocity, acceleration, torque, TCP acceleration (NaN where
            unchecked); margin: (P,) smallest distance to a position limit, rad;
            clearance: (P,) the smallest clearance at its samples, measured or bounded
            from below (`planner.palette.clearance`), m: a lower bound of the smallest
            measured (inf: none within reach);
            condition: (P,) the largest ω_cond.
        seconds: CPU time of the chunk, s (without the worker's one-time setup of the
            robot and the cell).
    """

    a: np.ndarray
    b: np.ndarray
    feasible: np.ndarray
    reason: np.ndarray
    shape: np.ndarray
    tau: np.ndarray
    duration: np.ndarray
    lift: np.ndarray
    lift_h: np.ndarray
    jerk: np.ndarray
    jv: np.ndarray
    start: np.ndarray
    end: np.ndarray
    normal: np.ndarray
    offsets: np.ndarray
    times: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    peak: np.ndarray
    margin: np.ndarray
    clearance: np.ndarray
    condition: np.ndarray
    seconds: float = 0.0


PEAK_KINDS = ("velocity", "acceleration", "torque", "tcp_acceleration")


#: Added to the DH lengths for the links' and the tool's girth, m.
GIRTH = 0.15


def sweep_radii(robot, tool_length: float, spans) -> np.ndarray:
    """(G, 6) upper bounds, per group of pairs (`Distances`: its chain span lo < hi) and
    joint k, m: on the distance from joint k's axis of any point of the group's distal
    body (chain position hi) that joint k moves relative to the other body: |a_k| and
    rows k+1…hi's |a_i| + |d_i| of the DH table (d_k runs along the axis itself), the
    tool's length when hi is the last link, and `GIRTH` (0 for a joint outside
    (lo, hi])."""
    dh = robot.dh
    a, d = np.abs(np.asarray(dh.a, float)), np.abs(np.asarray(dh.d, float))
    out = np.zeros((len(spans), 6))
    for g, (lo, hi) in enumerate(spans):
        for k in range(lo, hi):          # joint k+1 (0-based row k)
            out[g, k] = a[k] + np.sum((a + d)[k + 1:hi]) + GIRTH + \
                (tool_length if hi == 6 else 0.0)
    return out


def _setup(ctx):
    """The robot, kinematics and cell of a context, kept per worker process."""
    if ctx.token in _CACHE:
        return _CACHE[ctx.token]
    from planner import robots
    from planner.robots.cell.scene import build_scene
    from planner.robots.kinematics.fk import Kinematics

    robot = robots.load(ctx.robot).with_tcp(ctx.X_FT)
    pen, sheet, boxes = ctx.scene
    scene = build_scene(ctx.robot, tool=pen, sheet=sheet, boxes=boxes)
    tool = float(np.linalg.norm(np.asarray(ctx.X_FT)[:3, 3]))

    _CACHE.clear()
    dist = Distances(scene, ctx.contact_allowed, REACH)
    if ctx.groups and dist.groups != tuple(ctx.groups):
        raise PlannerError(f"this worker's clearance groups {dist.groups} differ from the "
                           f"palette's {tuple(ctx.groups)} (another planner version?)")
    _CACHE[ctx.token] = (robot, Kinematics.of(robot), scene,
                         sweep_radii(robot, tool, dist.spans), dist)
    return _CACHE[ctx.token]


def run_chunk(task) -> ChunkResult:
    """The pairs ``task = (context, a, b)`` (a, b: (P,) item indices) computed (see the
    module docstring), with BLAS on one thread (a worker is one core)."""
    from planner._blas import single_blas_thread

    with single_blas_thread():
        return _run_chunk(task)


def _run_chunk(task) -> ChunkResult:
    import time

    from planner.compose.pairwise import bridge_samples, optimize_pairs, pair_criterion, pair_terms

    ctx, a, b = task
    a = np.asarray(a, dtype=int)
    b = np.asarray(b, dtype=int)
    P = a.size
    robot, kin, _, _, _ = _setup(ctx)
    began = time.process_time()   # (a worker's one-time setup left out)
    ends = ctx.ends
    xa, xb = ends.exit[a], ends.entry[b]
    normal = ends.normal[b]
    terms = pair_terms(ends, a, b)
    alpha = np.full(P, ctx.alpha)
    tau = optimize_pairs(terms, xa, xb, normal, alpha)
    lifted = terms.lift > 0
    _, jv = pair_criterion(np.where(terms.join, 1.0, tau), xa, xb, terms.lift,
                           terms.lift_h, normal, terms.vbar, terms.norm2, alpha)
    jv = np.where(terms.join, 0.0, jv)
    duration = np.where(terms.join, 0.0, tau + np.where(lifted, 2 * terms.lift_h, 0.0))
    counts, t_all, p_all, v_all, acc_all = bridge_samples(tau, terms, xa, xb, normal,
                                                          ctx.step)
    offsets = np.concatenate([[0], np.cumsum(counts)])
    R = np.asarray(ctx.X_BW)[:3, :3]
    p_all = p_all @ R.T + np.asarray(ctx.X_BW)[:3, 3]
    v_all = v_all @ R.T
    acc_all = acc_all @ R.T
    owner = np.repeat(np.arange(P), counts)
    M = t_all.size
    jerk = _jerk(tau, terms, xa, xb, normal)

    reason = np.array([""] * P, dtype=object)
    reason[~ctx.item_ok[a]] = "item A is infeasible"
    reason[~ctx.item_ok[b]] = np.where(reason[~ctx.item_ok[b]] == "",
                                       "item B is infeasible", reason[~ctx.item_ok[b]])
    ok = ctx.item_ok[a] & ctx.item_ok[b]
    # Joints: the nearest analytic solution, followed from A's exit joints.
    X = np.zeros((M, 4, 4))
    X[:, :3, :3] = ctx.R_BT
    X[:, :3, 3] = p_all
    X[:, 3, 3] = 1.0
    q_prev0 = np.where(ok[:, None], ctx.q_exit[a], 0.0)
    ref = q_prev0[owner]
    q, broken = _follow(robot, X, ref, q_prev0, ok, counts, offsets)
    unreachable = broken
    reason[unreachable & ok] = "ik: no IK solution continues the branch (out of reach, "\
        "beyond a joint limit or a jump)"
    ok &= ~unreachable
    last = offsets[1:] - 1
    arrive = np.where(ok, np.max(np.abs(q[last] - np.where(ok[:, None], ctx.q_entry[b],
                                                            0.0)), axis=1), np.inf)
    branch = ok & ~(arrive <= ARRIVAL_TOLERANCE)
    reason[branch] = "branch: the transition arrives on another IK solution than B's " \
        "entry joints"
    ok &= ~branch
    # Rates, torques, limits (on the pairs still feasible).
    qd = np.full((M, 6), np.nan)
    qdd = np.full((M, 6), np.nan)
    cond = np.full(M, np.nan)
    peak = np.full((P, 4), np.nan)
    margin = np.full(P, np.nan)
    clearance = np.full(P, np.nan)
    cond_max = np.full(P, np.nan)
    live = ok[owner]
    if live.any():
        from planner.robots.mapping.dls import OMEGA_MAX
        from planner.robots.mapping.limits import check_limits
        from planner.robots.mapping.map import joint_torques

        V = np.zeros((int(live.sum()), 6))      # (the TCP's orientation is fixed)
        A = np.zeros_like(V)
        V[:, 3:], A[:, 3:] = v_all[live], acc_all[live]
        _, c_l, qd_l, qdd_l = kin.resolve_rates(q[live], V, A)
        qd[live], qdd[live], cond[live] = qd_l, qdd_l, c_l
        sing = np.zeros(P, dtype=bool)
        sing[owner[live][~(c_l <= OMEGA_MAX)]] = True
        reason[sing & ok] = "singular: the Jacobian's condition number exceeds " \
            f"{OMEGA_MAX:g}"
        ok &= ~sing
        live = ok[owner]
    if live.any():
        lim = ctx.limits
        ql, qdl, qddl = q[live], qd[live], qdd[live]
        tau_j = joint_torques(robot, ql, qdl, qddl, ctx.payload) \
            if lim.torque is not None else None
        # One time axis for the chunk: each pair's samples after the previous pair's.
        t_glob = t_all[live] + (float(t_all.max()) + 1.0) * owner[live]
        report = check_limits(robot, t_glob, ql, qdl, qddl, tau_j,
                              limits=lim, tcp_acceleration=acc_all[live])
        own = owner[live]
        for v in report.violations:
            hit = np.unique(own[(t_glob >= v.t_start) & (t_glob <= v.t_end)])
            for p in hit:
                if ok[p]:
                    reason[p] = f"limits: {v.kind} J{v.joint}" if v.joint else \
                        f"limits: {v.kind}"
            ok[hit] = False
        starts = np.flatnonzero(np.r_[True, own[1:] != own[:-1]])
        pairs_l = own[starts]
        # (each pair's extremes over its samples first, then over the joints: the same)
        for col, (values, bound) in enumerate(((qdl, lim.velocity),
                                               (qddl, lim.acceleration),
                                               (tau_j, lim.torque))):
            if values is None or bound is None:
                continue
            ratio = np.maximum.reduceat(np.abs(values) / bound, starts, axis=0)
            peak[pairs_l, col] = np.max(ratio, axis=1)
        if lim.tcp_acceleration is not None:
            ratio = np.linalg.norm(acc_all[live], axis=1) / lim.tcp_acceleration
            peak[pairs_l, 3] = np.maximum.reduceat(ratio, starts)
        if lim.lower is not None:
            m = np.min(np.minimum.reduceat(np.minimum(ql - lim.lower, lim.upper - ql), starts,
                                           axis=0), axis=1)
            for c in lim.coupled:
                v = c.value(ql)
                m = np.minimum(m, np.minimum.reduceat(np.minimum(v - c.lower, c.upper - v),
                                                      starts))
            margin[pairs_l] = m
        cond_max[pairs_l] = np.maximum.reduceat(cond[live], starts)
        live = ok[owner]
    if live.any():
        clear, hit = _collisions(ctx, a, b, ok, owner, offsets, q, t_all)
        clearance[:] = clear
        for p, text in hit.items():
            reason[p] = text
            ok[p] = False
    shape = np.where(terms.join, "join", np.where(lifted, "lift", "segment"))
    return ChunkResult(
        a=a, b=b, feasible=ok, reason=reason.astype(str), shape=shape, tau=tau,
        duration=duration, lift=terms.lift, lift_h=np.where(lifted, terms.lift_h, 0.0),
        jerk=jerk, jv=jv, start=xa, end=xb, normal=normal, offsets=offsets, times=t_all,
        q=q, qd=qd, qdd=qdd, peak=peak, margin=margin, clearance=clearance,
        condition=cond_max, seconds=time.process_time() - began)


def _follow(robot, X, ref, q_prev0, ok, counts, offsets):
    """The joints (M, 6) and the pairs broken (P,) bool: the pairs ``ok`` followed
    sample by sample from ``q_prev0`` (P, 6): at each sample the analytic solution
    (within the limits) nearest to the previous joints (max |Δq|, the first of equals);
    a pair whose step exceeds `planner.tolerances.JUMP_THRESHOLD` stops there (its later
    samples NaN, the jump's sample kept). NaN for the pairs not ``ok``.

    The same choice as among all 8 branches at every sample, computed on one shoulder's 4:
    each pair's shoulder is its first sample's choice, and the other shoulder's solutions
    differ from it by π (an odd multiple) in q1, so they are at least π − |Δq1| − 1e-9 away;
    a sample where that does not prove the nearest of the 4 nearest among the 8 (a step
    near π/2 or beyond, none of the 4 usable) is solved on all 8, and a pair that changes
    shoulder there is solved on all 8 from then on. The samples up to a pair's first step
    that does not stay on its first sample's branch (or is not so proven, or jumps) are
    chosen all at once; only from there is a pair walked sample by sample (`_walk`)."""
    from planner.tolerances import JUMP_THRESHOLD

    P = counts.size
    M = int(offsets[-1])
    q = np.full((M, 6), np.nan)
    broken = np.zeros(P, dtype=bool)
    if P == 0 or M == 0:
        return q, broken

    def full(idx):
        sol = robot.reachability(X[idx], q_ref=ref[idx])
        return np.where((sol.status == 0)[..., None], sol.q, np.nan)     # (n, 8, 6)

    def nearest(c, prev):
        # max |Δq| over the joints, a joint at a time (the same max, NaN kept)
        dist = np.abs(c[..., 0] - prev[:, None, 0])
        for k in range(1, 6):
            dist = np.maximum(dist, np.abs(c[..., k] - prev[:, None, k]))
        dist = np.where(np.isnan(dist), np.inf, dist)
        best = np.argmin(dist, axis=1)
        n = np.arange(c.shape[0])
        return best, dist[n, best], c[n, best]

    has = counts > 0
    first = offsets[:-1][has]
    best0, step0, chosen0 = nearest(full(first), q_prev0[has])
    shoulder = np.zeros(P, dtype=int)
    shoulder[has] = best0 // 4
    owner = np.repeat(np.arange(P), counts)
    sol = robot.reachability(X, q_ref=ref, shoulder=shoulder[owner])
    cand = np.where((sol.status == 0)[..., None], sol.q, np.nan)       # (M, 4, 6)
    # The first sample: the nearest of the 8 (solved above).
    alive = ok.copy()
    pick = alive[has]
    q[first[pick]] = chosen0[pick]
    bad = np.flatnonzero(has)[pick & (step0 > JUMP_THRESHOLD)]
    alive[bad] = False
    broken[bad] = True
    # The later ones, all at once, as if every pair stayed on its first sample's branch:
    # where each step's nearest of the 4 is that branch, provably the nearest of the 8,
    # and no jump, that is what the walk sample by sample chooses. From a pair's first
    # sample where not, the walk goes on sample by sample.
    branch = np.zeros(P, dtype=int)
    branch[has] = best0 % 4
    local = np.arange(M) - offsets[:-1][owner]
    rest = np.flatnonzero(alive[owner] & (local > 0))
    start = counts.copy()                 # each pair's first sample not so chosen
    if rest.size:
        b = branch[owner[rest]]
        prev = np.where((local[rest] == 1)[:, None], q[rest - 1], cand[rest - 1, b])
        best, step, chosen = nearest(cand[rest], prev)
        good = (best == b) & (np.pi - 1e-9 - np.abs(chosen[:, 0] - prev[:, 0]) > step) & \
            (step <= JUMP_THRESHOLD)
        q[rest] = chosen
        np.minimum.at(start, owner[rest[~good]], local[rest[~good]])
    redo = alive & (start < counts)
    if redo.any():
        rows = np.flatnonzero(redo)
        for p in rows:       # the choices from there on: the walk's
            q[offsets[p] + start[p]:offsets[p + 1]] = np.nan
        _walk(q, cand, full, nearest, redo, start, counts, offsets, shoulder, broken)
    return q, broken


def _walk(q, cand, full, nearest, alive, start, counts, offsets, shoulder, broken):
    """`_follow`'s walk sample by sample for the pairs ``alive`` from their sample
    ``start`` (≥ 1) on: at each sample the nearest of the 4 candidates to the previous
    joints, or of the 8 where that is not proven (see `_follow`); a jump stops a pair."""
    from planner.tolerances import JUMP_THRESHOLD

    prev = np.zeros((counts.size, 6))
    rows = np.flatnonzero(alive)
    prev[rows] = q[offsets[rows] + start[rows] - 1]
    switched = np.zeros(counts.size, dtype=bool)
    bound = np.pi - 1e-9
    for j in range(int(start[rows].min()), int(counts.max())):
        rows = np.flatnonzero(alive & (counts > j) & (start <= j))
        if rows.size == 0:
            continue
        at = offsets[rows] + j
        _, step, chosen = nearest(cand[at], prev[rows])
        proven = ~switched[rows] & (bound - np.abs(chosen[:, 0] - prev[rows, 0]) > step)
        redo = np.flatnonzero(~proven)
        if redo.size:
            b8, step[redo], chosen[redo] = nearest(full(at[redo]), prev[rows[redo]])
            switched[rows[redo]] |= (b8 // 4) != shoulder[rows[redo]]
        q[at] = chosen
        prev[rows] = chosen
        bad = rows[step > JUMP_THRESHOLD]
        alive[bad] = False
        broken[bad] = True


def _jerk(tau, terms, xa, xb, normal) -> np.ndarray:
    """½∫|x⃛|² dt of each bridge (0 for a join), m²/s⁵."""
    from planner.compose.pairwise import bridges_by_shape
    from planner.mj import basis

    out = np.zeros(tau.size)
    for rows, h, z in bridges_by_shape(tau, terms, xa, xb, normal):
        total = np.zeros(rows.size)
        for s in range(h.shape[1]):
            hs = h[:, s, None]
            y = np.stack([z[:, s, 0], hs * z[:, s, 1], hs * hs * z[:, s, 2],
                          z[:, s + 1, 0], hs * z[:, s + 1, 1], hs * hs * z[:, s + 1, 2]],
                         axis=1)
            total += 0.5 * np.einsum("pad,ab,pbd->p", y, basis.K, y) / h[:, s] ** 5
        out[rows] = total
    return out


class Distances:
    """Signed distances of a scene's pairs (within ``reach``; the allowed ones excepted),
    the smallest per group of pairs and pose (m; ``inf``: none within reach). A group is
    the pairs whose distance only the same joints change: two bodies of the arm (or its
    tool) at chain positions i < j, joints i+1…j; a moving body at chain position j and
    the cell, joints 1…j (`masks`, (G, 6) bool); the tool and the cell (``tcp``): with the
    tool's orientation fixed, the tool moves as the TCP does."""

    def __init__(self, scene, allowed, reach: float):
        self.scene, self.reach = scene, reach
        plant = scene.plant
        self.context = scene.diagram.CreateDefaultContext()
        self.plant_context = plant.GetMyContextFromRoot(self.context)
        self.sg_context = scene.scene_graph.GetMyContextFromRoot(self.context)
        self.port = scene.scene_graph.get_query_output_port()
        chain = self.chain = self._chain(scene)   # body name → chain position
        inspector = scene.scene_graph.model_inspector()
        skip = {tuple(sorted(p)) for p in allowed}

        def _pair(scene, inspector, a, b):
            names = (plant.GetBodyFromFrameId(inspector.GetFrameId(a)).name(),
                     plant.GetBodyFromFrameId(inspector.GetFrameId(b)).name())
            return tuple(sorted(names))

        cell = set(scene.cell_bodies)
        groups: dict[tuple, int] = {}
        self.kind = {}
        for a, b in inspector.GetCollisionCandidates():
            pair = _pair(scene, inspector, a, b)
            if pair in skip:
                k = -1
            else:
                moving = [n for n in pair if n not in cell]
                if len(moving) == 2:
                    lo, hi = sorted(chain[n] for n in moving)
                    key = ("self", lo, hi)
                elif moving and moving[0] == scene.tool_body:
                    key = ("tcp", 0, chain[moving[0]])
                else:
                    key = ("cell", 0, chain[moving[0]] if moving else 0)
                k = groups.setdefault(key, len(groups))
            self.kind[(a, b)] = self.kind[(b, a)] = k
        # The groups in a canonical order (sorted keys), not in the candidates' order,
        # which follows the geometries' ids and differs between processes: the items'
        # end clearances measured where the palette is prepared index the same groups
        # in every worker.
        renumber = {groups[key]: i for i, key in enumerate(sorted(groups))}
        self.kind = {pair: (renumber[k] if k >= 0 else k) for pair, k in self.kind.items()}
        groups = {key: renumber[k] for key, k in groups.items()}
        # The group of each pair by the geometries' integer ids (hashing Drake's
        # GeometryId objects cost more than the distance query itself), and the allowed
        # pairs filtered out of this context's queries (never measured: the same minima).
        self._group = {(a.get_value(), b.get_value()): k for (a, b), k in self.kind.items()}
        excluded = [(a, b) for (a, b), k in self.kind.items() if k < 0]
        if excluded:
            from pydrake.geometry import CollisionFilterDeclaration, GeometrySet

            declaration = CollisionFilterDeclaration()
            for a, b in excluded:
                declaration.ExcludeBetween(GeometrySet(a), GeometrySet(b))
            scene.scene_graph.collision_filter_manager(self.sg_context).Apply(declaration)
        keys = sorted(groups, key=groups.get)
        self.masks = np.array([[lo < j + 1 <= hi for j in range(6)] for _, lo, hi in keys],
                              dtype=bool).reshape(-1, 6)
        self.tcp = np.array([k[0] == "tcp" for k in keys], dtype=bool)
        self.groups = tuple(keys)
        self.spans = np.array([(lo, hi) for _, lo, hi in keys], dtype=int).reshape(-1, 2)

    def _chain(self, scene) -> dict:
        """Each moving body's chain position: the last joint (1–6) that moves it."""
        plant, ctx = scene.plant, self.plant_context
        names = list(scene.robot_bodies) + ([scene.tool_body] if scene.tool_body else [])
        bodies = {n: plant.GetBodyByName(n) for n in names}

        def poses(q):
            plant.SetPositions(ctx, scene.positions(q))
            return {n: plant.EvalBodyPoseInWorld(ctx, b).GetAsMatrix4()
                    for n, b in bodies.items()}

        rest = poses(np.full(6, 0.3))
        chain = dict.fromkeys(names, 0)
        for j in range(6):
            q = np.full(6, 0.3)
            q[j] += 0.5
            moved = poses(q)
            for n in names:
                if not np.allclose(moved[n], rest[n], atol=1e-9):
                    chain[n] = j + 1
        return chain

    def __call__(self, q) -> np.ndarray:
        """(n, G) group minima at the joint vectors q (n, 6)."""
        out = np.full((q.shape[0], self.masks.shape[0]), np.inf)
        positions = self.scene.plant_positions(q)
        plant, group = self.scene.plant, self._group
        for i in range(q.shape[0]):
            plant.SetPositions(self.plant_context, positions[i])
            query = self.port.Eval(self.sg_context)
            row = out[i]
            for r in query.ComputeSignedDistancePairwiseClosestPoints(self.reach):
                k = group[(r.id_A.get_value(), r.id_B.get_value())]
                d = r.distance
                if k >= 0 and d < row[k]:
                    row[k] = d
        return out


def _bounds(ctx):
    """The clearance bounds (`planner.palette.clearance.CellBounds`, `SelfGrid`) of a
    context set up by `_setup`, kept per worker process."""
    if ctx.token not in _BOUNDS:
        from planner.palette.clearance import SELF_REACH, CellBounds, SelfGrid

        _, kin, scene, radius, dist = _CACHE[ctx.token]
        _BOUNDS.clear()
        cell = CellBounds(scene, dist, kin)
        far = Distances(scene, ctx.contact_allowed, SELF_REACH)
        _BOUNDS[ctx.token] = (cell, SelfGrid(dist, radius, set(cell.groups), far))
    return _BOUNDS[ctx.token]


def _collisions(ctx, a, b, ok, owner, offsets, q, t_all):
    """The smallest clearance per pair (a lower bound, m; inf: none within reach) and
    the pairs that collide (index → reason: the first sample found colliding), by the
    check of the module docstring."""
    P = a.size
    clearance = np.full(P, math.inf)
    hits: dict[int, str] = {}
    dist = _CACHE[ctx.token][4]
    from planner.palette.clearance import SELF_RUN

    cell, grid = _bounds(ctx)
    idx = np.flatnonzero(ok[owner])
    if idx.size == 0:
        return clearance, hits
    ql = q[idx]
    p = owner[idx]
    # A bound at least the pair's smallest end clearance is not refined (it is not the
    # pair's smallest; it is still a bound).
    ends = np.minimum(ctx.exit_clear[a].min(axis=1), ctx.entry_clear[b].min(axis=1))
    enough = np.maximum(ends[p], 0.0)
    low = cell(ql, enough)
    # the self grid on runs of a transition's samples (their joints' box)
    at = idx - offsets[p]
    runs = np.flatnonzero(np.r_[True, (p[1:] != p[:-1]) | (at[1:] % SELF_RUN == 0)])
    size = np.diff(np.r_[runs, idx.size])
    own = grid(np.minimum.reduceat(ql, runs), np.minimum.reduceat(enough, runs),
               np.maximum.reduceat(ql, runs))
    own = np.repeat(own, size, axis=0)
    redo = own == -np.inf        # runs too wide for a cell: their samples one by one
    rows = np.flatnonzero(redo.any(axis=1))
    if rows.size:
        one = grid(ql[rows], enough[rows])
        own[rows] = np.where(redo[rows], one, own[rows])
    low = np.where(np.isnan(low), own, low)
    low = np.where(np.isnan(low), -np.inf, low)     # a group neither bounds: measured
    # The first and last sample of a transition are the items' own end poses, measured
    # with them.
    first = idx == offsets[p]
    last = (idx == offsets[p + 1] - 1) & ~first
    low[first] = ctx.exit_clear[a[p[first]]]
    low[last] = ctx.entry_clear[b[p[last]]]
    small = low.min(axis=1)
    need = np.flatnonzero(small < 0)
    if need.size:
        low[need] = dist(ql[need])
        small[need] = low[need].min(axis=1)
    small = np.where(small >= dist.reach, math.inf, small)
    starts = np.flatnonzero(np.r_[True, p[1:] != p[:-1]])
    clearance[p[starts]] = np.minimum.reduceat(small, starts)
    for i in np.flatnonzero(small < 0):
        if p[i] not in hits:
            hits[int(p[i])] = f"collision at {t_all[idx[i]] - t_all[offsets[p[i]]]:.3f} " \
                "s of the transition"
    return clearance, hits

"""Lower bounds on the clearances of `planner.palette.pairs.Distances`' groups at many
joint samples at once, so that most samples of a palette's transitions need no distance
query of Drake's.

A pair of convex sets S, C has the signed distance max over unit n of
(min_{x∈S} n·x − max_{y∈C} n·y) (separation; for overlapping sets, minus the penetration
depth): any one direction n gives a lower bound, the exact distance when n is the
direction of the closest features. `CellBounds` bounds every pair of a moving body's
collision geometry (a convex mesh, whose hull Drake uses; a cylinder; a sphere; a box) and
a cell box by the best of the box's six face normals (exact where the closest feature of
the box is a face: a body above the table), after the cheaper bounds of the geometry's
bounding sphere and (a mesh) its bounding box where those are already large enough, at
every sample, from the DH frames (`planner.robots.kinematics.fk.dh_frames`) and each
geometry's fixed pose in its DH frame. A pair of two fixed bodies (the base and the cell)
is constant: measured once.

`SelfGrid` bounds a group of the arm's own pairs (bodies at chain positions lo < hi),
whose distance depends only on joints lo+1…hi: measured (Drake) once at the centre c of a
cell of a grid in those joints, it is at least D(c) − Σ_k |q_k − c_k| r_k at every q of the
cell (r_k: `planner.palette.pairs.sweep_radii`, how far joint k can move the bodies
apart per radian). The cells are measured lazily, kept for the worker's later chunks and
halved (down to `SELF_LEVELS` levels) where a bound is not yet good enough.
"""

from __future__ import annotations

import math

import numpy as np

from planner.robots.kinematics.fk import dh_frames

#: A geometry's pose in its DH frame must be the same at two configurations within this
#: (m, and rad times the geometry's size): else the bounds are not used (Drake measures).
POSE_TOLERANCE = 1e-9
#: Subtracted from every bound (m): what the closed forms and Drake may differ by in
#: rounding (the DH frames against the plant's poses).
ROUNDING = 1e-9
#: The self grid's coarsest cell width (rad) and its number of levels (halvings). The
#: cells are fixed (multiples of the width) and measured at their centres alone: a
#: sample's bound does not depend on the chunk or on the cells measured before.
SELF_WIDTH = 0.8
SELF_LEVELS = 9
#: The reach of the self grid's measurements (m): far pairs prove large cells.
SELF_REACH = 1.0
#: The self grid bounds a transition's samples this many at a time (their joints' box).
SELF_RUN = 8


def _max3(x):
    """The largest of the three rows of x (3, N), (N,) (faster than max over axis 0)."""
    return np.maximum(np.maximum(x[0], x[1]), x[2])


class CellBounds:
    """Per-sample lower bounds of the groups of pairs (moving geometry, cell box).

    Attributes:
        groups: the groups covered (indices of `Distances.groups`), each with every one
            of its pairs bounded; constant: {group: value} of the groups of two fixed
            bodies (m, inf beyond the reach).
    """

    def __init__(self, scene, dist, kin):
        from pydrake.geometry import Box, Convex, Cylinder, Sphere

        plant, inspector = scene.plant, scene.scene_graph.model_inspector()
        chain = dist.chain
        cell = set(scene.cell_bodies)

        def body_of(gid):
            return plant.GetBodyFromFrameId(inspector.GetFrameId(gid)).name()

        rng = np.random.default_rng(0)
        qs = [rng.uniform(-1.5, 1.5, 6), rng.uniform(-1.5, 1.5, 6)]
        ids = inspector.GetAllGeometryIds()
        world = []
        for q in qs:
            plant.SetPositions(dist.plant_context, scene.positions(q))
            query = dist.port.Eval(dist.sg_context)
            poses = {g.get_value(): query.GetPoseInWorld(g).GetAsMatrix4() for g in ids}
            world.append(lambda g, poses=poses: poses[g.get_value()])
        frames = [kin.frames(q)[0] for q in qs]
        G = dist.masks.shape[0]
        self.moving: dict = {}   # geometry id value → `_moving`'s tuple
        self.boxes: dict = {}    # cell geometry id value → (R_BC, p_BC, half sizes)
        pairs: dict[int, list] = {}
        uncovered = set()
        constant_pairs: dict[int, list] = {}
        for (a, b), k in dist.kind.items():
            if k < 0 or a.get_value() > b.get_value() or dist.groups[k][0] == "self":
                continue                      # allowed; seen once; the arm's own: SelfGrid
            if body_of(a) in cell:
                a, b = b, a                   # a: the arm's (or the tool's), b: the cell's
            if chain[body_of(a)] == 0:
                constant_pairs.setdefault(k, []).append((a, b))
                continue
            shape_b = inspector.GetShape(b)
            info = self._moving(a, inspector.GetShape(a), chain[body_of(a)], frames, world,
                                (Box, Convex, Cylinder, Sphere))
            if info is None or not isinstance(shape_b, Box):
                uncovered.add(k)
                continue
            X = world[0](b)
            self.moving[a.get_value()] = info
            self.boxes[b.get_value()] = (X[:3, :3], X[:3, 3], np.asarray(shape_b.size()) / 2)
            pairs.setdefault(k, []).append((a.get_value(), b.get_value()))
        self.pairs = {k: v for k, v in pairs.items() if k not in uncovered}
        self.groups = tuple(sorted(self.pairs))
        # Two fixed bodies: one measurement (their distance does not change).
        self.constant = {}
        whole = [k for k in constant_pairs if k not in pairs and k not in uncovered]
        if whole:
            row = dist(np.zeros((1, 6)))[0]
            self.constant = {k: float(row[k]) for k in whole}
        self.G = G
        self.dh = kin.dh
        self.reach = dist.reach

    @staticmethod
    def _moving(gid, shape, j, frames, world, kinds):
        """(j, kind, (data, half), X_jG, c_j, rho) of a moving geometry, or None (not
        bounded): its DH frame j, its shape (points (V, 3) in G and their box's half
        sizes; cylinder (radius, half length); sphere radius), its pose in frame j, its
        bounding sphere's centre in frame j and radius, m."""
        Box, Convex, Cylinder, Sphere = kinds
        X = [np.linalg.inv(F[j]) @ w(gid) for F, w in zip(frames, world, strict=True)]
        if isinstance(shape, Convex):
            hull = shape.GetConvexHull()      # (of the mesh scaled, in G)
            data = np.array([hull.vertex(i) for i in range(hull.num_vertices())])
            size = float(np.max(np.linalg.norm(data, axis=1)))
            kind = "points"
        elif isinstance(shape, Box):
            h = np.asarray(shape.size()) / 2
            data = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1)
                             for sz in (-1, 1)]) * h
            size, kind = float(np.linalg.norm(h)), "points"
        elif isinstance(shape, Cylinder):
            data = (shape.radius(), shape.length() / 2)
            size, kind = math.hypot(*data), "cylinder"
        elif isinstance(shape, Sphere):
            data, size, kind = shape.radius(), 0.0, "sphere"
        else:
            return None
        d = X[1] - X[0]
        if np.abs(d[:3, 3]).max() + size * np.abs(d[:3, :3]).max() > POSE_TOLERANCE:
            return None
        if kind == "points":
            centre = (data.min(axis=0) + data.max(axis=0)) / 2
            rho = float(np.max(np.linalg.norm(data - centre, axis=1)))
            half = (data.max(axis=0) - data.min(axis=0)) / 2   # its box in G
        else:
            centre, rho = np.zeros(3), (size if kind == "cylinder" else data)
            half = None
        X_jC = X[0].copy()
        X_jC[:3, 3] = X[0][:3, :3] @ centre + X[0][:3, 3]
        return j, kind, (data, half), X[0], X_jC[:3, 3], rho

    def __call__(self, q, enough=None) -> np.ndarray:
        """(N, G) lower bounds at the joints q (N, 6) of N samples, m (inf: none within
        `Distances.reach`): NaN for the groups not covered, the constant groups' values.
        A bounding sphere's bound at least ``enough`` (N,) m (default: the reach) is not
        refined."""
        N = q.shape[0]
        enough = np.full(N, self.reach) if enough is None else np.minimum(enough, self.reach)
        out = np.full((N, self.G), np.nan)
        for k, v in self.constant.items():
            out[:, k] = v
        R, p = dh_frames(self.dh, q)
        poses = {}
        for k in self.groups:
            best = np.full(N, np.inf)
            for ga, gb in self.pairs[k]:
                if ga not in poses:
                    j, kind, data, X_jG, c_j, rho = self.moving[ga]
                    centre = np.einsum("abn,b->an", R[j], c_j) + p[j]
                    poses[ga] = (kind, data, R[j], p[j], X_jG, centre, rho)
                best = np.minimum(best, self._pair(poses[ga], self.boxes[gb], self.reach,
                                                   enough))
            out[:, k] = np.where(best >= self.reach, np.inf, best - ROUNDING)
        return out

    @staticmethod
    def _pair(moving, box, reach, enough) -> np.ndarray:
        """Lower bound (N,) of the signed distance of a moving geometry and a box: its
        bounding sphere's (exact: the centre's distance to the box less the radius); where
        that is less than ``enough``, the better of it and the best of the box's six face
        normals, for a mesh first with its bounding box in its own frame and, where still
        less than ``enough``, with its points (inf beyond the reach). Arrays with the
        samples last."""
        kind, data, R_j, p_j, X_jG, centre, rho = moving
        R_C, c, h = box
        h = h[:, None]
        local = R_C.T @ (centre - c[:, None])              # the sphere's centre in C (3, N)
        over = np.abs(local) - h
        most = _max3(over)
        pos = np.maximum(over, 0.0)
        outside = np.sqrt(pos[0] * pos[0] + pos[1] * pos[1] + pos[2] * pos[2])
        out = np.where(most > 0, outside, most) - rho
        near = np.flatnonzero(out < enough)
        if near.size == 0:
            return np.where(out < reach, out, np.inf)
        n = near.size
        # the box's axes in G: A[i, k] = g_i · c_k = (R_jGᵀ R_jᵀ R_C)[i, k]
        Rj = R_j[:, :, near]                                # (3, 3, n)
        M = np.matmul(R_C.T[None], Rj.transpose(1, 0, 2))  # R_jᵀ R_C (3, 3, n)
        A = (X_jG[:3, :3].T @ M.reshape(3, 3 * n)).reshape(3, 3, n)
        p_G = np.einsum("abn,b->an", Rj, X_jG[:3, 3]) + p_j[:, near]
        base = R_C.T @ (p_G - c[:, None])                   # G's origin in C (3, n)
        data, half = data
        if kind == "points":
            # first the points' box in G (it holds them), in closed form
            ext = (half @ np.abs(A).reshape(3, 3 * n)).reshape(3, n)
            faces = _max3(np.abs(local[:, near]) - h - ext)
            out[near] = np.maximum(out[near], faces)
            refine = faces < enough[near]
            if not refine.any():
                return np.where(out < reach, out, np.inf)
            near, A, base = near[refine], A[:, :, refine], base[:, refine]
            n = near.size
            proj = data @ A.reshape(3, 3 * n)               # (V, 3 n)
            lo = proj.min(axis=0).reshape(3, n)
            hi = proj.max(axis=0).reshape(3, n)
        else:
            if kind == "cylinder":
                r, length = data
                u = np.abs(A[2])                             # |axis · box axis| (3, n)
                ext = length * u + r * np.sqrt(np.clip(1.0 - u * u, 0.0, 1.0))
            else:
                ext = np.full((3, n), float(data))
            lo, hi = -ext, ext
        faces = _max3(np.maximum((base + lo) - h, -h - (base + hi)))
        out[near] = np.maximum(out[near], faces)
        return np.where(out < reach, out, np.inf)


class SelfGrid:
    """Lower bounds of the arm's own groups (see the module docstring), measured lazily
    on grids in each group's joints and kept across chunks."""

    def __init__(self, dist, radius, covered, far):
        self.dist = far
        self.reach = far.reach
        self.near = dist.reach
        self.groups = [g for g in range(dist.masks.shape[0])
                       if g not in covered and dist.groups[g][0] == "self"]
        self.joints = {g: np.flatnonzero(dist.masks[g]) for g in self.groups}
        self.radius = radius
        self.cache: dict = {g: {} for g in self.groups}
        self._queries: dict = {}

    def _measure(self, g, q) -> np.ndarray:
        """Group g's distances (N,) at q (N, 6) (inf beyond the reach), from a context
        of the scene that queries only its pairs (the others filtered out)."""
        far = self.dist
        if g not in self._queries:
            from pydrake.geometry import CollisionFilterDeclaration, GeometrySet

            scene = far.scene
            root = scene.diagram.CreateDefaultContext()
            plant_ctx = scene.plant.GetMyContextFromRoot(root)
            sg_ctx = scene.scene_graph.GetMyContextFromRoot(root)
            declaration = CollisionFilterDeclaration()
            for (a, b), k in far.kind.items():
                if k != g:
                    declaration.ExcludeBetween(GeometrySet(a), GeometrySet(b))
            scene.scene_graph.collision_filter_manager(sg_ctx).Apply(declaration)
            self._queries[g] = (plant_ctx, sg_ctx)
        plant_ctx, sg_ctx = self._queries[g]
        plant, port = far.scene.plant, far.port
        out = np.full(q.shape[0], np.inf)
        for i, positions in enumerate(far.scene.plant_positions(q)):
            plant.SetPositions(plant_ctx, positions)
            for r in port.Eval(sg_ctx).ComputeSignedDistancePairwiseClosestPoints(far.reach):
                out[i] = min(out[i], r.distance)
        return out

    def __call__(self, q, enough=None, upper=None) -> np.ndarray:
        """(N, G) lower bounds for the self groups (NaN elsewhere; -inf where no cell
        proves it: Drake must measure) at q (N, 6), or over the boxes of joints q…upper
        (N, 6), rad. A cell is halved until the bound is at least half its measured
        clearance, the reach or ``enough`` (N,) m, whichever is least (and not
        negative)."""
        lo, hi = q, (q if upper is None else upper)
        q = (lo + hi) / 2
        half = (hi - lo) / 2
        N = q.shape[0]
        enough = np.full(N, np.inf) if enough is None else enough
        out = np.full((N, self.dist.masks.shape[0]), np.nan)
        if N == 0:
            return out
        for g in self.groups:
            out[:, g] = self._group(g, q, half, enough)
        return np.where(out >= self.near, np.inf, out - ROUNDING)

    def _group(self, g, q, half, enough):
        J = self.joints[g]
        r = self.radius[g, J]
        N = q.shape[0]
        bound = np.full(N, -np.inf)
        todo = np.arange(N)
        cache = self.cache[g]
        reach = self.reach
        for level in range(SELF_LEVELS):
            if todo.size == 0:
                break
            w = SELF_WIDTH / 2 ** level
            todo = todo[half[todo][:, J].max(axis=1) <= w / 2]   # a box wider: given up
            if todo.size == 0:
                break
            key = np.floor(q[todo][:, J] / w).astype(np.int64)
            # one integer per cell (mixed radix over this call's ranges) to find the cells
            low = key.min(axis=0)
            span = key.max(axis=0) - low + 1
            code = np.zeros(todo.size, dtype=np.int64)
            for k in range(J.size):
                code = code * span[k] + (key[:, k] - low[k])
            _, first, inv = np.unique(code, return_index=True, return_inverse=True)
            codes = [(level, *row) for row in key[first].tolist()]
            values = np.empty(len(codes))
            new = []
            for u, c in enumerate(codes):
                v = cache.get(c)
                if v is None:
                    new.append(u)
                else:
                    values[u] = v
            if new:
                new = np.array(new)
                configs = np.zeros((new.size, 6))      # (the other joints: any)
                configs[:, J] = (key[first[new]] + 0.5) * w
                measured = np.minimum(self._measure(g, configs), reach)
                values[new] = measured
                for u, v in zip(new.tolist(), measured.tolist(), strict=True):
                    cache[codes[u]] = v
            centre = (key + 0.5) * w
            d = values[inv]
            b = d - (np.abs(q[todo][:, J] - centre) + half[todo][:, J]) @ r
            # good enough: at least half the cell's clearance, or 0 at the finest level
            want = np.minimum(np.minimum(0.5 * d, self.near), enough[todo])
            good = b >= (want if level < SELF_LEVELS - 1 else 0.0)
            good &= b >= 0
            bound[todo[good]] = b[good]
            todo = todo[~good]
        return bound

"""Vectorized tracking of the analytic IK branches along a pose path.

The same rule as `planner.robots.mapping.choice` (§5.1.3): at each sample, the solution nearest to
the previous joints, every joint compared modulo 2π, Euclidean norm. Because the distance
only depends on the joint values modulo 2π, the nearest successor of a solution c of
sample i−1 among the 8 of sample i is computed for all samples at once (`Tracks.successor`,
per c, on demand); following a branch then only visits the samples where its label changes
(at singularities), and its joint path is unwrapped (each joint moved by 2πk to stay
continuous) in one vectorized pass. At a wrist
singularity (some solution with |sin q5| below `WRIST_NEAR_SINGULAR`, where q4 comes from
the IK reference) the sample is recomputed with the previous joints as the reference,
exactly as `choice` does. The tests check that this equals `choose_offline` and
`choose_online` on their paths.

Private: used by `planner.robots.mapping.map` and `planner.robots.mapping.mixed_ik`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from planner.robots.kinematics.ik import N_BRANCHES
from planner.robots.kinematics.ik import wrap_angle as wrap
from planner.robots.mapping.choice import WRIST_NEAR_SINGULAR
from planner.tolerances import JUMP_THRESHOLD

TWO_PI = 2.0 * np.pi

#: Samples processed together when computing successors (keeps temporaries in cache).
_CHUNK = 8192

#: A step (rad) below which wrap_angle leaves it unchanged with a wide margin (π − 1e-6:
#: (step − π)/2π stays above −1 by far more than its rounding): a walk whose steps are
#: all smaller needs no unwrapping (`Tracks._path`).
_NO_WRAP = np.pi - 1e-6


@dataclass(frozen=True, eq=False)
class Tracks:
    """The analytic solutions of a path and each one's nearest successor.

    Attributes:
        X: the poses, (N, 4, 4).
        Q: the 8 solutions per sample, (N, 8, 6), rad (NaN: none).
        singular: samples with a solution at the wrist singularity, (N,) bool.
    """

    X: np.ndarray
    Q: np.ndarray
    singular: np.ndarray
    _columns: dict = field(default_factory=dict, repr=False)

    @classmethod
    def build(cls, X: np.ndarray, Q: np.ndarray) -> Tracks:
        with np.errstate(invalid="ignore"):
            singular = (np.abs(np.sin(Q[..., 4])) < WRIST_NEAR_SINGULAR).any(axis=1)
        return cls(X=X, Q=Q, singular=singular)

    def successor(self, c: int) -> tuple[np.ndarray, np.ndarray]:
        """For solution c of each sample i−1, the index of the nearest solution of sample i
        (−1 where there is none), (N,) (entry 0 is c); and the first sample ≥ i where that
        successor is not c itself, (N,) (N where none). Computed once per c."""
        if c not in self._columns:
            self._columns[c] = self._column(c)
        return self._columns[c]

    def compute_successors(self, columns) -> None:
        """Compute the successor columns ``columns`` together (faster than one by one)."""
        todo = [c for c in columns if c not in self._columns]
        if not todo:
            return
        succ = self._successors(np.asarray(todo))
        for k, c in enumerate(todo):
            self._columns[c] = self._with_changes(c, succ[:, k])

    def _column(self, c: int) -> tuple[np.ndarray, np.ndarray]:
        return self._with_changes(c, self._successors(np.array([c]))[:, 0])

    def _successors(self, cols: np.ndarray) -> np.ndarray:
        """(N, len(cols)) nearest successors of solutions ``cols``.

        Shortcut: solution c of sample i−1 is its own successor when its step d_c is less
        than half the distance from solution c of sample i to every other solution of
        sample i (triangle inequality). That distance is bounded below without computing
        it: the wrist partner (q4 + π, −q5, q6 + π) is at least π√2 away (away from the
        wrist singularity, which `follow` handles apart), and a solution of another arm
        configuration at least the distance between the (q1, q2, q3) of the two
        configurations. Only the samples failing the test compare all 8 candidates.
        """
        Q = self.Q
        N = Q.shape[0]
        succ = np.empty((N, cols.size), dtype=np.int64)
        succ[0] = cols
        if N == 1:
            return succ
        missing = np.isnan(Q[..., 0])
        # Lower bound on the distance from each solution to the others, per sample.
        arm = [np.ascontiguousarray(Q[:, 2 * a, :3]) for a in range(4)]  # arm configs
        gap = np.full((N, 4), np.sqrt(2.0) * np.pi)
        for a in range(4):
            for b in range(a + 1, 4):
                d = wrap(arm[a] - arm[b])
                dist = np.sqrt(np.einsum("nj,nj->n", d, d))
                np.fmin(gap[:, a], dist, out=gap[:, a])  # fmin: a missing one is no rival
                np.fmin(gap[:, b], dist, out=gap[:, b])
        if cols.size == Q.shape[1]:
            step = np.diff(Q, axis=0)
        else:
            step = Q[1:, cols] - Q[:-1, cols]
        # unwrapped: |Δ| ≥ its wrap, d_self only larger (the shortcut stays a sufficient test)
        d_self = np.sqrt(np.einsum("ncj,ncj->nc", step, step))
        with np.errstate(invalid="ignore"):
            own = 2.0 * d_self < gap[1:, cols >> 1]
        succ[1:] = cols
        todo = np.argwhere(~own)  # (k, 2): sample − 1, column index; NaN cases land here
        if todo.size:
            i = todo[:, 0] + 1
            c = cols[todo[:, 1]]
            for a in range(0, i.size, _CHUNK):
                ii, cc = i[a:a + _CHUNK], c[a:a + _CHUNK]
                d = wrap(_far(Q[ii]) - _far(Q[ii - 1, cc])[:, None, :])  # (k, 8, 6)
                d2 = np.einsum("kbj,kbj->kb", d, d)
                d2[missing[ii]] = np.inf
                best = np.argmin(d2, axis=1)
                ok = np.isfinite(d2[np.arange(ii.size), best]) & ~missing[ii - 1, cc]
                succ[ii, todo[a:a + _CHUNK, 1]] = np.where(ok, best, -1)
        return succ

    @staticmethod
    def _with_changes(c: int, succ: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        N = succ.size
        changes = np.flatnonzero(succ != c)
        nxt = np.full(N + 1, N, dtype=np.int64)
        nxt[changes] = changes
        nxt = np.minimum.accumulate(nxt[::-1])[::-1][:N]
        return succ, nxt

    def follow(self, robot, i0: int, q0: np.ndarray, branch: int, *,
               stop: int | None = None,
               jump_threshold: float = JUMP_THRESHOLD) -> tuple[np.ndarray, np.ndarray, int]:
        """Follow the nearest solution from sample i0 (joints q0, branch label ``branch``)
        up to sample ``stop`` (exclusive; default the end).

        Returns ``(q, labels, end)``: joints (M, 6) rad and branch labels (M,) for samples
        i0 … end−1, where ``end`` is ``stop`` if the path could be followed all the way, else
        the first sample with no solution or a step above ``jump_threshold`` (rad).
        """
        N = self.Q.shape[0]
        stop = N if stop is None else stop
        singular = self.singular
        sing_next = self._singular_next()
        runs_q, runs_lab, runs_step = [], [], []
        i, qi, b = i0, np.asarray(q0, dtype=float), int(branch)
        end = stop
        while True:
            labs, counts = [b], [1]      # the run's labels, as (label, repeat) pairs
            j = i + 1
            failed = False
            if j < stop and singular[i] and not singular[j]:
                b = _nearest(self.Q[j], qi)  # the successor of a recomputed sample
                if b < 0:
                    failed = True
                else:
                    labs.append(b)
                    counts.append(1)
                    j += 1
            while not failed and j < stop:
                # Run of samples whose successor keeps label b, up to a change, a singular
                # sample or the stop.
                succ, nxt = self.successor(b)
                k = min(int(nxt[j]), stop, int(sing_next[j]))
                labs.append(b)
                counts.append(k - j)
                j = k
                if j >= stop or singular[j]:
                    break
                b = int(succ[j])
                if b < 0:
                    failed = True
                    break
                labs.append(b)
                counts.append(1)
                j += 1
            lab_run = np.repeat(np.asarray(labs, dtype=np.int64), counts)
            q_run, step_run = self._path(i, qi, lab_run)
            if runs_q:     # the step from the previous run's last sample to this one
                runs_step.append(np.abs(q_run[0] - runs_q[-1][-1]).max(keepdims=True))
            runs_q.append(q_run)
            runs_lab.append(lab_run)
            runs_step.append(step_run)
            if failed or j >= stop:
                end = j if failed else stop
                break
            # Sample j is at the wrist singularity: recompute it with the previous joints as
            # the IK reference (q4 from them), as `choice` does.
            prev = q_run[-1]
            cands = robot.reachability(self.X[j], q_ref=prev).q[0]
            b = _nearest(cands, prev)
            if b < 0:
                end = j
                break
            i, qi = j, prev + wrap(cands[b] - prev)
        q = np.concatenate(runs_q) if len(runs_q) > 1 else runs_q[0]
        labels = np.concatenate(runs_lab) if len(runs_lab) > 1 else runs_lab[0]
        if q.shape[0] > 1:
            steps = np.concatenate(runs_step) if len(runs_step) > 1 else runs_step[0]
            big = np.flatnonzero(steps > jump_threshold)
            if big.size:
                end = i0 + int(big[0]) + 1
                q, labels = q[:end - i0], labels[:end - i0]
        return q, labels, end

    def _singular_next(self) -> np.ndarray:
        """For each sample, the first singular sample at or after it (N where none)."""
        if "singular_next" not in self._columns:
            N = self.singular.size
            nxt = np.full(N + 1, N, dtype=np.int64)
            idx = np.flatnonzero(self.singular)
            nxt[idx] = idx
            self._columns["singular_next"] = np.minimum.accumulate(nxt[::-1])[::-1][:N]
        return self._columns["singular_next"]

    def _path(self, i0: int, q0: np.ndarray,
              labels: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Joints of the walk i0, i0+1, … with the given labels, unwrapped from q0, (M, 6)
        rad, and each step's largest joint change |Δq|, (M − 1,) rad.

        The walk is g + 2πk: g the gathered solutions (g[0] = q0), k = round((est − g)/2π)
        with est = q0 + the running sum of the wrapped steps. A step s is its own wrap
        but for the turns c = ⌈(s − π)/2π⌉ that `wrap_angle` subtracts, so est − g is
        −2π times the running sum of those turns up to the rounding of the sum (far below
        π), and k is minus that running sum. A step smaller than `_NO_WRAP` has no turn:
        only the (few) larger steps are computed, and k only on the joints they move."""
        M = labels.size
        b = labels[0]
        if labels[-1] == b and (labels == b).all():
            g = self.Q[i0:i0 + M, b].copy()    # a slice: faster than a fancy gather
        else:
            g = self.Q[i0 + np.arange(M), labels]
        g[0] = q0
        if M < 2:
            return g, np.zeros(0)
        step = np.diff(g, axis=0)
        np.abs(step, out=step)
        for j in range(6):      # column by column: reductions over the short axis are slow
            col = step[:, j]
            big = np.flatnonzero(~(col < _NO_WRAP))
            if not big.size:
                continue
            s = g[big + 1, j] - g[big, j]               # the signed steps
            if np.isnan(s).any():                       # the general way
                return self._unwrapped(i0, q0, labels)
            turns = np.ceil((s - np.pi) * (1.0 / TWO_PI))   # as wrap_angle computes them
            k = np.zeros(M)
            k[big + 1] = -turns
            k = np.cumsum(k)
            g[:, j] = g[:, j] + TWO_PI * k
            step[:, j] = np.abs(np.diff(g[:, j]))
        return g, _row_max(step)

    def _unwrapped(self, i0: int, q0: np.ndarray,
                   labels: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """`_path` by its definition (for walks through missing solutions)."""
        g = self.Q[i0 + np.arange(labels.size), labels]
        g[0] = q0
        est = q0 + np.concatenate([np.zeros((1, 6)),
                                   np.cumsum(wrap(np.diff(g, axis=0)), axis=0)])
        q = g + TWO_PI * np.round((est - g) / TWO_PI)
        return q, np.abs(np.diff(q, axis=0)).max(axis=1)


def _row_max(a: np.ndarray) -> np.ndarray:
    """a.max(axis=1) of an (M, 6) array, column by column (NaN propagates the same)."""
    out = a[:, 0].copy()
    for j in range(1, a.shape[1]):
        np.maximum(out, a[:, j], out=out)
    return out


def _far(q: np.ndarray) -> np.ndarray:
    """q with its missing solutions (NaN) at 1e6 rad: never nearest while a real one
    exists."""
    return np.where(np.isnan(q), 1e6, q)


def _nearest(cands: np.ndarray, ref: np.ndarray) -> int:
    """Index of the candidate (8, 6) nearest to ref modulo 2π, or −1 if none exists."""
    d = np.linalg.norm(wrap(cands - ref), axis=-1)
    d = np.where(np.isnan(d), np.inf, d)
    b = int(np.argmin(d))
    return b if np.isfinite(d[b]) else -1


@dataclass(frozen=True, eq=False)
class StartChoice:
    """The branch a path starts on and, for the offline rule, what was scored.

    Attributes:
        branch: the start branch at t0.
        errors: offline only: e_i of Eq. 5.3 per start branch (rad·s; +inf where the
            branch is out of reach at t0 or cannot be followed without a jump), else None.
        paths: the followed joint paths by start branch (offline only; for reuse).
    """

    branch: int
    errors: np.ndarray | None
    paths: dict


def choose_start(robot, times: np.ndarray, tracks: Tracks, q_start: np.ndarray, rule,
                 *, jump_threshold: float = JUMP_THRESHOLD) -> StartChoice:
    """The start branch by ``rule``: ``"offline"`` (least e_i of Eq. 5.3 over the branches
    that can follow the whole path, as `choose_offline`; branch −1 if none can), ``"online"``
    (the solution within limits nearest q_start, else the nearest reachable one, as
    `choose_online`) or a branch number (0…7)."""
    from planner.errors import InputError, UnreachableError

    Q0 = tracks.Q[0]
    reachable = ~np.isnan(Q0[:, 0])
    if isinstance(rule, (int, np.integer)) and not isinstance(rule, bool):
        b = int(rule)
        if not 0 <= b < N_BRANCHES:
            raise InputError("unknown branch", name="branch", value=b,
                             valid=f"0…{N_BRANCHES - 1}, 'offline' or 'online'")
        if not reachable[b]:
            raise UnreachableError(f"branch {b} has no solution at the first pose",
                                   time=float(times[0]), pose=tracks.X[0])
        return StartChoice(branch=b, errors=None, paths={})
    if rule == "online":
        usable = reachable & robot.limits.within(np.where(np.isnan(Q0), 0.0, Q0))
        d = np.linalg.norm(Q0 - q_start, axis=1)
        d = np.where(np.isnan(d), np.inf, d)
        b = int(np.argmin(np.where(usable, d, np.inf))) if usable.any() else int(np.argmin(d))
        return StartChoice(branch=b, errors=None, paths={})
    if rule != "offline":
        raise InputError("unknown branch rule", name="branch", value=rule,
                         valid=f"'offline', 'online' or 0…{N_BRANCHES - 1}")
    cands = np.flatnonzero(reachable)
    tracks.compute_successors(cands)
    errors = np.full(N_BRANCHES, np.inf)
    paths = {}
    N = tracks.Q.shape[0]
    for b in cands:
        q, labels, end = tracks.follow(robot, 0, Q0[b], int(b),
                                       jump_threshold=jump_threshold)
        paths[int(b)] = (q, labels, end)
        if end < N:
            continue
        gap = np.linalg.norm(q - robot.limits.saturate(q), axis=1)
        errors[b] = 0.5 * float(np.sum(0.5 * (gap[1:] + gap[:-1]) * np.diff(times)))
    if not np.isfinite(errors).any():
        return StartChoice(branch=-1, errors=errors, paths=paths)
    return StartChoice(branch=int(np.argmin(errors)), errors=errors, paths=paths)

"""The joints of a palette's transitions (planner.palette.pairs._follow), solved on one
shoulder's branches where that provably gives the same choice: equal to following the
nearest of all 8 analytic solutions at every sample, jumps and unreachable poses included."""

from __future__ import annotations

import numpy as np

from planner import robots
from planner.palette.pairs import _follow
from planner.tolerances import JUMP_THRESHOLD


def follow_all_eight(robot, X, ref, q_prev0, ok, counts, offsets):
    """The reference: the nearest of the 8 solutions within the limits, sample by sample."""
    sol = robot.reachability(X, q_ref=ref)
    cand = np.where((sol.status == 0)[..., None], sol.q, np.nan)
    q = np.full((X.shape[0], 6), np.nan)
    prev, alive = q_prev0.copy(), ok.copy()
    broken = np.zeros(counts.size, dtype=bool)
    for j in range(int(counts.max())):
        rows = np.flatnonzero(alive & (counts > j))
        c = cand[offsets[rows] + j]
        dist = np.max(np.abs(c - prev[rows, None, :]), axis=2)
        dist = np.where(np.isnan(dist), np.inf, dist)
        best = np.argmin(dist, axis=1)
        step = dist[np.arange(rows.size), best]
        chosen = c[np.arange(rows.size), best]
        q[offsets[rows] + j] = chosen
        prev[rows] = chosen
        alive[rows[step > JUMP_THRESHOLD]] = False
        broken[rows[step > JUMP_THRESHOLD]] = True
    return q, broken


def test_following_one_shoulder_equals_following_all_eight():
    robot = robots.load("fanuc_lrmate200ic")
    rng = np.random.default_rng(3)
    P, n = 40, 60
    lo, hi = robot.joint_limits
    start = rng.uniform(np.maximum(lo, -2.5), np.minimum(hi, 2.5), (P, 6))
    end = start + rng.normal(0.0, 0.8, (P, 6))
    s = np.linspace(0.0, 1.0, n)[None, :, None]
    path = start[:, None] + s * (end - start)[:, None]       # (P, n, 6)
    path[:8, n // 2:, 0] += 1.6          # a jump of q1 halfway (beyond π/2: broken)
    path[8:12, n // 2:, 0] += 1.55       # a step just under π/2: on all 8 there
    path[12:16, n // 3:, :3] += 1.2      # wherever the arm lands (often another branch)
    path[16:20, :, 4] *= 0.01            # along the wrist singularity
    counts = np.full(P, n)
    counts[20:24] = [1, 2, 7, 30]        # (the rest of the path is not theirs)
    keep = np.concatenate([np.arange(c) + p * n for p, c in enumerate(counts)])
    X = robot.fk(path.reshape(-1, 6))[keep]
    offsets = np.concatenate([[0], np.cumsum(counts)])
    owner = np.repeat(np.arange(P), counts)
    q_prev0 = start.copy()
    q_prev0[24:28] += 0.3                # the first step not from the first pose
    ok = np.ones(P, dtype=bool)
    ok[28:30] = False
    ref = q_prev0[owner]
    got_q, got_broken = _follow(robot, X, ref, q_prev0, ok, counts, offsets)
    want_q, want_broken = follow_all_eight(robot, X, ref, q_prev0, ok, counts, offsets)
    assert want_broken[:8].all() and not want_broken[8:12].all()
    assert np.array_equal(got_q, want_q, equal_nan=True)
    assert np.array_equal(got_broken, want_broken)


def test_only_the_pairs_that_leave_their_branch_are_walked_sample_by_sample(monkeypatch):
    """The smooth pairs are chosen all at once; the walk sample by sample starts at a
    pair's first step that is not the same branch, provably nearest and under the jump."""
    from planner.palette import pairs

    robot = robots.load("fanuc_lrmate200ic")
    rng = np.random.default_rng(4)
    P, n = 12, 40
    lo, hi = robot.joint_limits
    start = rng.uniform(np.maximum(lo, -2.0), np.minimum(hi, 2.0), (P, 6))
    start[:, 4] = np.where(np.abs(start[:, 4]) < 0.3, 0.6, start[:, 4])
    s = np.linspace(0.0, 1.0, n)[None, :, None]
    path = start[:, None] + s * rng.normal(0.0, 0.05, (P, 1, 6))
    path[:3, 25:, 0] += 1.6              # jumps at sample 25
    counts = np.full(P, n)
    X = robot.fk(path.reshape(-1, 6))
    offsets = np.concatenate([[0], np.cumsum(counts)])
    owner = np.repeat(np.arange(P), counts)
    walked = []
    walk = pairs._walk

    def spy(q, cand, full, nearest, alive, begin, *rest):
        walked.append((np.flatnonzero(alive), begin[alive].copy()))
        return walk(q, cand, full, nearest, alive, begin, *rest)

    monkeypatch.setattr(pairs, "_walk", spy)
    ok = np.ones(P, dtype=bool)
    got_q, got_broken = _follow(robot, X, start[owner], start, ok, counts, offsets)
    want_q, want_broken = follow_all_eight(robot, X, start[owner], start, ok, counts, offsets)
    assert np.array_equal(got_q, want_q, equal_nan=True)
    assert np.array_equal(got_broken, want_broken)
    assert want_broken[:3].all() and not want_broken[3:].any()
    (rows, begin), = walked
    assert list(rows) == [0, 1, 2] and list(begin) == [25, 25, 25]

"""The vectorized branch tracking (planner.robots.mapping.tracking) reproduces the solution choice
of planner.robots.mapping.choice (§5.1.3) — the reference it replaces for speed."""

import functools

import numpy as np
import pytest

from planner import robots
from planner.robots.mapping.choice import choose_offline, choose_online
from planner.robots.mapping.tracking import Tracks, choose_start

DEG = np.pi / 180


@functools.cache
def robot(name):
    return robots.load(name)


def paths():
    t = np.linspace(0.0, 1.0, 301)
    sweep = np.tile([0.0, -0.5, 0.9, 0.3, 0.6, 0.2], (301, 1))
    sweep[:, 0] = (150 + 40 * np.sin(np.pi * t)) * DEG  # J1 beyond its limit (FANUC)
    wrist = np.tile([0.2, 0.3, -0.2, 0.7, 0.0, 0.4], (301, 1))
    wrist[:, 4] = np.linspace(0.5, -0.5, 301)  # crosses q5 = 0 exactly at the middle
    wrist[:, 3] += 0.3 * t
    spin = np.tile([0.3, 0.4, 0.1, -0.2, 1.0, 0.0], (301, 1))
    spin[:, 5] = np.linspace(-350, 350, 301) * DEG  # joint 6 over more than 2π
    spin[:, 3] = np.linspace(-2.0, 2.0, 301)
    rng = np.random.default_rng(3)
    c = rng.uniform(-1, 1, (6, 3))
    smooth = np.stack([c[j, 0] + 0.5 * np.sin(3 * t + c[j, 1]) for j in range(6)], axis=1)
    smooth[:, 4] = 0.8 + 0.3 * np.sin(5 * t)
    return {"j1_sweep": (t, sweep), "wrist_crossing": (t, wrist), "j6_spin": (t, spin),
            "smooth": (t, smooth)}


@pytest.mark.parametrize("path", list(paths()))
@pytest.mark.parametrize("name", ["abb_irb120", "fanuc_lrmate200ic"])
def test_equals_choose_offline_and_online(name, path):
    r = robot(name)
    t, q = paths()[path]
    X = r.fk(q)
    result = r.reachability(X, q_ref=q[0])
    tracks = Tracks.build(X, result.q)
    for rule, reference in (("offline", choose_offline), ("online", choose_online)):
        ref = reference(r, t, X, q_start=q[0])
        choice = choose_start(r, t, tracks, q[0], rule)
        assert choice.branch == ref.start_branch
        if rule == "offline":
            np.testing.assert_allclose(choice.errors, ref.errors, rtol=1e-12, atol=0)
        qq, labels, end = tracks.follow(r, 0, result.q[0, choice.branch], choice.branch)
        assert end == t.size
        np.testing.assert_array_equal(labels, ref.branch)
        np.testing.assert_allclose(qq, ref.q_free, rtol=0, atol=1e-12)


def test_follow_from_the_middle_and_stop_early():
    r = robot("fanuc_lrmate200ic")
    t, q = paths()["smooth"]
    X = r.fk(q)
    result = r.reachability(X, q_ref=q[0])
    tracks = Tracks.build(X, result.q)
    full, labels, _ = tracks.follow(r, 0, result.q[0, 0], 0)
    part, plabels, end = tracks.follow(r, 100, full[100], int(labels[100]), stop=200)
    assert end == 200
    np.testing.assert_allclose(part, full[100:200], atol=1e-12)
    np.testing.assert_array_equal(plabels, labels[100:200])


def test_a_branch_that_leaves_the_workspace_stops_with_its_sample():
    """FANUC front/up branch on a path whose elbow stretches out of reach and back: the
    configuration disappears, so following it must stop (no silent jump)."""
    r = robot("fanuc_lrmate200ic")
    t = np.linspace(0, 1, 201)
    q = np.tile([0.0, 0.6, 0.0, 0.2, 0.7, 0.1], (201, 1))
    X = r.fk(q)
    X[:, 0, 3] += 0.5 * np.sin(np.pi * t)  # pushes the TCP 0.5 m out, beyond the reach
    result = r.reachability(X, q_ref=q[0])
    assert not result.reachable[100].any()
    tracks = Tracks.build(X, result.q)
    _, _, end = tracks.follow(r, 0, result.q[0, 0], 0)
    assert 0 < end < 100


def test_the_walk_unwraps_only_its_large_steps_exactly():
    """`Tracks._path` (the turns of the steps of π or more, on the joints they move) gives
    the same numbers as its definition (every step wrapped and summed, `_unwrapped`): on
    solutions in (−π, π] that cross ±π, jump by several turns, step just below and above
    the shortcut's threshold, and change label, from a start moved by whole turns."""
    from planner.robots.kinematics.ik import wrap_angle
    from planner.robots.mapping.tracking import _NO_WRAP

    rng = np.random.default_rng(16)
    N = 2000
    step = rng.normal(0.0, 0.05, (N, 8, 6))
    step[700, :, 2] = 5 * 2 * np.pi + 0.01           # five whole turns at once
    step[900::10, :, 4] = np.pi - 0.5e-6             # |Δ| just below π, or just above
    step[1100::10, :, 3] = np.pi - 2e-6              # once wrapped (the shortcut's edge)
    step[1300, :, 1] = -np.pi                        # exactly π
    Q = wrap_angle(np.cumsum(step, axis=0))
    d = np.abs(np.diff(Q, axis=0))
    assert ((d > np.pi) & (d < np.pi + 1e-6)).sum() > 10
    assert ((d < np.pi) & (d >= _NO_WRAP)).sum() > 10
    tracks = Tracks.build(np.zeros((N, 4, 4)), Q)
    labels = np.zeros(N, dtype=np.int64)
    labels[500:] = 3
    labels[1500:] = 6
    for lab in (labels, np.full(N, 5, dtype=np.int64)):
        for i0, q0 in ((0, Q[0, lab[0]]), (250, Q[250, lab[250]] + 2 * np.pi)):
            q, steps = tracks._path(i0, q0, lab[i0:])
            ref, ref_steps = tracks._unwrapped(i0, q0, lab[i0:])
            np.testing.assert_array_equal(q, ref)
            np.testing.assert_array_equal(steps, ref_steps)
            np.testing.assert_array_equal(steps, np.abs(np.diff(ref, axis=0)).max(axis=1))


def test_successors_are_the_nearest_solutions_where_two_configurations_cross():
    """`Tracks._successors` (its shortcut: a solution is its own successor when its step is
    below half the distance to every other solution) gives, for every solution of every
    sample, the nearest solution of the next sample modulo 2π: on solutions with the
    structure of the closed form (wrist partners (q4 + π, −q5, q6 + π), two arm
    configurations that cross each other, joints crossing ±π) and steps of 0.02 rad."""
    from planner.robots.kinematics.ik import wrap_angle

    rng = np.random.default_rng(5)
    N = 3000
    t = np.linspace(-1.0, 1.0, N)[:, None]
    arm = np.cumsum(rng.normal(0.0, 0.02, (N, 4, 3)), axis=0) + rng.uniform(-3, 3, (4, 3))
    wrist = np.cumsum(rng.normal(0.0, 0.02, (N, 4, 3)), axis=0) + rng.uniform(-3, 3, (4, 3))
    wrist[..., 1] = 0.6 + 0.3 * np.sin(np.arange(N) / 200.0)[:, None]  # away from q5 = 0
    # Arm configuration 1 crosses configuration 0 (arm and wrist), each with its own steps.
    arm[:, 1] = arm[:, 0] + 0.05 * t * np.array([1.0, -0.6, 0.4]) \
        + np.cumsum(rng.normal(0.0, 0.01, (N, 3)), axis=0) * np.abs(t)
    wrist[:, 1] = wrist[:, 0] + 0.05 * t * np.array([0.5, 0.3, -0.8])
    Q = np.empty((N, 8, 6))
    Q[:, 0::2, :3] = Q[:, 1::2, :3] = arm
    Q[:, 0::2, 3:] = wrist
    Q[:, 1::2, 3:] = wrist * np.array([1.0, -1.0, 1.0]) + np.array([np.pi, 0.0, np.pi])
    Q = wrap_angle(Q)
    Q[1200:1300, 6] = np.nan                          # a configuration out of reach
    succ = Tracks.build(np.zeros((N, 4, 4)), Q)._successors(np.arange(8))
    d = wrap_angle(np.where(np.isnan(Q), 1e6, Q)[1:, None] - Q[:-1, :, None])  # (N-1, c, b)
    d2 = np.einsum("ncbj,ncbj->ncb", d, d)
    d2[np.broadcast_to(np.isnan(Q[1:, None, :, 0]), d2.shape)] = np.inf
    expected = np.argmin(d2, axis=2)
    gone = np.isnan(Q[:-1, :, 0]) | ~np.isfinite(d2.min(axis=2))
    expected[gone] = -1
    assert ((expected != np.arange(8)) & ~gone).sum() > 20    # the crossing swaps them
    np.testing.assert_array_equal(succ[1:], expected)

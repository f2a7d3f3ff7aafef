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

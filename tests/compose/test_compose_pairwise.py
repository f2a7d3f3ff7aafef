"""Method 'pairwise' (planner.compose.pairwise): 'assembly' with each optimized
transition's duration minimizing Eq. 4.2 on that transition alone, so that a transition
depends on its two items only (what a palette stores)."""

from __future__ import annotations

from functools import cache
from pathlib import Path

import numpy as np
import pytest

from planner.compose import Item, Placement, compose, expand_text
from planner.compose.compose import _pair_states, _pair_terms
from planner.compose.criterion import Factored, transition_criterion
from planner.compose.pairwise import (
    item_ends,
    optimize_pairs,
    pair_criterion,
    pair_terms,
)
from planner.compose.problem import build_problem
from planner.errors import InputError
from planner.primitives import load_library

ROOT = Path(__file__).resolve().parents[2]


@cache
def letters():
    return load_library(ROOT / "examples" / "libraries" / "scripts")


def text_items(text="hey you"):
    return expand_text(text, letters(), height=0.05)


def reference(k, terms, xa, xb, normal, tau):
    """Φ and dΦ/dτ of transition k by planner.compose.criterion on the pair alone."""
    if terms.lift[k] > 0:
        up = terms.lift[k] * normal[k]
        pts = np.vstack([xa[k, 0], xa[k, 0] + up, xb[k, 0] + up, xb[k, 0]])
        h = np.array([terms.lift_h[k], tau, terms.lift_h[k]])
        seg = np.array([1])
    else:
        pts = np.vstack([xa[k, 0], xb[k, 0]])
        h = np.array([tau])
        seg = np.array([0])
    fac = Factored(h, pts, (xa[k, 1], xa[k, 2]), (xb[k, 1], xb[k, 2]))
    interior = seg[0] > 0
    phi, _, grad = transition_criterion(fac, seg, terms.vbar[k:k + 1],
                                        terms.norm2[k:k + 1], np.array([0.98]),
                                        gradient=interior)
    return phi, (None if grad is None else float(grad[0]))


def test_the_pair_criterion_is_the_composition_criterion_on_the_pair_and_is_minimized():
    p = build_problem(text_items(), method="pairwise")
    rows = p.active
    xa, xb, normal = _pair_states(p, rows)
    terms = _pair_terms(p, rows)
    alpha = np.full(rows.size, 0.98)
    tau = optimize_pairs(terms, xa, xb, normal, alpha)
    lifted = 0
    for k in range(rows.size):
        for t in (tau[k], 1.7 * tau[k], 0.6 * tau[k]):
            phi, _ = pair_criterion(np.array([t]), xa[k:k + 1], xb[k:k + 1],
                                    terms.lift[k:k + 1], terms.lift_h[k:k + 1],
                                    normal[k:k + 1], terms.vbar[k:k + 1],
                                    terms.norm2[k:k + 1], alpha[k:k + 1])
            assert phi[0] == pytest.approx(reference(k, terms, xa, xb, normal, t)[0],
                                           rel=1e-12, abs=1e-15)
        if terms.lift[k] > 0:
            lifted += 1
            _, grad = reference(k, terms, xa, xb, normal, tau[k])
            lo = max(terms.approximated[k] / 100, terms.minimum[k])
            assert abs(grad) < 1e-9 or (tau[k] == pytest.approx(lo) and grad > 0)
        # a minimum: the neighbours on either side are no better
        for f in (1 - 1e-4, 1 + 1e-4):
            here = pair_criterion(np.array([tau[k], tau[k] * f]), *[
                np.repeat(x[k:k + 1], 2, axis=0) for x in (xa, xb, terms.lift,
                                                           terms.lift_h, normal,
                                                           terms.vbar, terms.norm2,
                                                           alpha)])[0]
            assert here[0] <= here[1] + 1e-15
    assert lifted >= 2


def test_a_transition_depends_on_its_two_items_only():
    items = text_items("hey you")
    c1 = compose(items, method="pairwise")
    c2 = compose([items[4], items[2], items[3], items[0]], method="pairwise")
    # The transition e→y (items 1→2 of the first) equals the same pair in the other show
    a = compose(items[1:3], method="pairwise").transition_durations[0]
    assert c1.transition_durations[1] == pytest.approx(a, rel=1e-13)
    b = compose([items[2], items[3]], method="pairwise").transition_durations[0]
    assert c2.transition_durations[1] == pytest.approx(b, rel=1e-13)
    # and the vectorized pair terms a palette computes are the composition's
    p = build_problem(items, method="pairwise")
    from planner.compose.assemble import own_trajectory, place

    placed = [place(it) for it in items]
    for q in placed:
        q.trajectory = own_trajectory(q)
    ends = item_ends(placed)
    t = pair_terms(ends, np.arange(len(items) - 1), np.arange(1, len(items)))
    np.testing.assert_allclose(t.approximated, p.approximated, rtol=1e-13)
    np.testing.assert_allclose(t.minimum, p.minimum, rtol=1e-13)
    np.testing.assert_allclose(t.vbar, p.mean_velocity, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(t.lift, p.lifts, rtol=1e-13)
    np.testing.assert_allclose(t.lift_h, p.lift_durations, rtol=1e-13)
    np.testing.assert_allclose(t.norm2, p.jv_scale, rtol=1e-12)
    assert list(np.where(t.join, "join", np.where(t.lift > 0, "lift", "segment"))) == \
        list(p.shapes)


def test_given_durations_give_the_same_composition_and_are_checked():
    items = text_items("hey")
    c = compose(items, method="pairwise")
    p = build_problem(items, method="pairwise")
    tau = c.transition_durations - 2 * np.asarray(p.lift_durations) * (
        np.asarray(p.lifts) > 0)
    g = compose(items, method="pairwise", durations=tau)
    np.testing.assert_allclose(g.via_times, c.via_times, rtol=0, atol=1e-12)
    np.testing.assert_allclose(g.via_points, c.via_points, rtol=0, atol=1e-15)
    with pytest.raises(InputError, match="pairwise"):
        compose(items, method="optimized", durations=tau)
    with pytest.raises(InputError, match="one positive duration"):
        compose(items, method="pairwise", durations=tau[:-1])


def test_pairwise_refuses_variability():
    from planner.compose import Variability

    line = text_items("e")[0].primitive
    items = [Item(primitive=line), Item(primitive=line, placement=Placement(
        translation=[0.05, 0, 0]))]
    with pytest.raises(InputError, match="variability"):
        compose(items, method="pairwise", variability=Variability(points=1e-3), seed=1)


def _ends(text="hey you"):
    from planner.compose.assemble import own_trajectory, place

    placed = [place(it) for it in text_items(text)]
    for q in placed:
        q.trajectory = own_trajectory(q)
    return item_ends(placed)


def _all_pairs(ends, contact):
    """Every ordered pair of items that moves: lifts (contact inferred, between
    letters) or one segment (contact)."""
    K = ends.exit.shape[0]
    a, b = (x.ravel() for x in np.meshgrid(np.arange(K), np.arange(K), indexing="ij"))
    terms = pair_terms(ends, a, b, contact=np.full(a.size, contact))
    keep = ~terms.join & ~terms.still
    a, b = a[keep], b[keep]
    terms = pair_terms(ends, a, b, contact=np.full(a.size, contact))
    return terms, ends.exit[a], ends.entry[b], ends.normal[b]


@pytest.mark.parametrize("contact", [-1, 1])
def test_the_closed_form_search_criterion_is_pair_criterion_and_its_derivative(contact):
    from planner.compose.pairwise import _STEP, _Criterion

    terms, xa, xb, normal = _all_pairs(_ends(), contact)
    lifted = terms.lift > 0
    assert lifted.mean() > 0.5 if contact < 0 else not lifted.any()
    P = terms.gap.size
    alpha = np.linspace(0.5, 0.99, P)
    args = (xa, xb, terms.lift, terms.lift_h, normal, terms.vbar, terms.norm2, alpha)
    crit = _Criterion(*args)
    rng = np.random.default_rng(3)
    u = np.log(terms.approximated) + rng.uniform(-np.log(100), np.log(100), P)
    phi, grad = crit(u, np.arange(P))
    ref, _ = pair_criterion(np.exp(u), *args)
    cplx, _ = pair_criterion(np.exp(u + 1j * _STEP), *args)
    np.testing.assert_allclose(phi, ref, rtol=1e-11)
    np.testing.assert_allclose(grad, cplx.imag / _STEP, rtol=1e-8, atol=1e-9)
    # a subset in another order gives the same values
    idx = rng.permutation(P)[:P // 2]
    sub = crit(u[idx], idx)
    np.testing.assert_array_equal(sub[0], phi[idx])
    np.testing.assert_array_equal(sub[1], grad[idx])
    # d²Φ/du² (the Newton steps'): the derivative of dΦ/du (central differences)
    _, same, curv = crit(u, np.arange(P), curvature=True)
    np.testing.assert_array_equal(same, grad)
    e = 1e-5
    fd = (crit(u + e, np.arange(P))[1] - crit(u - e, np.arange(P))[1]) / (2 * e)
    np.testing.assert_allclose(curv, fd, rtol=1e-7, atol=1e-9 * np.max(np.abs(fd)))


@pytest.mark.parametrize("contact", [-1, 1])
def test_optimized_pair_durations_are_the_roots_scipy_finds(contact):
    from scipy.optimize import brentq

    from planner.compose.pairwise import _STEP, OPTIMIZED_RANGE

    terms, xa, xb, normal = _all_pairs(_ends("hey"), contact)
    P = terms.gap.size
    alpha = np.full(P, 0.98)
    tau = optimize_pairs(terms, xa, xb, normal, alpha)
    inside = 0
    for k in range(P):
        args = [x[k:k + 1] for x in (xa, xb, terms.lift, terms.lift_h, normal, terms.vbar,
                                     terms.norm2, alpha)]

        def grad(u, args=args):
            """dΦ/du of pair k by the complex step of pair_criterion."""
            return pair_criterion(np.exp(np.array([u + 1j * _STEP])), *args)[0][0].imag / _STEP

        lo = max(np.log(terms.approximated[k] / OPTIMIZED_RANGE), np.log(terms.minimum[k]))
        hi = np.log(terms.approximated[k] * OPTIMIZED_RANGE)
        u = np.log(tau[k])
        if u <= lo + 1e-15:
            assert grad(lo) >= 0
            continue
        if u >= hi - 1e-15:
            assert grad(hi) <= 0
            continue
        inside += 1
        a, b = max(lo, u - 1e-3), min(hi, u + 1e-3)
        assert grad(a) < 0 < grad(b)
        root = brentq(grad, a, b, xtol=1e-15, rtol=1e-15)
        assert u == pytest.approx(root, rel=1e-12, abs=1e-13)
    assert inside >= P // 2


def _evaluate_one(z, h, breaks, t):
    """One MJTF (states z (n, 3, 3), durations h (n−1,), breaks (n,)) at times t: the
    per-bridge evaluation the flat one replaced."""
    from planner.mj import basis

    seg = np.clip(np.searchsorted(breaks, t, side="right") - 1, 0, h.size - 1)
    hs = h[seg][:, None]
    s = ((t - breaks[seg]) / h[seg])[:, None]
    a, b = z[seg], z[seg + 1]
    y = np.stack([a[:, 0], hs * a[:, 1], hs * hs * a[:, 2], b[:, 0], hs * b[:, 1],
                  hs * hs * b[:, 2]], axis=1)
    c = np.einsum("ij,mjd->mid", basis.HERMITE, y)
    powers = s ** np.arange(6)[None]
    dpow = np.zeros_like(powers)
    dpow[:, 1:] = np.arange(1, 6) * s ** np.arange(5)[None]
    ddpow = np.zeros_like(powers)
    ddpow[:, 2:] = np.arange(2, 6) * np.arange(1, 5) * s ** np.arange(4)[None]
    return (np.einsum("mi,mid->md", powers, c), np.einsum("mi,mid->md", dpow, c) / hs,
            np.einsum("mi,mid->md", ddpow, c) / hs**2)


def test_bridge_samples_are_each_bridge_evaluated_on_its_own():
    from planner.compose.pairwise import bridge_samples, bridges_by_shape, sample_bridges

    ends = _ends("hey")
    t1, xa1, xb1, n1 = _all_pairs(ends, -1)
    t2, xa2, xb2, n2 = _all_pairs(ends, 1)
    # lifts, one-segment bridges and a join (an item to itself) mixed
    terms = type(t1)(**{f: np.concatenate([getattr(t1, f), getattr(t2, f)])
                        for f in t1.__dataclass_fields__})
    xa, xb, normal = np.concatenate([xa1, xa2]), np.concatenate([xb1, xb2]), \
        np.concatenate([n1, n2])
    order = np.random.default_rng(5).permutation(terms.gap.size)
    terms = type(terms)(**{f: getattr(terms, f)[order] for f in terms.__dataclass_fields__})
    xa, xb, normal = xa[order], xb[order], normal[order]
    terms = type(terms)(**{f: getattr(terms, f).copy() for f in terms.__dataclass_fields__})
    terms.join[3] = True                     # a join: one sample, the exit state
    tau = optimize_pairs(terms, xa, xb, normal, np.full(terms.gap.size, 0.98))
    counts, t, x, v, acc = bridge_samples(tau, terms, xa, xb, normal, 0.01)
    offsets = np.concatenate([[0], np.cumsum(counts)])
    assert counts[3] == 1 and t[offsets[3]] == 0.0
    np.testing.assert_array_equal(np.stack([x, v, acc])[:, offsets[3]], xa[3])
    for rows, h, z in bridges_by_shape(tau, terms, xa, xb, normal):
        for j, p in enumerate(rows):
            breaks = np.r_[0.0, np.cumsum(h[j])]
            m = int(np.ceil(breaks[-1] / 0.01 - 1e-9))
            tt = np.minimum(np.arange(m + 1) * 0.01, breaks[-1])
            span = slice(offsets[p], offsets[p + 1])
            np.testing.assert_array_equal(t[span], tt)
            for got, want in zip((x[span], v[span], acc[span]),
                                 _evaluate_one(z[j], h[j], breaks, tt), strict=True):
                np.testing.assert_array_equal(got, want)
    listed = sample_bridges(tau, terms, xa, xb, normal, 0.01)
    for p in (0, 3, terms.gap.size - 1):
        for got, want in zip(listed[p], (t, x, v, acc), strict=True):
            np.testing.assert_array_equal(got, want[offsets[p]:offsets[p + 1]])

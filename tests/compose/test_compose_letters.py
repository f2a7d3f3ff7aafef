"""Composing the real letter library (examples/libraries/scripts): joins where cursive
letters touch, pen lifts across gaps, the pen never below the sheet by more than the
letters' own band, and the method ranking of §4.4."""

from __future__ import annotations

from functools import cache
from pathlib import Path

import numpy as np
import pytest

from planner.compose import METHODS, compose, expand_text
from planner.primitives import load_library

ROOT = Path(__file__).resolve().parents[2]
#: The letters' stated band for pen-down segments, fractions of the lift (planner.letters).
BAND = (-0.07, 0.11)
SAMPLES = 80  # per segment


@cache
def letters():
    return load_library(ROOT / "examples" / "libraries" / "scripts")


@cache
def composed(text, method):
    return compose(expand_text(text, letters(), height=0.05), method=method)


def segment_samples(c, s):
    t = np.linspace(c.via_times[s], c.via_times[s + 1], SAMPLES)
    return c.trajectory.eval(t)


def test_hey_joins_where_letters_touch_and_lifts_into_e():
    c = composed("hey", "optimized")
    # h ends on the join stroke e does not start with (e starts inside its box): lift;
    # e ends where y starts: one via point.
    assert [t.shape for t in c.transitions] == ["lift", "join"]
    assert c.transitions[0].lift == pytest.approx(0.005 * 0.05 / 0.04)
    assert np.count_nonzero(c.segment_kind == "transition") == 3


@pytest.mark.parametrize("text", ["a b", "hey"])
@pytest.mark.parametrize("method", METHODS)
def test_pen_lifts_clear_the_sheet_and_strokes_stay_in_the_band(text, method):
    c = composed(text, method)
    lifted = [t for t in c.transitions if t.shape == "lift"]
    assert lifted and all(not t.mode == "join" for t in lifted)
    lift = lifted[0].lift
    off = np.flatnonzero(~c.contact & (c.segment_kind == "transition"))
    assert off.size == 3 * len(lifted)
    for s in off:
        z = segment_samples(c, s)[:, 2]
        raised = c.via_points[s:s + 2, 2] > 0.5 * lift
        if raised.all():  # across: away from the ends of the transition
            assert np.min(z) >= 0.75 * lift
        else:  # up or down: never through the sheet
            assert np.min(z) >= BAND[0] * lift
    down = np.vstack([segment_samples(c, s) for s in np.flatnonzero(c.contact)])
    assert BAND[0] * lift <= np.min(down[:, 2]) and np.max(down[:, 2]) <= BAND[1] * lift


@pytest.mark.parametrize("method", ["assembly", "approximated", "optimized"])
def test_pen_leaves_and_lands_without_dragging(method):
    # In-plane travel while the pen is within 5 % of the lift of the sheet, on the lifts
    # between letters: short against the 1 mm touch-down segments. (The letters' own
    # lifts, timed by the letters module, travel up to 1.6 mm.)
    c = composed("hey", method)
    lift = c.transitions[0].lift
    for s in np.flatnonzero(~c.contact & (c.segment_kind == "transition")):
        x = segment_samples(c, s)
        low = x[:, 2] < 0.05 * lift
        step = np.linalg.norm(np.diff(x[:, :2], axis=0), axis=1)
        assert np.sum(step[low[1:] & low[:-1]]) <= 0.5e-3


@pytest.mark.parametrize("method", METHODS)
def test_a_long_text_never_dips_below_the_letters_band(method):
    c = composed("the quick brown fox", method)
    lift = max(t.lift for t in c.transitions)
    t = np.linspace(0.0, c.duration, 40_000)
    assert np.min(c.trajectory.eval(t)[:, 2]) >= BAND[0] * lift


@pytest.mark.parametrize("text", ["hey", "a b", "the quick brown fox"])
def test_method_ranking_on_letters(text):
    # §4.4: assembly above approximated (MJTF is optimal through the same via times),
    # optimized between assembly and MJTO.
    jerk = {m: composed(text, m).jerk_cost for m in METHODS}
    assert jerk["assembly"] >= jerk["approximated"]
    assert jerk["assembly"] >= jerk["optimized"] >= jerk["mjto"]


@pytest.mark.parametrize("method", ["approximated", "optimized"])
def test_no_transition_is_shorter_than_its_minimum(method):
    c = composed("the quick brown fox", method)
    for t, d in zip(c.transitions, c.transition_durations, strict=True):
        if t.shape != "join":
            assert d >= max(t.minimum, 0.01) * (1 - 1e-12)
    h = np.diff(c.via_times)[c.segment_kind == "transition"]
    assert np.min(h) >= 0.01 * (1 - 1e-12)


def criterion(c, alphas):
    """Φ of Eq. 4.2 of a composition: α J_V + (1 − α) τ over its transitions, τ the
    segment whose duration is solved for (the glide of a lift)."""
    h = np.diff(c.via_times)[c.segment_kind == "transition"]
    taus, pos = [], 0
    for t in c.transitions:
        if t.shape == "join":
            taus.append(0.0)
            continue
        width = 3 if t.shape == "lift" else 1
        taus.append(h[pos + width // 2])
        pos += width
    jv = np.array([t.jv for t in c.transitions])
    keep = np.array([t.shape != "join" for t in c.transitions])
    return float(np.sum((alphas * jv + (1 - alphas) * np.array(taus))[keep]))


def test_optimized_lifts_are_a_stationary_point_of_the_criterion():
    # The joint Newton solve over a show with joins and lifts: fixing the transitions at
    # the optimized durations reproduces Φ, and every 0.2 % move of one raises it.
    from planner.compose import Item, Transition

    items = expand_text("hey ab", letters(), height=0.05)
    c = compose(items, method="optimized")
    alphas = np.array([it.transition.alpha for it in items[1:]])
    assert {"lift", "join"} <= {t.shape for t in c.transitions}
    assert criterion(c, alphas) == pytest.approx(c.info["criterion"], rel=1e-10)

    def phi(durations):
        fixed = [items[0]] + [
            it if d == 0 else Item(
                primitive=it.primitive, placement=it.placement, label=it.label,
                transition=Transition(mode="fixed", duration=d, lift=it.transition.lift,
                                      contact=it.transition.contact))
            for it, d in zip(items[1:], durations, strict=True)]
        return criterion(compose(fixed, method="approximated"), alphas)

    tau = c.transition_durations
    best = phi(tau)
    assert best == pytest.approx(c.info["criterion"], rel=1e-10)
    for k in np.flatnonzero(tau > 0):
        for sign in (-1, 1):
            moved = tau.copy()
            moved[k] *= 1 + sign * 2e-3
            assert phi(moved) > best

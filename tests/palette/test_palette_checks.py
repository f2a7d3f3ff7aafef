"""The checks of a palette's pairs (planner.palette.pairs, in this process): a limit or a
collision on a transition makes that pair infeasible with its reason, not the others; an
item that does not map makes its pairs infeasible."""

from __future__ import annotations

import numpy as np
from _palettelib import ITEMS, palette_text

from planner.palette.pairs import run_chunk
from planner.palette.prepare import prepare
from planner.show import load_show


def all_pairs(text, tmp_path):
    path = tmp_path / "palette.yaml"
    path.write_text(text, encoding="utf-8")
    _, data, ctx, _ = prepare(load_show(path))
    K = len(data)
    a, b = np.repeat(np.arange(K), K), np.tile(np.arange(K), K)
    return data, run_chunk((ctx, a, b))


def test_a_transition_past_the_tcp_acceleration_limit_is_infeasible(tmp_path):
    # 0.37 g: above every item's own peak (at most 0.36 g), below some transitions'
    limit = 0.37 * 9.80665
    text = palette_text().replace("outputs:", f"limits: {{tcp_acceleration: {limit}}}\n"
                                              "outputs:")
    data, r = all_pairs(text, tmp_path)
    assert all(d.feasible for d in data)
    ratio = r.peak[:, 3]
    over = ratio > 1 + 1e-9
    assert over.any() and (~over).any()
    assert not r.feasible[over].any() and r.feasible[~over].all()
    assert all(why == "limits: tcp_acceleration" for why in r.reason[over])


def test_a_transition_through_a_box_collides_and_the_others_do_not(tmp_path):
    items = [("h", "h", (0.05, 0.14)), ("o", "o", (0.20, 0.02))]
    post = ("    - {name: post, size: [0.02, 0.02, 0.1], "
            "translation: [0.135, 0.095, 0.05]}\n")
    text = palette_text(items).replace("  contact_allowed:", post + "  contact_allowed:")
    data, r = all_pairs(text, tmp_path)
    assert all(d.feasible for d in data)
    collide = {(int(a), int(b)) for a, b, ok in zip(r.a, r.b, r.feasible, strict=True)
               if not ok}
    assert collide == {(0, 1), (1, 0)}, r.reason
    assert all(why.startswith("collision at ") for why in r.reason[~r.feasible])
    assert np.all(r.clearance[r.feasible] > 0)


def test_an_item_out_of_reach_makes_its_pairs_infeasible(tmp_path):
    items = [*ITEMS[:2], ("far", "o", (1.5, 0.05))]
    data, r = all_pairs(palette_text(items), tmp_path)
    assert [d.feasible for d in data] == [True, True, False]
    assert data[2].reason.startswith("mapping:")
    bad = (r.a == 2) | (r.b == 2)
    assert not r.feasible[bad].any() and r.feasible[~bad].all()
    assert set(r.reason[bad]) == {"item A is infeasible", "item B is infeasible"}


def test_the_peaks_and_margins_are_each_pairs_sample_extremes(tmp_path):
    path = tmp_path / "palette.yaml"
    path.write_text(palette_text(), encoding="utf-8")
    _, data, ctx, _ = prepare(load_show(path))
    K = len(data)
    a, b = np.repeat(np.arange(K), K), np.tile(np.arange(K), K)
    r = run_chunk((ctx, a, b))
    lim = ctx.limits
    assert r.feasible.all() and lim.velocity is not None and lim.lower is not None
    for p in range(a.size):
        span = slice(r.offsets[p], r.offsets[p + 1])
        q, qd, qdd = r.q[span], r.qd[span], r.qdd[span]
        assert r.peak[p, 0] == np.max(np.abs(qd) / lim.velocity)
        assert r.peak[p, 1] == np.max(np.abs(qdd) / lim.acceleration)
        margin = np.min(np.minimum(q - lim.lower, lim.upper - q))
        for c in lim.coupled:
            v = c.value(q)
            margin = min(margin, np.min(np.minimum(v - c.lower, c.upper - v)))
        assert r.margin[p] == margin
        assert 0 < r.margin[p] and 0 < r.peak[p, 0] < 1


def test_a_palette_sampled_coarser_than_the_collision_step_is_refused(tmp_path):
    """The pairs are checked at their samples: a step above the build's collision step
    (10 ms) could let a graze the build would see pass between them."""
    import pytest

    from planner.errors import InputError

    path = tmp_path / "palette.yaml"
    path.write_text(palette_text().replace("outputs: {step: 0.01}", "outputs: {step: 0.02}"),
                    encoding="utf-8")
    with pytest.raises(InputError, match=r"outputs\.step") as err:
        prepare(load_show(path))
    assert "0.02" in str(err.value) and "palette.yaml" in str(err.value)

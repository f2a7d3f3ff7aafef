"""The lower bounds of the palette's collision check (planner.palette.clearance): never
above Drake's signed distances, equal to them where the closest feature of a cell box is
a face, and a transition whose samples reach into a box is still refused."""

from __future__ import annotations

import numpy as np
import pytest
from _palettelib import ITEMS, palette_text

from planner.palette.pairs import Distances, _bounds, _setup, run_chunk
from planner.palette.prepare import prepare
from planner.show import load_show


@pytest.fixture(scope="module")
def palette(tmp_path_factory):
    path = tmp_path_factory.mktemp("clearance") / "palette.yaml"
    path.write_text(palette_text(), encoding="utf-8")
    _, _, ctx, _ = prepare(load_show(path))
    robot, kin, scene, radius, dist = _setup(ctx)
    cell, grid = _bounds(ctx)
    far = Distances(scene, ctx.contact_allowed, 2.0)     # beyond every pair's distance
    return ctx, kin, scene, dist, cell, grid, far


def _configurations(ctx, n=150, seed=3):
    rng = np.random.default_rng(seed)
    ends = np.concatenate([ctx.q_exit, ctx.q_entry])
    near = ends[rng.integers(0, ends.shape[0], n)] + rng.normal(0, 0.15, (n, 6))
    return np.concatenate([ends, near, rng.uniform(-2.5, 2.5, (n, 6))])


def _below(bound, truth, reach):
    """Each bound at most the distance; inf (none within the reach) only beyond it."""
    finite = np.isfinite(bound)
    assert np.all(bound[finite] <= truth[finite])
    assert np.all(truth[~finite] >= reach)


def test_the_cell_bounds_never_exceed_drakes_distances(palette):
    ctx, kin, scene, dist, cell, grid, far = palette
    q = _configurations(ctx)
    bound = cell(q)
    truth = far(q)
    assert len(cell.groups) >= 5 and ("tcp", 0, 6) in [dist.groups[k] for k in cell.groups]
    for k in cell.groups:
        _below(bound[:, k], truth[:, k], dist.reach)
    for k, value in cell.constant.items():
        assert np.allclose(truth[:, k], value, atol=1e-12)
    # bounds not refined past ``enough`` are still bounds, alone or among others
    for enough in (0.0, 0.00093):
        for rows in (slice(0, 8), *[slice(i, i + 1) for i in range(8)]):
            bound = cell(q[rows], np.full(q[rows].shape[0], enough))
            for k in cell.groups:
                _below(bound[:, k], truth[rows, k], dist.reach)


def test_the_cell_bounds_equal_drakes_where_the_closest_feature_is_a_face(palette):
    """At the items' ends the pen stands on the sheet above the table's top face (the
    tool against the table: ~1 mm): the bound is the distance itself."""
    ctx, kin, scene, dist, cell, grid, far = palette
    q = np.concatenate([ctx.q_exit, ctx.q_entry])
    tcp = [k for k in cell.groups if dist.groups[k][0] == "tcp"][0]
    bound = cell(q)[:, tcp]
    truth = far(q)[:, tcp]
    assert np.all(truth < 0.005)
    assert np.allclose(bound, truth, atol=1e-8)


def test_the_self_grid_bounds_never_exceed_drakes_distances(palette):
    ctx, kin, scene, dist, cell, grid, far = palette
    q = _configurations(ctx, n=60, seed=5)
    bound = grid(q)
    truth = far(q)
    assert grid.groups and not set(grid.groups) & set(cell.groups)
    for g in grid.groups:
        known = bound[:, g] > -np.inf
        assert known.mean() > 0.5
        _below(bound[known, g], truth[known, g], dist.reach)
    # over boxes of joints: a bound for every q of the box
    lo, hi = q[:20] - 0.01, q[:20] + 0.01
    boxed = grid(lo, None, hi)
    rng = np.random.default_rng(0)
    inside = lo + (hi - lo) * rng.uniform(size=lo.shape)
    truth = far(inside)
    for g in grid.groups:
        known = boxed[:, g] > -np.inf
        _below(boxed[known, g], truth[known, g], dist.reach)


def test_the_stored_clearance_is_a_lower_bound_of_every_samples(palette):
    ctx, kin, scene, dist, cell, grid, far = palette
    K = ctx.q_exit.shape[0]
    a, b = np.repeat(np.arange(K), K), np.tile(np.arange(K), K)
    r = run_chunk((ctx, a, b))
    assert r.feasible.sum() >= K * (K - 1) // 2
    for p in np.flatnonzero(r.feasible):
        qs = r.q[r.offsets[p]:r.offsets[p + 1]]
        smallest = dist(qs).min()
        assert 0 <= r.clearance[p] <= smallest + 1e-12   # (the ends: the items' joints)


@pytest.mark.parametrize("height", [0.036, 0.05])
def test_a_transition_whose_samples_reach_into_a_bar_is_refused(tmp_path, height):
    """A bar across the sheet between two letters, which the pen's lift from h to o
    crosses ~4 cm high: at 3.6 cm it clears it (a few mm, closer than any bound but the
    exact ones), at 5 cm some samples reach into it: refused (Drake measures the samples
    whose bound is negative), the other way round (elsewhere) not."""
    items = [ITEMS[0], ("o", "o", (0.20, 0.10))]
    bar = (f"    - {{name: bar, size: [0.01, 0.3, {height}], "
           f"translation: [0.145, 0.105, {height / 2}]}}\n")
    text = palette_text(items).replace("  contact_allowed:", bar + "  contact_allowed:")
    path = tmp_path / "palette.yaml"
    path.write_text(text, encoding="utf-8")
    _, data, ctx, _ = prepare(load_show(path))
    assert all(d.feasible for d in data)
    r = run_chunk((ctx, np.array([0, 1]), np.array([1, 0])))
    dist = _setup(ctx)[4]
    smallest = [dist(r.q[r.offsets[p]:r.offsets[p + 1]]).min() for p in range(2)]
    assert list(r.feasible) == [height < 0.04, True]
    assert [s >= 0 for s in smallest] == list(r.feasible)
    if height > 0.04:
        assert r.reason[0].startswith("collision at ")
    assert np.all(r.clearance[r.feasible] <= np.array(smallest)[r.feasible] + 1e-12)


def test_the_results_do_not_depend_on_the_chunk_or_the_cells_measured_before(tmp_path):
    """The grid's cells are fixed and measured at their centres alone; the one cell over
    a chunk only proves bounds a pair's smallest clearance does not depend on. Without
    the table the items' ends are clearest from the wrist's own pairs (6 mm): the grid's
    bounds are the pairs' smallest."""
    from planner.palette import pairs

    text = palette_text().replace(
        "  boxes:\n    - {name: table, size: [0.8, 0.6, 0.02], translation: [0.1485, 0.105, "
        "-0.011]}\n", "").replace("[[tool, sheet], [sheet, table]]", "[[tool, sheet]]")
    assert "table" not in text
    path = tmp_path / "palette.yaml"
    path.write_text(text, encoding="utf-8")
    _, _, ctx, _ = prepare(load_show(path))
    K = ctx.q_exit.shape[0]
    a, b = np.repeat(np.arange(K), K), np.tile(np.arange(K), K)
    whole = run_chunk((ctx, a, b))
    pairs._BOUNDS.clear()
    for p in reversed(range(a.size)):
        one = run_chunk((ctx, a[p:p + 1], b[p:p + 1]))
        assert one.feasible[0] == whole.feasible[p] and one.reason[0] == whole.reason[p]
        assert one.clearance[0] == pytest.approx(whole.clearance[p], rel=0, abs=1e-12)
    ends = np.minimum(ctx.exit_clear[a].min(axis=1), ctx.entry_clear[b].min(axis=1))
    assert np.any(whole.clearance[whole.feasible] < ends[whole.feasible])

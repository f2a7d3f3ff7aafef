"""The collision distances of the palette's pairs (planner.palette.pairs.Distances): the
allowed pairs are filtered out of its own queries, and its group minima equal those of a
plain query of the scene with the allowed pairs skipped."""

from __future__ import annotations

import numpy as np
from _palettelib import palette_text

from planner.palette.pairs import _setup
from planner.palette.prepare import prepare
from planner.show import load_show


def test_distances_skip_the_allowed_pairs_and_keep_the_minima(tmp_path):
    path = tmp_path / "palette.yaml"
    path.write_text(palette_text(), encoding="utf-8")
    _, _, ctx, _ = prepare(load_show(path))
    _, _, scene, _, dist = _setup(ctx)
    q = np.concatenate([ctx.q_exit, ctx.q_entry])
    got = dist(q)
    # the reference: a fresh context of the scene (no filter added), every pair queried
    root = scene.diagram.CreateDefaultContext()
    plant_ctx = scene.plant.GetMyContextFromRoot(root)
    sg_ctx = scene.scene_graph.GetMyContextFromRoot(root)
    port = scene.scene_graph.get_query_output_port()
    want = np.full_like(got, np.inf)
    allowed_seen = 0
    for i, positions in enumerate(scene.plant_positions(q)):
        scene.plant.SetPositions(plant_ctx, positions)
        for r in port.Eval(sg_ctx).ComputeSignedDistancePairwiseClosestPoints(dist.reach):
            k = dist.kind[(r.id_A, r.id_B)]
            if k < 0:
                allowed_seen += 1
            else:
                want[i, k] = min(want[i, k], r.distance)
        scene.plant.SetPositions(dist.plant_context, positions)
        own = dist.port.Eval(dist.sg_context).ComputeSignedDistancePairwiseClosestPoints(
            dist.reach)
        assert all(dist.kind[(r.id_A, r.id_B)] >= 0 for r in own)
    assert allowed_seen > 0          # the pen touches the sheet at the items' ends
    assert np.array_equal(got, want)


def _groups_in_a_new_process(ctx, queue):
    from planner.palette.pairs import _setup

    queue.put(_setup(ctx)[4].groups)


def test_the_groups_are_the_same_in_every_process(tmp_path):
    """The items' end clearances are measured where the palette is prepared and read by
    the workers by column: the groups must be in one order in every process (the
    candidates' order follows the geometries' ids, which differ between processes)."""
    import multiprocessing

    import pytest

    from planner.errors import PlannerError
    from planner.palette import pairs

    path = tmp_path / "palette.yaml"
    path.write_text(palette_text(), encoding="utf-8")
    _, _, ctx, _ = prepare(load_show(path))
    assert ctx.groups == tuple(sorted(ctx.groups)) and len(ctx.groups) > 3
    spawn = multiprocessing.get_context("spawn")
    queue = spawn.Queue()
    proc = spawn.Process(target=_groups_in_a_new_process, args=(ctx, queue))
    proc.start()
    other = queue.get(timeout=120)
    proc.join(timeout=30)
    assert other == ctx.groups
    assert _setup(ctx)[4].groups == ctx.groups
    # a worker whose groups differ refuses the context rather than mixing columns
    import dataclasses

    pairs._CACHE.clear()
    wrong = dataclasses.replace(ctx, token="other", groups=ctx.groups[::-1])
    with pytest.raises(PlannerError, match="clearance groups"):
        _setup(wrong)

"""Valid shows load into the schema's frozen dataclasses, with the schema's defaults."""

import dataclasses
import os

import numpy as np
import pytest
from _showlib import HEAD, SMALL, write_show
from numpy.testing import assert_allclose

from planner.show import load_show
from planner.show.schema import (
    IK,
    Cell,
    Orientation,
    Outputs,
    Place,
    Show,
    Solve,
    Tool,
    TransitionSpec,
    UserLimits,
    Workspace,
)


def test_minimal_show_has_the_schema_defaults(lib_dir):
    show = load_show(write_show(lib_dir, HEAD + "sequence:\n  - primitive: lib/a\n"))
    assert isinstance(show, Show)
    assert show.robot == "fanuc_lrmate200ic"
    for name, cls in [("workspace", Workspace), ("tool", Tool), ("orientation", Orientation),
                      ("ik", IK), ("limits", UserLimits), ("cell", Cell), ("solve", Solve),
                      ("outputs", Outputs)]:
        assert getattr(show, name) == cls(), name
    assert show.tempo is None and show.variability is None and show.method == "optimized"
    item = show.sequence[0]
    assert item.primitive == "lib/a" and item.place == Place() and item.transition is None
    assert sorted(show.primitives["lib"]) == ["a", "b", "e", "h", "y"]
    with pytest.raises(dataclasses.FrozenInstanceError):
        show.method = "mjto"


def test_values_are_read_with_their_types(lib_dir):
    show = load_show(write_show(lib_dir, SMALL + "outputs: {step: 1e-3, cnt: 50}\n"
                                "ik: {branch: 3}\n"))
    assert show.outputs.step == 1e-3 and isinstance(show.outputs.step, float)
    assert show.outputs.cnt == 50 and isinstance(show.outputs.cnt, int)
    assert show.ik.branch == 3
    assert show.workspace.translation == (0.4, 0.0, 0.1)
    assert all(isinstance(x, float) for x in show.workspace.translation)
    assert show.sequence[1].transition == TransitionSpec(beats=1.0)
    assert show.sequence[1].transition.duration(show.tempo) == pytest.approx(0.5)
    assert show.sequence[2].text == "hey" and show.sequence[2].height == 0.03


def test_paths_are_relative_to_the_show_file(lib_dir, tmp_path_factory):
    (lib_dir / "shows").mkdir()
    path = write_show(lib_dir / "shows", HEAD.replace("lib: lib", "lib: ../lib") +
                      "sequence:\n  - primitive: lib/a\n")
    elsewhere = tmp_path_factory.mktemp("cwd")
    cwd = os.getcwd()
    os.chdir(elsewhere)
    try:
        show = load_show(path)
    finally:
        os.chdir(cwd)
    assert show.libraries["lib"] == str((lib_dir / "lib").resolve())


def test_a_model_file_path_is_resolved(lib_dir):
    from planner.robots.model.files import resolve

    model = resolve("abb_irb120")
    (lib_dir / "arm.urdf").write_bytes(model.read_bytes())
    show = load_show(write_show(lib_dir, HEAD.replace("fanuc_lrmate200ic", "arm.urdf") +
                                "sequence:\n  - primitive: lib/a\n"))
    assert show.robot == str((lib_dir / "arm.urdf").resolve())


def test_merge_keys_and_anchors(lib_dir):
    text = HEAD + ("sequence:\n"
                   "  - primitive: lib/a\n"
                   "    place: &p {translation: [0.01, 0.02, 0.0], scale: 2}\n"
                   "  - primitive: lib/b\n"
                   "    place: {<<: *p, scale: 3}\n")
    show = load_show(write_show(lib_dir, text))
    assert show.sequence[0].place == Place(translation=(0.01, 0.02, 0.0), scale=2.0)
    assert show.sequence[1].place == Place(translation=(0.01, 0.02, 0.0), scale=3.0)


def test_lines_are_kept_for_later_stages(lib_dir):
    show = load_show(write_show(lib_dir, SMALL))
    assert show.line("sequence[2].text") == 11
    assert show.line("sequence[2].place.translation") == 13
    assert show.line("sequence[2].transition.nonexistent") == 14


def test_program_name_defaults_to_the_file_name(lib_dir):
    show = load_show(write_show(lib_dir, SMALL, name="my-show.yaml"))
    assert show.program_name == "MY_SHOW"
    show = load_show(write_show(lib_dir, SMALL + "outputs: {program: HEY1}\n"))
    assert show.program_name == "HEY1"


def test_poses_against_drake_roll_pitch_yaw(lib_dir):
    from pydrake.math import RigidTransform, RollPitchYaw

    text = SMALL.replace("workspace: {translation: [0.40, 0.0, 0.10]}",
                         "workspace: {translation: [0.40, -0.1, 0.10], rotation: [10, -20, "
                         "75]}") + "tool: {xyz: [0.01, 0, 0.1], rpy: [0, 90, 30]}\n"
    show = load_show(write_show(lib_dir, text))
    expected = RigidTransform(RollPitchYaw(np.radians([10, -20, 75])), [0.40, -0.1, 0.10])
    assert_allclose(show.workspace.X_BW, expected.GetAsMatrix4(), atol=1e-15)
    expected = RigidTransform(RollPitchYaw(np.radians([0, 90, 30])), [0.01, 0, 0.1])
    assert_allclose(show.tool.X_FT, expected.GetAsMatrix4(), atol=1e-15)
    assert_allclose(show.orientation.R_WT @ [0, 0, 1], [0, 0, -1], atol=1e-15)

"""Show → composer items (texts placed as a whole) and the checks made without solving."""

from pathlib import Path

import numpy as np
import pytest
from _showlib import HEAD, SMALL, write_show
from numpy.testing import assert_allclose

from planner.compose import expand_text
from planner.show import ShowFileError, ShowFileErrors, load_show
from planner.show.check import check_show
from planner.show.items import letter_set, show_items, transition

ROOT = Path(__file__).resolve().parents[2]
HEY = ROOT / "examples" / "hey.yaml"


def _text_show(lib_dir, place):
    return load_show(write_show(lib_dir, HEAD + f"sequence:\n  - text: hey\n    height: "
                                f"0.03\n    place: {place}\n"))


def test_text_placement_equals_expand_text_with_origin_and_rotation(lib_dir):
    """With scale 1, carrying the word by its place equals laying it out there."""
    show = _text_show(lib_dir, "{translation: [0.01, -0.02, 0.03], rotation: [20, 0, 35]}")
    items = show_items(show)
    R = show.sequence[0].place.R_WP
    reference = expand_text("hey", letter_set(show.primitives["lib"]), height=0.03,
                            origin=[0.01, -0.02, 0.03], rotation=R)
    assert [it.label for it in items.items] == list("hey")
    assert items.sequence_index == (0, 0, 0)
    for k, ref in enumerate(reference):
        assert_allclose(items.placed_points(k),
                        ref.placement.points(ref.primitive, ref.primitive.points), atol=1e-15)


def test_text_scale_scales_the_whole_word(lib_dir):
    """place.scale s on a word of height h equals the word laid out at height s·h."""
    show = _text_show(lib_dir, "{translation: [0.01, 0, 0], scale: 1.5, time_scale: 2}")
    items = show_items(show)
    reference = expand_text("hey", letter_set(show.primitives["lib"]), height=0.045,
                            origin=[0.01, 0, 0])
    for k, ref in enumerate(reference):
        assert_allclose(items.placed_points(k),
                        ref.placement.points(ref.primitive, ref.primitive.points), atol=1e-15)
        assert items.items[k].placement.time_scale == 2.0


def test_transitions_in_seconds_and_beats(lib_dir):
    show = load_show(write_show(lib_dir, SMALL))
    items = show_items(show)
    assert items.items[1].transition.mode == "fixed"
    assert items.items[1].transition.duration == pytest.approx(60 / 120)
    assert items.items[2].transition.duration == 0.5
    assert items.items[0].transition is None
    assert transition(None, 120) is None
    assert items.sequence_index == (0, 1, 2, 2, 2)


def test_check_passes_and_summarizes(lib_dir):
    result = check_show(write_show(lib_dir, SMALL))
    line = result.summary()
    assert "\n" not in line
    assert "ok: fanuc_lrmate200ic, 3 sequence item(s) → 5 primitive(s)" in line
    # reach: a2 + ρ + |d6| (+ no tool) from the model's DH table (FANUC: 0.300, 0.075,
    # −0.320, −0.080).
    assert result.reach.reach == pytest.approx(0.300 + np.hypot(0.075, 0.320) + 0.080)
    assert 0 < result.reach.margin < result.reach.reach


def test_out_of_reach_placement_is_located(lib_dir):
    text = HEAD + ("sequence:\n"
                   "  - primitive: lib/a\n"
                   "  - primitive: lib/b\n"
                   "    place: {translation: [1.2, 0, 0]}\n")
    path = write_show(lib_dir, text)
    with pytest.raises(ShowFileError) as info:
        check_show(path)
    error = info.value
    assert (error.key, error.line) == ("sequence[1].place", 7)
    assert "out of the robot's reach" in str(error)
    assert "farther from the shoulder than the arm's reach" in str(error)
    assert "within 0.709 m of the shoulder" in str(error)


def test_orientation_the_arm_cannot_take_is_reported(lib_dir):
    """A point 0.6 m ahead at shoulder height with the tool pointing back at the base:
    within the TCP's reach, but with a 10 cm tool the wrist centre would be 0.705 m from
    the shoulder, beyond a2 + ρ = 0.629 m."""
    text = HEAD + ("workspace: {translation: [0.45, 0, 0]}\n"
                   "tool: {xyz: [0, 0, 0.1]}\n"
                   "orientation: {rpy: [0, -90, 0]}\n"
                   "sequence:\n"
                   "  - primitive: lib/a\n"
                   "    place: {translation: [0.15, 0, 0.33], scale: 0.1}\n")
    with pytest.raises(ShowFileError) as info:
        check_show(write_show(lib_dir, text))
    assert "no IK solution with the tool orientation" in str(info.value)
    assert info.value.key == "sequence[0].place"
    assert "within 0.809 m of the shoulder" in str(info.value)


def test_every_item_out_of_reach_is_reported(lib_dir):
    text = HEAD + ("sequence:\n"
                   "  - primitive: lib/a\n"
                   "    place: {translation: [2, 0, 0]}\n"
                   "  - primitive: lib/b\n"
                   "  - primitive: lib/a\n"
                   "    place: {translation: [0, 2, 0]}\n")
    with pytest.raises(ShowFileErrors) as info:
        check_show(write_show(lib_dir, text))
    assert [e.key for e in info.value.errors] == ["sequence[0].place", "sequence[2].place"]


def test_key_orientations_use_the_distance_from_the_shoulder(lib_dir):
    text = HEAD + ("orientation:\n  mode: keys\n  keys:\n    - {time: 0, rpy: [180, 0, 0]}\n"
                   "sequence:\n  - primitive: lib/a\n    place: {translation: [0, 0, 0.1]}\n")
    assert check_show(write_show(lib_dir, text)).reach.margin > 0.1
    far = text.replace("[0, 0, 0.1]", "[0.5, 0, 0.1]")
    with pytest.raises(ShowFileError, match="farther from the shoulder"):
        check_show(write_show(lib_dir, far))


@pytest.mark.skipif(not HEY.is_file(), reason="examples/hey.yaml not present")
def test_hey_example_checks_and_its_points_are_reachable_pen_down():
    result = check_show(HEY)
    assert [it.label for it in result.items.items] == list("hey")
    # Independent: every placed via point of the letters lies on the sheet (W's x–y plane,
    # inside the sheet) and 0.3–0.6 m in front of the base.
    show = result.show
    X_BW = show.workspace.X_BW
    for k in range(len(result.items.items)):
        p_W = result.items.placed_points(k)
        lift = 0.005 * 0.05 / 0.04      # the library's pen lift, scaled to the height
        assert np.all(p_W[:, 2] >= -1e-12) and np.all(p_W[:, 2] <= lift + 1e-12)
        assert np.all((p_W[:, 0] > 0) & (p_W[:, 0] < show.workspace.sheet.width))
        assert np.all((p_W[:, 1] > 0) & (p_W[:, 1] < show.workspace.sheet.height))
        p_B = p_W @ X_BW[:3, :3].T + X_BW[:3, 3]
        assert np.all((p_B[:, 0] > 0.3) & (p_B[:, 0] < 0.6))


def test_a_model_without_dh_table_is_refused(lib_dir):
    import re

    from planner.errors import InputError
    from planner.robots.model.files import resolve

    urdf = resolve("fanuc_lrmate200ic").read_text(encoding="utf-8")
    urdf = re.sub(r"<planner:kinematics.*?</planner:kinematics>", "", urdf, flags=re.S)
    (lib_dir / "bare.urdf").write_text(urdf, encoding="utf-8")
    text = HEAD.replace("fanuc_lrmate200ic", "bare.urdf") + "sequence:\n  - primitive: lib/a\n"
    with pytest.raises(InputError, match="no planner:kinematics DH table"):
        check_show(write_show(lib_dir, text))


def test_letters_the_composer_refuses_are_located(tmp_path):
    """A library of flat letters cannot be scaled to a height: the composer's error is
    reported at the text's line."""
    from planner.primitives import Primitive, save_library

    flat = Primitive(name="h", times=[0.0, 0.5], points=[[0, 0, 0], [0.02, 0, 0]],
                     frame="writing_plane")
    save_library({"h": flat}, tmp_path / "lib")
    path = write_show(tmp_path, HEAD + "sequence:\n  - text: hh\n    height: 0.05\n")
    with pytest.raises(ShowFileError) as info:
        check_show(path)
    assert (info.value.key, info.value.line) == ("sequence[0].text", 5)
    assert "the letters do not compose" in str(info.value)


SHEET = HEAD + "workspace:\n  translation: [0.35, 0.1, 0.0]\n  sheet: {width: 0.2, height: 0.1}\n"


def test_letters_off_the_sheet_are_reported(lib_dir):
    on = SHEET + "sequence:\n  - text: hey\n    height: 0.03\n    place: {translation: " \
        "[0.05, 0.03, 0]}\n"
    check_show(write_show(lib_dir, on))
    for translation, why in (("[0.17, 0.03, 0]", "x beyond the width"),
                             ("[0.05, 0.08, 0]", "y beyond the height"),
                             ("[0.05, 0.03, 0.01]", "above the sheet")):
        path = write_show(lib_dir, on.replace("[0.05, 0.03, 0]", translation))
        with pytest.raises(ShowFileError) as info:
            check_show(path)
        assert (info.value.key, info.value.line) == ("sequence[0].place", 10), why
        assert "pen-down via point(s) off the sheet" in str(info.value), why
        assert "0 ≤ x ≤ 0.2 m, 0 ≤ y ≤ 0.1 m, z = 0 in W" in str(info.value)


def test_gestures_are_not_held_to_the_sheet(lib_dir):
    check_show(write_show(lib_dir, SHEET + "sequence:\n  - primitive: lib/a\n"
                          "    place: {translation: [0, 0, 0.1]}\n"))


def test_via_points_inside_a_box(lib_dir):
    text = HEAD + ("cell:\n  boxes:\n    - {name: block, size: [0.2, 0.2, 0.2]}\n"
                   "sequence:\n  - primitive: lib/a\n  - primitive: lib/b\n"
                   "    place: {translation: [0, 0, 0.3]}\n")
    with pytest.raises(ShowFileError) as info:
        check_show(write_show(lib_dir, text))
    assert (info.value.key, info.value.line) == ("sequence[0].place", 8)
    assert "inside the box 'block'" in str(info.value)
    assert "[tool, block] in cell.contact_allowed" in str(info.value)
    allowed = text.replace("cell:\n", "cell:\n  contact_allowed: [[block, tool]]\n")
    check_show(write_show(lib_dir, allowed))


@pytest.mark.skipif(not HEY.is_file(), reason="examples/hey.yaml not present")
def test_hey_example_maps_to_joints_comfortably():
    """The arm writes "hey" on one analytic IK branch, far from singularities (condition
    number of J below 20, |q5| above 20°) and within its position and speed limits."""
    from planner import robots
    from planner.build import transform_trajectory
    from planner.robots import map_trajectory
    from planner.show.items import compose_show

    show = load_show(HEY)
    position = transform_trajectory(compose_show(show).trajectory, show.workspace.X_BW)
    robot = robots.load(show.robot).with_tcp(show.tool.X_FT)
    R_BT = show.workspace.X_BW[:3, :3] @ show.orientation.R_WT
    joints = map_trajectory(robot, position, R_BT, dt=0.01)
    assert joints.report.ok, joints.report.summary()
    assert joints.condition.max() < 20
    assert np.degrees(np.abs(joints.q[:, 4])).min() > 20

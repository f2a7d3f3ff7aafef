"""Controller joint conventions, checked by forward kinematics of the models.

FANUC's J3 is measured from the horizontal: the forearm's elevation is the controller's J3
whatever J2 is. ABB's axis values are the model's."""

import numpy as np
import pytest
from conftest import X_PLANE, mapped, robot

from planner.export import format_rapid, format_tp, from_controller, instructions, to_controller
from planner.export.readback import parse_rapid, parse_tp


def forearm_elevation(name, q):
    """Angle of the forearm (DH frame 3 origin → wrist centre, frame 4) above the
    horizontal, in the arm's vertical plane, rad."""
    F = robot(name).dh.frames(q)
    d = F[:, 4, :3, 3] - F[:, 3, :3, 3]
    radial = d[:, 0] * np.cos(q[:, 0]) + d[:, 1] * np.sin(q[:, 0])
    return np.arctan2(d[:, 2], radial)


def test_fanuc_zero_pose_is_upright_with_the_forearm_horizontal():
    q = np.zeros((1, 6))
    assert forearm_elevation("fanuc_lrmate200ic", q)[0] == pytest.approx(0, abs=1e-12)
    F = robot("fanuc_lrmate200ic").dh.frames(q)
    upper = F[0, 2, :3, 3] - F[0, 1, :3, 3]           # J2 axis → J3 axis
    np.testing.assert_allclose(upper / np.linalg.norm(upper), [0, 0, 1], atol=1e-12)
    assert to_controller("fanuc_lrmate200ic", q)[0, 2] == 0


def test_fanuc_j3_is_the_forearm_elevation_whatever_j2():
    rng = np.random.default_rng(3)
    q = rng.uniform(-1, 1, (200, 6))
    j3 = np.radians(to_controller("fanuc_lrmate200ic", q)[:, 2])
    np.testing.assert_allclose(forearm_elevation("fanuc_lrmate200ic", q), j3, atol=1e-12)
    # hold the controller's J3 and move J2: the forearm keeps its elevation
    q2 = q.copy()
    q2[:, 1] += 0.3
    q2[:, 2] += 0.3
    np.testing.assert_allclose(forearm_elevation("fanuc_lrmate200ic", q2),
                               forearm_elevation("fanuc_lrmate200ic", q), atol=1e-12)
    # whereas the serial q3 alone is not the elevation
    assert np.abs(forearm_elevation("fanuc_lrmate200ic", q) - q[:, 2]).max() > 0.5


def test_conversion_round_trips_and_only_touches_j3_on_fanuc():
    rng = np.random.default_rng(4)
    q = rng.uniform(-2, 2, (50, 6))
    for name in ("fanuc_lrmate200ic", "abb_irb120"):
        np.testing.assert_allclose(from_controller(name, to_controller(name, q)), q,
                                   atol=1e-14)
    f = to_controller("fanuc_lrmate200ic", q)
    np.testing.assert_allclose(np.delete(f, 2, axis=1), np.degrees(np.delete(q, 2, axis=1)))
    np.testing.assert_allclose(f[:, 2], np.degrees(q[:, 2] - q[:, 1]))
    np.testing.assert_array_equal(to_controller("abb_irb120", q), np.degrees(q))


def test_abb_axis_values_are_the_models_and_axis_3_is_relative_to_axis_2():
    # ABB's calibration pose: upper arm upright, forearm horizontal at all axes 0
    q = np.zeros((1, 6))
    assert forearm_elevation("abb_irb120", q)[0] == pytest.approx(0, abs=1e-12)
    # moving axis 2 alone tilts the forearm with the upper arm (relative axis 3)
    q2 = np.array([[0, 0.3, 0, 0, 0, 0]])
    assert forearm_elevation("abb_irb120", q2)[0] == pytest.approx(-0.3, abs=1e-12)
    assert to_controller("abb_irb120", q2)[0, 2] == 0


def _written_points(name, text_or_files, parse):
    program = parse(text_or_files)
    return program, robot(name).fk(from_controller(name, program.joints))[:, :3, 3]


def test_a_pen_path_written_for_the_fanuc_stays_on_its_plane():
    jt = mapped("fanuc_lrmate200ic")
    np.testing.assert_allclose(jt.X_BT[:, 0, 3], X_PLANE["fanuc_lrmate200ic"], atol=1e-12)
    instr = instructions(jt.times, jt.q, robot_name=jt.robot_name)
    program, p = _written_points(jt.robot_name, format_tp(instr, "PEN"), parse_tp)
    # 3 decimals of a degree on the pendant: ≤ 5e-4 deg per joint, ~1e-5 m at the pen
    assert np.abs(p[:, 0] - X_PLANE[jt.robot_name]).max() < 3e-5
    np.testing.assert_allclose(p, jt.X_BT[instr.indices, :3, 3], atol=3e-5)
    # read without the J3 conversion, the same numbers leave the plane by centimetres
    wrong = robot(jt.robot_name).fk(np.radians(program.joints))[:, :3, 3]
    assert np.abs(wrong[:, 0] - X_PLANE[jt.robot_name]).max() > 1e-2


def test_a_pen_path_written_for_the_abb_stays_on_its_plane():
    jt = mapped("abb_irb120")
    instr = instructions(jt.times, jt.q, robot_name=jt.robot_name)
    _, p = _written_points(jt.robot_name, format_rapid(instr, "PEN"), parse_rapid)
    assert np.abs(p[:, 0] - X_PLANE[jt.robot_name]).max() < 3e-6
    np.testing.assert_allclose(p, jt.X_BT[instr.indices, :3, 3], atol=3e-6)


#: Joint axes of ROS-Industrial's models (fanuc_lrmate200ic_support/urdf/
#: lrmate200ic_macro.xacro, abb_irb120_support/urdf/irb120_3_58_macro.xacro), whose drivers
#: apply J3 = q3 − q2 (FANUC, J23_factor = 1) and the identity (ABB) to these axes.
ROS_INDUSTRIAL_AXES = {
    "fanuc_lrmate200ic": [(0, 0, 1), (0, 1, 0), (0, -1, 0), (-1, 0, 0), (0, -1, 0), (-1, 0, 0)],
    "abb_irb120": [(0, 0, 1), (0, 1, 0), (0, 1, 0), (1, 0, 0), (0, 1, 0), (1, 0, 0)],
}


@pytest.mark.parametrize("name", sorted(ROS_INDUSTRIAL_AXES))
def test_our_joint_axes_are_those_the_drivers_convert(name):
    from pathlib import Path

    from lxml import etree

    urdf = Path(__file__).resolve().parents[2] / "robots" / f"{name}.urdf"
    root = etree.parse(str(urdf)).getroot()
    axes = {j.get("name"): tuple(int(float(v)) for v in j.find("axis").get("xyz").split())
            for j in root.findall("joint") if j.get("type") == "revolute"}
    assert [axes[f"joint_{i}"] for i in range(1, 7)] == ROS_INDUSTRIAL_AXES[name]

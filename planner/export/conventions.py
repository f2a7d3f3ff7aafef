"""Joint conventions of the controllers: the one place where model joints (rad, the DH q of
`robots/README.md`) become controller joints (deg) and back.

Which convention a robot's controller uses is the robot's ``j3_from_horizontal`` in
`planner.robots.registry`; the controllers themselves are `planner.export.controllers`.

* FANUC R-30iA (LR Mate 200iC): J1, J2, J4–J6 are the model's q in degrees; J3 is measured
  from the horizontal (the J2/J3 interaction), so **J3 = q3 − q2**. Checked by forward
  kinematics (tests/export/test_conventions.py): with J3 held, the forearm's elevation does
  not change when J2 moves, and it is horizontal at J3 = 0 (q2 = q3 = 0: upper arm upright,
  forearm horizontal). The same relation is applied by ROS-Industrial's FANUC driver
  (``J23_factor = 1`` for the LR Mate 200iC: ROS J3 = controller J3 + J2, with the same
  joint axes as our URDF) and by RPI's ``fanuc_motion_program_exec`` (it writes
  J3 = q3 − q2 into the ``/POS`` joint representation).
* ABB IRC5 (IRB 120): the controller's axis values are the model's q in degrees. Our URDF
  has the axes of ABB's (and ROS-Industrial's ``abb_irb120_support``: z, y, y, x, y, x), the
  calibration pose (upper arm upright, forearm horizontal, wrist straight) is q = 0, and
  axis 3 is relative to axis 2 on ABB arms (ROS-Industrial's ABB driver converts only
  deg ↔ rad).
"""

from __future__ import annotations

import numpy as np

from planner.export.controllers import controller
from planner.robots import registry


def _j3_from_horizontal(robot_name: str) -> bool:
    """The registry's J2/J3 convention of a robot with a controller (else `InputError`)."""
    controller(robot_name)
    return registry.get(robot_name).j3_from_horizontal


def to_controller(robot_name: str, q) -> np.ndarray:
    """Model joints q (…, 6) rad → controller joints (…, 6) deg."""
    q = np.asarray(q, dtype=float)
    out = np.degrees(q)
    if _j3_from_horizontal(robot_name):
        out[..., 2] = np.degrees(q[..., 2] - q[..., 1])
    return out


def from_controller(robot_name: str, joints_deg) -> np.ndarray:
    """Controller joints (…, 6) deg → model joints (…, 6) rad (inverse of `to_controller`)."""
    j = np.asarray(joints_deg, dtype=float)
    out = np.radians(j)
    if _j3_from_horizontal(robot_name):
        out[..., 2] = np.radians(j[..., 2] + j[..., 1])
    return out

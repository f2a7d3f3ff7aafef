"""Robot models, kinematics, inverse kinematics and dynamics.

    >>> from planner import robots
    >>> robot = robots.load("fanuc_lrmate200ic")        # or "abb_irb120", or a .urdf path
    >>> X_BT = robot.fk([0, 0, 0, 0, -1.57, 0])         # 4×4 pose of tool0 in the base, m
    >>> q_all = robot.ik(X_BT)                          # (8, 6) rad, NaN where no solution

Subpackages and modules:

* `planner.robots.model`: `robot` (the `Robot` class, Drake), `files` (built-in models and
  model files), `limits` (the limit model `Limits`, coupled limits);
* `planner.robots.kinematics`: `dh` (DH tables), `ik` (closed-form IK and the branch
  ordering), `fk` (vectorized closed-form Jacobian and J̇q̇), `so3` (rotations, rpy, poses),
  `orientation` (orientation paths, Annexe F);
* `planner.robots.dynamics` (vectorized inverse dynamics, RNEA);
* `planner.robots.mapping`: `map` (`map_trajectory`), `limits` (the limit check and its
  report), `choice` (solution choice along a path, §5.1.3), `tracking`, `dls` (damped least
  squares, Annexe C), `rmr` (Resolved Motion Rate, §5.2), `mixed_ik` (§5.3), `mixed_mj`
  (§5.4);
* `planner.robots.cell`: `scene` (the cell as a Drake diagram), `collision`;
* `planner.robots.validate` (input validators: joints, poses, times), `planner.tolerances`.

Importing this package does not import pydrake; `load` and `Robot` do, on first use.
"""

from __future__ import annotations

from planner.robots.kinematics.ik import BRANCH_NAMES, N_BRANCHES, branch_index
from planner.robots.model.files import BUILTIN_MODELS

__all__ = [
    "BRANCH_NAMES",
    "BUILTIN_MODELS",
    "CellBox",
    "JointTrajectory",
    "KeyOrientations",
    "LimitReport",
    "LimitViolation",
    "Limits",
    "N_BRANCHES",
    "Pen",
    "Robot",
    "Sheet",
    "branch_index",
    "build_scene",
    "check_collisions",
    "check_limits",
    "choose_offline",
    "choose_online",
    "load",
    "map_trajectory",
    "mixed_ik",
    "mixed_minimum_jerk",
    "pose",
    "rotation_rpy",
]

#: Public names imported on first use (some modules import pydrake).
_LAZY = {
    "CellBox": "cell.scene",
    "Pen": "cell.scene",
    "Sheet": "cell.scene",
    "build_scene": "cell.scene",
    "check_collisions": "cell.collision",
    "choose_online": "mapping.choice",
    "choose_offline": "mapping.choice",
    "JointTrajectory": "mapping.map",
    "map_trajectory": "mapping.map",
    "LimitReport": "mapping.limits",
    "LimitViolation": "mapping.limits",
    "check_limits": "mapping.limits",
    "KeyOrientations": "kinematics.orientation",
    "Limits": "model.limits",
    "mixed_ik": "mapping.mixed_ik",
    "mixed_minimum_jerk": "mapping.mixed_mj",
    "pose": "kinematics.so3",
    "Robot": "model.robot",
    "rotation_rpy": "kinematics.so3",
}


def load(name):
    """Load a robot: a built-in name (``"fanuc_lrmate200ic"``, ``"abb_irb120"``) or the path
    of a URDF/SDF model file. Returns a `planner.robots.model.robot.Robot`.

    Raises:
        InputError: unknown name, unreadable file, or a model that is not a 6-axis arm.
    """
    import dataclasses

    from planner.robots import registry
    from planner.robots.model import files as model_files
    from planner.robots.model.robot import Robot

    robot = Robot.from_file(model_files.resolve(name))
    entry = registry.find(name)
    # A registered name names the robot (several names may share a model file).
    if entry is not None and robot.name != entry.name:
        robot = dataclasses.replace(robot, name=entry.name)
    return robot


def __getattr__(name):
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(f"planner.robots.{_LAZY[name]}"), name)
    raise AttributeError(f"module 'planner.robots' has no attribute {name!r}")

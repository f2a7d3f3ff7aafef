"""Robot models, kinematics, inverse kinematics and dynamics.

    >>> from planner import robots
    >>> robot = robots.load("fanuc_lrmate200ic")        # or "abb_irb120", or a .urdf path
    >>> X_BT = robot.fk([0, 0, 0, 0, -1.57, 0])         # 4×4 pose of tool0 in the base, m
    >>> q_all = robot.ik(X_BT)                          # (8, 6) rad, NaN where no solution

Modules: `planner.robots.robot` (the `Robot` class, Drake), `planner.robots.ik` (closed-form
IK and the branch ordering), `planner.robots.dh` (DH tables), `planner.robots.limits`,
`planner.robots.choice` (solution choice along a path, §5.1.3), `planner.tolerances`;
and for mapping Cartesian trajectories to joints: `planner.robots.kinematics` (vectorized
closed-form Jacobian and J̇q̇), `planner.robots.dls` (damped least squares, Annexe C),
`planner.robots.orientation` (orientation paths, Annexe F), `planner.robots.rmr` (Resolved
Motion Rate, §5.2), `planner.robots.mixed_ik` (§5.3), `planner.robots.mapping`
(`map_trajectory` and the limit report), `planner.robots.mixed_mj` (§5.4),
`planner.robots.rnea` (vectorized inverse dynamics).
Importing this package does not import pydrake; `load` and `Robot` do, on first use.
"""

from __future__ import annotations

from planner.robots._model_file import BUILTIN_MODELS
from planner.robots.ik import BRANCH_NAMES, N_BRANCHES, branch_index

__all__ = [
    "BRANCH_NAMES",
    "BUILTIN_MODELS",
    "Limits",
    "N_BRANCHES",
    "Robot",
    "branch_index",
    "choose_offline",
    "choose_online",
    "load",
    "map_trajectory",
    "mixed_ik",
    "mixed_minimum_jerk",
]

_LAZY = {
    "choose_online": "choice",
    "choose_offline": "choice",
    "map_trajectory": "mapping",
    "Limits": "mapping",
    "mixed_ik": "mixed_ik",
    "mixed_minimum_jerk": "mixed_mj",
}


def load(name):
    """Load a robot: a built-in name (``"fanuc_lrmate200ic"``, ``"abb_irb120"``) or the path
    of a URDF/SDF model file. Returns a `planner.robots.robot.Robot`.

    Raises:
        InputError: unknown name, unreadable file, or a model that is not a 6-axis arm.
    """
    import dataclasses

    from planner.robots import _model_file, registry
    from planner.robots.robot import Robot

    robot = Robot.from_file(_model_file.resolve(name))
    entry = registry.find(name)
    # A registered name names the robot (several names may share a model file).
    if entry is not None and robot.name != entry.name:
        robot = dataclasses.replace(robot, name=entry.name)
    return robot


def __getattr__(name):
    if name == "Robot":
        from planner.robots.robot import Robot

        return Robot
    if name in _LAZY:
        import importlib

        return getattr(importlib.import_module(f"planner.robots.{_LAZY[name]}"), name)
    raise AttributeError(f"module 'planner.robots' has no attribute {name!r}")

"""Shared cases of the export tests: real `JointTrajectory`s from `map_trajectory` on a
small pen path drawn on a vertical plane in front of each arm, and a tiny synthetic joint
path for golden files."""

import functools

import numpy as np
import pytest
from pydrake.math import RollPitchYaw

from planner import robots
from planner.mj import mjtf

ARMS = ("fanuc_lrmate200ic", "abb_irb120")

#: Plane x = X_PLANE[arm] (m, in B) on which the pen path lies; centre (y, z) of the path.
X_PLANE = {"fanuc_lrmate200ic": 0.45, "abb_irb120": 0.40}
Z_CENTRE = {"fanuc_lrmate200ic": 0.40, "abb_irb120": 0.45}


@functools.cache
def robot(name):
    return robots.load(name)


def pen_path(name, duration=1.2, n=9):
    """Via times (n,) s and points (n, 3) m of a figure-of-eight on the plane x = X_PLANE."""
    s = np.linspace(0, 1, n)
    times = duration * s
    pts = np.column_stack([np.full(n, X_PLANE[name]), 0.06 * np.sin(2 * np.pi * s),
                           Z_CENTRE[name] + 0.03 * np.sin(4 * np.pi * s)])
    return times, pts


#: The tool pointing forward (+x of B), perpendicular to the plane.
R_FORWARD = RollPitchYaw(0.0, np.pi / 2, 0.0).ToRotationMatrix()


@functools.cache
def mapped(name, duration=1.2, dt=1e-3, limits=None):
    times, pts = pen_path(name, duration)
    kwargs = {} if limits is None else {"limits": limits}
    return robots.map_trajectory(robot(name), mjtf(times, pts), R_FORWARD, dt=dt, **kwargs)


@pytest.fixture(params=ARMS)
def arm(request):
    return request.param


def small_joint_path(n=41, dt=1e-3):
    """A smooth synthetic joint path (n samples every dt s), rad: the golden-file case."""
    t = np.arange(n) * dt
    q = np.column_stack([0.2 + 0.5 * t, -0.1 + 2.0 * t ** 2, 0.3 - 0.4 * t,
                         np.sin(3 * t), -0.7 + 0.2 * t, 1.0 - 3.0 * t ** 2])
    return t, q

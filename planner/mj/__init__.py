"""Minimum-jerk motion: point to point, fixed via times (MJTF), optimized via times (MJTO).

Pure numerics (numpy, scipy, pydrake); no file or network I/O. Times in seconds, positions
in the caller's unit (metres or radians inside the planner).

Public API:
    point_to_point(x0, xf, duration, *, start=None, end=None)
    mjtf(times, points, *, start=None, end=None, weights=None, solver="auto", ...)
    mjto(points, duration, *, start=None, end=None, times=None, method="banded", ...)
    MJTO_METHODS, MJTO_PRACTICAL_METHODS   mjto's methods (all; all but the "scp" reference)
    chord_times(points, duration)          distance-proportional via times (Eq. 3.8)
    optimal_cost(h, points, start, end, derivatives=1, groups=None)
                                           J*(h), its gradient and Hessian (or grouped)
    hessian_product(h, points, start, end, vectors=V)   ∇²J*·V in O(n·k)
    blend_constant, blend_linear           the blending baselines of §3.6
    Trajectory, concatenate, refine        piecewise polynomials in normalized local time
    end_condition(condition, dim, name)    validates an end condition: None (rest) or a
                                           (velocity, acceleration) pair -> two arrays (dim,)

Modules: ``basis`` (constant matrices of the quintic), ``banded`` (the banded MJTF engine
that compose and primitives share), ``fixed_times`` (MJTF), ``cost`` (J*(h) and its
derivatives), ``optimal_times`` (MJTO: ``strategy``, ``structured``, ``nlp``, ``newton``,
``scp``), ``qp`` (MJTF with bounds as a MathematicalProgram), ``trajectory``, ``p2p``,
``blending``.

pydrake is imported only when a MathematicalProgram is built (``mjtf(..., solver=
"clarabel")``, ``mjto``) or a trajectory is converted (`Trajectory.to_drake`).
"""

from planner.mj._validate import boundary as end_condition
from planner.mj.blending import blend_constant, blend_linear
from planner.mj.cost import hessian_product, optimal_cost
from planner.mj.fixed_times import MjtfInfo, chord_times, mjtf
from planner.mj.optimal_times import METHODS as MJTO_METHODS
from planner.mj.optimal_times import PRACTICAL_METHODS as MJTO_PRACTICAL_METHODS
from planner.mj.optimal_times import MjtoInfo, MjtoStallWarning, mjto
from planner.mj.p2p import point_to_point
from planner.mj.trajectory import Trajectory, concatenate, refine

__all__ = [
    "MJTO_METHODS",
    "MJTO_PRACTICAL_METHODS",
    "MjtfInfo",
    "MjtoInfo",
    "MjtoStallWarning",
    "Trajectory",
    "blend_constant",
    "blend_linear",
    "chord_times",
    "concatenate",
    "end_condition",
    "hessian_product",
    "mjtf",
    "mjto",
    "optimal_cost",
    "point_to_point",
    "refine",
]

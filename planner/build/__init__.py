"""Building a show (what ``planner build`` runs): compose, map to joints, check, export,
plot, preview. The layer above `planner.show` (which loads and checks show files).

    >>> from planner.build import build_show
    >>> from planner.show import load_show
    >>> result = build_show(load_show("examples/hey.yaml"), "out/hey")

Modules: `pipeline` (`build_show`, `BuildResult`, the Cartesian outputs), `context`
(`BuildContext`, what a stage sees), `stages` (joints and limits, collisions, export,
plots, preview: one module each).
"""

from planner.build.context import BuildContext, Stage, transform_trajectory
from planner.build.pipeline import (
    TIMINGS_FILE,
    TRAJECTORY_COLUMNS,
    VIA_COLUMNS,
    BuildResult,
    build_show,
    default_stages,
    trajectory_csv,
    via_points_csv,
)

__all__ = ["TIMINGS_FILE", "TRAJECTORY_COLUMNS", "VIA_COLUMNS", "BuildContext", "BuildResult",
           "Stage", "build_show", "default_stages", "trajectory_csv", "transform_trajectory",
           "via_points_csv"]

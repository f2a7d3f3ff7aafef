"""Built-in model names resolve to the model files of the checkout planner is imported
from, even when another checkout is installed in editable mode."""

from pathlib import Path

import planner
from planner.robots import BUILTIN_MODELS
from planner.robots.model.files import resolve

ROOT = Path(__file__).resolve().parents[2]


def test_builtin_models_come_from_this_checkout():
    checkout = Path(planner.__file__).resolve().parents[1]
    if not (checkout / "pyproject.toml").is_file():   # an installed wheel: nothing to check
        return
    for name, filename in BUILTIN_MODELS.items():
        assert resolve(name) == checkout / "robots" / filename

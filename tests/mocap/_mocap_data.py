"""Where the real motion-capture files are: ``ROOT.parent / "shared" / "data" / "mocap"``
(``PLANNER_DATA`` overrides the data folder). Tests skip cleanly when a file is absent."""

import os
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DATA = Path(os.environ.get("PLANNER_DATA", ROOT.parent / "shared" / "data")) / "mocap"


def real(relative: str) -> Path:
    """The real file ``relative`` (e.g. ``"c3d/x.c3d"``), or a skip when it is absent."""
    path = DATA / relative
    if not path.is_file():
        pytest.skip(f"real data absent: {path}")
    return path

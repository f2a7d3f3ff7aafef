"""Golden files of small exports (a 40 ms synthetic joint path, both controllers, single
and split programs, XML and CSV). Regenerate after an intended format change with

    PLANNER_REGEN_GOLDEN=1 PYTHONPATH=$PWD python -m pytest -q tests/export/test_golden.py

and review the diff of tests/export/golden/ before committing it."""

import os
from pathlib import Path

import pytest
from conftest import small_joint_path

from planner.export import format_joints_csv, format_rapid, format_tp, format_xml, instructions

GOLDEN = Path(__file__).resolve().parent / "golden"
STAMP = 1_700_000_000   # s since the epoch: 2023-11-14 22:13:20 UTC


def cases():
    t, q = small_joint_path()
    fan = instructions(t, q, robot_name="fanuc_lrmate200ic")
    abb = instructions(t, q, robot_name="abb_irb120", zone="z7", custom_zones={"z7": 7.0})
    out = {"SMALL.ls": format_tp(fan, "SMALL", timestamp=STAMP),
           "SMALL.mod": format_rapid(abb, "SMALL", soft_servo=20, timestamp=STAMP),
           "trajectory.xml": format_xml(t, q),
           "joints.csv": format_joints_csv(t, q, robot_name="abb_irb120")}
    for name, text in format_tp(fan, "PAGED", moves_per_page=2, timestamp=STAMP).items():
        out[f"paged/{name}"] = text
    for name, text in format_rapid(abb, "SPLIT", moves_per_module=2,
                                   timestamp=STAMP).items():
        out[f"split/{name}"] = text
    return out


@pytest.mark.parametrize("name", sorted(cases()))
def test_matches_the_golden_file(name, monkeypatch):
    monkeypatch.delenv("SOURCE_DATE_EPOCH", raising=False)
    data = cases()[name]
    data = data.encode("utf-8") if isinstance(data, str) else data
    path = GOLDEN / name
    if os.environ.get("PLANNER_REGEN_GOLDEN"):
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_bytes(data)
    assert path.read_bytes() == data, f"{name} differs from {path} (see the module docstring)"


def test_every_golden_file_is_still_produced():
    on_disk = {str(p.relative_to(GOLDEN)) for p in GOLDEN.rglob("*") if p.is_file()}
    assert on_disk == set(cases())

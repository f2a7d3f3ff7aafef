"""The numerical contract (planner/tolerances.py): one module, every constant documented
and asserted by a test, and the README's table generated from it."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import planner.tolerances as tolerances

ROOT = Path(__file__).resolve().parent.parent


def _tool():
    spec = importlib.util.spec_from_file_location("gen_tolerance_docs",
                                                  ROOT / "tools" / "gen_tolerance_docs.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_every_constant_is_documented_and_read():
    tool = _tool()
    found = tool.constants()
    names = [c["name"] for c in found]
    assert names == sorted(set(names), key=names.index)  # each defined once
    assert set(names) == {k for k in vars(tolerances) if k.isupper()}
    for c in found:
        assert c["doc"], f"{c['name']} has no #: comment"
        assert c["value"] == getattr(tolerances, c["name"])
        assert 0 < c["value"] < 10


def test_every_constant_is_asserted_by_a_test():
    tool = _tool()
    unasserted = [c["name"] for c in tool.constants() if not tool.users(c["name"])]
    assert not unasserted, f"no test imports {unasserted}"


def test_users_finds_only_real_references(tmp_path):
    """The check can fail: a tests folder that never names a constant yields none."""
    tool = _tool()
    (tmp_path / "test_a.py").write_text("X = 1e-9  # a restated number, not the constant\n")
    (tmp_path / "test_b.py").write_text("from planner.tolerances import LIMIT_TOL\n")
    assert tool.users("LIMIT_TOL", tmp_path) == ["test_b.py"]
    assert tool.users("RIGID_TOL", tmp_path) == []


def test_readme_table_is_up_to_date():
    tool = _tool()
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    assert tool.replace_in(text) == text, "run python tools/gen_tolerance_docs.py"

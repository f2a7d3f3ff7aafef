"""The README's tour shows `planner check examples/bad.yaml`: the file exists and the
command prints exactly the error block the README shows (exit code 2)."""

import re
from pathlib import Path

from click.testing import CliRunner

from planner.cli import main

ROOT = Path(__file__).resolve().parents[2]


def test_readme_error_block_is_what_check_prints_for_bad_yaml(monkeypatch):
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```\n(Error: \d+ problems in examples/bad\.yaml:\n.*?)\n```",
                        readme, flags=re.S)
    assert len(blocks) == 1
    monkeypatch.chdir(ROOT)
    result = CliRunner().invoke(main, ["check", "examples/bad.yaml"])
    assert result.exit_code == 2
    assert result.output.strip() == blocks[0].strip()

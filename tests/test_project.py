"""The project's promises about itself: README commands, CI script, examples."""

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def readme_commands():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    return re.findall(r"```(?:sh|bash)\n(.*?)\n```", text, flags=re.S)


def test_ci_runs_exactly_the_readme_test_command():
    install_and_run, test = readme_commands()[:2]
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    assert test.strip() in ci
    assert "pytest" in test


def test_first_readme_command_runs_a_bundled_example():
    install_and_run = readme_commands()[0]
    assert "examples/" in install_and_run
    path = re.search(r"(examples/\S+)", install_and_run).group(1)
    assert (ROOT / path).is_file()


@pytest.mark.parametrize("script", sorted((ROOT / "examples").glob("*.py")),
                         ids=lambda p: p.name)
def test_example_runs(script):
    result = subprocess.run([sys.executable, str(script)], capture_output=True, text=True,
                            timeout=120, cwd=ROOT)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip()


def test_source_checkout_finds_the_robot_models(tmp_path):
    """Importing planner from the repository (not installed) still finds robots/*.urdf."""
    code = ("import planner, planner.robots as r; "
            f"assert planner.__file__.startswith({str(ROOT)!r}); "
            "print(r.load('abb_irb120').name)")
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                            cwd=tmp_path, env={"PYTHONPATH": str(ROOT), "PATH": "/usr/bin"},
                            timeout=120)
    assert result.returncode == 0, result.stderr
    assert result.stdout.strip() == "abb_irb120"


def test_first_readme_command_builds(tmp_path):
    """The `planner build …` of the first README command, run by the CLI into tmp_path."""
    import shlex

    from click.testing import CliRunner

    from planner.cli import main

    install_and_run = readme_commands()[0]
    args = shlex.split(install_and_run.split("&&")[-1])
    assert args[0].endswith("planner") and args[1] == "build"
    args = [str(ROOT / a) if a.startswith("examples/") else a for a in args[1:]]
    args[args.index("--out") + 1] = str(tmp_path / "hey")
    result = CliRunner().invoke(main, args + ["--no-preview", "--no-plots"])
    assert result.exit_code == 0, result.output
    assert (tmp_path / "hey" / "HEY.ls").is_file()

"""``planner trajectory``: no data loss, no silent misreads, one-line errors."""

import numpy as np
import pytest
from click.testing import CliRunner

from planner.cli import main
from planner.tables import read_table


def run(*args):
    return CliRunner().invoke(main, [str(a) for a in args])


@pytest.fixture
def points(tmp_path):
    src = tmp_path / "p.csv"
    src.write_text("x,y\n0,0\n1,2\n3,1\n")
    return src


def test_existing_output_is_refused_without_force(tmp_path, points):
    out = tmp_path / "out.csv"
    out.write_text("precious\n")
    result = run("trajectory", points, "-T", 2, "--timing", "chord", "-o", out)
    assert result.exit_code == 2
    assert "--output: exists; pass --force" in result.output
    assert out.read_text() == "precious\n"
    result = run("trajectory", points, "-T", 2, "--timing", "chord", "-o", out, "--force")
    assert result.exit_code == 0, result.output
    assert read_table(out).columns[0] == "t"


def test_the_input_is_never_overwritten_even_with_force(points):
    before = points.read_text()
    result = run("trajectory", points, "-T", 2, "--timing", "chord", "-o", points, "--force")
    assert result.exit_code == 2
    assert "would overwrite an input file" in result.output
    assert points.read_text() == before


def test_missing_output_folder_fails_before_the_solve(tmp_path, points):
    out = tmp_path / "no" / "such" / "out.csv"
    result = run("trajectory", points, "-T", 2, "-o", out)
    assert result.exit_code == 2
    assert "the output folder does not exist" in result.output
    assert "MJTO" not in result.output  # nothing was solved


def test_the_write_is_atomic_no_temporary_left(tmp_path, points):
    out = tmp_path / "out.csv"
    assert run("trajectory", points, "-T", 2, "--timing", "chord", "-o", out).exit_code == 0
    assert sorted(p.name for p in tmp_path.iterdir()) == ["out.csv", "p.csv"]


def test_a_header_of_numbers_is_refused(tmp_path):
    src = tmp_path / "noheader.csv"
    src.write_text("0,0\n1,2\n3,1\n")
    result = run("trajectory", src, "-T", 2)
    assert result.exit_code == 2
    assert "noheader.csv:1: header: the first row is numbers, not column names" in \
        result.output


def test_a_utf8_byte_order_mark_is_not_part_of_the_header(tmp_path):
    src = tmp_path / "bom.csv"
    src.write_bytes("\ufefft,x\n0,0\n1,1\n".encode())
    table = read_table(src)
    assert table.columns == ("t", "x")
    result = run("trajectory", src)
    assert result.exit_code == 0, result.output
    assert "timing: file" in result.output


@pytest.mark.parametrize("timing", ["chord", "file"])
def test_method_without_optimize_is_refused(tmp_path, timing):
    src = tmp_path / "t.csv"
    src.write_text("t,x\n0,0\n1,1\n2,0\n")
    result = run("trajectory", src, "-T", 2, "--timing", timing, "--method", "newton")
    assert result.exit_code == 2
    assert "--method newton chooses the MJTO solver and has no effect" in result.output


def test_a_tiny_step_is_refused_before_allocating(tmp_path, points):
    result = run("trajectory", points, "-T", 2, "--timing", "chord", "--dt", "1e-9",
                 "-o", tmp_path / "o.csv")
    assert result.exit_code == 2
    assert "dt: sampling 2 s every 1e-09 s needs 2,000,000," in result.output
    assert "at most 10,000,000 samples" in result.output


@pytest.mark.parametrize("content", ["x,y\n1e300,2e300\n-1e300,1e299\n3e300,-1e300\n",
                                     "x,y\n1e-300,2e-300\n-1e-300,1e-299\n3e-300,-1e-300\n"],
                         ids=["huge", "tiny"])
def test_extreme_magnitudes_solve_or_fail_in_one_line(tmp_path, content):
    src = tmp_path / "big.csv"
    src.write_text(content)
    result = run("trajectory", src, "-T", 2)
    assert result.exception is None or isinstance(result.exception, SystemExit), \
        result.exception
    assert result.exit_code in (0, 1, 2)
    if result.exit_code == 0:  # MJTO times do not depend on the positions' scale
        scaled = tmp_path / "unit.csv"
        rows = np.array([[float(v) for v in line.split(",")]
                         for line in content.splitlines()[1:]])
        rows /= np.abs(rows).max()
        scaled.write_text("x,y\n" + "\n".join(f"{float(a)!r},{float(b)!r}" for a, b in rows) + "\n")
        reference = run("trajectory", scaled, "-T", 2)
        times = [line for line in result.output.splitlines() if line.startswith("via")]
        assert times == [line for line in reference.output.splitlines()
                         if line.startswith("via")]


@pytest.mark.parametrize("method", ["snopt", "newton"])
def test_all_via_points_equal(tmp_path, method):
    src = tmp_path / "eq.csv"
    src.write_text("x,y\n1,1\n1,1\n1,1\n")
    result = run("trajectory", src, "-T", 2, "--method", method)
    assert result.exception is None or isinstance(result.exception, SystemExit)
    assert result.exit_code in (0, 2), result.output


def test_outputs_get_the_usual_file_mode(tmp_path, points):
    """Atomic writes go through a private temporary file; the result must still have the
    mode a plain write gives (0666 less the umask), not 0600."""
    import os

    out = tmp_path / "out.csv"
    assert run("trajectory", points, "-T", 2, "--timing", "chord", "-o", out).exit_code == 0
    mask = os.umask(0)
    os.umask(mask)
    assert out.stat().st_mode & 0o777 == 0o666 & ~mask

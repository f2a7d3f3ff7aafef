"""ABB RAPID: layout, zones, strings, targets, modules, rapidchecker, round trip."""

import re
import subprocess
import sys

import numpy as np
import pytest
from _rapid_tool import rapidchecker_runs
from conftest import mapped, small_joint_path

from planner.errors import InputError
from planner.export import format_rapid, instructions
from planner.export.instructions import RAPID_ZONES
from planner.export.readback import parse_rapid

TARGET = re.compile(r"^  CONST jointtarget jt(\d+) := \[\[([^\]]*)\],\[([^\]]*)\]\];$", re.M)
MOVE = re.compile(r"^    MoveAbsJ jt(\d+), (v\w+)(\\T:=\d+\.\d{3})?, (\w+), (\w+);$", re.M)


@pytest.fixture(scope="module")
def abb():
    jt = mapped("abb_irb120")
    return jt, instructions(jt.times, jt.q, robot_name=jt.robot_name)


def check_module(text, declared=()):
    """What rapidchecker does not check: target shapes, zones, string lengths."""
    for m in TARGET.finditer(text):
        robax = m.group(2).split(",")
        assert len(robax) == 6 and m.group(3) == ",".join(["9E+09"] * 6)
        for v in robax:
            digits = v.replace("-", "").replace(".", "").lstrip("0")
            assert len(digits) <= 7 and re.fullmatch(r"-?\d+\.\d{4}", v), v
    for m in MOVE.finditer(text):
        assert m.group(4) in RAPID_ZONES or m.group(4) in declared
    for s in re.findall(r'"([^"]*)"', text):
        assert len(s) <= 80
    return len(TARGET.findall(text)), len(MOVE.findall(text))


def test_round_trip_joints_and_cumulative_time(abb):
    jt, instr = abb
    text = format_rapid(instr, "HEY")
    assert check_module(text) == (len(instr), len(instr))
    back = parse_rapid(text)
    assert np.abs(back.joints - np.degrees(jt.q[instr.indices])).max() <= 1e-3
    assert np.abs(back.joints - instr.joints).max() <= 5e-5 + 1e-9        # 4 decimals
    assert np.abs(back.time_ms - (jt.times[instr.indices] - jt.times[0]) * 1000).max() <= 1.0
    assert back.time_ms[-1] == 1200 and back.zones == instr.zones and back.approach == "v100"


def test_one_explicit_moveabsj_per_move_with_its_time(abb):
    _, instr = abb
    text = format_rapid(instr, "HEY", approach_speed="v200")
    moves = MOVE.findall(text)
    assert moves[0] == ("1", "v200", "", "fine", "tool0")
    for k, (i, speed, t, zone, tool) in enumerate(moves[1:], start=1):
        assert int(i) == k + 1 and speed == "v1000" and tool == "tool0"
        assert zone == instr.zones[k]
        assert t == f"\\T:={instr.durations_ms[k] / 1000:.3f}"
    assert text.startswith("MODULE HEY\n") and text.endswith("ENDMODULE\n")
    assert "  PROC main()\n" in text and "  ENDPROC\n" in text
    assert "SoftAct" not in text


def test_soft_servo_and_declared_zones():
    t, q = small_joint_path()
    instr = instructions(t, q, robot_name="abb_irb120", zone="z7", custom_zones={"z7": 7.0})
    text = format_rapid(instr, "SOFT", soft_servo=30)
    assert "  CONST zonedata z7 := [FALSE,7.0000,10.5000,10.5000,1.0500,10.5000,1.0500];" in text
    check_module(text, declared=("z7",))
    body = text.split("PROC main()\n")[1]
    lines = [s.strip() for s in body.split("\n")]
    first_move = lines.index("MoveAbsJ jt1, v100, fine, tool0;")
    assert lines[first_move + 1:first_move + 7] == [f"SoftAct {a}, 30;" for a in range(1, 7)]
    assert lines[lines.index("ENDPROC") - 1] == "SoftDeact;"
    with pytest.raises(InputError, match="soft_servo"):
        format_rapid(instr, "SOFT", soft_servo=101)


def test_long_plans_split_into_modules_called_from_main(abb):
    _, instr = abb
    files = format_rapid(instr, "HEY", moves_per_module=40)
    parts = -(-len(instr) // 40)
    assert list(files) == ["HEY.mod"] + [f"HEY_{k}.mod" for k in range(1, parts + 1)]
    main = files["HEY.mod"]
    calls = re.findall(r"^    (HEY_run\d+);$", main, re.M)
    assert calls == [f"HEY_run{k}" for k in range(1, parts + 1)]
    total = 0
    for k in range(1, parts + 1):
        part = files[f"HEY_{k}.mod"]
        assert part.startswith(f"MODULE HEY_{k}\n") and f"  PROC HEY_run{k}()\n" in part
        n_targets, n_moves = check_module(part)
        assert n_targets == n_moves == min(40, len(instr) - 40 * (k - 1))
        total += n_moves
    assert total == len(instr)
    back = parse_rapid(files)
    np.testing.assert_array_equal(back.durations_ms, instr.durations_ms)
    assert np.abs(back.joints - instr.joints).max() <= 5e-5 + 1e-9


@pytest.mark.parametrize("kwargs,match", [
    ({"module": "1HEY"}, "module"), ({"module": "A" * 33}, "module"),
    ({"module": "HEY", "tool": "my tool"}, "tool"),
    ({"module": "HEY", "approach_speed": "v123"}, "speeddata"),
    ({"module": "A" * 28, "moves_per_module": 40}, "the procedures"),
])
def test_bad_names_and_options_are_refused(abb, kwargs, match):
    _, instr = abb
    with pytest.raises(InputError, match=match):
        format_rapid(instr, **kwargs)


def test_other_controllers_lists_are_refused():
    fan = instructions(*small_joint_path(), robot_name="fanuc_lrmate200ic")
    with pytest.raises(InputError, match="ABB"):
        format_rapid(fan, "HEY")


needs_rapidchecker = pytest.mark.skipif(not rapidchecker_runs(),
                                        reason="rapidchecker does not run as a program "
                                               "(python -m rapidchecker) in this environment")


def rapidchecker(paths):
    """rapidchecker (AGPL) run as an external program, never imported."""
    r = subprocess.run([sys.executable, "-m", "rapidchecker", *map(str, paths)],
                       capture_output=True, text=True, timeout=120)
    return r.returncode, r.stdout + r.stderr


@needs_rapidchecker
def test_small_modules_pass_rapidchecker(tmp_path):
    t, q = small_joint_path(n=61)
    instr = instructions(t, q, robot_name="abb_irb120", zone="z7", custom_zones={"z7": 7.0})
    paths = []
    one = tmp_path / "ONE.mod"
    one.write_text(format_rapid(instr, "ONE", soft_servo=20))
    paths.append(one)
    for name, text in format_rapid(instr, "SPLIT", moves_per_module=3).items():
        (tmp_path / name).write_text(text)
        paths.append(tmp_path / name)
    code, out = rapidchecker(paths)
    assert code == 0, out
    # and it does reject a broken module (the check is not vacuous)
    bad = tmp_path / "BAD.mod"
    bad.write_text(one.read_text().replace("ENDPROC", "ENDPRO"))
    code, out = rapidchecker([bad])
    assert code != 0

"""FANUC TP ASCII: layout, names, pages, and the round trip through the reader."""

import re
from datetime import UTC, datetime

import numpy as np
import pytest
from conftest import mapped, small_joint_path

from planner.errors import InputError
from planner.export import format_tp, instructions
from planner.export.readback import parse_tp


@pytest.fixture(scope="module")
def fanuc():
    jt = mapped("fanuc_lrmate200ic")
    return jt, instructions(jt.times, jt.q, robot_name=jt.robot_name)


def test_round_trip_joints_and_cumulative_time(fanuc):
    jt, instr = fanuc
    text = format_tp(instr, "HEY")
    back = parse_tp(text)
    assert back.names == ("HEY",)
    assert np.abs(back.joints - instr.joints).max() <= 5e-4 + 1e-9     # 3 decimals
    # against the plan itself (the samples, controller convention)
    plan = np.degrees(jt.q[instr.indices])
    plan[:, 2] = np.degrees(jt.q[instr.indices, 2] - jt.q[instr.indices, 1])
    assert np.abs(back.joints - plan).max() <= 1e-3
    assert np.abs(back.time_ms - (jt.times[instr.indices] - jt.times[0]) * 1000).max() <= 1.0
    assert back.time_ms[-1] == 1200
    assert back.zones == instr.zones and back.approach == "10%"


def test_layout_follows_the_controller_listing(fanuc):
    _, instr = fanuc
    text = format_tp(instr, "HEY", approach_speed=20, comment="pen path", utool=2,
                     timestamp=datetime(2026, 3, 4, 5, 6, 7, tzinfo=UTC))
    lines = text.split("\n")
    assert lines[0] == "/PROG  HEY" and lines[1] == "/ATTR" and text.endswith("/END\n")
    for key in ("OWNER", "COMMENT", "CREATE", "MODIFIED", "LINE_COUNT", "PROTECT",
                "DEFAULT_GROUP"):
        assert re.search(rf"^{key}\s*= .*;$", text, re.M), key
    assert 'COMMENT\t\t= "pen path";' in lines
    assert "CREATE\t\t= DATE 26-03-04  TIME 05:06:07;" in lines
    assert "DEFAULT_GROUP\t= 1,*,*,*,*;" in lines
    assert f"LINE_COUNT\t= {len(instr)};" in lines
    assert [s for s in lines if s in ("/ATTR", "/MN", "/POS", "/END")] == \
        ["/ATTR", "/MN", "/POS", "/END"]
    assert lines[lines.index("/MN") + 1] == "   1:J P[1] 20% FINE ;"
    assert lines[lines.index("/MN") + 2] == f"   2:J P[2] {instr.durations_ms[1]}msec CNT100 ;"
    moves = re.findall(r"^ *\d+:J P\[\d+\] (\d+)msec (CNT\d+|FINE) ;$", text, re.M)
    assert len(moves) == len(instr) - 1
    assert all(1 <= int(ms) <= 32000 for ms, _ in moves)
    assert text.count("P[") == 2 * len(instr)
    block = text.split("/POS\n")[1].split("};")[0]
    assert block.startswith("P[1]{\n   GP1:\n\tUF : 0, UT : 2,\n\tJ1=")
    value = r" +-?\d+\.\d{3} deg"
    assert re.search(rf"\tJ1={value},\tJ2={value},\tJ3={value},"
                     rf"\n\tJ4={value},\tJ5={value},\tJ6={value}\n$", block)
    assert text.isascii() and "\r" not in text


@pytest.mark.parametrize("name,ok", [("HEY", True), ("A", True), ("PEN_2", True),
                                     ("ABCDEFGH", True), ("ABCDEFGHI", False),
                                     ("hey", False), ("1HEY", False), ("_HEY", False),
                                     ("HE Y", False), ("HÉY", False), ("", False)])
def test_program_names_are_validated(name, ok):
    t, q = small_joint_path()
    instr = instructions(t, q, robot_name="fanuc_lrmate200ic")
    if ok:
        assert format_tp(instr, name).startswith(f"/PROG  {name}\n")
    else:
        with pytest.raises(InputError, match="program name"):
            format_tp(instr, name)


def test_long_plans_split_into_pages_called_from_a_main_program(fanuc):
    jt, instr = fanuc
    files = format_tp(instr, "HEY", moves_per_page=50)
    pages = -(-len(instr) // 50)
    assert list(files) == ["HEY.ls"] + [f"HEY{k}.ls" for k in range(1, pages + 1)]
    main = files["HEY.ls"]
    calls = re.findall(r"^ *(\d+):  CALL (\w+) ;$", main, re.M)
    assert calls == [(str(k), f"HEY{k}") for k in range(1, pages + 1)]
    for k in range(1, pages + 1):
        page = files[f"HEY{k}.ls"]
        assert page.startswith(f"/PROG  HEY{k}\n")
        n_moves = len(re.findall(r"^ *\d+:J ", page, re.M))
        assert n_moves == min(50, len(instr) - 50 * (k - 1))
    assert "% FINE ;" in files["HEY1.ls"] and "%" not in files["HEY2.ls"].split("/MN")[1]
    back = parse_tp(files)
    np.testing.assert_array_equal(back.durations_ms, instr.durations_ms)
    assert np.abs(back.joints - instr.joints).max() <= 5e-4 + 1e-9
    with pytest.raises(InputError, match="8 characters"):
        format_tp(instr, "ABCDEFGH", moves_per_page=50)


def test_moves_beyond_the_msec_range_and_other_controllers_are_refused():
    t = np.linspace(0, 40, 4001)
    q = np.outer(t / 40, np.full(6, 0.1))          # a straight joint line: one long move
    instr = instructions(t, q, robot_name="fanuc_lrmate200ic", method="error",
                         tolerance=1e-3, max_step=40)
    assert instr.durations_ms.max() > 32000
    with pytest.raises(InputError, match="msec"):
        format_tp(instr, "SLOW")
    abb = instructions(*small_joint_path(), robot_name="abb_irb120")
    with pytest.raises(InputError, match="FANUC"):
        format_tp(abb, "ABB")


@pytest.mark.parametrize("kwargs", [{"comment": "x" * 17}, {"comment": 'a"b'},
                                    {"approach_speed": 0}, {"approach_speed": 101},
                                    {"uframe": 10}, {"utool": 0}, {"moves_per_page": 0}])
def test_bad_options_are_refused(kwargs):
    instr = instructions(*small_joint_path(), robot_name="fanuc_lrmate200ic")
    with pytest.raises(InputError):
        format_tp(instr, "HEY", **kwargs)


def test_dates_come_from_source_date_epoch_then_the_given_timestamp(monkeypatch):
    instr = instructions(*small_joint_path(), robot_name="fanuc_lrmate200ic")
    monkeypatch.delenv("SOURCE_DATE_EPOCH", raising=False)
    assert "DATE 70-01-01  TIME 00:00:00" in format_tp(instr, "HEY")
    assert "DATE 23-11-14  TIME 22:13:20" in format_tp(instr, "HEY", timestamp=1.7e9)
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "1000000000")
    assert "DATE 01-09-09  TIME 01:46:40" in format_tp(instr, "HEY", timestamp=1.7e9)
    monkeypatch.setenv("SOURCE_DATE_EPOCH", "soon")
    with pytest.raises(InputError, match="SOURCE_DATE_EPOCH"):
        format_tp(instr, "HEY")


def test_every_joint_is_written_at_9_3f_and_a_negative_zero_as_zero(fanuc):
    # The positions are formatted a block at a time: each value exactly as f"{v:9.3f}",
    # a value that rounds to -0.000 written " 0.000", whatever the others hold.
    import dataclasses

    _, instr = fanuc
    joints = np.array(instr.joints, dtype=float)
    specials = [-0.0004, 0.0004, -0.0, -0.00049, -10.0004, -100.0, 179.9996, -1e-12]
    joints[1:1 + len(specials), 0] = specials
    joints[2, 1:] = [-0.0002, -0.0, 0.0, -0.0001, 12.3456]
    text = format_tp(dataclasses.replace(instr, joints=joints), "HEY")
    written = re.findall(r"J(\d)= (.{9}) deg", text)
    assert len(written) == 6 * len(joints)
    for (j, value), v in zip(written, joints.ravel(), strict=True):
        expected = f"{v:9.3f}"
        expected = "    0.000" if expected.strip() == "-0.000" else expected
        assert value == expected, (j, v)
    assert "-0.000" not in text


def test_positions_as_written_are_read_by_their_layout_to_the_same_joints(fanuc,
                                                                         monkeypatch):
    # A position exactly as format_tp writes it is read by one match of its layout;
    # any other (J's in another order, other spacing) as before, one J at a time.
    from planner.export import readback

    _, instr = fanuc
    text = format_tp(instr, "HEY")

    class Refuse:
        def findall(self, *a):
            raise AssertionError("read one J at a time")

    with monkeypatch.context() as m:
        m.setattr(readback, "_TP_J", Refuse())
        fast = parse_tp(text)
    other = text.replace(" deg,\tJ2=", " deg,  \tJ2=")
    other, count = re.subn(r"(\tJ4=[^,]*deg),(\tJ5=[^,]*deg),(\tJ6=[^\n]*deg)\n",
                           r"\3,\2,\1\n", other)       # J6, J5, J4
    assert count == len(instr.joints)
    slow = parse_tp(other)
    np.testing.assert_array_equal(fast.joints, slow.joints)
    assert fast.zones == slow.zones
    np.testing.assert_array_equal(fast.durations_ms, slow.durations_ms)


def test_a_program_as_written_is_read_in_one_pass_to_the_line_by_line_numbers(
        fanuc, monkeypatch):
    # /MN and /POS exactly as format_tp writes them are read by one pass of each
    # section: the same Program as reading them line by line; a program with anything
    # else in them (an instruction between the moves, a line between the positions) is
    # read line by line (which refuses the instruction)
    from planner.export import readback

    _, instr = fanuc
    files = format_tp(instr, "HEY", moves_per_page=4)
    fast = parse_tp(files)
    with monkeypatch.context() as m:
        m.setattr(readback, "_tp_as_written", lambda s: None)
        slow = parse_tp(files)
    for name in ("durations_ms", "joints"):
        np.testing.assert_array_equal(getattr(fast, name), getattr(slow, name))
    assert (fast.zones, fast.approach, fast.names) == (slow.zones, slow.approach,
                                                       slow.names)
    text = format_tp(instr, "HEY")
    called = []
    real = readback._tp_as_written
    monkeypatch.setattr(readback, "_tp_as_written",
                        lambda s: called.append(real(s)) or called[-1])
    parse_tp(text)
    assert called[-1] is not None
    with pytest.raises(InputError, match="numbered joint move"):
        parse_tp(text.replace("\n   2:J", "\n  R[1]=0 ;\n   2:J", 1))
    assert called[-1] is None
    with pytest.raises(InputError, match="numbered joint move"):
        parse_tp(text.replace("\n/POS\n", "\n\n/POS\n", 1))      # an empty line
    assert called[-1] is None
    spaced = parse_tp(text.replace("\n};\nP[2]", "\n};\n\nP[2]", 1))
    assert called[-1] is None
    np.testing.assert_array_equal(spaced.joints, parse_tp(text).joints)

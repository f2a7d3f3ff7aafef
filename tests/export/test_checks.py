"""Input checks of the export helpers that the other test files do not reach."""

import dataclasses
import re
from datetime import datetime

import numpy as np
import pytest
from conftest import small_joint_path

from planner.errors import InputError
from planner.export import (
    fit_limits,
    format_joints_csv,
    format_rapid,
    format_tp,
    format_xml,
    instructions,
)
from planner.export._stamp import build_time
from planner.export.readback import parse_joints_csv, parse_rapid, parse_tp, parse_xml


def test_timestamps_must_be_aware_datetimes_or_numbers(monkeypatch):
    monkeypatch.delenv("SOURCE_DATE_EPOCH", raising=False)
    with pytest.raises(InputError, match="time zone"):
        build_time(datetime(2026, 1, 1))
    with pytest.raises(InputError, match="seconds since the epoch"):
        build_time("yesterday")
    assert build_time(86400.7).isoformat() == "1970-01-02T00:00:00+00:00"


@pytest.mark.parametrize("fmt", [format_xml, format_joints_csv])
def test_data_files_refuse_bad_shapes_and_unordered_times(fmt):
    t, q = small_joint_path()
    with pytest.raises(InputError, match=r"q \(N, 6\)"):
        fmt(t, q[:, :4])
    t2 = t.copy()
    t2[5] = t2[4]
    with pytest.raises(InputError, match="increase"):
        fmt(t2, q)


@pytest.mark.parametrize("kwargs,match", [({"max_factor": 1.0}, "max_factor"),
                                          ({"max_factor": np.inf}, "max_factor"),
                                          ({"rtol": 0.0}, "rtol"), ({"rtol": 1.0}, "rtol")])
def test_fit_limits_checks_its_options(kwargs, match):
    with pytest.raises(InputError, match=match):
        fit_limits(lambda s: None, **kwargs)


def test_instructions_need_a_1d_time_array_and_string_zones():
    t, q = small_joint_path()
    with pytest.raises(InputError, match="1-D"):
        instructions(t[:1], q[:1], robot_name="abb_irb120")
    with pytest.raises(InputError, match="1-D"):
        instructions(t[:, None], q, robot_name="abb_irb120")
    with pytest.raises(InputError, match="string"):
        instructions(t, q, robot_name="fanuc_lrmate200ic", zone=100)


def _abb_list(**changes):
    instr = instructions(*small_joint_path(), robot_name="abb_irb120")
    return dataclasses.replace(instr, **changes)


def test_rapid_rechecks_a_list_built_by_hand():
    instr = _abb_list()
    with pytest.raises(InputError, match="moves_per_module"):
        format_rapid(instr, "M", moves_per_module=0)
    zones = list(instr.zones)
    zones[2] = "z7"
    with pytest.raises(InputError, match="zone neither predefined nor declared"):
        format_rapid(_abb_list(zones=tuple(zones)), "M")
    joints = np.array(instr.joints)
    joints[1, 5] = 1200.0
    with pytest.raises(InputError, match="1000 deg"):
        format_rapid(_abb_list(joints=joints), "M")


def test_rapid_strings_stay_within_80_characters_with_the_longest_names():
    instr = _abb_list()
    name = "M" * 26                                    # + "_run" + 2 digits = 32
    texts = [format_rapid(instr, "M" * 32)]
    texts += format_rapid(instr, name, moves_per_module=1).values()
    for text in texts:
        for s in re.findall(r'"([^"]*)"', text):
            assert len(s) <= 80


@pytest.mark.parametrize("mangle,match", [
    (lambda s: s.replace("/PROG  ", "/PROGRAM "), "no /PROG"),
    (lambda s: s.replace("/POS\n", "/POSITIONS\n"), "/POS"),
    (lambda s: s.replace("   2:J P[2]", "   3:J P[2]"), "numbered joint move"),
    (lambda s: s.replace("P[3]{", "P[33]{"), "missing position"),
    (lambda s: s.replace("J5=", "J7=", 1), "J1…J6"),
], ids=["prog", "section", "numbering", "missing", "joints"])
def test_the_tp_reader_refuses_what_the_planner_does_not_write(mangle, match):
    instr = instructions(*small_joint_path(), robot_name="fanuc_lrmate200ic")
    text = format_tp(instr, "HEY")
    parse_tp(text)
    with pytest.raises(InputError, match=match):
        parse_tp(mangle(text))
    files = format_tp(instr, "HEY", moves_per_page=2)
    files["HEY.ls"] = files["HEY.ls"].replace("CALL", "KALL")
    with pytest.raises(InputError, match="calls no page"):
        parse_tp(files)


@pytest.mark.parametrize("mangle,match", [
    (lambda s: s.replace("MODULE HEY", "MOD HEY"), "not a RAPID module"),
    (lambda s: s.replace("],[9E+09", ",1.0],[9E+09", 1), "6 \\+ 6"),
    (lambda s: s.replace("PROC main()", "PROC start()"), "PROC main"),
], ids=["module", "target", "main"])
def test_the_rapid_reader_refuses_what_the_planner_does_not_write(mangle, match):
    text = format_rapid(_abb_list(), "HEY")
    parse_rapid(text)
    with pytest.raises(InputError, match=match):
        parse_rapid(mangle(text))


def test_the_xml_and_csv_readers_refuse_other_files():
    t, q = small_joint_path()
    with pytest.raises(InputError, match="trajectory"):
        parse_xml(format_xml(t, q).replace(b"<data", b"<info"))
    with pytest.raises(InputError, match="header"):
        parse_joints_csv(format_joints_csv(t, q).replace("t,q1", "time,q1"))

"""Every check of the readers and the processing functions, triggered once: each bad
input gives an `InputError` whose message names the problem (and the file and line)."""

import copy

import numpy as np
import pytest
from test_readers import TINY_BVH, vicon_csv, write_trc

from planner.errors import InputError
from planner.mocap import (
    fill_gaps,
    lowpass,
    read_raw,
    segment_at_speed_minima,
    segments_from_ranges,
    speed,
)


def raises(path, message):
    with pytest.raises(InputError) as info:
        read_raw(path)
    assert message in str(info.value)
    return str(info.value)


def last_data_rows_dropped(text, keep):
    head, motion = text.split("Frame Time: 0.01\r\n")
    rows = motion.splitlines(keepends=True)
    return head + "Frame Time: 0.01\r\n" + "".join(rows[:keep])


BVH_CASES = {
    "end of file": (lambda s: s[:s.index("  CHANNELS 6")], "unexpected end of file"),
    "brace": (lambda s: s.replace("ROOT root\n{", "ROOT root\n("), "tiny.bvh:3: expected '{'"),
    "offset count": (lambda s: s.replace("OFFSET 10 0 0", "OFFSET 10 0"),
                     "tiny.bvh:8: expected 'OFFSET x y z'"),
    "offset value": (lambda s: s.replace("OFFSET 10 0 0", "OFFSET 10 a 0"),
                     "tiny.bvh:8: OFFSET values must be numbers"),
    "channel count": (lambda s: s.replace("CHANNELS 3 X", "CHANNELS three X"),
                      "tiny.bvh:9: expected 'CHANNELS n names…'"),
    "channel repeat": (lambda s: s.replace("Xrotation Yrotation Zrotation",
                                           "Xrotation Xrotation Zrotation"),
                       "tiny.bvh:9: a channel repeats"),
    "keyword": (lambda s: s.replace("End Site", "End Sight"),
                "tiny.bvh:10: expected 'JOINT name', 'End Site' or '}'"),
    "end brace": (lambda s: s.replace("End Site\n    {", "End Site\n    ["),
                  "tiny.bvh:11: expected '{'"),
    "end offset count": (lambda s: s.replace("OFFSET 0 5 0", "OFFSET 0 5"),
                         "tiny.bvh:12: expected 'OFFSET x y z'"),
    "end offset value": (lambda s: s.replace("OFFSET 0 5 0", "OFFSET 0 b 0"),
                         "tiny.bvh:12: OFFSET values must be numbers"),
    "end close": (lambda s: s.replace("OFFSET 0 5 0\n    }", "OFFSET 0 5 0\n    {"),
                  "tiny.bvh:13: expected '}' closing the End Site"),
    "root": (lambda s: s.replace("ROOT root", "ROOT root extra"),
             "tiny.bvh:2: expected 'ROOT name'"),
    "motion": (lambda s: s.replace("MOTION", "MOTIONS"),
               "tiny.bvh:16: expected 'MOTION' after the hierarchy"),
    "names repeat": (lambda s: s.replace("JOINT arm", "JOINT root"), "joint names repeat"),
    "frames keyword": (lambda s: s.replace("Frames: 3", "Frame: 3"),
                       "tiny.bvh:17: expected 'Frames: n'"),
    "frames integer": (lambda s: s.replace("Frames: 3", "Frames: 3.5"),
                       "tiny.bvh:17: the frame count must be an integer"),
    "frame time keyword": (lambda s: s.replace("Frame Time: 0.01", "FrameTime: 0.01"),
                           "tiny.bvh:18: expected 'Frame Time: seconds'"),
    "frame time number": (lambda s: s.replace("Frame Time: 0.01", "Frame Time: abc"),
                          "tiny.bvh:18: the frame time must be a number"),
    "frame time positive": (lambda s: s.replace("Frame Time: 0.01", "Frame Time: 0"),
                            "tiny.bvh:18: the frame time must be positive"),
    "finite": (lambda s: s.replace("1 2 3 90 0 0 90 0 0", "1 2 3 inf 0 0 90 0 0"),
               "tiny.bvh:20: channel values must be finite"),
    "one frame": (lambda s: last_data_rows_dropped(s, 1), "fewer than 2 frames of motion"),
}


@pytest.mark.parametrize("case", list(BVH_CASES))
def test_bvh_checks(tmp_path, case):
    edit, message = BVH_CASES[case]
    path = tmp_path / "tiny.bvh"
    path.write_bytes(edit(TINY_BVH).encode())
    raises(path, message)


def test_bvh_unreadable_and_binary(tmp_path):
    (tmp_path / "folder.bvh").mkdir()
    raises(tmp_path / "folder.bvh", "cannot read")
    path = tmp_path / "binary.bvh"
    path.write_bytes(b"HIERARCHY\n\xff\xfe\x00")
    raises(path, "not a text file")


def trc_text(tmp_path, markers=("A", "B"), rows=5):
    path = tmp_path / "bad.trc"
    write_trc(path, list(markers), np.arange(rows * 3 * len(markers), dtype=float).reshape(
        rows, -1))
    return path.read_text()


def replace_line(text, index, new):
    lines = text.split("\n")
    lines[index] = new(lines[index])
    return "\n".join(lines)


TRC_CASES = {
    "short": (lambda s: "\n".join(s.split("\n")[:3]), "too short for a TRC file"),
    "path file type": (lambda s: s.replace("PathFileType", "PathType", 1),
                       "bad.trc:1: not a TRC file"),
    "rate number": (lambda s: replace_line(s, 2, lambda ln: "abc" + ln[3:]),
                    "bad.trc:3: DataRate: not a number"),
    "rate positive": (lambda s: replace_line(s, 2, lambda ln: "0" + ln[3:]),
                      "bad.trc:3: DataRate: must be positive"),
    "frame column": (lambda s: s.replace("Frame#", "Frame", 1),
                     "bad.trc:4: expected 'Frame#', 'Time' and the marker names"),
    "name missing": (lambda s: s.replace("Time\tA\t\t", "Time\t\t\t", 1),
                     "bad.trc:4: column[3]: a marker name is missing"),
    "no names": (lambda s: replace_line(s, 3, lambda ln: "Frame#\tTime"),
                 "bad.trc:4: no marker names"),
    "too many values": (lambda s: replace_line(s, 7, lambda ln: ln + "\t1\t2\t3"),
                        "bad.trc:8: expected at most 8 values, found 11"),
    "no time": (lambda s: replace_line(s, 7, lambda ln: "2\t\t" + ln.split("\t", 2)[2]),
                "bad.trc:8: column[2]: missing frame number or time"),
}


@pytest.mark.parametrize("case", list(TRC_CASES))
def test_trc_checks(tmp_path, case):
    edit, message = TRC_CASES[case]
    text = edit(trc_text(tmp_path))
    path = tmp_path / "bad.trc"
    path.write_text(text)
    raises(path, message)


def test_trc_repeated_names_one_row_and_unreadable(tmp_path):
    path = tmp_path / "bad.trc"
    path.write_text(trc_text(tmp_path, markers=("A", "A")))
    raises(path, "bad.trc:4: a marker name repeats (got 'A')")
    path.write_text(trc_text(tmp_path, rows=1))
    raises(path, "fewer than 2 data rows (1)")
    (tmp_path / "folder.trc").mkdir()
    raises(tmp_path / "folder.trc", "cannot read")


def vicon(markers=("A", "B"), rows=4):
    return vicon_csv(np.arange(rows * 3 * len(markers), dtype=float).reshape(rows, -1),
                     list(markers))


VICON_CASES = {
    "infinite": (lambda s: s.replace("\n2,0,6.00000", "\n2,0,inf"),
                 "bad.csv:14: Sub:A.X: must be finite"),
    "ends early": (lambda s: s[:s.index("Trajectories") + 17], "the Trajectories block ends"),
    "rate number": (lambda s: s.replace("Trajectories\n100", "Trajectories\nabc"),
                    "bad.csv:9: expected the rate (Hz) after 'Trajectories'"),
    "rate positive": (lambda s: s.replace("Trajectories\n100", "Trajectories\n0"),
                      "bad.csv:9: the rate must be positive"),
    "axes header": (lambda s: s.replace("Frame,Sub Frame,X", "Frame,SubFrame,X"),
                    "bad.csv:11: expected 'Frame,Sub Frame,X,Y,Z,…'"),
    "triples": (lambda s: s.replace("X,Y,Z,X,Y,Z", "X,Y,Z,X,Y,Z,X"),
                "bad.csv:11: the coordinate columns do not come in X,Y,Z triples"),
    "name missing": (lambda s: s.replace(",,Sub:A,,", ",,,,"),
                     "bad.csv:10: column[3]: a marker name is missing"),
    "xyz": (lambda s: s.replace("X,Y,Z,X,Y,Z", "X,Z,Y,X,Y,Z"),
            "bad.csv:11: Sub:A: expected X,Y,Z under each marker"),
    "units differ": (lambda s: s.replace(",,mm,mm,mm", ",,mm,m,mm"),
                     "bad.csv:12: the markers' units differ"),
    "too many values": (lambda s: s.replace("\n2,0,6.00000", "\n2,0,6.00000,9,9,9,9,9,9,9"),
                        "bad.csv:14: expected 8 values, found"),
    "frame missing": (lambda s: s.replace("\n2,0,6.00000", "\n,0,6.00000"),
                      "bad.csv:14: missing frame number"),
    "one row": (lambda s: s.replace("\n2,0,", "\n\n2,0,"), "fewer than 2 data rows in the"),
}


@pytest.mark.parametrize("case", list(VICON_CASES))
def test_vicon_csv_checks(tmp_path, case):
    edit, message = VICON_CASES[case]
    path = tmp_path / "bad.csv"
    text = edit(vicon())
    assert text != vicon() or case == "ends early"
    path.write_text(text)
    raises(path, message)


def test_vicon_repeated_marker(tmp_path):
    path = tmp_path / "bad.csv"
    path.write_text(vicon(markers=("A", "A")))
    raises(path, "bad.csv:10: a marker name repeats (got 'Sub:A')")


COLUMN = "Time,P[0],P[1],P[2]\n0,1,2,3\n0.01,1,2,3\n0.02,1,2,3\n"
COLUMN_CASES = {
    "empty": (lambda s: "\n\n", "empty file"),
    "unknown layout": (lambda s: "a,b\n1,2\n", "bad.csv:1: not a marker CSV"),
    "column name": (lambda s: s.replace("P[2]", "Q"),
                    "bad.csv:1: column[4]: expected a column named NAME[0..3] (got 'Q')"),
    "column repeats": (lambda s: s.replace("P[1]", "P[0]"),
                       "bad.csv:1: a column repeats (got 'P[0]')"),
    "column missing": (lambda s: s.replace(",P[2]", "").replace(",3\n", "\n"),
                       "bad.csv:1: P: a marker lacks one of its x, y, z columns"),
    "row width": (lambda s: s.replace("0.01,1,2,3", "0.01,1,2"),
                  "bad.csv:3: expected 4 values, found 3"),
    "missing time": (lambda s: s.replace("0.01,1,2,3", ",1,2,3"), "bad.csv:3: Time: missing time"),
    "one row": (lambda s: "Time,P[0],P[1],P[2]\n0,1,2,3\n", "fewer than 2 data rows (1)"),
    "decreasing": (lambda s: s.replace("0.02,1", "0.005,1"),
                   "bad.csv:3: Time: the time column must increase"),
}


@pytest.mark.parametrize("case", list(COLUMN_CASES))
def test_column_csv_checks(tmp_path, case):
    edit, message = COLUMN_CASES[case]
    path = tmp_path / "bad.csv"
    path.write_text(edit(COLUMN))
    raises(path, message)
    (tmp_path / "folder.csv").mkdir()
    raises(tmp_path / "folder.csv", "cannot read")


@pytest.fixture
def c3d_dict(tmp_path):
    """The dictionary ezc3d returns for a small valid file written here."""
    ezc3d = pytest.importorskip("ezc3d")
    c3d = ezc3d.c3d()
    c3d["parameters"]["POINT"]["RATE"]["value"] = [100.0]
    c3d["parameters"]["POINT"]["LABELS"]["value"] = ("a", "b")
    c3d["data"]["points"] = np.ones((4, 2, 10))
    c3d.add_parameter("POINT", "UNITS", "mm")
    c3d.write(str(tmp_path / "ok.c3d"))
    read = ezc3d.c3d(str(tmp_path / "ok.c3d"))
    return {"parameters": copy.deepcopy(dict(read["parameters"])),
            "header": copy.deepcopy(dict(read["header"])),
            "data": {"points": np.array(read["data"]["points"])}}


def c3d_case(c3d_dict, change):
    data = copy.deepcopy(c3d_dict)
    change(data)
    return data


C3D_CASES = {
    "no 3-D points": (lambda d: d["data"].__setitem__("points", np.ones((2, 2, 10))),
                      "POINT: no 3-D point data"),
    "one frame": (lambda d: (d["data"].__setitem__("points", np.ones((4, 2, 1))),
                             d["header"]["points"].__setitem__("last_frame", 0)),
                  "POINT:FRAMES: fewer than 2 frames"),
    "frame count": (lambda d: (d["header"]["points"].__setitem__("last_frame", 20),
                               d["parameters"]["POINT"]["FRAMES"].__setitem__("value", [21])),
                    "the point data has a different frame count from the header and from "
                    "POINT:FRAMES (got 10)"),
    "rate": (lambda d: d["parameters"]["POINT"]["RATE"].__setitem__("value", [0.0]),
             "POINT:RATE: must be a positive rate"),
}


@pytest.mark.parametrize("case", list(C3D_CASES))
def test_c3d_checks(tmp_path, monkeypatch, c3d_dict, case):
    import ezc3d

    change, message = C3D_CASES[case]
    monkeypatch.setattr(ezc3d, "c3d", lambda path: c3d_case(c3d_dict, change))
    raises(tmp_path / "ok.c3d", message)


def test_c3d_header_overflow_is_a_note(tmp_path, monkeypatch, c3d_dict):
    """A header frame range that disagrees while POINT:FRAMES matches the data (the
    16-bit header overflows on long recordings): read, with a note."""
    import ezc3d

    data = c3d_case(c3d_dict, lambda d: d["header"]["points"].__setitem__("last_frame", 3))
    monkeypatch.setattr(ezc3d, "c3d", lambda path: data)
    raw = read_raw(tmp_path / "ok.c3d")
    assert raw.times.size == 10
    assert any("frame range holds 4 frames; POINT:FRAMES and the data hold 10" in n
               for n in raw.notes)


def test_c3d_missing_file(tmp_path):
    raises(tmp_path / "missing.c3d", "missing.c3d: no such file")


def test_processing_argument_checks():
    t = np.arange(50) / 100.0
    x = np.column_stack([t, t**2, 0 * t])
    cases = [
        (lambda: lowpass(np.zeros((1, 3)), 100.0, 5.0), "samples: must have shape (N,)"),
        (lambda: lowpass(x, -1.0, 5.0), "rate: must be a positive rate in Hz"),
        (lambda: lowpass(x, 100.0, 5.0, order=0), "order: must be a positive integer"),
        (lambda: lowpass(x, 100.0, 5.0, order=2.5), "order: must be a positive integer"),
        (lambda: fill_gaps(t[:-1], x), "times: must have one time per sample"),
        (lambda: fill_gaps(t, x, context=0), "context: must be a positive integer"),
        (lambda: speed(t[:-1], x), "samples: must be (N,) times and (N, d) samples"),
        (lambda: segment_at_speed_minima(t, x, min_duration=0),
         "min_duration: must be a positive duration"),
        (lambda: segments_from_ranges(t, [(0.001, 0.005)]), "ranges[0]: holds fewer than 2"),
    ]
    for call, message in cases:
        with pytest.raises(InputError) as info:
            call()
        assert message in str(info.value), message

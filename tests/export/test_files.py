"""The XML of Fig. 7.10 and joints.csv: structure and round trips."""

import numpy as np
import pytest
from conftest import mapped, small_joint_path
from lxml import etree

from planner.errors import InputError
from planner.export import format_joints_csv, format_xml
from planner.export.readback import parse_joints_csv, parse_xml


def test_xml_has_the_structure_of_figure_7_10(arm):
    jt = mapped(arm)
    data = format_xml(jt.times, jt.q)
    assert data.startswith(b"<?xml version='1.0' encoding='UTF-8'?>\n<trajectory>")
    root = etree.fromstring(data)
    assert root.tag == "trajectory" and root[0].tag == "data"
    assert set(root[0].attrib) == {"dt", "tf"}
    points = root[1:]
    assert len(points) == jt.times.size and {p.tag for p in points} == {"point"}
    assert all(list(p.attrib) == ["t", "q1", "q2", "q3", "q4", "q5", "q6"] for p in points)


def test_xml_round_trip_in_degrees(arm):
    jt = mapped(arm)
    dt, tf, t, q = parse_xml(format_xml(jt.times, jt.q))
    assert dt == pytest.approx(1e-3, abs=1e-9) and tf == pytest.approx(1.2, abs=1e-9)
    assert np.abs(t - (jt.times - jt.times[0])).max() <= 5e-7
    assert np.abs(q - np.degrees(jt.q)).max() <= 5e-5 + 1e-12


def test_csv_round_trip_in_radians_with_a_units_line(arm):
    jt = mapped(arm)
    text = format_joints_csv(jt.times, jt.q, robot_name=arm)
    first, header = text.split("\n")[:2]
    assert first.startswith("#") and "s" in first and "rad" in first and arm in first
    assert header == "t,q1,q2,q3,q4,q5,q6"
    t, q = parse_joints_csv(text)
    assert np.abs(t - (jt.times - jt.times[0])).max() <= 5e-7
    assert np.abs(q - jt.q).max() <= 5e-10
    assert "-0.000000000," not in text


def test_nan_and_bad_shapes_are_refused():
    t, q = small_joint_path()
    q = q.copy()
    q[3, 2] = np.nan
    for fmt in (format_xml, format_joints_csv):
        with pytest.raises(InputError, match="finite"):
            fmt(t, q)
        with pytest.raises(InputError):
            fmt(t, q[:, :4])


def test_the_xml_as_written_is_read_without_the_parser_to_the_same_numbers(arm,
                                                                         monkeypatch):
    # trajectory.xml exactly as format_xml writes it is read without the parser (3–4 times
    # faster than the XML parser): the same numbers; anything else goes to the parser.
    jt = mapped(arm)
    data = format_xml(jt.times, jt.q - 0.3)
    with monkeypatch.context() as m:
        m.setattr(etree, "fromstring", lambda *a, **k: pytest.fail("parsed"))
        fast = parse_xml(data)
    variants = [data.replace(b'"/>\n', b'" />\n', 1),                 # other layouts
                data.replace(b"\n  <point", b"\n    <point", 1),
                data.replace(b"'UTF-8'", b'"UTF-8"')]
    parsed, seen, real = [], [], etree.fromstring
    for variant in variants:
        with monkeypatch.context() as m:
            m.setattr(etree, "fromstring", lambda *a, **k: seen.append(1) or real(*a, **k))
            parsed.append(parse_xml(variant))
    assert len(seen) == len(variants)
    for other in parsed:
        assert fast[:2] == other[:2]
        np.testing.assert_array_equal(fast[2], other[2])
        np.testing.assert_array_equal(fast[3], other[3])
    assert fast[3].shape == (jt.times.size, 6)


def test_joints_csv_is_the_text_of_savetxt():
    # joints.csv's rows formatted without np.savetxt's per-row calls: the same text.
    import io

    rng = np.random.default_rng(4)
    t = np.arange(500) * 1e-3
    q = rng.normal(0, 2, (500, 6))
    q[:20] = rng.uniform(-1e-9, 1e-9, (20, 6))       # values written as ±0.000000000
    q[20, :] = -0.0
    buf = io.StringIO()
    np.savetxt(buf, np.column_stack([t - t[0], q]), fmt=["%.6f"] + ["%.9f"] * 6,
               delimiter=",")
    body = format_joints_csv(t, q).split("\n", 2)[2]
    assert body == buf.getvalue().replace("-0.000000000", "0.000000000")


def _per_row_xml(times, q) -> bytes:
    """trajectory.xml formatted one row at a time with ``%`` (the reference text)."""
    rel = times - times[0]
    dt = float(np.median(np.diff(times))) if times.size > 1 else 0.0
    row = ('  <point t="%.6f" q1="%.4f" q2="%.4f" q3="%.4f" q4="%.4f" q5="%.4f" '
           'q6="%.4f"/>')
    lines = ["<?xml version='1.0' encoding='UTF-8'?>", "<trajectory>",
             f'  <data dt="{dt:.6f}" tf="{rel[-1]:.6f}"/>']
    lines += [row % tuple(r) for r in np.column_stack([rel, np.degrees(q)]).tolist()]
    lines.append("</trajectory>\n")
    return "\n".join(lines).encode("utf-8")


def test_the_xml_numbers_are_the_text_of_percent_formatting():
    # the vectorized formatter gives the bytes of "%.4f" per value, halves (rounded to
    # even on the exact binary value), values within an ulp of a half, -0.0000 and
    # values of 10,000 or more (formatted per row) included
    rng = np.random.default_rng(7)
    n = 4000
    t = 12.5 + np.arange(n) * 1e-3
    deg = rng.uniform(-400, 400, (n, 6))
    deg[:300] = np.round(deg[:300], 4) + 0.00005                 # near halves
    deg[300:600] = rng.integers(-64000, 64000, (300, 6)) / 32.0   # exact halves
    deg[600:610] = rng.uniform(-1e-6, 1e-6, (10, 6))              # ±0.0000
    deg[610] = -0.0
    deg[611] = [0.03125, -0.03125, 0.00005, 0.00015, 9999.99994, -9999.99994]
    q = np.radians(deg)
    assert format_xml(t, q) == _per_row_xml(t, q)
    big = q.copy()
    big[5, 2] = np.radians(12345.0)                                # beyond the tables
    assert format_xml(t, big) == _per_row_xml(t, big)
    assert b'q3="12345.0000"' in format_xml(t, big)


def test_the_xml_as_written_read_without_the_parser_is_compared_with_its_writing(
        monkeypatch):
    # a file whose every number reads well but that is not byte for byte what
    # format_xml writes of them (another attribute name, a leading zero, a plus sign,
    # an exponent, two points, a space more) is read by the XML parser, never by the
    # quotes alone
    t = np.arange(50) * 1e-3
    q = np.radians(np.random.default_rng(3).uniform(-90, 90, (50, 6)))
    data = format_xml(t, q)
    line = data.split(b"\n")[3]
    value = line.split(b'"')[3]                       # q1 of the first point
    variants = [data.replace(b' q1="', b' q7="', 1),
                data.replace(b'q1="' + value, b'q1="0' + value, 1),
                data.replace(b'q1="' + value, b'q1="+' + value.lstrip(b"-"), 1),
                data.replace(b'q1="' + value, b'q1="' + value + b"e0", 1),
                data.replace(b' q2="', b'  q2="', 1)]
    seen, real = [], etree.fromstring
    monkeypatch.setattr(etree, "fromstring",
                        lambda *a, **k: seen.append(1) or real(*a, **k))
    for k, variant in enumerate(variants):
        assert variant != data
        try:
            parse_xml(variant)
        except Exception:                             # noqa: BLE001 — the parser's error
            pass
        assert len(seen) == k + 1, variant.split(b"\n")[3]
    parse_xml(data)
    assert len(seen) == len(variants)


def test_joints_csv_numbers_near_halves_and_large_are_the_text_of_savetxt():
    # joints.csv by columns: values within an ulp of a half of the last digit rounded as
    # "%.9f" rounds them, a value beyond the digit tables (per row) too
    import io

    rng = np.random.default_rng(8)
    t = np.arange(300) * 1e-3
    q = rng.normal(0, 2, (300, 6))
    q[:100] = np.round(q[:100], 9) + 5e-10
    q[100:120] = rng.integers(-2 ** 20, 2 ** 20, (20, 6)) / 2 ** 11
    q[150, 4] = 12345.678
    for values in (q[:149], q):
        buf = io.StringIO()
        np.savetxt(buf, np.column_stack([t[:len(values)], values]),
                   fmt=["%.6f"] + ["%.9f"] * 6, delimiter=",")
        body = format_joints_csv(t[:len(values)], values).split("\n", 2)[2]
        assert body == buf.getvalue().replace("-0.000000000", "0.000000000")

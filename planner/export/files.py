"""The joint trajectory as data files: the XML of the seed's Fig. 7.10 and ``joints.csv``.

* XML (§7.3.3, Fig. 7.10)::

      <?xml version='1.0' encoding='UTF-8'?>
      <trajectory>
        <data dt="0.001000" tf="1.200000"/>
        <point t="0.000000" q1="19.0000" q2="23.4000" ... q6="22.7000"/>
        ...
      </trajectory>

  ``dt`` and ``tf`` in s (``dt`` the median step, ``tf`` the duration), ``t`` in s from the
  first point (6 decimals), joints in degrees (4 decimals), the model's convention (for the
  ABB, the IRC5's values; for the FANUC, J3 is the serial q3, not the controller's).
* CSV: a ``#`` line with the units, then ``t,q1,…,q6``: s (6 decimals) and rad (9 decimals),
  model convention.

Both take every sample given (the seed kept 1 ms in the XML and decimated on the robot).
"""

from __future__ import annotations

import functools
import io

import numpy as np

from planner import _checks
from planner.errors import InputError


def _samples(times, q):
    t = _checks.float_array(times, "times")
    q = _checks.float_array(q, "q")
    if t.ndim != 1 or t.size < 1 or q.shape != (t.size, 6):
        raise InputError(f"need times (N,) and q (N, 6), got {t.shape} and {q.shape}",
                         name="q")
    _checks.finite(t, "times")
    _checks.finite(q, "q")
    _checks.increasing(t, "times")
    return t, q


def subsample(times: np.ndarray, step: float) -> np.ndarray:
    """Indices of the samples on the grid ``step`` (s) from times[0], plus the last one
    (the samples are taken evenly spaced: every round(step / Δt)-th)."""
    dt = times[1] - times[0] if times.size > 1 else step
    k = max(1, int(round(step / dt)))
    idx = np.arange(0, times.size, k)
    if idx[-1] != times.size - 1:
        idx = np.r_[idx, times.size - 1]
    return idx


def format_xml(times, q) -> bytes:
    """The XML trajectory file of Fig. 7.10 (times (N,) s, q (N, 6) rad → degrees).

    Fixed element names and numbers only, so the file is well-formed by construction
    (tests/export/test_files.py parses it); the bytes are those lxml writes for the same
    tree (2-space indentation). The numbers are formatted by `_fixed_columns` (86,500
    points in about 0.07 s, 4–5× faster than ``%`` per row; the same text).
    """
    t, q = _samples(times, q)
    rel = t - t[0]
    dt = float(np.median(np.diff(t))) if t.size > 1 else 0.0
    return xml_document(dt, float(rel[-1]), rel, np.degrees(q))


#: trajectory.xml's point line: the attributes and how many decimals each is written with.
XML_POINT = (("t", 6), ("q1", 4), ("q2", 4), ("q3", 4), ("q4", 4), ("q5", 4), ("q6", 4))


def xml_document(dt: float, tf: float, rel, deg) -> bytes:
    """trajectory.xml's bytes of ``dt`` and ``tf`` (s), the times from the first point
    ``rel`` (N,) s and the joints ``deg`` (N, 6) degrees, as `format_xml` writes them
    (also what `planner.export.readback.parse_xml` compares a file with)."""
    head = ("<?xml version='1.0' encoding='UTF-8'?>\n<trajectory>\n"
            f'  <data dt="{dt:.6f}" tf="{tf:.6f}"/>\n').encode()
    columns = [rel] + [deg[:, j] for j in range(6)]
    points = _point_lines(columns)
    if points is None:                  # numbers too large for the tables: per row
        row = "  <point " + " ".join(f'{k}="%.{d}f"' for k, d in XML_POINT) + "/>\n"
        points = "".join(row % tuple(r) for r in zip(*(c.tolist() for c in columns),
                                                   strict=True)).encode()
    return head + points + b"</trajectory>\n"


def _point_lines(columns) -> bytes | None:
    """The ``<point .../>`` lines of the columns (t, q1…q6), or ``None`` when a value is
    beyond `_fixed_columns`' range."""
    names = [name for name, _ in XML_POINT]
    seps = [f'  <point {names[0]}="'] + [f'" {name}="' for name in names[1:]]
    return _rows(columns, [d for _, d in XML_POINT], seps, '"/>\n')


def _rows(columns, decimals, seps, end: str) -> bytes | None:
    """The text of rows ``seps[0] x_0 seps[1] x_1 … end``, each x_k ``"%.{decimals[k]}f"``
    of column k (N,) (`_fixed_columns`), or ``None`` when a value is beyond its range."""
    n = columns[0].size
    parts = []
    for sep, digits, values in zip(seps, decimals, columns, strict=True):
        if sep:
            parts.append(_constant(sep, n))
        blocks = _fixed_columns(values, digits)
        if blocks is None:
            return None
        parts += blocks
    parts.append(_constant(end, n))
    if not n:
        return b""
    text = np.concatenate(parts, axis=1).ravel()
    return text[text != 0].tobytes()


def _constant(text: str, n: int) -> np.ndarray:
    row = np.frombuffer(text.encode(), dtype=np.uint8)
    return np.broadcast_to(row, (n, row.size))


@functools.cache
def _digit_table(width: int, lead: bool = False) -> np.ndarray:
    """(10**width, width) ASCII digits of 0 … 10**width − 1, zero-padded (``lead``: the
    leading zeros as 0 bytes, one digit kept for 0)."""
    rows = "".join(("%*d" if lead else "%0*d") % (width, v) for v in range(10 ** width))
    table = np.frombuffer(rows.encode(), dtype=np.uint8).reshape(-1, width).copy()
    table[table == ord(" ")] = 0
    return table


def _fixed_columns(x, decimals: int) -> list | None:
    """``"%.{decimals}f" % v`` for each v of x (N,), as (N, ·) uint8 blocks whose bytes,
    0 bytes dropped, are that text: sign, integer part, point, decimals; ``None`` when
    some |v| rounds to 10,000 or more.

    The digits are those of n = round(|v|·10^decimals) (halves to even, as ``%`` rounds
    the exact binary value): rint of the floating-point product is that n unless the
    product lies within a few units in the last place of a half (its own rounding could
    then cross it): those values are rounded by ``%`` itself."""
    x = np.asarray(x, dtype=float)
    y = np.abs(x) * 10.0 ** decimals
    n = np.rint(y)
    if x.size and not n.max() < 10.0 ** (4 + decimals):
        return None
    near_half = np.abs(np.abs(y - n) - 0.5) <= 4 * np.spacing(y.max(initial=0.0))
    n = n.astype(np.int64)
    for i in np.flatnonzero(near_half).tolist():
        n[i] = int(f"{abs(float(x[i])):.{decimals}f}".replace(".", ""))
        if n[i] >= 10 ** (4 + decimals):
            return None
    whole, frac = np.divmod(n, 10 ** decimals)
    parts = [np.where(np.signbit(x), ord("-"), 0).astype(np.uint8)[:, None],
             np.take(_digit_table(4, lead=True), whole, axis=0),
             np.full((x.size, 1), ord("."), dtype=np.uint8)]
    left = decimals
    while left:
        width = min(4, left)
        left -= width
        chunk, frac = divmod(frac, 10 ** left) if left else (frac, None)
        parts.append(np.take(_digit_table(width), chunk, axis=0))
    return parts


def format_joints_csv(times, q, *, robot_name: str | None = None) -> str:
    """``joints.csv``: times (N,) s and model joints q (N, 6) rad, one row per sample."""
    t, q = _samples(times, q)
    who = f" of {robot_name}" if robot_name else ""
    buf = io.StringIO()
    buf.write(f"# t: s from the start; q1..q6: rad, model convention{who}\n")
    buf.write("t,q1,q2,q3,q4,q5,q6\n")
    data = np.column_stack([t - t[0], q])
    # np.savetxt's text (the same format per row), by columns (`_rows`)
    text = _rows(list(data.T), [6] + [9] * 6, [""] + [","] * 6, "\n")
    if text is None:
        row = ",".join(["%.6f"] + ["%.9f"] * 6) + "\n"
        text = "".join(map(row.__mod__, map(tuple, data.tolist()))).encode()
    buf.write(text.decode())
    return buf.getvalue().replace("-0.000000000", "0.000000000")

"""PNG plots: valid files of the stated size, curves and markers where they belong."""

from __future__ import annotations

import struct

import numpy as np
import pytest

from planner.errors import InputError
from planner.mj import mjto
from planner.viz import plots


def png_size(path):
    data = path.read_bytes()
    assert data[:8] == b"\x89PNG\r\n\x1a\n"
    assert data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


def count_color(path, hex_color):
    from matplotlib.image import imread

    img = (imread(path)[..., :3] * 255).round().astype(int)
    rgb = [int(hex_color[i:i + 2], 16) for i in (1, 3, 5)]
    return int(np.all(img == rgb, axis=-1).sum())


def expected(size):
    return (int(size[0] * plots.DPI), int(size[1] * plots.DPI))


@pytest.fixture(scope="module")
def trajectory():
    pts = np.array([[0, 0, 0], [0.1, 0.05, 0], [0.2, 0.0, 0.02], [0.25, -0.05, 0.0]])
    traj = mjto(pts, 2.0)
    t, v = traj.sample(0.01, derivatives=3)
    return traj, t, v


def test_tcp(tmp_path, trajectory):
    traj, t, v = trajectory
    with_via = plots.plot_tcp(tmp_path / "tcp.png", t, *v, via_times=traj.breaks)
    without = plots.plot_tcp(tmp_path / "tcp0.png", t, *v)
    assert png_size(with_via) == png_size(without) == expected(plots.TCP_SIZE)
    assert count_color(with_via, plots.VIA_COLOR) > 50
    assert count_color(without, plots.VIA_COLOR) == 0
    for color in plots.AXIS_COLORS:
        assert count_color(without, color) > 100
    assert sorted(p.name for p in tmp_path.iterdir()) == ["tcp.png", "tcp0.png"]


def test_tcp_overwrites_atomically_and_checks_input(tmp_path, trajectory):
    _, t, v = trajectory
    out = tmp_path / "tcp.png"
    out.write_bytes(b"old")
    plots.plot_tcp(out, t, *v)
    assert png_size(out) == expected(plots.TCP_SIZE)
    with pytest.raises(InputError, match="pos.*one row per time"):
        plots.plot_tcp(out, t, v[0][:-1], v[1], v[2], v[3])
    with pytest.raises(InputError, match="times.*increase"):
        plots.plot_tcp(out, t[::-1], *v)
    with pytest.raises(InputError, match="no such folder"):
        plots.plot_tcp(tmp_path / "missing" / "x.png", t, *v)
    assert [p.name for p in tmp_path.iterdir()] == ["tcp.png"]


def test_compare(tmp_path, trajectory):
    _, t, v = trajectory
    speed = np.linalg.norm(v[1], axis=1)
    one = {"optimized": (t, v[0], speed, 1.5)}
    two = one | {"assembly": (t, v[0] + 0.05, 1.3 * speed, 3.0)}
    a = plots.plot_compare(tmp_path / "one.png", one)
    b = plots.plot_compare(tmp_path / "two.png", two)
    assert png_size(a) == png_size(b) == expected(plots.COMPARE_SIZE)
    assert count_color(a, "#1f77b4") > 100   # first method: matplotlib's C0
    assert count_color(a, "#ff7f0e") == 0    # no second method
    assert count_color(b, "#ff7f0e") > 100
    with pytest.raises(InputError, match="non-empty"):
        plots.plot_compare(tmp_path / "x.png", {})
    with pytest.raises(InputError, match="speed"):
        plots.plot_compare(tmp_path / "x.png", {"m": (t, v[0], speed[:-1], 1.0)})


class Violation:
    def __init__(self, kind, joint, t_peak, value, t_start=None, t_end=None):
        self.kind, self.joint, self.t_peak, self.value = kind, joint, t_peak, value
        self.t_start, self.t_end = t_start, t_end


def joint_data(n=6):
    t = np.linspace(0, 10, 1001)
    q = np.column_stack([np.sin(t + j) for j in range(n)])
    qd = np.column_stack([np.cos(t + j) for j in range(n)])
    tau = 10 * q
    return t, q, qd, tau


def test_joints_marks_violations_only_when_there_are(tmp_path):
    t, q, qd, tau = joint_data()
    limits = dict(lower=-np.ones(6) * 0.9, upper=np.ones(6) * 0.9,
                  velocity=np.ones(6) * 0.95, torque=None)
    clean = plots.plot_joints(tmp_path / "clean.png", t, q, qd, tau, limits)
    bad = plots.plot_joints(tmp_path / "bad.png", t, q, qd, tau, limits, violations=[
        Violation("position", 2, 0.57, 1.0, 0.3, 0.9), Violation("velocity", 6, 1.3, -0.99),
        Violation("acceleration", 1, 2.0, 5.0)])
    assert png_size(clean) == png_size(bad) == expected(plots.JOINTS_SIZE)
    assert count_color(clean, plots.VIOLATION_COLOR) == 0
    assert count_color(bad, plots.VIOLATION_COLOR) > 20
    assert count_color(clean, plots.LIMIT_COLOR) > 100
    nolimits = plots.plot_joints(tmp_path / "nolim.png", t, q, qd, None, None)
    assert count_color(nolimits, plots.LIMIT_COLOR) < count_color(clean, plots.LIMIT_COLOR)


def test_joints_accepts_dict_limits_and_checks_input(tmp_path):
    t, q, qd, tau = joint_data(3)
    out = plots.plot_joints(tmp_path / "j.png", t, q, qd, tau,
                            {"lower": [-1, -1, -1], "upper": [1, 1, 1], "torque": [9, 9, 9]})
    assert png_size(out)[0] == expected(plots.JOINTS_SIZE)[0]
    with pytest.raises(InputError, match="limits.upper"):
        plots.plot_joints(tmp_path / "j.png", t, q, qd, tau, {"upper": [1, 1]})
    with pytest.raises(InputError, match="joint out of range"):
        plots.plot_joints(tmp_path / "j.png", t, q, qd, tau, None,
                          violations=[Violation("position", 4, 1.0, 1.0)])
    with pytest.raises(InputError, match="qd"):
        plots.plot_joints(tmp_path / "j.png", t, q, qd[:, :2], tau, None)


def test_plots_module_does_not_import_matplotlib_at_import():
    import subprocess
    import sys

    code = "import sys, planner.viz.plots; print('matplotlib' in sys.modules)"
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True)
    assert out.stdout.strip() == "False"


def _collect_figures(monkeypatch) -> list:
    """The figures the plots save from now on, in order (each still written)."""
    figures = []
    save = plots._save
    monkeypatch.setattr(plots, "_save", lambda fig, path: (figures.append(fig),
                                                           save(fig, path))[1])
    return figures


def test_joints_tick_labels_stay_in_their_column(tmp_path, monkeypatch):
    """Tiny torques (a wrist joint's 2e-4 N·m) are written with an offset/exponent, not as
    long labels such as '−0.000150' that run into the plot on their left."""
    t, q, qd, tau = joint_data()
    tau = tau.copy()
    tau[:, 5] = -2e-4 + 5e-5 * np.sin(3 * t)
    figures = _collect_figures(monkeypatch)
    plots.plot_joints(tmp_path / "j.png", t, q, qd, tau, None)
    fig, = figures
    renderer = fig.canvas.get_renderer()
    axes = np.array(fig.axes).reshape(-1, 3)
    for row in axes:
        for left, ax in zip(row[:-1], row[1:], strict=True):
            right_edge = left.get_window_extent(renderer).x1
            labels = ax.get_yticklabels() + ax.texts     # (the plots draw their own)
            assert len(labels) >= 3
            for label in labels:
                if label.get_visible() and label.get_text():
                    assert label.get_window_extent(renderer).x0 > right_edge, label


def test_the_via_lines_draw_the_pixels_of_vlines():
    # tcp.png's via times: one LineCollection of one path offset to each via time (Agg
    # draws it once and copies it: vlines' 1,500 paths took half of tcp.png's time for
    # a page), drawn pixel for pixel as vlines draws (overlapping lines darker).
    x = np.sort(np.random.default_rng(2).uniform(0.0, 80.0, 1500))
    images = []
    for own in (True, False):
        fig = plots._figure((4.0, 3.0))
        ax = fig.subplots()
        ax.plot([0.0, 80.0], [-3.0, 5.0])
        ax.set_xlim(-2.0, 82.0)
        if own:
            lines = plots._vertical_lines(ax, x, color=plots.VIA_COLOR, lw=0.5, alpha=0.4)
        else:
            lines = ax.vlines(x, 0, 1, transform=ax.get_xaxis_transform(),
                              color=plots.VIA_COLOR, lw=0.5, alpha=0.4)
        fig.canvas.draw()
        count = len(lines.get_offsets()) if own else len(lines.get_segments())
        if own:
            assert len(lines.get_paths()) == 1
        images.append((np.asarray(fig.canvas.buffer_rgba()).copy(), ax.get_ylim(),
                       tuple(ax.dataLim.intervalx), count))
    (a, ylim_a, xlim_a, n_a), (b, ylim_b, xlim_b, n_b) = images
    assert n_a == n_b == x.size and ylim_a == ylim_b and xlim_a == xlim_b
    np.testing.assert_array_equal(a, b)


def test_joints_labels_are_plain_text(tmp_path, monkeypatch):
    """joints.png writes no math text (parsing it was a quarter of the plot's time): tick
    labels in plain digits with a unicode minus, a small panel's exponent as '×10⁻⁴'."""
    t, q, qd, tau = joint_data()
    tau = tau.copy()
    tau[:, 5] = -2e-4 + 5e-5 * np.sin(3 * t)
    figures = _collect_figures(monkeypatch)
    plots.plot_joints(tmp_path / "j.png", t, q, qd, tau, None)
    fig, = figures
    texts = [fig.texts, *(ax.texts for ax in fig.axes)]
    for ax in fig.axes:
        texts.append(ax.get_xticklabels() + ax.get_yticklabels())
        texts.append([ax.yaxis.get_offset_text(), ax.title, ax.xaxis.label, ax.yaxis.label])
    strings = [text.get_text() for group in texts for text in group]
    assert strings and not any("$" in s for s in strings)
    assert any("−" in s for s in strings)      # negative ticks: a unicode minus
    wrist = np.array(fig.axes).reshape(-1, 3)[5, 2]
    assert "×10⁻⁴" in [text.get_text() for text in wrist.texts]


def test_plots_make_ticks_only_inside_the_view(tmp_path, monkeypatch, trajectory):
    """matplotlib makes a tick (five artists) per location of the locator, drawn or not:
    the locators give only the ticks inside the view, the same ones drawn."""
    _, t, v = trajectory
    figures = _collect_figures(monkeypatch)
    plots.plot_joints(tmp_path / "j.png", *joint_data(), None)
    plots.plot_tcp(tmp_path / "tcp.png", t, *v, via_times=[0.5, 1.0])
    for fig in figures:
        for ax in fig.axes:
            for axis, (lo, hi) in ((ax.xaxis, ax.get_xlim()), (ax.yaxis, ax.get_ylim())):
                locs = axis.get_majorticklocs()
                assert np.all((locs >= min(lo, hi) - 1e-9) & (locs <= max(lo, hi) + 1e-9))
                assert len(axis.majorTicks) <= max(len(locs), 1)


def test_joints_draw_their_own_ticks_where_matplotlib_would(tmp_path, monkeypatch):
    """joints.png's ticks are one marker line and plain texts per panel (matplotlib's own
    ticks were two thirds of its drawing): at the nice locations inside the view, the
    labels left of the panel (right of the panel on their left), the row's name left of
    them."""
    from matplotlib.markers import TICKLEFT
    from matplotlib.ticker import MaxNLocator

    t, q, qd, tau = joint_data()
    figures = _collect_figures(monkeypatch)
    plots.plot_joints(tmp_path / "j.png", t, q, qd, tau, None)
    fig, = figures
    renderer = fig.canvas.get_renderer()
    for k, ax in enumerate(fig.axes):
        assert len(ax.yaxis.get_majorticklocs()) == 0     # no matplotlib ticks
        lo, hi = ax.get_ylim()
        want = MaxNLocator(nbins=4, steps=plots.NICE_STEPS).tick_values(lo, hi)
        want = want[(want >= lo) & (want <= hi)]
        marks, = [line for line in ax.lines if line.get_marker() == TICKLEFT]
        np.testing.assert_allclose(marks.get_ydata(), want)
        labels = [text for text in ax.texts if text.get_horizontalalignment() == "right"]
        assert len(labels) == want.size
        box = ax.get_window_extent(renderer)
        for label in labels:
            extent = label.get_window_extent(renderer)
            assert extent.x1 < box.x0 and box.y0 - 1 <= extent.y0 + extent.height / 2
        if k % 3 == 0:
            assert ax.yaxis.label.get_window_extent(renderer).x1 < min(
                label.get_window_extent(renderer).x0 for label in labels)
    for ax in fig.axes[-3:]:
        assert len(ax.xaxis.get_majorticklocs()) == 0 and ax.get_xlabel() == "t (s)"
        assert "10" in [text.get_text() for text in ax.texts]


def test_png_bytes_are_the_canvas_pixels_unfiltered():
    """The PNGs hold exactly the pixels Agg draws (as savefig's would), written as RGBA
    rows without PNG filters (Pillow's filter search took two thirds of the encoding),
    with the resolution (pHYs) of `plots.DPI`."""
    import io
    import zlib

    from matplotlib.image import imread

    fig = plots._figure((3.0, 2.0))
    ax = fig.subplots()
    ax.plot([0.0, 1.0], [0.0, 1.0], color="#1f77b4")
    ax.set_title("−0.5 ×10⁻⁴")
    data = plots.png_bytes(fig)
    expected_pixels = np.asarray(fig.canvas.buffer_rgba())
    saved = io.BytesIO()
    fig.savefig(saved, format="png", dpi=plots.DPI)
    np.testing.assert_array_equal(imread(io.BytesIO(data)), imread(io.BytesIO(saved.getvalue())))
    np.testing.assert_array_equal((imread(io.BytesIO(data)) * 255).round(), expected_pixels)
    assert data == plots.png_bytes(fig)     # the same bytes again
    chunks, at = {}, 8
    while at < len(data):
        size, = struct.unpack(">I", data[at:at + 4])
        tag = data[at + 4:at + 8].decode()
        chunks.setdefault(tag, []).append(data[at + 8:at + 8 + size])
        at += 12 + size
    assert list(chunks)[0] == "IHDR" and list(chunks)[-1] == "IEND"
    width, height = struct.unpack(">II", chunks["IHDR"][0][:8])
    assert (width, height) == expected((3.0, 2.0))
    ppm = round(plots.DPI / 0.0254)
    assert struct.unpack(">IIB", chunks["pHYs"][0]) == (ppm, ppm, 1)
    raw = zlib.decompress(b"".join(chunks["IDAT"]))
    rows = np.frombuffer(raw, dtype=np.uint8).reshape(height, 1 + 4 * width)
    assert np.all(rows[:, 0] == 0)

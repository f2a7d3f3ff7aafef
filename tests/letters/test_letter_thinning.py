"""Thinning of font polylines into via points, and the via-point layout of strokes."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

from planner.letters import dequantize, thin_stroke, via_points
from planner.letters.build import MAX_SHIFT
from planner.letters.power_law import power_law_exponent
from planner.mj import mjto


def distance_to_polyline(p, poly):
    best = np.inf
    for a, b in zip(poly[:-1], poly[1:], strict=True):
        ab = b - a
        s = np.clip((p - a) @ ab / (ab @ ab), 0, 1) if ab @ ab > 0 else 0.0
        best = min(best, np.linalg.norm(p - (a + s * ab)))
    return best if len(poly) > 1 else np.linalg.norm(p - poly[0])


@pytest.mark.parametrize("seed", range(20))
def test_random_polylines(seed):
    rng = np.random.default_rng(seed)
    k = rng.integers(2, 40)
    # Integer grid like Hershey's, with repeats and straight runs.
    steps = rng.integers(-2, 3, size=(k - 1, 2)) * (rng.random((k - 1, 1)) > 0.2)
    pts = np.vstack([[0, 0], np.cumsum(steps, axis=0)]).astype(float)
    ms, tol = 0.5, 0.2
    out = thin_stroke(pts, min_spacing=ms, collinear_tolerance=tol)
    assert_allclose(out[0], pts[0])
    if np.linalg.norm(pts[-1] - pts[0]) >= ms or len(out) > 1:
        assert_allclose(out[-1], pts[-1])
    if len(out) > 1:
        assert np.linalg.norm(np.diff(out, axis=0), axis=1).min() >= ms
    # Every original vertex stays close to the thinned polyline.
    for p in pts:
        assert distance_to_polyline(p, out) <= tol + ms + 1e-12
    # A subset of the original vertices, in order.
    idx = [int(np.flatnonzero((pts == q).all(axis=1))[0]) for q in out]
    assert idx == sorted(idx) or len(set(map(tuple, pts))) < len(pts)


def test_collinear_and_duplicate_vertices_go_cusps_stay():
    pts = np.array([[0, 0], [1, 0], [1, 0], [2, 0], [3, 0], [2, 0], [2, 1], [2, 2.0]])
    out = thin_stroke(pts, min_spacing=0.1, collinear_tolerance=0.01)
    assert_allclose(out, [[0, 0], [3, 0], [2, 0], [2, 2]])


def test_a_dot_is_one_point():
    out = thin_stroke([[0, 0], [0.01, 0], [0, 0.01]], min_spacing=0.1, collinear_tolerance=0.01)
    assert out.shape == (1, 2)


def test_via_points_join_strokes_by_lifts():
    strokes = [np.array([[0.0, 0.0], [0.01, 0.0], [0.01, 0.01]]),
               np.array([[0.02, 0.0], [0.03, 0.0]]),
               np.array([[0.0301, 0.0], [0.04, 0.01]])]
    pts, contact = via_points(strokes, height=0.04, lift=0.005)
    T, F = True, False
    assert contact.tolist() == [T, T, T, T, F, F, F, T, T, T, F, F, T, T, T]
    # Touch-down and lift-off points 2 % of the height (0.8 mm) from each stroke end.
    assert_allclose(pts[:5], [[0, 0, 0], [0.0008, 0, 0], [0.01, 0, 0], [0.01, 0.0092, 0],
                              [0.01, 0.01, 0]], atol=1e-15)
    assert_allclose(pts[5], [0.01, 0.01, 0.005])
    assert_allclose(pts[6], [0.02, 0.0, 0.005])
    assert_allclose(pts[7:11, 0], [0.02, 0.0208, 0.0292, 0.03], atol=1e-15)
    # Ends 0.1 mm apart (< 1 % of the height): one raised point midway.
    assert_allclose(pts[11], [0.03005, 0.0, 0.005])
    assert_allclose(pts[12], [0.0301, 0.0, 0.0])


def test_short_end_segments_get_no_contact_points():
    pts, contact = via_points([np.array([[0.0, 0.0], [0.001, 0.0], [0.001, 0.001]])],
                              height=0.04, lift=0.005)
    assert pts.shape == (3, 3) and contact.tolist() == [True, True]


def test_single_dot_glyph_lifts_off():
    pts, contact = via_points([np.array([[0.0, 0.0]])], height=0.04, lift=0.005)
    assert_allclose(pts, [[0, 0, 0], [0, 0, 0.005]])
    assert contact.tolist() == [False]


def test_no_strokes():
    pts, contact = via_points([], height=0.04, lift=0.005)
    assert pts.shape == (0, 3) and contact.shape == (0,)


@pytest.mark.parametrize("seed", range(10))
def test_dequantize_stays_in_the_rounding_cell(seed):
    rng = np.random.default_rng(seed)
    th = np.sort(rng.uniform(0, 2 * np.pi, rng.integers(5, 30)))
    pts = np.round(np.column_stack([rng.uniform(3, 9) * np.cos(th),
                                    rng.uniform(3, 9) * np.sin(th)]))
    out = dequantize(pts, smoothing=1.0)
    unique = pts[np.concatenate([[True], np.any(np.diff(pts, axis=0) != 0, axis=1)])]
    assert out.shape == unique.shape
    assert np.abs(out - unique).max() <= MAX_SHIFT + 1e-12
    assert_allclose(out[[0, -1]], unique[[0, -1]], atol=0)
    assert_allclose(dequantize(pts, smoothing=0.0), unique, atol=0)


def test_dequantize_keeps_corners():
    # A V: down 6 steps, up 6 steps; the bottom turns by ~127 degrees.
    pts = np.array([[i, -2 * i] for i in range(7)] + [[7 + i, -12 + 2 * (i + 1)]
                                                        for i in range(6)], dtype=float)
    out = dequantize(pts)
    assert_allclose(out[6], [6, -12], atol=0)


def test_dequantize_restores_the_power_law_on_a_rounded_ellipse():
    """An ellipse rounded to Hershey's integer grid (20 vertices per turn): MJTO through
    the raw vertices loses the two-thirds law, through de-quantized ones it keeps it."""
    th = np.linspace(0, 4 * np.pi, 41)
    raw = np.round(np.column_stack([7 * np.cos(th), 4.5 * np.sin(th)]))
    betas = []
    for pts in (raw, dequantize(raw)):
        traj = mjto(np.column_stack([pts * 0.04 / 21, np.zeros(len(pts))]), 2.0)
        t, values = traj.sample(1e-3, derivatives=2)
        middle = (t > 0.5) & (t < 1.5)
        betas.append(power_law_exponent(values[1][middle], values[2][middle]).beta)
    assert betas[0] < 0.2
    assert betas[1] == pytest.approx(1 / 3, abs=0.03)

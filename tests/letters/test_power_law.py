"""The two-thirds power law: closed forms, real pen recordings, and our letters."""

from __future__ import annotations

import os
import string
from pathlib import Path

import numpy as np
import pytest

from planner.errors import InputError
from planner.letters import build_letters, load_font
from planner.letters.power_law import (
    contact_mask,
    power_law_exponent,
    smoothed_derivatives,
    speed_curvature,
)
from planner.letters.reference import pen_strokes, read_character_trajectories, read_svc
from planner.mj import mjto

ROOT = Path(__file__).resolve().parents[2]
DATA = Path(os.environ.get("PLANNER_DATA", ROOT.parent / "shared" / "data")) / "handwriting"
JACK = DATA / "bdalab__jack_18-07-2014_M_0006_Doe_12-10-2020.svc"
SIGNAL = DATA / "bdalab__signal.svc"
UCI = DATA / "uciCT_CharTrajMV.csv"
needs_data = pytest.mark.skipif(not DATA.is_dir(), reason="handwriting recordings absent")


def harmonic_ellipse(a, b, omega, t):
    """x = a cos ωt, y = b sin ωt: obeys v = K κ^(−1/3) exactly, K = (ab ω³)^(1/3)."""
    vel = np.column_stack([-a * omega * np.sin(omega * t), b * omega * np.cos(omega * t)])
    acc = -omega**2 * np.column_stack([a * np.cos(omega * t), b * np.sin(omega * t)])
    return vel, acc


def test_harmonic_ellipse_is_exactly_one_third():
    t = np.linspace(0, 2 * np.pi, 2001)
    vel, acc = harmonic_ellipse(0.03, 0.01, 1.0, t)
    fit = power_law_exponent(vel, acc)
    assert fit.beta == pytest.approx(1 / 3, abs=1e-9)
    assert fit.r2 == pytest.approx(1.0, abs=1e-9)
    assert fit.log_gain == pytest.approx(np.log((0.03 * 0.01) ** (1 / 3)), abs=1e-9)


def test_constant_speed_ellipse_is_zero():
    # Arc-length parametrization by dense resampling: speed constant, curvature varies.
    s = np.linspace(0, 2 * np.pi, 20001)
    p = np.column_stack([0.03 * np.cos(s), 0.01 * np.sin(s)])
    arc = np.concatenate([[0], np.cumsum(np.linalg.norm(np.diff(p, axis=0), axis=1))])
    u = np.interp(np.linspace(0, arc[-1], 4001), arc, s)
    tangent = np.column_stack([-0.03 * np.sin(u), 0.01 * np.cos(u)])
    norm = np.linalg.norm(tangent, axis=1)
    vel = tangent / norm[:, None]
    # a = κ n at unit speed.
    _, kappa = speed_curvature(tangent, -np.column_stack([0.03 * np.cos(u), 0.01 * np.sin(u)]))
    normal = np.column_stack([-vel[:, 1], vel[:, 0]])
    acc = kappa[:, None] * normal
    fit = power_law_exponent(vel, acc)
    assert abs(fit.beta) < 1e-9


def test_mjto_through_an_ellipse_follows_the_law():
    """Viviani & Flash (1995): minimum jerk through via points on an ellipse gives β ≈ 1/3."""
    th = np.linspace(0, 4 * np.pi, 17)
    pts = np.column_stack([0.02 * np.cos(th), 0.008 * np.sin(th)])
    traj = mjto(pts, 2.0)
    t, values = traj.sample(1e-3, derivatives=2)
    middle = (t > 0.5) & (t < 1.5)  # away from the rest-to-rest ends
    fit = power_law_exponent(values[1][middle], values[2][middle])
    assert fit.beta == pytest.approx(1 / 3, abs=0.01)
    assert fit.r2 > 0.99


def test_too_few_samples_and_bad_shapes():
    with pytest.raises(InputError, match="too few samples"):
        power_law_exponent(np.ones((5, 2)), np.ones((5, 2)))
    with pytest.raises(InputError, match="shape"):
        power_law_exponent(np.ones((5, 4)), np.ones((5, 4)))
    with pytest.raises(InputError, match="percentiles"):
        power_law_exponent(np.ones((50, 2)), np.ones((50, 2)), curvature_percentiles=(50, 10))


def letters_exponents(smoothing=1.0, trim=0.2):
    """Pooled fit and per-letter fits over a–z, pen-down samples of the MJTO
    trajectories, ``trim`` of each stroke's duration left out at both ends."""
    library = build_letters(load_font("scripts"), string.ascii_lowercase, height=0.04,
                            smoothing=smoothing)
    vel, acc, each = [], [], []
    for prim in library.values():
        t, values = prim.trajectory().sample(1e-3, derivatives=2)
        mask = contact_mask(prim, t, trim=trim)
        vel.append(values[1][mask])
        acc.append(values[2][mask])
        each.append(power_law_exponent(values[1][mask], values[2][mask]).beta)
    return power_law_exponent(np.vstack(vel), np.vstack(acc)), np.array(each)


def test_letters_exponent():
    """Measured (README, "Letters"): per-letter median 0.30 (quartiles 0.25–0.36), pooled
    0.24; the recordings give 0.28–0.31."""
    pooled, each = letters_exponents()
    assert 0.27 < np.median(each) < 0.36
    assert 0.2 < pooled.beta < 0.33
    assert pooled.samples > 5_000


def test_letters_exponent_needs_dequantized_vertices():
    """Through the font's raw integer vertices the law is much weaker (pooled 0.18)."""
    raw, each_raw = letters_exponents(smoothing=0.0)
    smooth, each = letters_exponents()
    assert raw.beta < smooth.beta - 0.04
    assert np.median(each_raw) < np.median(each) - 0.04


def test_contact_mask_trims_stroke_ends(letters_h=None):
    prim = build_letters(load_font("scripts"), "h", height=0.04)["h"]
    t = np.linspace(0, prim.duration, 10_001)
    full = contact_mask(prim, t)
    trimmed = contact_mask(prim, t, trim=0.2)
    assert np.all(full[trimmed]) and trimmed.sum() < 0.7 * full.sum()
    assert trimmed.sum() > 0.5 * full.sum()
    with pytest.raises(InputError, match="trim"):
        contact_mask(prim, t, trim=0.5)


def svc_exponent(path, time_unit, length_unit):
    rec = read_svc(path, time_unit=time_unit, length_unit=length_unit)
    vel, acc = [], []
    for t, xy in pen_strokes(rec):
        v, a = smoothed_derivatives(t, xy)
        vel.append(v)
        acc.append(a)
    return power_law_exponent(np.vstack(vel), np.vstack(acc)), rec


@needs_data
def test_bdalab_cursive_recording():
    fit, rec = svc_exponent(JACK, "ms", 5e-6)
    assert [len(t) for t, _ in pen_strokes(rec)] == [220, 43, 238]
    assert 0.27 < fit.beta < 0.36
    # Invariant to the length unit assumed for the tablet.
    other, _ = svc_exponent(JACK, "ms", 1e-3)
    assert other.beta == pytest.approx(fit.beta, abs=1e-9)


@needs_data
def test_bdalab_drawing_recording():
    fit, rec = svc_exponent(SIGNAL, "s", 1e-3)
    assert len(pen_strokes(rec)) == 5
    assert 0.27 < fit.beta < 0.36


@needs_data
def test_uci_character_trajectories():
    data = read_character_trajectories(UCI)
    assert len(data) == 100
    assert {s.letter for s in data.values()} <= set(string.ascii_lowercase)
    from scipy.signal import savgol_filter

    vel, acc = [], []
    for s in data.values():
        v = s.velocity * s.rate
        a = savgol_filter(v, 7, 3, deriv=1, delta=1 / s.rate, axis=0)
        down = (s.force > 0) & (np.hypot(v[:, 0], v[:, 1]) > 0)
        vel.append(v[down])
        acc.append(a[down])
    fit = power_law_exponent(np.vstack(vel), np.vstack(acc))
    assert 0.24 < fit.beta < 0.34


def test_svc_reader_errors(tmp_path):
    bad = tmp_path / "bad.svc"
    bad.write_text("2\n1 2 3 1 0 0 0\n1 2 x 1 0 0 0\n")
    with pytest.raises(InputError, match=r"bad.svc:3.*not a number"):
        read_svc(bad, time_unit="ms", length_unit=1e-3)
    bad.write_text("2\n1 2 3 1 0 0 0\n1 2 3 1 0 0\n")
    with pytest.raises(InputError, match="expected 7 fields"):
        read_svc(bad, time_unit="ms", length_unit=1e-3)
    bad.write_text("2\n1 2 3 1 0 0 0\n1 2 3 1 0 0 0\n")
    with pytest.raises(InputError, match="increase"):
        read_svc(bad, time_unit="ms", length_unit=1e-3)

"""Damped least squares (Annexe C) and the singularity measures (Annexe D)."""

import numpy as np
import pytest

from planner import robots
from planner.errors import InputError
from planner.robots.mapping.dls import (
    LAMBDA_MAX,
    OMEGA_MAX,
    condition_damping,
    damped_pinv,
    singularity_measures,
)


def matrices_with_condition(cond, seed, n=6):
    """Random n×n matrices with singular values from 2 down to 2/cond."""
    rng = np.random.default_rng(seed)
    out = []
    for c in np.atleast_1d(cond):
        U, _ = np.linalg.qr(rng.normal(size=(n, n)))
        V, _ = np.linalg.qr(rng.normal(size=(n, n)))
        s = 2.0 * np.geomspace(1.0, 1.0 / c, n)
        out.append(U @ np.diag(s) @ V.T)
    return np.array(out)


def test_equals_numpy_pinv_below_the_threshold():
    J = matrices_with_condition(np.linspace(1.5, 999.0, 50), seed=0)
    d = damped_pinv(J)
    assert not d.damped.any()
    np.testing.assert_allclose(d.pinv, np.linalg.pinv(J), rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(d.pinv @ J, np.broadcast_to(np.eye(6), J.shape), atol=1e-9)


def test_equals_numpy_pinv_on_real_jacobians():
    r = robots.load("fanuc_lrmate200ic")
    q = np.random.default_rng(1).uniform(-2, 2, (100, 6))
    J = r.jacobian(q)
    d = damped_pinv(J)
    ok = d.condition < OMEGA_MAX
    assert ok.sum() > 90
    np.testing.assert_allclose(d.pinv[ok], np.linalg.pinv(J[ok]), rtol=1e-9, atol=1e-9)
    # Rectangular task rows (3 × 6) too.
    Jv = J[ok][:, 3:]
    np.testing.assert_allclose(damped_pinv(Jv).pinv, np.linalg.pinv(Jv), rtol=1e-9, atol=1e-9)


def test_damping_law_is_eq_c3_and_continuous():
    c = np.array([1.0, 999.0, 1000.0, 1000.0 + 1e-9, 2000.0, 1e6, np.inf])
    lam2 = condition_damping(c)
    expected = np.where(c < OMEGA_MAX, 0.0, (1 - (OMEGA_MAX / c) ** 2) * LAMBDA_MAX**2)
    np.testing.assert_allclose(lam2, expected, rtol=1e-15, atol=0)
    assert lam2[2] == 0.0 and lam2[3] < 1e-14  # continuous at ω_max
    assert lam2[-1] == pytest.approx(LAMBDA_MAX**2)
    # Custom parameters.
    assert condition_damping(20.0, omega_max=10.0, lambda_max=0.1) == pytest.approx(
        0.75 * 0.01)


def test_bounded_near_and_at_singularities():
    """With damping, every inverted singular value σ/(σ² + λ²) ≤ 1/(2λ): ‖J†‖ stays bounded
    as σ_min → 0, where the exact pseudo-inverse explodes."""
    J = matrices_with_condition([2e3, 1e5, 1e8, 1e12], seed=2)
    d = damped_pinv(J)
    assert d.damped.all()
    lam = np.sqrt(d.damping)
    norms = np.linalg.norm(d.pinv, ord=2, axis=(1, 2))
    assert (norms <= 1.0 / (2.0 * lam) * (1 + 1e-9)).all()
    assert norms[-1] <= 1.0 / (2.0 * LAMBDA_MAX) * (1 + 1e-6)  # λ → λ_max as ω_cond → ∞
    exact = np.linalg.norm(np.linalg.pinv(J), ord=2, axis=(1, 2))
    assert exact[-1] > 1e11
    # Exactly singular: finite, and J† maps the lost direction to 0.
    Js = J[0].copy()
    U, s, Vt = np.linalg.svd(Js)
    s[-1] = 0.0
    Js = U @ np.diag(s) @ Vt
    ds = damped_pinv(Js)
    assert ds.condition > 1e15 and np.isfinite(ds.pinv).all()
    assert ds.damping == pytest.approx(LAMBDA_MAX**2)
    assert np.abs(ds.pinv @ U[:, -1]).max() < 1e-12


def test_measures_follow_their_definitions():
    J = matrices_with_condition([3.0, 50.0, 1e4], seed=3)
    m = singularity_measures(J)
    s = np.linalg.svd(J, compute_uv=False)
    np.testing.assert_allclose(m.condition, s[:, 0] / s[:, -1], rtol=1e-12)
    np.testing.assert_allclose(m.manipulability,
                               np.sqrt(np.linalg.det(J @ np.swapaxes(J, 1, 2))), rtol=1e-7)
    np.testing.assert_allclose(m.omega_ps, np.sqrt(m.condition / m.manipulability),
                               rtol=1e-12)
    m2 = singularity_measures(sigma=s)
    np.testing.assert_allclose(m2.omega_ps, m.omega_ps, rtol=1e-15)
    # The wrist singularity of the FANUC: ω_ps grows as q5 → 0.
    r = robots.load("fanuc_lrmate200ic")
    q = np.tile([0.0, 0.3, 0.0, 0.4, 0.0, 0.2], (4, 1))
    q[:, 4] = [0.5, 0.1, 0.01, 0.0]
    ps = singularity_measures(r.jacobian(q)).omega_ps
    assert np.all(np.diff(ps) > 0) and ps[0] < 50 < ps[1] and (ps[-1] > 1e10)


def test_bad_parameters_and_inputs():
    with pytest.raises(InputError, match="omega_max"):
        damped_pinv(np.eye(6), omega_max=0.5)
    with pytest.raises(InputError, match="lambda_max"):
        damped_pinv(np.eye(6), lambda_max=-1)
    with pytest.raises(InputError, match="J"):
        damped_pinv(np.ones(6))
    with pytest.raises(InputError, match="finite"):
        damped_pinv(np.full((6, 6), np.nan))

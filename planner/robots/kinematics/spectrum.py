"""The extreme eigenvalues of many small symmetric matrices at once, for condition numbers.

`Kinematics.resolve_rates` needs ω_cond = σ_max/σ_min of a 6×6 Jacobian at every sample
(tens of thousands per path). LAPACK through `numpy.linalg.eigvalsh` spends ≈ 3 µs per
6×6 matrix, mostly in per-matrix call overhead. Here every step is one numpy operation over
all the matrices:

1. Householder tridiagonalization of the symmetric A (Golub & Van Loan 2013, §8.3.1):
   A = Q T Qᵀ with T tridiagonal (diagonal d, off-diagonal e), the same eigenvalues.
2. Laguerre's method on p(x) = det(T − x I), evaluated with p′ and p″ by the three-term
   recurrence of T's leading minors. For a polynomial whose roots are all real, Laguerre's
   iteration started above the largest root (or below the smallest) converges to it
   monotonically, cubically near a simple root (Parlett 1964). λ_max starts at
   Gershgorin's upper bound; λ_min at 0 once the LDLᵀ pivots of T (its Sturm sequence at
   0) show that A is positive definite.

Each sample iterates until its step stops shrinking, turns back, or falls below 4 ulp;
one that needs more than `_MAX_ITERATIONS` (a close pair at an end of the spectrum, where
Laguerre converges linearly) is solved by ``numpy.linalg.eigvalsh``: which method a
sample gets depends on that sample alone, never on the others in the batch. The results
have the accuracy of a backward-stable eigenvalue solver: λ to ≈ eps·λ_max absolutely,
like ``eigvalsh``.

Pure numpy.
"""

from __future__ import annotations

import numpy as np

#: Laguerre iterations per sample (a simple root needs 3–6); the few samples not converged
#: by then (a close pair of extreme eigenvalues) get LAPACK's ``eigvalsh`` instead.
_MAX_ITERATIONS = 10

_EPS = np.finfo(float).eps


def extreme_eigenvalues(A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(λ_min, λ_max) of symmetric matrices A (n, n, N) (samples on the last axis), each
    (N,). λ_min is 0.0 where A is not numerically positive definite (a pivot of the LDLᵀ
    factorization of its tridiagonal form is ≤ 0)."""
    A = np.asarray(A, dtype=float)
    d, e = _tridiagonal(A.copy())
    e2 = e * e
    ae = np.abs(e)
    bound = d.copy()
    bound[:-1] += ae
    bound[1:] += ae
    # Upper bounds of λ_max: Gershgorin's and the Frobenius norm.
    start = np.minimum(bound.max(axis=0), np.sqrt((d * d).sum(axis=0) + 2.0 * e2.sum(axis=0)))
    hi, slow_hi = _laguerre(d, e2, start, above=True)
    # Sturm sequence at 0: every pivot of T's LDLᵀ positive ⇔ T (and A) positive definite.
    pivot = d[0].copy()
    definite = pivot > 0
    for k in range(1, d.shape[0]):
        with np.errstate(divide="ignore", invalid="ignore"):
            pivot = d[k] - e2[k - 1] / pivot
        definite &= pivot > 0
    lo = np.zeros(d.shape[1])
    slow = slow_hi
    if definite.any():
        lo_d, slow_lo = _laguerre(d[:, definite], e2[:, definite],
                                  np.zeros(int(definite.sum())), above=False)
        lo[definite] = lo_d
        slow = slow.copy()
        slow[np.flatnonzero(definite)[slow_lo]] = True
    if slow.any():
        lam = np.linalg.eigvalsh(np.moveaxis(A[:, :, slow], -1, 0))
        hi[slow] = lam[:, -1]
        lo[slow] = np.where(lam[:, 0] > 0, lam[:, 0], 0.0)
    return lo, hi


def gram_condition(J: np.ndarray) -> np.ndarray:
    """ω_cond = σ_max/σ_min of matrices J (m, n, N) (samples on the last axis), from the
    extreme eigenvalues of JᵀJ: (N,), +inf where JᵀJ is not numerically positive
    definite. Accurate to ≈ eps·ω_cond² relative (σ_min² is resolved to eps·σ_max²)."""
    n = J.shape[1]
    G = np.empty((n, n, J.shape[2]))
    for i in range(n):
        for j in range(i, n):
            G[i, j] = G[j, i] = (J[:, i] * J[:, j]).sum(axis=0)
    lo, hi = extreme_eigenvalues(G)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(lo > 0, np.sqrt(hi / np.where(lo > 0, lo, 1.0)), np.inf)


def _tridiagonal(A: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Diagonal (n, N) and off-diagonal (n − 1, N) of a tridiagonal form of the symmetric
    A (n, n, N), which is overwritten."""
    n, N = A.shape[0], A.shape[2]
    d = np.empty((n, N))
    e = np.empty((n - 1, N))
    for k in range(n - 2):
        x = A[k + 1:, k]
        norm = np.sqrt((x * x).sum(axis=0))
        x0 = x[0]
        alpha = np.where(x0 >= 0, -norm, norm)
        v = x.copy()
        v[0] = x0 - alpha
        vtv = 2.0 * norm * (norm + np.abs(x0))
        with np.errstate(divide="ignore", invalid="ignore"):
            beta = np.where(vtv > 0, 2.0 / vtv, 0.0)
        trailing = A[k + 1:, k + 1:]
        p = beta * (trailing * v[None]).sum(axis=1)
        w = p - (0.5 * beta * (p * v).sum(axis=0)) * v
        trailing -= v[:, None] * w[None] + w[:, None] * v[None]
        d[k] = A[k, k]
        e[k] = alpha
    d[n - 2], e[n - 2], d[n - 1] = A[n - 2, n - 2], A[n - 1, n - 2], A[n - 1, n - 1]
    return d, e


def _laguerre(d: np.ndarray, e2: np.ndarray, x: np.ndarray, *,
              above: bool) -> tuple[np.ndarray, np.ndarray]:
    """The largest (``above``, from x above it) or smallest (from x below it) eigenvalue of
    the tridiagonal matrices (d, e² = squared off-diagonal), (N,), and which samples did
    not converge within `_MAX_ITERATIONS` (N,) bool."""
    n = d.shape[0]
    x = np.array(x, dtype=float)
    active = np.arange(x.size)
    prev = np.full(x.size, np.inf)
    sign = 1.0 if above else -1.0
    for _ in range(_MAX_ITERATIONS):
        xa = x[active]
        # p, p′, p″ of det(T − x I) by the leading minors' recurrence.
        p0, dp0, ddp0 = 1.0, 0.0, 0.0
        p1, dp1, ddp1 = d[0] - xa, -1.0, 0.0
        for k in range(1, n):
            t = d[k] - xa
            b = e2[k - 1]
            p1, p0 = t * p1 - b * p0, p1
            dp1, dp0 = t * dp1 - p0 - b * dp0, dp1
            ddp1, ddp0 = t * ddp1 - 2.0 * dp0 - b * ddp0, ddp1
        with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
            g = dp1 / p1
            h = g * g - ddp1 / p1
            root = np.sqrt(np.maximum((n - 1) * (n * h - g * g), 0.0))
            step = n / (g + sign * root)
        size = np.abs(step)
        # A step the right way that keeps shrinking is taken; one that turns back, grows
        # or is not finite (p = 0: on the root) means rounding noise: stop there.
        take = np.isfinite(step) & (sign * step > 0) & (size < prev[active])
        x[active[take]] = xa[take] - step[take]
        prev[active[take]] = size[take]
        more = take & (size > 4.0 * _EPS * np.abs(xa))
        if not more.all():
            active, d, e2 = active[more], d[:, more], e2[:, more]
        if active.size == 0:
            break
    slow = np.zeros(x.size, dtype=bool)
    slow[active] = True
    return x, slow

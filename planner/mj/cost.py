"""The optimal MJTF cost J*(h) as a function of the segment durations, and its derivatives.

J*(h) is the minimum jerk cost ½∫‖x⃛‖² dt through fixed via points with segment
durations h (one banded MJTF solve, `planner.mj.banded`). By the envelope theorem its
gradient is the partial derivative of the segment costs at the optimal (fixed) via-point
states, free after the solve; its Hessian comes from implicit differentiation of the
MJTF optimality conditions (one more banded solve per direction). MJTO
(`planner.mj.optimal_times`) minimizes J* over h; `optimal_cost` and `hessian_product`
are also public for callers that differentiate J* themselves.

Public: `optimal_cost`, `hessian_product` (validated), `validated_cost` and
`hessian_apply` (the solvers' inner loop, on validated input), `segment_cost_terms`,
`mixed_terms` (F_zh), and the jerk-row constants `JERK_ROWS`, `JERK_GRAM`.
"""

from __future__ import annotations

import numpy as np
from scipy.linalg import solveh_banded

from planner._checks import float_array
from planner.errors import InputError
from planner.mj import _validate, basis
from planner.mj.banded import (
    banded_subset,
    normalized_states,
    solve_states,
    state_hessian_blocks,
)

#: Jerk rows of HERMITE (c3, c4, c5 from y), and the same applied to e∘y and e(e−1)∘y.
JERK_ROWS = basis.HERMITE[3:]
_JERK_ROWS_E = JERK_ROWS * basis.STATE_POWER
_JERK_ROWS_E2 = JERK_ROWS * basis.STATE_POWER * (basis.STATE_POWER - 1)
JERK_GRAM = basis.G5[3:, 3:]


def segment_cost_terms(h: np.ndarray, y: np.ndarray, order: int = 1):
    """Segment costs J_i and their h-derivatives at fixed physical end states.

    Args:
        h: durations (m,), seconds.
        y: normalized end states (6, m, d) from `normalized_states`.
        order: 0, 1 or 2 — how many derivatives in h to return.

    Every term is a quadratic form in the jerk coefficients (c3, c4, c5), which are small
    when the motion is smooth: forming them first and then the (positive definite) Gram
    form avoids the quadratic cancellation of yᵀKy, which loses whole digits of J on
    clustered via points. With c = HERMITE·y, c¹ = HERMITE·(e∘y), c² = HERMITE·(e(e−1)∘y),
    e = (0,1,2,0,1,2):
        J   = ½ h⁻⁵ cᵀGc
        J'  = h⁻⁶ (cᵀGc¹ − 2.5 cᵀGc)
        J'' = h⁻⁷ (15 cᵀGc − 10 cᵀGc¹ + c¹ᵀGc¹ + cᵀGc²)
    """
    shape = (3,) + y.shape[1:]
    flat = y.reshape(6, -1)
    c = (JERK_ROWS @ flat).reshape(shape)  # (3, m, d)
    gc = (JERK_GRAM @ c.reshape(3, -1)).reshape(shape)
    cgc = np.einsum("imd,imd->m", c, gc)
    out = [0.5 * cgc / h**5]
    if order >= 1:
        c1 = (_JERK_ROWS_E @ flat).reshape(shape)
        cgc1 = np.einsum("imd,imd->m", c1, gc)
        out.append((cgc1 - 2.5 * cgc) / h**6)
    if order >= 2:
        c2 = (_JERK_ROWS_E2 @ flat).reshape(shape)
        gc1 = (JERK_GRAM @ c1.reshape(3, -1)).reshape(shape)
        c1gc1 = np.einsum("imd,imd->m", c1, gc1)
        cgc2 = np.einsum("imd,imd->m", c2, gc)
        out.append((15 * cgc - 10 * cgc1 + c1gc1 + cgc2) / h**7)
    return out


def optimal_cost(h, points, start=None, end=None, *, derivatives: int = 1, groups=None):
    """J*(h) and its exact gradient (and Hessian) with respect to the segment durations.

    Args:
        h: segment durations (n-1,), seconds, > 0.
        points: via points (n, d) (or (n,) for one axis).
        start, end: ``None`` (rest) or (velocity, acceleration) pairs at the ends.
        derivatives: 0 → J; 1 → (J, g); 2 → (J, g, H) with the exact Hessian by
            implicit differentiation of the MJTF optimality conditions.
        groups: ``None``, or durations grouped into k variables: an (n-1,) array of
            integer labels 0…k-1 (duration i belongs to group groups[i]) or an (n-1, k)
            matrix Q (h = h₀ + Q·x). Then g is Qᵀ∇J* (k,) and H is Qᵀ∇²J*Q (k, k): the
            derivatives with respect to x, e.g. one time scale per primitive or one
            variable per transition.

    Cost: J and g are one banded MJTF solve and O(n·d) more (the gradient is the
    envelope-theorem partial derivative of each segment's cost at fixed states, so it is
    free after the solve); H is one banded solve with d·k right-hand sides, O(n·d·k)
    (k = n-1 without groups: O(n²·d), use groups or `hessian_product` at scale).
    Units: J in unit²/s⁵, g in unit²/s⁶, H in unit²/s⁷ (per unit of x for groups).

    Raises:
        InputError: bad input, named with its index and value (as in `mjtf`).
    """
    pts, h, start, end = _cost_input(h, points, start, end)
    if derivatives not in (0, 1, 2):
        raise InputError("derivative order out of range", name="derivatives",
                         value=derivatives, valid="0, 1 or 2")
    if groups is None:
        return validated_cost(h, pts, start, end, derivatives)
    q = _group_matrix(groups, h.size)
    if derivatives == 0:
        return validated_cost(h, pts, start, end, 0)
    z = solve_states(h, pts, start, end)
    y = normalized_states(h, z)
    terms = segment_cost_terms(h, y, derivatives)
    cost, grad = float(terms[0].sum()), q.T @ terms[1]
    if derivatives == 1:
        return cost, grad
    return cost, grad, q.T @ hessian_apply(h, y, terms[2], q)


def hessian_product(h, points, start=None, end=None, *, vectors):
    """∇²J*(h) @ vectors in O(n·d·k) (one banded solve with d·k right-hand sides).

    Args:
        h, points, start, end: as in `optimal_cost`.
        vectors: (n-1,) or (n-1, k) directions in duration space, seconds.

    Returns:
        (J, g, Hv): J* (unit²/s⁵), ∇J* (n-1,) and ∇²J*·vectors with the shape of
        ``vectors`` (unit²/s⁷ per second of direction).
    """
    pts, h, start, end = _cost_input(h, points, start, end)
    v = float_array(vectors, "vectors")
    one = v.ndim == 1
    v2 = v[:, None] if one else v
    if v2.ndim != 2 or v2.shape[0] != h.size:
        raise InputError("need one row per segment", name="vectors", value=v.shape,
                         valid=f"shape ({h.size},) or ({h.size}, k)")
    _validate.finite(v2, "vectors")
    z = solve_states(h, pts, start, end)
    y = normalized_states(h, z)
    terms = segment_cost_terms(h, y, 2)
    hv = hessian_apply(h, y, terms[2], v2)
    return float(terms[0].sum()), terms[1], hv[:, 0] if one else hv


def _cost_input(h, points, start, end):
    pts = _validate.points_array(points)
    n, d = pts.shape
    try:
        h = np.asarray(h, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InputError(f"not numeric: {exc}", name="h") from None
    if h.shape != (n - 1,):
        raise InputError("need one duration per segment", name="h", value=h.shape,
                         valid=f"shape ({n - 1},)")
    _validate.finite(h, "h")
    if np.any(h <= 0):
        i = int(np.argmax(h <= 0))
        raise InputError("durations must be positive", name="h", index=i, value=h[i],
                         valid="> 0 s")
    return (pts, h, _validate.boundary(start, d, "start"),
            _validate.boundary(end, d, "end"))


def _group_matrix(groups, m: int) -> np.ndarray:
    """(m, k) matrix Q from integer labels (m,) or a given (m, k) matrix."""
    try:
        g = np.asarray(groups)
    except (TypeError, ValueError):
        raise InputError("not an array", name="groups", value=groups) from None
    if g.ndim == 1:
        if g.shape != (m,) or not np.issubdtype(g.dtype, np.integer) or np.any(g < 0):
            raise InputError("labels must be m non-negative integers", name="groups",
                             value=g.shape, valid=f"shape ({m},), integers >= 0")
        q = np.zeros((m, int(g.max()) + 1))
        q[np.arange(m), g] = 1.0
        return q
    if g.ndim != 2 or g.shape[0] != m:
        raise InputError("need one row per segment", name="groups", value=g.shape,
                         valid=f"shape ({m},) labels or ({m}, k)")
    q = g.astype(float)
    _validate.finite(q, "groups")
    return q


def validated_cost(h, points, start, end, derivatives=1):
    """`optimal_cost` on validated input without groups (the MJTO solvers' inner loop):
    J, (J, g) or (J, g, H) for ``derivatives`` 0, 1, 2."""
    h = np.asarray(h, dtype=float)
    z = solve_states(h, points, start, end)
    y = normalized_states(h, z)  # (6, m, d)
    terms = segment_cost_terms(h, y, min(derivatives, 2))
    cost = float(terms[0].sum())
    if derivatives == 0:
        return cost
    if derivatives == 1:
        return cost, terms[1]
    return cost, terms[1], _hessian(h, y, terms[2])


#: `mixed_terms` = (_MIXED_C·c + _MIXED_C1·c¹) scaled by powers of h: HERMITEᵀ G over the
#: jerk rows, with the (e_j − 5) factor folded in.
_MIXED_C = (basis.STATE_POWER - 5.0)[:, None] * (JERK_ROWS.T @ JERK_GRAM)
_MIXED_C1 = JERK_ROWS.T @ JERK_GRAM


def mixed_terms(h: np.ndarray, y: np.ndarray) -> np.ndarray:
    """F_zh: ∂(∂J_i/∂h_i)/∂z_j at fixed states, shape (6, m, d) for the six end states.

    ∂J_i'/∂z_j = h^(e_j − 6) HERMITE[:, j]ᵀ ((e_j − 5) G c + G c¹) over the jerk rows.
    """
    e = basis.STATE_POWER.astype(float)
    flat = y.reshape(6, -1)
    c = JERK_ROWS @ flat  # the jerk coefficients first, as in `segment_cost_terms`
    c1 = _JERK_ROWS_E @ flat
    mixed = (_MIXED_C @ c + _MIXED_C1 @ c1).reshape(y.shape)
    mixed *= (h[None, :] ** (e[:, None] - 6.0))[:, :, None]
    return mixed


def _hessian(h: np.ndarray, y: np.ndarray, f_hh: np.ndarray) -> np.ndarray:
    """∇²J*(h) = F_hh − F_hz F_zz⁻¹ F_zh (implicit differentiation; F = Σ J_i(z, h))."""
    return hessian_apply(h, y, f_hh, np.eye(h.size))


def hessian_apply(h, y, f_hh, vectors: np.ndarray) -> np.ndarray:
    """∇²J*(h) @ vectors, (m, k), in O(n·d·k): one banded solve with d·k right-hand sides.

    ``y``: normalized end states; ``f_hh``: ``segment_cost_terms(h, y, 2)[2]``."""
    m, d = h.size, y.shape[2]
    n = m + 1
    k = vectors.shape[1]
    out = f_hh[:, None] * vectors
    if n <= 2:
        return out
    mixed = mixed_terms(h, y)  # (6, m, d)
    free = np.zeros((n, 3), dtype=bool)
    free[1:-1, 1:] = True
    flat = np.flatnonzero(free.ravel())
    index = -np.ones(3 * n, dtype=int)
    index[flat] = np.arange(flat.size)
    seg = np.arange(m)
    # F_zh @ vectors: row (state) of segment i's end state j gets mixed[j, i]·v_i.
    rhs = np.zeros((flat.size, d, k))
    rows_of = []
    for j in range(6):
        rows = index[3 * (seg + j // 3) + j % 3]
        ok = rows >= 0
        rows_of.append((rows, ok))
        np.add.at(rhs, rows[ok], mixed[j, ok, :, None] * vectors[ok, None, :])
    diag, off = state_hessian_blocks(h)
    ab = banded_subset(diag, off, flat)
    sol = solveh_banded(ab, rhs.reshape(flat.size, d * k), lower=False,
                        check_finite=False).reshape(flat.size, d, k)
    # F_hz @ sol: segment i collects Σ_j mixed[j, i]·sol[row of (i, j)].
    for j, (rows, ok) in enumerate(rows_of):
        out[ok] -= np.einsum("md,mdk->mk", mixed[j, ok], sol[rows[ok]])
    return out

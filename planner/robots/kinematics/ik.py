"""Closed-form inverse kinematics of 6-axis arms with an offset elbow and a spherical wrist.

Covers the DH family of the seed's two arms (Annexe A): α1 = ±π/2, α2 ∈ {0, π}, α3 = ±π/2,
α4 = −α5 = ±π/2, any α6; d2 = d3 = d5 = 0 and a4 = a5 = a6 = 0 (the last three axes meet at
the wrist centre). The derivation is ours (the printed Tableaux A.3/A.5 have typos, see
robots/README.md); every step is written in terms of the DH table, not the arm:

* Wrist centre: p_W = p_6 − d6·z5, with z5 = R_B6 · (0, sin α6, cos α6).
* Shoulder: the wrist centre lies in the arm plane, so θ1 = atan2(p_y, p_x) or that + π.
* Elbow: in DH frame 1 the wrist centre is (x, y) = (r − a1, sin α1 (p_z − d1)) with
  r = cos θ1 p_x + sin θ1 p_y (signed). With d4' = −sin α3 · d4, ρ = √(a3² + d4'²) and
  β = atan2(d4', a3), the law of cosines gives cos(θ3 + β) = (x² + y² − a2² − ρ²)/(2 a2 ρ).
* Shoulder pitch: θ2 = atan2(y, x) − atan2(cos α2 · v, a2 + u) with
  u = a3 cos θ3 − d4' sin θ3, v = a3 sin θ3 + d4' cos θ3.
* Wrist: Q = R_03ᵀ R_B6 Rx(−α6) = Rz(θ4) Ry(k θ5) Rz(θ6) with k = −sin α4. θ4 = atan2(±k Q23,
  ±k Q13); then M = Rz(−θ4) Q = Ry(k θ5) Rz(θ6) gives θ5 = k·atan2(M13, M33) and
  θ6 = atan2(M21, M22), which stay exact for any θ4 — hence at the wrist singularity
  (sin θ5 = 0) θ4 is taken from a reference and θ6 absorbs the rest of the rotation.

Branch ordering (fixed; each bit is a sign choice that is continuous along a path away from
the singularity where its two values meet):

    branch = 4·shoulder + 2·elbow + wrist
    shoulder 0: θ1 = atan2(p_y, p_x) (wrist centre in front of the J1 axis), 1: θ1 + π (behind);
    elbow    0: "up" — the elbow of the zero pose for shoulder 0, its mirror for shoulder 1:
                the J3 axis is above the line from the J2 axis to the wrist centre whenever
                the wrist centre is beyond J2 on the shoulder's side (r > a1); 1: "down";
    wrist    0: sin θ5 ≥ 0 (q5 ≥ 0 for both arms, whose θ5 offset is 0), 1: sin θ5 ≤ 0.

Branch 0 (front, up, q5 ≥ 0) contains the zero pose. Pure numpy; no pydrake.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import numpy as np

from planner.errors import InputError
from planner.robots.kinematics.dh import DHTable
from planner.tolerances import REACH_TOL, SHOULDER_SINGULAR_TOL, WRIST_SINGULAR_TOL

#: Number of analytic solutions (branches).
N_BRANCHES = 8

#: Human-readable name of each branch, indexed by branch number.
BRANCH_NAMES = tuple(
    f"{('front', 'back')[b >> 2]}/{('up', 'down')[(b >> 1) & 1]}/{('q5+', 'q5-')[b & 1]}"
    for b in range(N_BRANCHES)
)


TWO_PI = 2.0 * np.pi


def branch_index(shoulder: int, elbow: int, wrist: int) -> int:
    """Branch number of a (shoulder, elbow, wrist) bit triple, each 0 or 1."""
    return 4 * shoulder + 2 * elbow + wrist


def wrap_angle(angle: np.ndarray) -> np.ndarray:
    """Angles moved by multiples of 2π into (−π, π] (the one wrap of planner.robots).

    angle − 2π·⌈(angle − π)/(2π)⌉, computed in one scratch array (the same operations,
    the same numbers: a path's (N, 8, 6) solutions made four arrays of 30 MB)."""
    if np.ndim(angle) == 0 or not isinstance(angle, np.ndarray) or angle.dtype != float:
        return angle - TWO_PI * np.ceil((angle - np.pi) * (1.0 / TWO_PI))
    turns = np.subtract(angle, np.pi)
    turns *= 1.0 / TWO_PI
    np.ceil(turns, out=turns)
    turns *= TWO_PI
    return np.subtract(angle, turns, out=turns)



@dataclass(frozen=True, eq=False)
class ArmGeometry:
    """The constants of the closed-form solution, derived from a DH table.

    Raises:
        InputError: the table is not of the supported family (see the module docstring).
    """

    dh: DHTable

    def __post_init__(self):
        dh = self.dh
        if dh.n != 6:
            raise InputError("analytic IK needs a 6-joint DH table", name="dh",
                             value=dh.n, valid="6 rows")
        s, c = np.sin(dh.alpha), np.cos(dh.alpha)
        tol = 1e-12
        checks = [
            ("alpha[0]", abs(abs(s[0]) - 1) < tol, dh.alpha[0], "±π/2"),
            ("alpha[1]", abs(s[1]) < tol, dh.alpha[1], "0 or π"),
            ("alpha[2]", abs(abs(s[2]) - 1) < tol, dh.alpha[2], "±π/2"),
            ("alpha[3]", abs(abs(s[3]) - 1) < tol, dh.alpha[3], "±π/2"),
            ("alpha[4]", abs(s[4] + s[3]) < tol and abs(c[4]) < tol, dh.alpha[4],
             "−alpha[3]"),
            ("d[1]", dh.d[1] == 0, dh.d[1], "0 (no shoulder offset)"),
            ("d[2]", dh.d[2] == 0, dh.d[2], "0 (no elbow offset)"),
            ("d[4]", dh.d[4] == 0, dh.d[4], "0 (spherical wrist)"),
            ("a[3]", dh.a[3] == 0, dh.a[3], "0 (spherical wrist)"),
            ("a[4]", dh.a[4] == 0, dh.a[4], "0 (spherical wrist)"),
            ("a[5]", dh.a[5] == 0, dh.a[5], "0 (spherical wrist)"),
            ("a[1]", dh.a[1] > 0, dh.a[1], "> 0"),
        ]
        for name, ok, value, valid in checks:
            if not ok:
                raise InputError("DH table outside the analytic IK's family",
                                 name=f"dh.{name}", value=float(value), valid=valid)
        # Constants of the solution, computed once (the dataclass is frozen).
        ca6, sa6 = np.cos(dh.alpha[5]), np.sin(dh.alpha[5])
        for name, value in (("_cos_alpha", c), ("_sin_alpha", s), ("_k", float(-s[3])),
                            ("_Rx_m_a6", np.array([[1.0, 0.0, 0.0], [0.0, ca6, sa6],
                                                   [0.0, -sa6, ca6]]))):
            object.__setattr__(self, name, value)

    # Derived constants (computed once) -----------------------------------------------
    @cached_property
    def d4p(self) -> float:
        """d4' = −sin α3 · d4: the signed forearm length in the arm plane (m)."""
        return float(-np.sin(self.dh.alpha[2]) * self.dh.d[3])

    @cached_property
    def rho(self) -> float:
        """Distance from the J3 axis to the wrist centre (m)."""
        return float(np.hypot(self.dh.a[2], self.d4p))

    @cached_property
    def beta(self) -> float:
        """Angle of the J3-to-wrist-centre segment in DH frame 3's x–y plane (rad)."""
        return float(np.arctan2(self.d4p, self.dh.a[2]))

    @cached_property
    def elbow_up_sign(self) -> float:
        """Sign of θ3 + β at the zero pose: the "up" elbow of the front shoulder."""
        value = wrap_angle(np.array(self.dh.theta_offset[2] + self.beta))
        return 1.0 if value >= 0 else -1.0

    # The solution -----------------------------------------------------------------------
    def solve_columns(self, X_B6: np.ndarray, q_ref: np.ndarray,
                      shoulder=None) -> tuple[list, np.ndarray]:
        """The solutions of `solve` before they are broadcast to one array: the six joint
        columns (rad, wrapped), q1 of shape (N, S, 1, 1), q2 and q3 (N, S, 2, 1), q4–q6
        (N, S, 2, 2) — S shoulders (2, or 1 with ``shoulder``), then 2 elbows, 2 wrists —
        and which arm solutions are reachable, (N, S, 2). Per-joint work on them (as
        `planner.robots.model.robot.Robot.reachability`'s nearest representative) is done
        once per distinct value.

        The matrix products (R_03, Q) are written out entry by entry on arrays of shape
        (N, shoulders, elbows[, wrists]), and each angle's cosine and sine are taken once on
        the smallest array that holds it: 2–3× faster than stacked 3×3 products, the same
        numbers to rounding."""
        dh = self.dh
        off = dh.theta_offset
        ca, sa = self._cos_alpha, self._sin_alpha
        R = X_B6[:, :3, :3]
        # Wrist centre: p_6 − d6·z5, z5 = R_B6 (0, sin α6, cos α6).
        p = X_B6[:, :3, 3] - dh.d[5] * (R[:, :, 1] * sa[5] + R[:, :, 2] * ca[5])
        px, py, pz = p[:, 0], p[:, 1], p[:, 2]

        # Shoulder (N, S): S = 2 (front, back), or 1 (the one asked for).
        rxy = np.hypot(px, py)
        phi = np.where(rxy > SHOULDER_SINGULAR_TOL, np.arctan2(py, px), q_ref[:, 0] + off[0])
        r = np.cos(phi) * px + np.sin(phi) * py
        if shoulder is None:
            theta1 = np.stack([phi, phi + np.pi], axis=1)
            r = np.stack([r, -r], axis=1)
        else:
            back = np.asarray(shoulder, dtype=bool)[:, None]
            theta1 = np.where(back, phi[:, None] + np.pi, phi[:, None])
            r = np.where(back, -r[:, None], r[:, None])

        # Elbow (N, S, 2 elbows).
        a1, d1, a2, a3 = dh.a[0], dh.d[0], dh.a[1], dh.a[2]
        d4p, rho, beta = self.d4p, self.rho, self.beta
        x = r - a1
        y = (sa[0] * (pz - d1))[:, None]
        cos_e = (x**2 + y**2 - a2**2 - rho**2) / (2.0 * a2 * rho)
        reachable = np.abs(cos_e) <= 1.0 + REACH_TOL
        gamma = np.arccos(np.clip(cos_e, -1.0, 1.0))
        up = self.elbow_up_sign * np.array([1.0, -1.0])  # per shoulder: front, back
        sign = np.stack([up, -up], axis=1)  # (shoulder, elbow)
        sign = sign[None] if shoulder is None else \
            sign[np.asarray(shoulder, dtype=int)][:, None]
        theta3 = sign * gamma[:, :, None] - beta
        c3, s3 = np.cos(theta3), np.sin(theta3)
        u = a3 * c3 - d4p * s3
        v = a3 * s3 + d4p * c3
        theta2 = np.arctan2(y, x)[:, :, None] - np.arctan2(ca[1] * v, a2 + u)
        c2, s2 = np.cos(theta2), np.sin(theta2)
        c1, s1 = np.cos(theta1)[:, :, None], np.sin(theta1)[:, :, None]

        # R_03 = Rot(θ1, α1) Rot(θ2, α2) Rot(θ3, α3), Rot(θ, α) = Rz(θ) Rx(α): (N, S, 2).
        R01 = _dh_rotation(c1, s1, ca[0], sa[0])
        R02 = _product(R01, _dh_rotation(c2, s2, ca[1], sa[1]))
        R03 = _product(R02, _dh_rotation(c3, s3, ca[2], sa[2]))
        # W = R_B6 Rx(−α6) per pose, (N, 1, 1) each; Q = R_03ᵀ W, the 7 entries used.
        W = R @ self._Rx_m_a6
        w = [[W[:, i, j][:, None, None] for j in range(3)] for i in range(3)]

        def q_entry(i, j):
            return R03[0][i] * w[0][j] + R03[1][i] * w[1][j] + R03[2][i] * w[2][j]

        Q13, Q23, Q33 = q_entry(0, 2), q_entry(1, 2), q_entry(2, 2)
        Q11, Q21, Q12, Q22 = q_entry(0, 0), q_entry(1, 0), q_entry(0, 1), q_entry(1, 1)

        # Wrist (N, S, 2, 2 wrists).
        k = self._k
        singular = np.hypot(Q13, Q23) <= WRIST_SINGULAR_TOL
        t4 = np.arctan2(k * Q23, k * Q13)
        if singular.any():
            t4 = np.where(singular, (q_ref[:, 3] + off[3])[:, None, None], t4)
        # The second wrist, θ4 + π, turns M13, M21 and M22 to their opposites: θ5 → −θ5,
        # θ6 → θ6 + π. At the singularity both wrists are the first.
        c4, s4 = np.cos(t4), np.sin(t4)
        M13 = c4 * Q13 + s4 * Q23
        M21 = -s4 * Q11 + c4 * Q21
        M22 = -s4 * Q12 + c4 * Q22
        t5 = k * np.arctan2(M13, Q33)
        t6 = np.arctan2(M21, M22)
        shape = t4.shape + (2,)  # (N, S, 2, 2)
        theta4, theta5, theta6 = np.empty(shape), np.empty(shape), np.empty(shape)
        theta4[..., 0], theta5[..., 0], theta6[..., 0] = t4, t5, t6
        theta4[..., 1] = t4 + np.pi
        np.negative(t5, out=theta5[..., 1])
        theta6[..., 1] = t6 + np.pi
        if singular.any():
            for theta in (theta4, theta5, theta6):
                theta[..., 1] = np.where(singular, theta[..., 0], theta[..., 1])

        columns = [wrap_angle(theta1 - off[0])[:, :, None, None],
                   wrap_angle(theta2 - off[1])[..., None],
                   wrap_angle(theta3 - off[2])[..., None],
                   wrap_angle(theta4 - off[3]), wrap_angle(theta5 - off[4]),
                   wrap_angle(theta6 - off[5])]
        return columns, reachable

    def solve(self, X_B6: np.ndarray, q_ref: np.ndarray, shoulder=None) -> np.ndarray:
        """All 8 solutions for flange poses X_B6 (N, 4, 4): (N, 8, 6) rad, NaN where a branch
        has none. Angles are wrapped to (−π, π]; q_ref (N, 6) supplies q4 at the wrist
        singularity and q1 at the shoulder singularity. With ``shoulder`` ((N,) 0 or 1)
        only that shoulder's 4 branches of each pose: (N, 4, 6), branches 4·shoulder + 0…3,
        the same values as the full solve's."""
        return assemble(*self.solve_columns(X_B6, q_ref, shoulder))


def assemble(columns: list, reachable: np.ndarray) -> np.ndarray:
    """The solutions (N, branches, 6) from `ArmGeometry.solve_columns`' joint columns
    (each broadcastable to (N, S, 2, 2)), NaN where the arm solution is unreachable."""
    shape = columns[3].shape
    q = np.empty(shape + (6,))
    for j, column in enumerate(columns):
        q[..., j] = column
    if not reachable.all():
        q[~reachable] = np.nan
    return q.reshape(shape[0], -1, 6)


def _dh_rotation(c, s, ca: float, sa: float) -> list:
    """The entries [[..], [..], [..]] of Rz(θ) Rx(α) for cos θ, sin θ (arrays) and α; the
    zero entry is None."""
    return [[c, -s * ca, s * sa], [s, c * ca, -c * sa], [None, sa, ca]]


def _product(A: list, B: list) -> list:
    """Entries of A B for 3×3 matrices given entry by entry (None = 0)."""
    out = []
    for i in range(3):
        row = []
        for j in range(3):
            terms = [A[i][m] * B[m][j] for m in range(3)
                     if A[i][m] is not None and B[m][j] is not None]
            total = terms[0]
            for t in terms[1:]:
                total = total + t
            row.append(total)
        out.append(row)
    return out


def nearest_representative(q: np.ndarray, q_ref: np.ndarray, lower: np.ndarray | None = None,
                           upper: np.ndarray | None = None) -> np.ndarray:
    """The representative q + 2πk of each joint value nearest to q_ref (rad).

    With ``lower``/``upper`` (rad), the nearest representative *within the limits* is taken
    where one exists (this is how a joint whose range exceeds 2π, e.g. joint 6, is unwrapped);
    elsewhere the nearest one overall. Broadcasts over leading axes; NaN stays NaN.
    """
    two_pi = 2.0 * np.pi
    # The same operations as k = round((q_ref − q)/2π), clipped to [k_min, k_max] where
    # that range is not empty, q + 2π·k, in three scratch arrays (not a dozen of 30 MB).
    k = np.subtract(q_ref, q)
    if not isinstance(k, np.ndarray) or k.ndim == 0 or k.dtype != float:
        k = np.round(k / two_pi)
        if lower is not None and upper is not None:
            k_min = np.ceil((lower - q) / two_pi - 1e-12)
            k_max = np.floor((upper - q) / two_pi + 1e-12)
            k = np.where(k_min <= k_max, np.clip(k, k_min, k_max), k)
        return q + two_pi * k
    k /= two_pi
    np.round(k, out=k)
    if lower is not None and upper is not None:
        k_min = np.subtract(lower, q)
        k_min /= two_pi
        k_min -= 1e-12
        np.ceil(k_min, out=k_min)
        k_max = np.subtract(upper, q)
        k_max /= two_pi
        k_max += 1e-12
        np.floor(k_max, out=k_max)
        has = k_min <= k_max
        np.copyto(k, np.clip(k, k_min, k_max, out=k_min), where=has)
    k *= two_pi
    return np.add(q, k, out=k)

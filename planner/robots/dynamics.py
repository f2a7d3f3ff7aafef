"""Inverse dynamics of a serial revolute arm, vectorized over samples (recursive
Newton–Euler, Annexe E.2).

`Robot.inverse_dynamics` calls Drake's `CalcInverseDynamics` once per sample (≈ 8 µs from
Python, 0.5 s for a 60 s path at 1 kHz). This module reads the same model out of the plant —
joint frames, axes, masses, centres of mass and inertias — and runs the recursive
Newton–Euler algorithm (Yoshikawa 1990; the seed's Algorithm 3) for all samples at once in
numpy. It computes the same quantity, τ = M(q) q̈ + C(q, q̇) q̇ − τ_g(q) (N·m; gravity
included through a base acceleration of −g; no friction), and the tests compare it with
Drake's to 1e-9 relative.

Everything is in the robot base frame B (Drake's world frame, where `planner.robots.load` welds
at the identity). Only serial chains of revolute joints without joint damping or reflected
rotor inertia are supported (`ChainDynamics.from_robot` raises `InputError` otherwise);
both built-in models qualify.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from planner.errors import InputError
from planner.robots import validate
from planner.robots.kinematics.so3 import cross, skew

#: Samples per vectorized pass.
_CHUNK = 4096


@dataclass(frozen=True, eq=False)
class ChainDynamics:
    """The rigid-body data of a serial revolute chain, read from a Drake plant.

    Attributes:
        X_WP0: pose of the first joint's parent body in W, (4, 4).
        X_PF: pose of each joint's frame F in its parent body P, (6, 4, 4).
        X_MC: pose of each child body C in the joint's child frame M, (6, 4, 4).
        axis: each joint's axis in F (= in M), unit, (6, 3).
        mass: link masses, (6,), kg.
        com: centres of mass in the child body frame, (6, 3), m.
        inertia: rotational inertias about the centre of mass, in the child body frame,
            (6, 3, 3), kg·m².
        gravity: gravity vector in W, (3,), m/s².
    """

    X_WP0: np.ndarray
    X_PF: np.ndarray
    X_MC: np.ndarray
    axis: np.ndarray
    mass: np.ndarray
    com: np.ndarray
    inertia: np.ndarray
    gravity: np.ndarray

    @classmethod
    def from_robot(cls, robot) -> ChainDynamics:
        """Read the chain of ``robot.plant`` in the order of ``robot.joint_names``.

        Raises:
            InputError: the joints do not form a serial chain in that order, or a joint has
                damping or reflected inertia (not modelled here).
        """
        from pydrake.multibody.tree import RevoluteJoint

        plant = robot.plant
        context = plant.CreateDefaultContext()
        X_PF, X_MC, axis, mass, com, inertia = [], [], [], [], [], []
        prev_child = None
        for name in robot.joint_names:
            joint = plant.GetJointByName(name)
            if not isinstance(joint, RevoluteJoint):
                raise InputError("only revolute joints are supported", name="model",
                                 value=name)
            if prev_child is not None and joint.parent_body().index() != prev_child.index():
                raise InputError("joints must form a serial chain in joint order",
                                 name="model", value=name)
            if prev_child is None:
                X_WP0 = plant.EvalBodyPoseInWorld(context,
                                                  joint.parent_body()).GetAsMatrix4()
            damping = np.asarray(joint.default_damping_vector())
            if np.any(damping != 0):
                raise InputError("joint damping is not modelled by the vectorized RNEA",
                                 name="model", value=name)
            actuator_inertia = 0.0
            for idx in plant.GetJointActuatorIndices():
                act = plant.get_joint_actuator(idx)
                if act.joint().index() == joint.index():
                    actuator_inertia = act.default_reflected_inertia()
            if actuator_inertia != 0:
                raise InputError("reflected rotor inertia is not modelled by the vectorized "
                                 "RNEA", name="model", value=name)
            X_PF.append(joint.frame_on_parent().GetFixedPoseInBodyFrame().GetAsMatrix4())
            X_CM = joint.frame_on_child().GetFixedPoseInBodyFrame()
            X_MC.append(X_CM.inverse().GetAsMatrix4())
            axis.append(np.asarray(joint.revolute_axis(), dtype=float))
            body = joint.child_body()
            M = body.default_spatial_inertia()
            p = np.asarray(M.get_com(), dtype=float)
            mass.append(float(M.get_mass()))
            com.append(p)
            inertia.append(M.Shift(p).CalcRotationalInertia().CopyToFullMatrix3())
            prev_child = joint.child_body()
        return cls(X_WP0=np.asarray(X_WP0), X_PF=np.array(X_PF), X_MC=np.array(X_MC),
                   axis=np.array(axis), mass=np.array(mass), com=np.array(com),
                   inertia=np.array(inertia),
                   gravity=np.asarray(plant.gravity_field().gravity_vector(), dtype=float))

    def with_payload(self, mass: float, p_LP) -> ChainDynamics:
        """The chain carrying a point mass ``mass`` (kg) rigidly attached to the last link
        at ``p_LP`` (3,) m in that link's body frame: the last link's mass, centre of mass
        and rotational inertia are merged with it (parallel-axis theorem)."""
        import dataclasses

        m_p = float(mass)
        p = np.asarray(p_LP, dtype=float)
        if not (np.isfinite(m_p) and m_p >= 0) or p.shape != (3,) or \
                not np.isfinite(p).all():
            raise InputError("need a mass ≥ 0 (kg) and a point (3,) m", name="payload",
                             value=(m_p, p.tolist()))
        if m_p == 0:
            return self
        m6, c6, I6 = self.mass[5], self.com[5], self.inertia[5]
        m = m6 + m_p
        c = (m6 * c6 + m_p * p) / m

        def shift(mass_i, d):
            return mass_i * (np.dot(d, d) * np.eye(3) - np.outer(d, d))

        I = I6 + shift(m6, c6 - c) + shift(m_p, p - c)
        mass_all, com_all, inertia_all = self.mass.copy(), self.com.copy(), \
            self.inertia.copy()
        mass_all[5], com_all[5], inertia_all[5] = m, c, I
        return dataclasses.replace(self, mass=mass_all, com=com_all, inertia=inertia_all)

    def inverse_dynamics(self, q, qd, qdd) -> np.ndarray:
        """Joint torques τ = M q̈ + C q̇ − τ_g, (6,) or (N, 6), N·m, for q (rad), q̇ (rad/s)
        and q̈ (rad/s²) of shape (6,) or (N, 6)."""
        arr, single = validate.joints(q)
        vel, _ = validate.joints(qd, "qd")
        acc, _ = validate.joints(qdd, "qdd")
        for other, name in ((vel, "qd"), (acc, "qdd")):
            if other.shape != arr.shape:
                raise InputError("must have the same shape as q", name=name,
                                 value=other.shape, valid=f"shape {arr.shape}")
        N = arr.shape[0]
        tau = np.empty((N, 6))
        qT, vT, aT = arr.T, vel.T, acc.T
        for a in range(0, N, _CHUNK):  # chunks that stay in cache: 2–3× faster
            b = min(N, a + _CHUNK)
            tau[a:b] = self._rnea(qT[:, a:b], vT[:, a:b], aT[:, a:b]).T
        return tau[0] if single else tau

    def _rnea(self, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray) -> np.ndarray:
        """RNEA with samples on the last axis: q, q̇, q̈ (6, N) → τ (6, N).

        Vectors are (3, N) and rotations (3, 3, N), combined with explicit elementwise
        products (numpy's einsum over 3×3 blocks was 5× slower)."""
        N = q.shape[1]
        R_P = np.broadcast_to(self.X_WP0[:3, :3, None], (3, 3, N))
        p_P = np.broadcast_to(self.X_WP0[:3, 3, None], (3, N))
        omega = np.zeros((3, N))
        omega_dot = np.zeros((3, N))
        a_o = np.broadcast_to(-self.gravity[:, None], (3, N)).copy()
        o_prev = p_P
        z_all, o_all, c_all, F_all, Nm_all = [], [], [], [], []
        for i in range(6):
            R_PF, p_PF = self.X_PF[i, :3, :3], self.X_PF[i, :3, 3]
            R_F = _rot_const(R_P, R_PF)
            o = p_P + _matvec_const(R_P, p_PF)
            u = self.axis[i]
            c, s = np.cos(q[i]), np.sin(q[i])
            z = _matvec_const(R_F, u)  # joint axis in W
            # R_M = R_F Rot(u, q) = c R_F + s R_F [u]× + (1 − c) (R_F u) uᵀ (Rodrigues),
            # column by column, without the terms that a zero of u makes zero.
            R_M = np.empty((3, 3, N))
            K = skew(u)
            S = _rot_const(R_F, K)
            one_minus_c_z = (1.0 - c) * z
            for k in range(3):
                col = c * R_F[:, k]
                if any(K[:, k] != 0):
                    col = col + s * S[:, k]
                if u[k] != 0:
                    col = col + one_minus_c_z * u[k]
                R_M[:, k] = col
            R_MC, p_MC = self.X_MC[i, :3, :3], self.X_MC[i, :3, 3]
            R_C = _rot_const(R_M, R_MC)
            p_C = o + _matvec_const(R_M, p_MC)
            # Joint origin o is fixed in the parent: its acceleration from the parent's.
            d = o - o_prev
            a_o = a_o + cross(omega_dot, d) + cross(omega, cross(omega, d))
            omega_dot = omega_dot + z * qdd[i] + cross(omega, z * qd[i])
            omega = omega + z * qd[i]
            cpos = p_C + _matvec_const(R_C, self.com[i])
            r = cpos - o
            a_c = a_o + cross(omega_dot, r) + cross(omega, cross(omega, r))
            # Euler's equation in the body frame, rotated back to W.
            I = self.inertia[i]
            w_b = _matvec_transposed(R_C, omega)
            wd_b = _matvec_transposed(R_C, omega_dot)
            Nm_b = _const_matvec(I, wd_b) + cross(w_b, _const_matvec(I, w_b))
            z_all.append(z)
            o_all.append(o)
            c_all.append(cpos)
            F_all.append(self.mass[i] * a_c)
            Nm_all.append(_matvec(R_C, Nm_b))
            R_P, p_P, o_prev = R_C, p_C, o
        tau = np.empty((6, N))
        f = np.zeros((3, N))
        n = np.zeros((3, N))
        o_next = None
        for i in range(5, -1, -1):
            o = o_all[i]
            n_new = Nm_all[i] + cross(c_all[i] - o, F_all[i]) + n
            if o_next is not None:
                n_new = n_new + cross(o_next - o, f)
            f = F_all[i] + f
            n = n_new
            tau[i] = (z_all[i] * n).sum(axis=0)
            o_next = o
        return tau



def _matvec(A: np.ndarray, v: np.ndarray) -> np.ndarray:
    """A v for A (3, 3, N), v (3, N)."""
    return A[:, 0] * v[0] + A[:, 1] * v[1] + A[:, 2] * v[2]


def _matvec_transposed(A: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Aᵀ v for A (3, 3, N), v (3, N)."""
    return A[0] * v[0] + A[1] * v[1] + A[2] * v[2]


def _matvec_const(A: np.ndarray, v: np.ndarray) -> np.ndarray:
    """A v for A (3, 3, N), constant v (3,)."""
    return _combine([(A[:, k], v[k]) for k in range(3)], A.shape[::2])


def _const_matvec(C: np.ndarray, v: np.ndarray) -> np.ndarray:
    """C v for constant C (3, 3), v (3, N)."""
    return _combine([(v[k], C[:, k, None]) for k in range(3)], v.shape)


def _rot_const(A: np.ndarray, C: np.ndarray) -> np.ndarray:
    """A C for A (3, 3, N), constant C (3, 3)."""
    out = np.empty(A.shape)
    for k in range(3):
        out[:, k] = _combine([(A[:, m], C[m, k]) for m in range(3)], A.shape[::2])
    return out


def _combine(terms: list, shape) -> np.ndarray:
    """Σ array·coefficient over (array, constant coefficient) terms, in their order, without
    the terms whose coefficients are all zero and without multiplying by a coefficient of
    one: the same numbers as the full sum (adding a zero term changes nothing but the
    sign of an exact zero), in a fraction of the operations for the models' sparse
    constants (identity joint rotations, axes along a coordinate axis)."""
    total = None
    for array, coef in terms:
        flat = coef.ravel().tolist() if isinstance(coef, np.ndarray) else [float(coef)]
        if all(c == 0 for c in flat):
            continue
        term = array if all(c == 1 for c in flat) else array * coef
        total = term if total is None else total + term
    return np.zeros(shape) if total is None else total

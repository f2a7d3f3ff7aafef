"""`Robot`: an arm's model (a finalized Drake `MultibodyPlant`), kinematics, IK and dynamics.

Frames (monogram notation): B the base frame (``base_link``, the mounting face, z up),
F the flange frame (``tool0``, z out of the faceplate; the seed's DH frame 6), T the tool
centre point (TCP), fixed in F by X_FT (identity unless set with `Robot.with_tcp`).
Units: m, kg, s, rad, N·m. Joint vectors are in the model's convention (the DH q of the
model file), shape (6,) or (N, 6).
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from pydrake.math import RigidTransform
from pydrake.multibody.parsing import Parser
from pydrake.multibody.plant import MultibodyPlant
from pydrake.multibody.tree import JacobianWrtVariable, MultibodyForces, RevoluteJoint

from planner.errors import InputError
from planner.robots import validate
from planner.robots.kinematics.dh import DHTable
from planner.robots.kinematics.ik import (
    BRANCH_NAMES,
    N_BRANCHES,
    ArmGeometry,
    assemble,
    nearest_representative,
)
from planner.robots.model import files as model_files
from planner.robots.model.limits import CoupledLimit, Limits

#: Reachability codes of `IKResult.status`.
OK, UNREACHABLE, BEYOND_LIMITS = 0, 1, 2


@dataclass(frozen=True, eq=False)
class IKResult:
    """All analytic solutions for N poses and whether each is usable.

    Attributes:
        q: solutions, shape (N, 8, 6), rad; NaN rows where a branch has no solution. Each
            joint is the representative (±2π) within its limits nearest to the reference.
        status: per pose and branch, shape (N, 8): ``OK`` (0), ``UNREACHABLE`` (1: the
            pose is out of this branch's reach) or ``BEYOND_LIMITS`` (2: a solution exists
            but some joint or coupled limit is violated).
        beyond: which joints violate a limit, shape (N, 8, 6) bool (a coupled limit is
            attributed to the joint it adjusts); all False where unreachable.
    """

    q: np.ndarray
    status: np.ndarray
    beyond: np.ndarray

    @property
    def mask(self) -> np.ndarray:
        """Usable (reachable and within limits) solutions, shape (N, 8) bool."""
        return self.status == OK

    @property
    def reachable(self) -> np.ndarray:
        """Solutions that exist, within limits or not, shape (N, 8) bool."""
        return self.status != UNREACHABLE


@dataclass(frozen=True, eq=False, kw_only=True)
class Robot:
    """A 6-axis arm over a finalized `MultibodyPlant`. Build it with `planner.robots.load`.

    Attributes:
        name: the model's name (e.g. ``"fanuc_lrmate200ic"``).
        model_path: the model file it was loaded from.
        joint_names: the six joint names, in the order of q.
        limits: position/speed/coupled limits read from the model file.
        dh: the DH table of the model file (``None`` for a model without one: then `ik` is
            unavailable and `fk` uses the plant).
        X_FT: pose of the TCP T in the flange frame F, 4×4 (m).
        plant: the finalized plant (base welded to the world at the identity, so the world
            frame is B). Treat as read-only.
    """

    name: str
    model_path: Path
    joint_names: tuple[str, ...]
    limits: Limits
    dh: DHTable | None
    X_FT: np.ndarray
    plant: MultibodyPlant
    _context: object = dataclasses.field(repr=False)
    _base: object = dataclasses.field(repr=False)
    _flange: object = dataclasses.field(repr=False)
    _q_index: np.ndarray = dataclasses.field(repr=False)
    _geometry: ArmGeometry | None = dataclasses.field(repr=False)

    # Construction -----------------------------------------------------------------------
    @classmethod
    def from_file(cls, path) -> Robot:
        """Load a model file (URDF or SDF) into a new finalized plant.

        The model must have exactly six revolute joints, a base frame and a flange frame
        (``base_link`` and ``tool0`` unless its ``planner:kinematics`` names others).
        """
        path = Path(path)
        extras = model_files.read_extras(path) if path.suffix.lower() == ".urdf" else \
            model_files.ModelExtras(robot_name=path.stem, base="base_link", flange="tool0",
                                    dh=None, coupled=())
        plant = MultibodyPlant(time_step=0.0)
        try:
            parser = Parser(plant)
            model_files.add_mesh_package(parser)
            parser.AddModels(str(path))
            base = plant.GetFrameByName(extras.base)
            flange = plant.GetFrameByName(extras.flange)
        except RuntimeError as exc:
            raise InputError(f"Drake could not load the model: {exc}", name="model",
                             source=str(path)) from None
        plant.WeldFrames(plant.world_frame(), base, RigidTransform())
        plant.Finalize()
        joints = arm_joints(plant, extras, path)
        q_index = np.array([j.position_start() for j in joints])
        if any(j.velocity_start() != j.position_start() for j in joints):
            raise InputError("position and velocity orderings differ", name="model",
                             source=str(path))
        lower = np.array([j.position_lower_limits()[0] for j in joints])
        upper = np.array([j.position_upper_limits()[0] for j in joints])
        velocity = np.array([j.velocity_upper_limits()[0] for j in joints])
        names = tuple(j.name() for j in joints)
        coupled = []
        for spec in extras.coupled:
            c = np.zeros(6)
            for jn, coef in zip(spec.joints, spec.coefficients, strict=True):
                if jn not in names:
                    raise InputError("coupled limit names an unknown joint",
                                     name=f"coupled_limit {spec.name!r}", value=jn,
                                     valid=f"one of {names}", source=str(path))
                c[names.index(jn)] = coef
            if spec.adjust not in names:
                raise InputError("coupled limit adjusts an unknown joint",
                                 name=f"coupled_limit {spec.name!r}", value=spec.adjust,
                                 source=str(path))
            coupled.append(CoupledLimit(name=spec.name, coefficients=c, lower=spec.lower,
                                        upper=spec.upper, adjust=names.index(spec.adjust)))
        limits = Limits(lower=lower, upper=upper, velocity=velocity, coupled=tuple(coupled),
                        sources={"position": "model file", "velocity": "model file"})
        geometry = ArmGeometry(extras.dh) if extras.dh is not None else None
        X_FT = np.eye(4)
        X_FT.setflags(write=False)
        return cls(name=extras.robot_name, model_path=path, joint_names=names, limits=limits,
                   dh=extras.dh, X_FT=X_FT, plant=plant, _context=plant.CreateDefaultContext(),
                   _base=base, _flange=flange, _q_index=q_index, _geometry=geometry)

    def with_tcp(self, X_FT) -> Robot:
        """The same robot with its TCP at X_FT (4×4 pose of the TCP in the flange frame, m).
        The plant is shared."""
        arr, single = validate.poses(X_FT, "X_FT")
        if not single:
            raise InputError("must be one 4×4 transform", name="X_FT",
                             value=arr.shape)
        tcp = arr[0].copy()
        tcp.setflags(write=False)
        return dataclasses.replace(self, X_FT=tcp)

    # Limits -----------------------------------------------------------------------------
    @property
    def flange_frame(self):
        """The plant's flange frame F (Drake `Frame`; the model's ``tool0`` by default)."""
        return self._flange

    @property
    def joint_limits(self) -> tuple[np.ndarray, np.ndarray]:
        """(lower, upper) per-joint position limits from the model file, rad, shape (6,)."""
        return self.limits.lower.copy(), self.limits.upper.copy()

    @property
    def velocity_limits(self) -> np.ndarray:
        """Per-joint speed limits from the model file, rad/s, shape (6,)."""
        return self.limits.velocity.copy()

    @property
    def coupled_limits(self) -> tuple[CoupledLimit, ...]:
        """Coupled position limits from the model file (e.g. FANUC's J3 = q3 − q2)."""
        return self.limits.coupled

    def within_limits(self, q) -> np.ndarray | bool:
        """Whether q (6,) or (N, 6), rad, satisfies every position limit, coupled included."""
        arr, single = validate.joints(q)
        ok = self.limits.within(arr)
        return bool(ok[0]) if single else ok

    def unwrap(self, q, q_ref=None) -> np.ndarray:
        """Each joint of q moved by a multiple of 2π to the representative within its limits
        nearest to q_ref (rad; default 0), or the nearest one overall where none is within.
        This is how joints whose range exceeds 2π (joint 6, FANUC's joint 4) are chosen."""
        arr, single = validate.joints(q)
        ref = self._reference(q_ref, arr.shape[0])
        out = nearest_representative(arr, ref, self.limits.lower, self.limits.upper)
        return out[0] if single else out

    # Kinematics -------------------------------------------------------------------------
    def fk(self, q) -> np.ndarray:
        """Pose X_BT of the TCP in the base frame for q (6,) or (N, 6), rad: (4, 4) or
        (N, 4, 4), metres. Uses the DH product (vectorized); equals `fk_plant` to ~1e-15."""
        arr, single = validate.joints(q)
        if self.dh is None:
            return self.fk_plant(q)
        X = self.dh.fk(arr) @ self.X_FT
        return X[0] if single else X

    def fk_plant(self, q) -> np.ndarray:
        """As `fk`, computed by the plant (one sample at a time)."""
        arr, single = validate.joints(q)
        out = np.empty((arr.shape[0], 4, 4))
        for i, qi in enumerate(arr):
            self._set(qi)
            out[i] = self.plant.CalcRelativeTransform(
                self._context, self._base, self._flange).GetAsMatrix4() @ self.X_FT
        return out[0] if single else out

    def jacobian(self, q) -> np.ndarray:
        """Spatial velocity Jacobian of the TCP, in the base frame: (6, 6) or (N, 6, 6).

        Rows are [ω_BT; v_BT] — angular velocity of T on top (rad/s), then the translational
        velocity of the TCP point (m/s), both expressed in B (Drake's order); columns are
        joints, so V_BT = J q̇.
        """
        arr, single = validate.joints(q)
        p_FT = self.X_FT[:3, 3].copy()
        out = np.empty((arr.shape[0], 6, 6))
        for i, qi in enumerate(arr):
            self._set(qi)
            J = self.plant.CalcJacobianSpatialVelocity(
                self._context, JacobianWrtVariable.kV, self._flange, p_FT, self._base,
                self._base)
            out[i] = J[:, self._q_index]
        return out[0] if single else out

    def bias_acceleration(self, q, qd) -> np.ndarray:
        """J̇q̇: the TCP's spatial acceleration in B at q̈ = 0, [α; a], (6,) or (N, 6)
        (rad/s², m/s²), same row order as `jacobian`; so A_BT = J q̈ + J̇q̇."""
        arr, single = validate.joints(q)
        vel, _ = validate.joints(qd, "qd")
        self._same_count(arr, vel, "qd")
        p_FT = self.X_FT[:3, 3].copy()
        out = np.empty((arr.shape[0], 6))
        for i in range(arr.shape[0]):
            self._set(arr[i], vel[i])
            A = self.plant.CalcBiasSpatialAcceleration(
                self._context, JacobianWrtVariable.kV, self._flange, p_FT, self._base,
                self._base)
            out[i, :3] = A.rotational()
            out[i, 3:] = A.translational()
        return out[0] if single else out

    # Dynamics ---------------------------------------------------------------------------
    def inverse_dynamics(self, q, qd, qdd) -> np.ndarray:
        """Joint torques τ = M(q) q̈ + C(q, q̇) q̇ − τ_g(q) the motors must apply (N·m), for
        samples q, q̇, q̈ of shape (6,) or (N, 6) (rad, rad/s, rad/s²); no friction, no
        payload beyond the model's links (Drake's `CalcInverseDynamics`, gravity included)."""
        arr, single = validate.joints(q)
        vel, _ = validate.joints(qd, "qd")
        acc, _ = validate.joints(qdd, "qdd")
        self._same_count(arr, vel, "qd")
        self._same_count(arr, acc, "qdd")
        forces = MultibodyForces(self.plant)
        out = np.empty((arr.shape[0], 6))
        vdot = np.zeros(6)
        for i in range(arr.shape[0]):
            self._set(arr[i], vel[i])
            self.plant.CalcForceElementsContribution(self._context, forces)
            vdot[self._q_index] = acc[i]
            tau = self.plant.CalcInverseDynamics(self._context, vdot, forces)
            out[i] = tau[self._q_index]
        return out[0] if single else out

    def gravity_torques(self, q) -> np.ndarray:
        """Torques that hold the arm still against gravity at q (N·m): −τ_g(q), (6,) or
        (N, 6); equals `inverse_dynamics(q, 0, 0)`."""
        arr, single = validate.joints(q)
        out = np.empty((arr.shape[0], 6))
        for i, qi in enumerate(arr):
            self._set(qi)
            out[i] = -self.plant.CalcGravityGeneralizedForces(self._context)[self._q_index]
        return out[0] if single else out

    def mass_matrix(self, q) -> np.ndarray:
        """Joint-space mass matrix M(q) (kg·m²), (6, 6) or (N, 6, 6)."""
        arr, single = validate.joints(q)
        out = np.empty((arr.shape[0], 6, 6))
        ix = np.ix_(self._q_index, self._q_index)
        for i, qi in enumerate(arr):
            self._set(qi)
            out[i] = self.plant.CalcMassMatrix(self._context)[ix]
        return out[0] if single else out

    # Inverse kinematics -----------------------------------------------------------------
    @property
    def branch_names(self) -> tuple[str, ...]:
        """Names of the 8 IK branches, by index (see `planner.robots.kinematics.ik`)."""
        return BRANCH_NAMES

    def ik(self, X_BT, q_ref=None) -> np.ndarray:
        """All 8 analytic IK solutions of TCP poses X_BT (4, 4) or (N, 4, 4) (m):
        (8, 6) or (N, 8, 6) rad, NaN rows where a branch has none (out of reach).

        Branches are ordered as documented in `planner.robots.kinematics.ik` (branch 0 = front
        shoulder, elbow up, q5 ≥ 0). Solutions beyond the joint limits are returned too;
        `reachability` tells which. q_ref (6,) or (N, 6), rad, default 0: each joint is
        the representative (±2π) within limits nearest to it, and it gives q4 at a wrist
        singularity (q5 = 0) and q1 at a shoulder singularity.
        """
        result = self.reachability(X_BT, q_ref)
        return result.q[0] if np.ndim(X_BT) == 2 else result.q

    def reachability(self, X_BT, q_ref=None, shoulder=None) -> IKResult:
        """The analytic solutions of X_BT (4, 4) or (N, 4, 4) with their status per pose and
        branch (always with a leading N axis; see `IKResult`). With ``shoulder`` ((N,) 0
        or 1) only that shoulder's branches 4·shoulder + 0…3 of each pose (axis of 4, not
        8), the same values as the full result's."""
        geometry = self._require_ik()
        X, _ = validate.poses(X_BT)
        ref = self._reference(q_ref, X.shape[0])
        X_BF = X @ np.linalg.inv(self.X_FT) if not np.array_equal(self.X_FT, np.eye(4)) else X
        # The nearest representative per joint column, once per distinct value (q1 is shared
        # by a shoulder's 4 branches, q2 and q3 by 2): the same numbers as on all 8, which
        # few poses take in one call (six calls' overhead would outweigh the saving).
        columns, reachable = geometry.solve_columns(X_BF, ref, shoulder)
        lower, upper = self.limits.lower, self.limits.upper
        if X.shape[0] < 64:
            q = nearest_representative(assemble(columns, reachable), ref[:, None, :], lower,
                                       upper)
        else:
            q = assemble([nearest_representative(c, ref[:, j, None, None, None],
                                                 None if lower is None else lower[j],
                                                 None if upper is None else upper[j])
                          for j, c in enumerate(columns)], reachable)
        exists = ~np.isnan(q[..., 0])
        beyond = self.limits.violations(q) & exists[..., None]
        status = np.where(~exists, UNREACHABLE, np.where(beyond.any(axis=-1), BEYOND_LIMITS,
                                                         OK)).astype(np.int8)
        return IKResult(q=q, status=status, beyond=beyond)

    # Internals --------------------------------------------------------------------------
    def _require_ik(self) -> ArmGeometry:
        if self._geometry is None:
            raise InputError("this model has no planner:kinematics DH table, which the "
                             "analytic IK needs", name="model", value=str(self.model_path))
        return self._geometry

    def _reference(self, q_ref, n: int) -> np.ndarray:
        if q_ref is None:
            return np.zeros((n, 6))
        ref, single = validate.joints(q_ref, "q_ref")
        if single:
            return np.broadcast_to(ref, (n, 6))
        if ref.shape[0] != n:
            raise InputError("must have one row per pose", name="q_ref",
                             value=ref.shape, valid=f"shape (6,) or ({n}, 6)")
        return ref

    @staticmethod
    def _same_count(q: np.ndarray, other: np.ndarray, name: str) -> None:
        if other.shape != q.shape:
            raise InputError("must have the same shape as q", name=name,
                             value=other.shape, valid=f"shape {q.shape}")

    def _set(self, q: np.ndarray, qd: np.ndarray | None = None) -> None:
        positions = np.zeros(6)
        positions[self._q_index] = q
        self.plant.SetPositions(self._context, positions)
        velocities = np.zeros(6)
        if qd is not None:
            velocities[self._q_index] = qd
        self.plant.SetVelocities(self._context, velocities)



def arm_joints(plant, extras, path, instance=None) -> list:
    """The arm's six revolute joints of a finalized ``plant`` (of model ``instance``, or
    all), in the DH table's order when the model file gives one (``extras``, from
    `planner.robots.model.files.read_extras`); an `InputError` naming ``path`` otherwise."""
    indices = plant.GetJointIndices() if instance is None else plant.GetJointIndices(instance)
    joints = [plant.get_joint(i) for i in indices if plant.get_joint(i).num_positions() > 0]
    if len(joints) != 6 or not all(isinstance(j, RevoluteJoint) for j in joints) \
            or plant.num_positions() != 6:
        raise InputError("the model must have exactly six revolute joints", name="model",
                         value=[j.name() for j in joints], source=str(path))
    if extras.dh is None:
        return joints
    by_name = {j.name(): j for j in joints}
    missing = [n for n in extras.dh.joints if n not in by_name]
    if missing:
        raise InputError("planner:dh names joints the model does not have",
                         name="planner:dh", value=missing, source=str(path))
    return [by_name[n] for n in extras.dh.joints]

__all__ = ["Robot", "IKResult", "OK", "UNREACHABLE", "BEYOND_LIMITS", "N_BRANCHES"]

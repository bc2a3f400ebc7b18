"""Robot dynamics and kinematics behind one small interface.

Every controller sees the robot only through :class:`RobotModel`. The one
implementation shipped is :class:`PinocchioModel`, loaded from a URDF file.
Joint-space quantities follow Pinocchio's names: ``q`` (shape ``(nq,)``),
``v`` and ``a`` (shape ``(nv,)``), ``tau`` (shape ``(nv,)``, in [N m]).
"""

from __future__ import annotations

import contextlib
import math
import os
import re
import stat
import sys
import tempfile
from collections.abc import Iterator, Sequence
from pathlib import Path
from typing import NamedTuple, Protocol, runtime_checkable

import numpy as np
import numpy.typing as npt
import pinocchio as pin

from .. import native
from ..exceptions import FrameNotFound, URDFLoadError

_WORLD = pin.Convention.WORLD
_LWA = pin.LOCAL_WORLD_ALIGNED


@runtime_checkable
class RobotModel(Protocol):
    """What a controller or simulator needs to know about a robot."""

    @property
    def nq(self) -> int:
        """Dimension of the configuration vector."""

    @property
    def nv(self) -> int:
        """Dimension of the velocity vector (number of actuated DoFs)."""

    @property
    def joint_names(self) -> list[str]:
        """Names of the actuated joints, in velocity order."""

    @property
    def coordinate_joints(self) -> list[str]:
        """Name of the joint that owns each configuration entry, length nq."""

    @property
    def frame_names(self) -> list[str]:
        """Names of the frames :meth:`frame_position` accepts."""

    @property
    def is_vector_space(self) -> bool:
        """True when q lives in R^nv, so integrate(q, dq) is q + dq."""

    @property
    def lower_limits(self) -> np.ndarray:
        """Lower position limits, shape (nq,); -inf where unbounded."""

    @property
    def upper_limits(self) -> np.ndarray:
        """Upper position limits, shape (nq,); +inf where unbounded."""

    @property
    def bounded_coordinates(self) -> np.ndarray:
        """Boolean mask (nq,) of the entries of q that have finite limits."""

    @property
    def effort_limits(self) -> np.ndarray:
        """Actuator torque limits [N m], shape (nv,); +inf where unspecified."""

    def neutral(self) -> np.ndarray:
        """Neutral configuration, shape (nq,)."""

    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """Joint-space inertia matrix M(q), symmetric, shape (nv, nv)."""

    def nonlinear_effects(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """Coriolis, centrifugal and gravity torques C(q, v) v + G(q)."""

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """Gravity torque G(q) in [N m], shape (nv,)."""

    def inverse_dynamics(
        self, q: np.ndarray, v: np.ndarray, a: np.ndarray
    ) -> np.ndarray:
        """Torque M(q) a + C(q, v) v + G(q) in [N m], shape (nv,)."""

    def forward_dynamics(
        self, q: np.ndarray, v: np.ndarray, tau: np.ndarray
    ) -> np.ndarray:
        """Joint acceleration M^-1 (tau - C v - G) in [rad/s^2]."""

    def integrate(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Configuration reached from q by the displacement dq (nv,)."""

    def difference(self, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
        """Displacement dq (nv,) with integrate(q0, dq) = q1."""

    def frame_position(self, q: np.ndarray, frame: str) -> np.ndarray:
        """World position of a frame's origin in [m], shape (3,)."""

    def frame_positions(self, q: np.ndarray, frame: str) -> np.ndarray:
        """World positions of a frame's origin at K configurations, (K, 3) [m]."""

    def frame_jacobian(self, q: np.ndarray, frame: str) -> np.ndarray:
        """Linear Jacobian of a frame's origin in world axes, (3, nv)."""

    def frame_jdot_v(self, q: np.ndarray, v: np.ndarray, frame: str) -> np.ndarray:
        """Classical acceleration of a frame's origin at a = 0: J̇(q, v) v."""

    # Members the streaming reference and the real-time loop call per cycle ------
    def frame_position_jacobian(
        self, q: np.ndarray, frame: str
    ) -> tuple[np.ndarray, np.ndarray]:
        """World position (3,) [m] and linear Jacobian (3, nv) in one call."""


class JointSlice(NamedTuple):
    """Where one joint's coordinates sit in q and v.

    Attributes:
        name: Joint name (the URDF's).
        kind: Joint type, e.g. ``JointModelRZ`` (for messages).
        idx_q: First index in q; ``nq`` entries.
        nq: Number of configuration entries (2 for a continuous joint).
        idx_v: First index in v; ``nv`` entries.
        nv: Number of velocity entries.
    """

    name: str
    kind: str
    idx_q: int
    nq: int
    idx_v: int
    nv: int


@runtime_checkable
class URDFRobot(RobotModel, Protocol):
    """A :class:`RobotModel` built from a URDF file.

    Another plant (MuJoCo) rebuilds it from the same file with the same
    dynamics.
    """

    @property
    def urdf_path(self) -> Path | None:
        """The URDF file, or None for a model built in code."""

    @property
    def locked_joints(self) -> tuple[str, ...]:
        """Joints of the URDF locked out of the model (held at neutral)."""

    @property
    def gravity_vector(self) -> np.ndarray:
        """Gravity acceleration in world axes [m/s^2], shape (3,)."""

    def joint_slices(self) -> list[JointSlice]:
        """Every joint of the model (the universe excluded), in model order."""


class PinocchioModel:
    """A :class:`RobotModel` computed by Pinocchio from a URDF model.

    Args:
        model: Pinocchio model (gravity included, default -9.81 m/s^2 on z).
        urdf_path: URDF file the model was built from, if any (for visuals).
        package_dirs: Folders where the URDF's ``package://`` meshes resolve.
        full_model: The model before joints were locked (default: ``model``).
        locked_joints: Names of the joints locked out of ``full_model``.
    """

    def __init__(
        self,
        model: pin.Model,
        urdf_path: Path | None = None,
        package_dirs: Sequence[str] = (),
        full_model: pin.Model | None = None,
        locked_joints: Sequence[str] = (),
    ):
        """Wrap a Pinocchio model and allocate its data."""
        self.model = model
        self.data = model.createData()
        self.urdf_path = urdf_path
        self.package_dirs = tuple(str(d) for d in package_dirs)
        self.full_model = model if full_model is None else full_model
        self.locked_joints = tuple(locked_joints)
        self._frame_ids: dict[str, int] = {}
        self._zero_v = np.zeros(model.nv)
        self._vector_space = model.nq == model.nv and all(
            j.shortname().startswith(("JointModelR", "JointModelP"))
            and "Unbounded" not in j.shortname()
            for j in model.joints[1:]
        )
        # Short names used by the per-step methods.
        self._model, self._data = model, self.data

    @classmethod
    def from_urdf(
        cls,
        path: str | Path,
        package_dirs: Sequence[str] | None = None,
        lock: Sequence[str] = (),
    ) -> PinocchioModel:
        """Load a fixed-base robot from a URDF file.

        Args:
            path: URDF file.
            package_dirs: Folders where ``package://`` mesh paths resolve
                (only needed for visual geometry, not for dynamics).
            lock: Joints removed from the model (Pinocchio's reduced model),
                held at their neutral position.

        Raises:
            URDFLoadError: if the file is not a readable regular file or cannot
                be parsed, a joint to lock does not exist, the base is not
                fixed (a floating or planar joint left unlocked), or the
                dynamics are unusable (a moving joint carries no mass,
                singular inertia).
        """
        path = Path(path)
        check_urdf_file(path)
        said: list[str] = []
        try:
            with _native_stderr(said):  # urdfdom prints its reason on fd 2
                full = pin.buildModelFromUrdf(str(path))
        except (RuntimeError, ValueError) as err:
            reason = " ".join(str(err).split())
            parser = _urdfdom_reason(said[0] if said else "")
            if parser and parser not in reason:
                reason = f"{reason} (urdfdom: {parser})"
            raise URDFLoadError(f"cannot parse URDF {path}: {reason}") from err
        lock_ids = []
        for name in lock:
            if not full.existJointName(name):
                joints = ", ".join(list(full.names)[1:])
                raise URDFLoadError(
                    f"cannot lock unknown joint '{name}' of {path.name}; joints: "
                    f"{joints}"
                )
            lock_ids.append(full.getJointId(name))
        model = full
        if lock_ids:
            model = pin.buildReducedModel(full, lock_ids, pin.neutral(full))
        if model.nv == 0:
            raise URDFLoadError(f"URDF {path} has no moving joint")
        for j in range(1, model.njoints):
            kind = model.joints[j].shortname()
            if kind in ("JointModelFreeFlyer", "JointModelPlanar"):
                name = model.names[j]
                raise URDFLoadError(
                    f"joint '{name}' of {path.name} is a "
                    f"{'floating' if 'Free' in kind else 'planar'} base joint: "
                    f"the controllers need a fixed-base arm; fix the base by "
                    f"locking joint '{name}'",
                    fix=("lock", name),
                )
        instance = cls(model, path, package_dirs or (), full, tuple(lock))
        instance._check_dynamics()
        return instance

    def _check_dynamics(self) -> None:
        """Refuse models whose mass matrix would be singular or undefined."""
        model = self.model
        source = self.urdf_path.name if self.urdf_path else "the model"
        for j in range(1, model.njoints):
            body = model.inertias[j]
            if not (math.isfinite(body.mass) and body.mass >= 0.0):
                raise URDFLoadError(
                    f"link of joint '{model.names[j]}' of {source} has mass "
                    f"{body.mass} kg; a mass must be finite and >= 0"
                )
            if not np.all(np.isfinite(body.inertia)):
                raise URDFLoadError(
                    f"link of joint '{model.names[j]}' of {source} has a "
                    "non-finite inertia tensor"
                )
        for j in range(1, model.njoints):
            if model.joints[j].nv == 0:
                continue
            mass = sum(model.inertias[i].mass for i in model.subtrees[j])
            if mass <= 0.0:
                name = model.names[j]
                raise URDFLoadError(
                    f"joint '{name}' of {source} moves no mass (no "
                    "<inertial> on its link or beyond); add inertial data or lock "
                    f"joint '{name}'",
                    fix=("lock", name),
                )
        mass_matrix = self.mass_matrix(self.neutral())
        eig = np.linalg.eigvalsh(mass_matrix)
        if eig[0] <= 1e-12 * max(eig[-1], 1e-12):
            raise URDFLoadError(
                f"the mass matrix of {source} is singular at the "
                "neutral configuration (a moving link with no inertia about its "
                "joint axis?)"
            )

    def with_model(self, model: pin.Model) -> PinocchioModel:
        """Same robot (URDF, meshes, locks) with another Pinocchio model.

        Used for plant-side variations (e.g. heavier links): ``model`` must
        have the same joints as this one.
        """
        return PinocchioModel(
            model,
            self.urdf_path,
            self.package_dirs,
            self.full_model,
            self.locked_joints,
        )

    def reduce_configuration(self, q_full: npt.ArrayLike | None) -> np.ndarray | None:
        """Map a configuration of the full (unlocked) model onto this model.

        Returns None for None or a vector of the wrong size.
        """
        full = self.full_model
        if q_full is None:
            return None
        q_full = np.asarray(q_full, dtype=float)
        if q_full.shape != (full.nq,):
            return None
        q = self.neutral()
        for j in range(1, self.model.njoints):
            src = full.joints[full.getJointId(self.model.names[j])]
            dst = self.model.joints[j]
            q[dst.idx_q : dst.idx_q + dst.nq] = q_full[src.idx_q : src.idx_q + src.nq]
        return q

    def base_position(self, q: np.ndarray) -> np.ndarray:
        """World position of the first moving joint [m], shape (3,)."""
        pin.forwardKinematics(self._model, self._data, q)
        return self._data.oMi[1].translation.copy()

    @property
    def gravity_vector(self) -> np.ndarray:
        """Gravity acceleration in world axes [m/s^2], shape (3,)."""
        return np.array(self.model.gravity.linear, dtype=float)

    def joint_slices(self) -> list[JointSlice]:
        """Every joint of the model (the universe excluded), in model order."""
        model = self.model
        return [
            JointSlice(
                model.names[j],
                model.joints[j].shortname(),
                model.joints[j].idx_q,
                model.joints[j].nq,
                model.joints[j].idx_v,
                model.joints[j].nv,
            )
            for j in range(1, model.njoints)
        ]

    # Dimensions and names -------------------------------------------------
    @property
    def nq(self) -> int:
        """Dimension of the configuration vector."""
        return self.model.nq

    @property
    def nv(self) -> int:
        """Dimension of the velocity vector."""
        return self.model.nv

    @property
    def joint_names(self) -> list[str]:
        """Names of the moving joints, in velocity order."""
        return [
            name
            for name, joint in zip(self.model.names[1:], self.model.joints[1:])
            if joint.nv > 0
        ]

    @property
    def coordinate_joints(self) -> list[str]:
        """Name of the joint that owns each configuration entry, length nq."""
        names = [""] * self.model.nq
        for j in range(1, self.model.njoints):
            joint = self.model.joints[j]
            for i in range(joint.idx_q, joint.idx_q + joint.nq):
                names[i] = self.model.names[j]
        return names

    @property
    def frame_names(self) -> list[str]:
        """Names of all frames of the model."""
        return [f.name for f in self.model.frames]

    @property
    def lower_limits(self) -> np.ndarray:
        """Lower joint position limits from the URDF, shape (nq,)."""
        return self.model.lowerPositionLimit.copy()

    @property
    def upper_limits(self) -> np.ndarray:
        """Upper joint position limits from the URDF, shape (nq,)."""
        return self.model.upperPositionLimit.copy()

    @property
    def effort_limits(self) -> np.ndarray:
        """Joint effort limits [N m], shape (nv,).

        A URDF limit of 0 means "unspecified" and reads as +inf, not as
        "zero torque".
        """
        limits = self.model.effortLimit.copy()
        limits[limits <= 0.0] = np.inf
        return limits

    @property
    def velocity_limits(self) -> np.ndarray:
        """Joint velocity limits [rad/s], shape (nv,); 0 reads as +inf."""
        limits = self.model.velocityLimit.copy()
        limits[limits <= 0.0] = np.inf
        return limits

    def visual_model(self) -> pin.GeometryModel:
        """Visual geometry of the URDF (meshes resolved in package_dirs)."""
        path = self.urdf_path
        if path is None:
            raise URDFLoadError("this model was not loaded from a URDF file")
        try:
            return pin.buildGeomFromUrdf(
                self.model,
                str(path),
                pin.GeometryType.VISUAL,
                package_dirs=[str(d) for d in self.package_dirs],
            )
        except (RuntimeError, ValueError) as err:
            reason = " ".join(str(err).split())
            raise URDFLoadError(
                f"cannot load the visual geometry of {path}: {reason} (give the "
                "folder that package:// paths start from as a package dir)"
            ) from err

    def visual_placements(
        self, visual: pin.GeometryModel, qs: npt.ArrayLike
    ) -> list[list[np.ndarray]]:
        """Transform (4, 4) of every object of ``visual`` at each configuration.

        Args:
            visual: Geometry of this model (from :meth:`visual_model`).
            qs: Configurations, shape (K, nq).

        Returns:
            Per configuration, one (4, 4) world transform per geometry object
            (``oMg``; the meshes carry their own scale).
        """
        data, visual_data = self.model.createData(), visual.createData()
        placements = []
        for q in np.atleast_2d(np.asarray(qs, dtype=float)):
            pin.forwardKinematics(self.model, data, q)
            pin.updateGeometryPlacements(self.model, data, visual, visual_data)
            placements.append([m.homogeneous.copy() for m in visual_data.oMg])
        return placements

    @property
    def bounded_coordinates(self) -> np.ndarray:
        """Mask (nq,) of the configuration entries with finite URDF limits.

        Only 1-DoF joints with nq = nv count: a continuous joint's (cos, sin)
        pair has no position limit.
        """
        mask = np.zeros(self.model.nq, dtype=bool)
        lower, upper = self.model.lowerPositionLimit, self.model.upperPositionLimit
        for joint in self.model.joints[1:]:
            if joint.nq == 1 and joint.nv == 1:
                i = joint.idx_q
                mask[i] = (
                    np.isfinite(lower[i])
                    and np.isfinite(upper[i])
                    and (upper[i] > lower[i])
                )
        return mask

    def neutral(self) -> np.ndarray:
        """Neutral configuration, shape (nq,)."""
        return pin.neutral(self.model)

    def frame_id(self, frame: str) -> int:
        """Index of a frame by name.

        Raises:
            FrameNotFound: with the list of frames that exist.
        """
        try:
            return self._frame_ids[frame]
        except KeyError:
            pass
        matches = [i for i, f in enumerate(self.model.frames) if f.name == frame]
        if not matches:
            raise FrameNotFound(frame, self.frame_names)
        # A link and a joint may share a name: prefer the link (body) frame.
        bodies = [i for i in matches if self.model.frames[i].type == pin.BODY]
        self._frame_ids[frame] = fid = (bodies or matches)[0]
        return fid

    # Dynamics ---------------------------------------------------------------
    def mass_matrix(self, q: np.ndarray) -> np.ndarray:
        """Joint-space inertia M(q) from ``crba``, full symmetric (nv, nv)."""
        mass = pin.crba(self._model, self._data, q)
        return np.triu(mass) + np.triu(mass, 1).T

    def nonlinear_effects(self, q: np.ndarray, v: np.ndarray) -> np.ndarray:
        """C(q, v) v + G(q) in [N m] from ``nonLinearEffects``."""
        return pin.nonLinearEffects(self._model, self._data, q, v).copy()

    def gravity(self, q: np.ndarray) -> np.ndarray:
        """G(q) in [N m] from ``computeGeneralizedGravity``."""
        return pin.computeGeneralizedGravity(self._model, self._data, q).copy()

    def inverse_dynamics(
        self, q: np.ndarray, v: np.ndarray, a: np.ndarray
    ) -> np.ndarray:
        """M(q) a + C(q, v) v + G(q) in [N m] from ``rnea``."""
        return pin.rnea(self._model, self._data, q, v, a)

    def forward_dynamics(
        self, q: np.ndarray, v: np.ndarray, tau: np.ndarray
    ) -> np.ndarray:
        """M^-1 (tau - C v - G) in [rad/s^2] from ``aba``.

        ABA in the WORLD convention: slightly faster than LOCAL, and the one
        ``pin.abaInParallel`` uses, so serial and batched runs agree bit for
        bit.
        """
        return pin.aba(self._model, self._data, q, v, tau, _WORLD)

    def integrate(self, q: np.ndarray, dq: np.ndarray) -> np.ndarray:
        """Configuration ``pin.integrate(q, dq)``."""
        return pin.integrate(self._model, q, dq)

    def difference(self, q0: np.ndarray, q1: np.ndarray) -> np.ndarray:
        """Displacement ``pin.difference(q0, q1)``, shape (nv,)."""
        return pin.difference(self._model, q0, q1)

    @property
    def is_vector_space(self) -> bool:
        """True when q lives in R^nv, so integrate(q, dq) is q + dq."""
        return self._vector_space

    # Kinematics -------------------------------------------------------------
    def frame_position(self, q: np.ndarray, frame: str) -> np.ndarray:
        """World position of the frame's origin in [m], shape (3,)."""
        fid = self.frame_id(frame)
        pin.forwardKinematics(self._model, self._data, q)
        return pin.updateFramePlacement(self._model, self._data, fid).translation.copy()

    def frame_positions(
        self, q: np.ndarray, frame: str, *, compiled: bool = True
    ) -> np.ndarray:
        """World positions of the frame's origin at K configurations, (K, 3).

        Args:
            q: Configurations, shape (K, nq).
            frame: Frame name.
            compiled: Make the K Pinocchio calls in the native extension
                (``frame_positions`` of toolkit/native/reference.cpp) when it
                imports: the same forwardKinematics and updateFramePlacement
                as the Python loop, so the same positions bit for bit, without
                a Python call per configuration. False: the Python loop.
        """
        fid = self.frame_id(frame)
        ext = native.extension() if compiled else None
        if ext is not None:
            out = np.empty((len(q), 3))
            ext.frame_positions(
                self._model.saveToString(),
                fid,
                np.ascontiguousarray(q, dtype=float).reshape(len(q), self.nq),
                out,
            )
            return out
        model, data = self._model, self._data
        forward, update = pin.forwardKinematics, pin.updateFramePlacement
        out = np.empty((len(q), 3))
        for k, qk in enumerate(q):
            forward(model, data, qk)
            out[k] = update(model, data, fid).translation
        return out

    def frame_jacobian(self, q: np.ndarray, frame: str) -> np.ndarray:
        """Linear Jacobian (3, nv) of the frame origin, world axes."""
        fid = self.frame_id(frame)
        jac = pin.computeFrameJacobian(
            self._model, self._data, q, fid, pin.LOCAL_WORLD_ALIGNED
        )
        # A one-joint arm's (6, 1) Jacobian comes back as a (6,) vector.
        return jac[:3].reshape(3, self.nv).copy()

    def frame_jdot_v(self, q: np.ndarray, v: np.ndarray, frame: str) -> np.ndarray:
        """J̇(q, v) v of the frame origin, world axes, in [m/s^2], (3,)."""
        fid = self.frame_id(frame)
        pin.forwardKinematics(self._model, self._data, q, v, self._zero_v)
        return pin.getFrameClassicalAcceleration(
            self._model, self._data, fid, pin.LOCAL_WORLD_ALIGNED
        ).linear.copy()

    # Orientation and reach (the path IK's needs) -----------------------------
    def frame_placement(
        self, q: np.ndarray, frame: str
    ) -> tuple[np.ndarray, np.ndarray]:
        """World rotation (3, 3) and position [m] (3,) of a frame."""
        fid = self.frame_id(frame)
        pin.forwardKinematics(self._model, self._data, q)
        placement = pin.updateFramePlacement(self._model, self._data, fid)
        return placement.rotation.copy(), placement.translation.copy()

    def frame_jacobian6(self, q: np.ndarray, frame: str) -> np.ndarray:
        """Jacobian (6, nv) of the frame: rows [linear; angular], world axes.

        LOCAL_WORLD_ALIGNED: the linear rows are the velocity of the frame's
        origin [m/s per rad/s], the angular rows its world angular velocity.
        """
        fid = self.frame_id(frame)
        return (
            pin.computeFrameJacobian(
                self._model, self._data, q, fid, pin.LOCAL_WORLD_ALIGNED
            )
            .reshape(6, self.nv)
            .copy()
        )

    def frame_jdot_v6(self, q: np.ndarray, v: np.ndarray, frame: str) -> np.ndarray:
        """J̇(q, v) v of :meth:`frame_jacobian6`, (6,): [m/s^2; rad/s^2].

        The classical acceleration of the origin and the angular acceleration
        at a = 0, world axes.
        """
        fid = self.frame_id(frame)
        pin.forwardKinematics(self._model, self._data, q, v, self._zero_v)
        motion = pin.getFrameClassicalAcceleration(
            self._model, self._data, fid, pin.LOCAL_WORLD_ALIGNED
        )
        return np.concatenate([motion.linear, motion.angular])

    def frame_reach(self, frame: str) -> tuple[np.ndarray, float]:
        """(center [m] (3,), radius [m]): a ball the frame's origin never leaves.

        The center is the first moving joint of the frame's chain; the radius
        adds the constant distance between consecutive joint origins (a
        revolute joint's child origin turns about an axis through its own),
        the offset of the frame from its joint, and each prismatic joint's
        largest travel (inf when unbounded). An upper bound of the reach.
        """
        model, data = self._model, self._data
        fid = self.frame_id(frame)
        q = pin.neutral(model)
        pin.forwardKinematics(model, data, q)
        tip = pin.updateFramePlacement(model, data, fid).translation
        chain = []
        joint = model.frames[fid].parentJoint
        while joint > 0:
            chain.append(joint)
            joint = model.parents[joint]
        if not chain:
            return tip.copy(), 0.0
        chain.reverse()
        radius = float(np.linalg.norm(tip - data.oMi[chain[-1]].translation))
        for parent, child in zip(chain[:-1], chain[1:]):
            radius += float(
                np.linalg.norm(
                    data.oMi[child].translation - data.oMi[parent].translation
                )
            )
        for j in chain:
            kind = model.joints[j].shortname()
            if kind.startswith("JointModelP") and "Planar" not in kind:
                i = model.joints[j].idx_q
                lower = model.lowerPositionLimit[i]
                upper = model.upperPositionLimit[i]
                radius += float(max(abs(lower), abs(upper)))
        return data.oMi[chain[0]].translation.copy(), radius

    # Members the streaming reference and the real-time loop call per cycle ------
    def frame_position_jacobian(
        self, q: np.ndarray, frame: str
    ) -> tuple[np.ndarray, np.ndarray]:
        """World position (3,) [m] and linear Jacobian (3, nv), world axes.

        One ``computeFrameJacobian`` (forward kinematics included), about a
        third of the cost of :meth:`frame_position` then
        :meth:`frame_jacobian`: the inner call of a streaming reference.
        """
        fid = self.frame_id(frame)
        jac = pin.computeFrameJacobian(self._model, self._data, q, fid, _LWA)
        return self._data.oMf[fid].translation.copy(), jac[:3].reshape(3, self.nv)


@contextlib.contextmanager
def _native_stderr(said: list[str]) -> Iterator[None]:
    """Hold what native code writes on fd 2 in the block; append it to ``said``.

    urdfdom prints its own ``Error:`` lines before Pinocchio raises: the
    toolkit reports the problem in one line of its own, with that reason.
    Without a usable fd 2 the block runs as it is.
    """
    try:
        sys.stderr.flush()
        saved = os.dup(2)
    except (OSError, ValueError):
        yield
        return
    with tempfile.TemporaryFile() as held:
        os.dup2(held.fileno(), 2)
        try:
            yield
        finally:
            os.dup2(saved, 2)
            os.close(saved)
            held.seek(0)
            said.append(held.read(65536).decode("utf-8", "replace"))


def _urdfdom_reason(text: str) -> str:
    """The message urdfdom printed, as one line without its source location."""
    text = re.sub(r"\bat line \d+ in \S+", "", text)
    return " ".join(text.replace("Error:", " ").split())


def check_urdf_file(path: Path) -> None:
    """Raise URDFLoadError unless ``path`` is a readable regular file.

    Names the problem: missing, a directory, a device or FIFO, unreadable.
    """
    try:
        mode = path.stat().st_mode
    except FileNotFoundError:
        raise URDFLoadError(f"URDF file not found: {path}") from None
    except OSError as err:
        raise URDFLoadError(f"cannot read URDF {path}: {err.strerror}") from None
    if stat.S_ISDIR(mode):
        raise URDFLoadError(f"URDF path {path} is a directory, not a file")
    if not stat.S_ISREG(mode):
        raise URDFLoadError(f"URDF path {path} is not a regular file")
    try:
        with path.open("rb") as handle:
            handle.read(1)
    except OSError as err:
        raise URDFLoadError(f"cannot read URDF {path}: {err.strerror}") from None


@runtime_checkable
class PoseModel(RobotModel, Protocol):
    """A :class:`RobotModel` that also gives frame orientations and its reach.

    What 6-D (position and orientation) IK and the reach check need;
    :class:`PinocchioModel` is one.
    """

    def frame_placement(
        self, q: np.ndarray, frame: str
    ) -> tuple[np.ndarray, np.ndarray]:
        """World rotation (3, 3) and position [m] (3,) of a frame."""

    def frame_jacobian6(self, q: np.ndarray, frame: str) -> np.ndarray:
        """Jacobian (6, nv), rows [linear; angular], world axes."""

    def frame_jdot_v6(self, q: np.ndarray, v: np.ndarray, frame: str) -> np.ndarray:
        """J̇(q, v) v of :meth:`frame_jacobian6`, (6,)."""

    def frame_reach(self, frame: str) -> tuple[np.ndarray, float]:
        """(center [m] (3,), radius [m]) of a ball the frame never leaves."""

"""MuJoCo as the plant of the toolkit's closed loop (the Plant protocol).

One MuJoCo data holds one run: the plant takes states of shape (nq,) and
(nv,), or a batch of one, (1, nq) and (1, nv), and refuses larger batches.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np
import numpy.typing as npt

from ..exceptions import DimensionMismatch, InvalidParameter
from ..sim.plants import CheckedStep, checked_state
from .convert import import_mujoco, mujoco_model
from .coordinates import JointMap

if TYPE_CHECKING:
    from ..robot.model import URDFRobot
    from ..sim.disturbances import Disturbance


class MuJoCoPlant(CheckedStep):
    """A :class:`~toolkit.sim.plants.Plant` integrated by MuJoCo.

    The torque is applied as generalized force (``qfrc_applied``) and held
    over the control period, which MuJoCo integrates in ``substeps`` steps
    of its ``integrator``; with ``rk4`` this is the same zero-order hold and
    classical RK4 as :class:`~toolkit.sim.plants.PinocchioPlant`. States are
    in the Pinocchio model's coordinates and joint order.

    Args:
        model: The robot, loaded from a URDF (``PinocchioModel.from_urdf``);
            MuJoCo's model is built by :func:`~toolkit.mujoco.mujoco_model`.
        substeps: MuJoCo steps per control period, >= 1.
        integrator: ``rk4`` (default), ``euler``, ``implicit`` or
            ``implicitfast``.
        disturbance: d(t) [N m] added to the held torque at the start of
            each MuJoCo step (held over that step); None for none.

    Attributes:
        mj_model: The ``mujoco.MjModel``.
        mj_data: Its ``mujoco.MjData`` (the plant's state).
        joints: The :class:`~toolkit.mujoco.JointMap` between the two.

    Raises:
        InvalidParameter: bad ``substeps`` or ``integrator``, or a model
            without URDF file.
        URDFLoadError: a URDF MuJoCo cannot compile.
    """

    #: B, the runs one plant holds (a batch of one is accepted, see :meth:`reset`).
    run_count = 1

    def __init__(
        self,
        model: URDFRobot,
        substeps: int = 1,
        integrator: str = "rk4",
        disturbance: Disturbance | None = None,
    ):
        """Build the MuJoCo model and data (the state is set by :meth:`reset`)."""
        if isinstance(substeps, bool) or int(substeps) != substeps or substeps < 1:
            raise InvalidParameter(
                f"substeps must be a positive integer, got {substeps}"
            )
        self._mujoco = import_mujoco()
        self.substeps = int(substeps)
        self.disturbance = disturbance
        self.mj_model = mujoco_model(model, integrator)
        self.mj_data = self._mujoco.MjData(self.mj_model)
        self.joints = JointMap(model, self.mj_model)
        self._dof = self.joints.dof
        self._force = np.zeros(self.mj_model.nv)
        self._row = False  # states given as a batch of one, (1, n)
        self._tau_shape: tuple[int, ...] = (self.joints.nv,)
        self.reset(model.neutral(), np.zeros(model.nv))

    @property
    def nq(self) -> int:
        """Dimension of the (Pinocchio) configuration vector."""
        return self.joints.nq

    @property
    def nv(self) -> int:
        """Dimension of the velocity (and torque) vector."""
        return self.joints.nv

    def _set_state(self, q: np.ndarray, v: np.ndarray) -> None:
        data = self.mj_data
        data.qpos[:] = self.joints.to_mujoco(q)
        data.qvel[:] = 0.0
        data.qvel[self._dof] = v

    def reset(self, q: npt.ArrayLike, v: npt.ArrayLike) -> None:
        """Set the state to (q, v) [rad, rad/s]: (nq,), (nv,) or (1, nq), (1, nv).

        Raises:
            DimensionMismatch: a batch of more than one run, or states of
                another length (one line).
            InvalidParameter: states that are not finite.
        """
        if np.ndim(q) == 2 and np.shape(q)[0] != 1:
            raise DimensionMismatch(
                f"MuJoCoPlant simulates one run, got a batch of {np.shape(q)[0]}; "
                "use the Pinocchio plant for batches"
            )
        nq, nv = self.nq, self.nv
        need = f"MuJoCoPlant needs q ({nq},) and v ({nv},)"
        qs, vs = checked_state(q, v, [(nq,), (nv,), (1, nq), (1, nv)], need)
        self._row = qs.ndim == 2
        self._tau_shape = (1, nv) if self._row else (nv,)
        if self._row:
            qs, vs = qs[0], vs[0]
        self._mujoco.mj_resetData(self.mj_model, self.mj_data)
        self._set_state(qs, vs)

    def state(self) -> tuple[np.ndarray, np.ndarray]:
        """The current (q, v), shapes (nq,) and (nv,)."""
        data = self.mj_data
        return self.joints.from_mujoco(data.qpos), data.qvel[self._dof].copy()

    @property
    def torque_shape(self) -> tuple[int, ...]:
        """(nv,), or (1, nv) after a batch-of-one :meth:`reset`."""
        return self._tau_shape

    def step_unchecked(
        self, t: float, tau: np.ndarray, dt: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """Step over [t, t + dt] [s] with ``tau`` [N m] held; return (q, v).

        ``tau`` has shape :attr:`torque_shape` (then q, v are (1, nq),
        (1, nv) after a batch-of-one :meth:`reset`). Unchecked (the loop's
        call); :meth:`step` checks first: a non-finite torque would make
        MuJoCo reset the arm.
        """
        h = dt / self.substeps
        option = self.mj_model.opt
        if option.timestep != h:
            option.timestep = h
        force, data = self._force, self.mj_data
        mj_step = self._mujoco.mj_step
        if self._row:
            tau = tau[0]
        for j in range(self.substeps):
            force[self._dof] = tau
            if self.disturbance is not None:
                force[self._dof] += self.disturbance(t + j * h)
            data.qfrc_applied[:] = force
            mj_step(self.mj_model, data)
        q, v = self.state()
        if self._row:
            return q[None], v[None]
        return q, v

    # Dynamics at a given state, for cross-checks against Pinocchio ---------
    def _forward(self, q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> None:
        self._set_state(np.asarray(q, dtype=float), np.asarray(v, dtype=float))
        self._force[:] = 0.0
        self._force[self._dof] = tau
        self.mj_data.qfrc_applied[:] = self._force
        self._mujoco.mj_forward(self.mj_model, self.mj_data)

    def mass_matrix(self, q: npt.ArrayLike) -> np.ndarray:
        """MuJoCo's joint-space inertia M(q), (nv, nv), in Pinocchio's order.

        Like :meth:`forward_dynamics`, this overwrites the plant's state.
        """
        q = np.asarray(q, dtype=float)
        self._forward(q, np.zeros(self.nv), np.zeros(self.nv))
        full = np.zeros((self.mj_model.nv, self.mj_model.nv))
        self._mujoco.mj_fullM(self.mj_model, self.mj_data, full)
        return full[np.ix_(self._dof, self._dof)]

    def bias_forces(self, q: npt.ArrayLike, v: npt.ArrayLike) -> np.ndarray:
        """C(q, q̇) q̇ + G(q) [N m], shape (nv,) (overwrites the state)."""
        self._forward(np.asarray(q), np.asarray(v), np.zeros(self.nv))
        return self.mj_data.qfrc_bias[self._dof].copy()

    def forward_dynamics(
        self, q: npt.ArrayLike, v: npt.ArrayLike, tau: npt.ArrayLike
    ) -> np.ndarray:
        """Joint acceleration q̈ [rad/s^2] under ``tau``, (nv,) (overwrites state)."""
        self._forward(np.asarray(q), np.asarray(v), np.asarray(tau, dtype=float))
        return self.mj_data.qacc[self._dof].copy()

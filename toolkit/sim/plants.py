"""What the simulator integrates: the plant protocol and the Pinocchio RK4 plant.

A :class:`Plant` holds the robot's true state and advances it over one
control period with the torque held (zero-order hold). :class:`PinocchioPlant`
integrates M q̈ + C q̇ + G = τ + d(t) - τ_f(q̇) with classical RK4 on
Pinocchio's ``aba``; another engine (MuJoCo, hardware-in-the-loop) can be the
plant of the same :func:`~toolkit.sim.simulate` by implementing the protocol.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np
import numpy.typing as npt

from ..exceptions import DimensionMismatch
from ..robot.model import RobotModel
from ..task.timing import check_substeps
from .disturbances import Disturbance
from .integrators import Step, rk4_step, vector_space_rk4
from .plant import Friction


@runtime_checkable
class Plant(Protocol):
    """A simulated (or real) robot driven by joint torques.

    Configurations have shape (nq,), velocities and torques (nv,), in the
    same joint order as the controller's :class:`~toolkit.robot.RobotModel`.
    """

    @property
    def nq(self) -> int:
        """Dimension of the configuration vector."""

    @property
    def nv(self) -> int:
        """Dimension of the velocity (and torque) vector."""

    def reset(self, q: np.ndarray, v: np.ndarray) -> None:
        """Set the state to (q, v) [rad, rad/s]."""

    def step(
        self, t: float, tau: np.ndarray, dt: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """Advance from t to t + dt [s] with ``tau`` [N m] held; return (q, v)."""


class PinocchioPlant:
    """RK4 on a :class:`~toolkit.robot.RobotModel`'s forward dynamics.

    Args:
        model: Model integrated as the robot (e.g. a mismatched copy).
        substeps: RK4 steps per control period, >= 1.
        disturbance: d(t) [N m] added to the held torque at the start of
            each RK4 step (held over that step); None for none.
        friction: Joint friction felt by the plant; None for none.
    """

    def __init__(
        self,
        model: RobotModel,
        substeps: int = 1,
        disturbance: Disturbance | None = None,
        friction: Friction | None = None,
    ):
        """Prepare the integrator (the state is set by :meth:`reset`)."""
        self.model = model
        self.substeps = check_substeps(substeps)
        nv = model.nv
        if disturbance is not None and np.shape(disturbance(0.0)) not in ((nv,), (1,)):
            raise DimensionMismatch(
                f"the disturbance gives shape {np.shape(disturbance(0.0))} at t = 0; "
                f"the plant needs ({nv},)"
            )
        if friction is not None:
            for name in ("viscous", "coulomb"):
                size = np.size(getattr(friction, name))
                if size not in (1, nv):
                    raise DimensionMismatch(
                        f"Friction.{name} has {size} values for a {nv}-joint arm; "
                        f"give 1 or {nv}"
                    )
        self.disturbance = disturbance
        self.friction = friction
        self._q = model.neutral()
        self._v = np.zeros(model.nv)
        self._step: Step | None = None
        self._h = 0.0
        fd = model.forward_dynamics
        if friction is None:
            self._dynamics = fd
        else:
            torque = friction.torque

            def dynamics(q, v, tau):
                return fd(q, v, tau - torque(v))

            self._dynamics = dynamics

    @property
    def nq(self) -> int:
        """Dimension of the configuration vector."""
        return self.model.nq

    @property
    def nv(self) -> int:
        """Dimension of the velocity vector."""
        return self.model.nv

    def reset(self, q: npt.ArrayLike, v: npt.ArrayLike) -> None:
        """Set the state to (q, v)."""
        self._q = np.array(q, dtype=float)
        self._v = np.array(v, dtype=float)

    def _stepper(self, dt: float) -> Step:
        h = dt / self.substeps
        if self._step is None or h != self._h:
            self._h = h
            if self.model.is_vector_space:
                self._step = vector_space_rk4(self._dynamics, self.model.nv, h)
            else:
                integrate, dynamics = self.model.integrate, self._dynamics

                def step(q, v, tau):
                    return rk4_step(dynamics, integrate, q, v, tau, h)

                self._step = step
        return self._step

    def step(
        self, t: float, tau: np.ndarray, dt: float
    ) -> tuple[np.ndarray, np.ndarray]:
        """Advance over [t, t + dt] with ``tau`` held: ``substeps`` RK4 steps."""
        step = self._stepper(dt)
        q, v = self._q, self._v
        if self.disturbance is None:
            for _ in range(self.substeps):
                q, v = step(q, v, tau)
        else:
            h, d = self._h, self.disturbance
            for j in range(self.substeps):
                q, v = step(q, v, tau + d(t + j * h))
        self._q, self._v = q, v
        return q, v

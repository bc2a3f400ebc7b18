"""What the loop needs from an arm: read the state, write the torque."""

from __future__ import annotations

from typing import Protocol

import numpy as np

from ..exceptions import InvalidParameter, ToolkitError
from ..sim.plants import Plant


class ArmFault(ToolkitError):
    """The arm stopped answering, blocked, or gave something that is no state.

    No new state for too long, a call that does not return, a read that is
    not (t, q, v), or the arm's process died. :func:`~toolkit.realtime.run_loop`
    stops at it (the arm is told to hold zero torque) and returns it in
    ``LoopResult.error``, like a real arm's driver that gives up after a
    number of consecutive missed packets.
    """


class ArmIO(Protocol):
    """The I/O of a torque-controlled arm, as its driver offers it.

    A real arm's interface implements these three methods (see
    docs/deploy.md); the loop calls :meth:`read` then :meth:`write` once a
    cycle and :meth:`hold` when it stops.
    """

    @property
    def nv(self) -> int:
        """Number of actuated joints (length of tau)."""

    def read(self) -> tuple[float, np.ndarray, np.ndarray]:
        """The latest state (t [s] on the arm's clock, q (nq,), v (nv,))."""

    def write(self, tau: np.ndarray) -> None:
        """Command the torque tau [N m], shape (nv,), from now on."""

    def hold(self) -> None:
        """Command zero torque (the loop stops, or a cycle failed)."""


class InProcessArm:
    """A plant stepped inside the loop's process: each write advances it by dt.

    :meth:`read` gives the plant's state at its time t = k dt; :meth:`write`
    holds tau over [t, t + dt] (``plant.step``), so the loop and the plant
    share one clock: the reference run the stand-in is compared with.

    Args:
        plant: A :class:`~toolkit.sim.plants.Plant`, already ``reset`` to the
            start (e.g. ``toolkit.mujoco.MuJoCoPlant``).
        q0: Its start configuration, shape (nq,).
        v0: Its start velocity [rad/s], shape (nv,).
        dt: Control period [s], > 0.
    """

    def __init__(self, plant: Plant, q0: np.ndarray, v0: np.ndarray, dt: float):
        """Reset the plant to (q0, v0) at t = 0."""
        if not dt > 0.0:
            raise InvalidParameter(f"InProcessArm.dt must be > 0 s, got {dt!r}")
        self.plant, self.dt = plant, float(dt)
        self._q, self._v = np.array(q0, dtype=float), np.array(v0, dtype=float)
        plant.reset(self._q, self._v)
        self._steps = 0
        self._zero = np.zeros(plant.nv)

    @property
    def nv(self) -> int:
        """Number of actuated joints."""
        return self.plant.nv

    def read(self) -> tuple[float, np.ndarray, np.ndarray]:
        """The plant's (t, q, v) now."""
        return self._steps * self.dt, self._q, self._v

    def write(self, tau: np.ndarray) -> None:
        """Step the plant over one period with tau held."""
        self._q, self._v = self.plant.step(self._steps * self.dt, tau, self.dt)
        self._steps += 1

    def hold(self) -> None:
        """Nothing to hold: the plant only moves when written to."""


class VelocityEstimator(Protocol):
    """An estimator of q̇ from samples of q (``toolkit.sim.differentiators``)."""

    def reset(self, q0: np.ndarray, v0: np.ndarray | None = None) -> None:
        """Start from the sample q0."""

    def update(self, q: np.ndarray) -> np.ndarray:
        """Take the next sample; return the velocity estimate."""


class VelocityFromPosition:
    """An arm whose v is estimated from its q: for arms that measure only q.

    :meth:`read` passes each new sample of q (a state time after the
    previous one) to the estimator once and returns its estimate as v; a
    repeated state returns the last estimate again.

    Args:
        arm: The arm (its own v is ignored).
        estimator: e.g. ``LevantDifferentiator(dt, L)`` or
            ``FilteredDifference(dt, f_c)``, with dt the arm's period.
    """

    def __init__(self, arm: ArmIO, estimator: VelocityEstimator):
        """Wrap ``arm``; the estimator starts at the first read."""
        self.arm, self.estimator = arm, estimator
        self._t: float | None = None
        self._v = np.zeros(arm.nv)

    @property
    def nv(self) -> int:
        """Number of actuated joints."""
        return self.arm.nv

    def read(self) -> tuple[float, np.ndarray, np.ndarray]:
        """(t, q, v̂) with v̂ from the estimator."""
        t, q, _ = self.arm.read()
        if self._t is None:
            self.estimator.reset(q)
        if self._t is None or t > self._t:
            self._v = self.estimator.update(q)
            self._t = t
        return t, q, self._v

    def write(self, tau: np.ndarray) -> None:
        """Command tau [N m]."""
        self.arm.write(tau)

    def hold(self) -> None:
        """Zero torque."""
        self.arm.hold()

"""Pinocchio's batched dynamics: rnea and aba for B states in one C++ call.

States are rows of C-contiguous (B, n) arrays; Pinocchio takes their
transposes, which are column-major (n, B) matrices sharing the same memory,
so nothing is copied. One thread: parallelism across cores is the job of
processes (sweeps), not of OpenMP threads inside a step.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np
import pinocchio as pin

from ..exceptions import DimensionMismatch, InvalidParameter
from .model import PinocchioModel, RobotModel

#: Joint accelerations (B, nv) of states and torques (q, v, tau), each (B, ·).
BatchForwardDynamics = Callable[[np.ndarray, np.ndarray, np.ndarray], np.ndarray]


class BatchDynamics:
    """rnea/aba of one model over batches of states (``pin.ModelPool``).

    Args:
        model: The robot model.
        threads: OpenMP threads per call (1: best on small machines).
    """

    def __init__(self, model: PinocchioModel, threads: int = 1):
        """Allocate a pool of Pinocchio model/data for ``threads`` threads."""
        self.model = model
        self.threads = int(threads)
        self._pool = pin.ModelPool(model.model, self.threads)
        self._nq, self._nv = model.nq, model.nv

    def _check(self, q: np.ndarray, v: np.ndarray, x: np.ndarray) -> None:
        b = q.shape[0]
        if (
            q.shape != (b, self._nq)
            or v.shape != (b, self._nv)
            or x.shape != (b, self._nv)
        ):
            raise DimensionMismatch(
                f"batched dynamics need q ({b}, {self._nq}) and v, a/tau "
                f"({b}, {self._nv}); got {q.shape}, {v.shape}, {x.shape}"
            )

    def inverse_dynamics(
        self, q: np.ndarray, v: np.ndarray, a: np.ndarray
    ) -> np.ndarray:
        """M(q) a + C(q, v) v + G(q) per row [N m], shape (B, nv)."""
        q, v, a = (np.ascontiguousarray(x, dtype=float) for x in (q, v, a))
        self._check(q, v, a)
        tau = np.empty_like(a)
        pin.rneaInParallel(self.threads, self._pool, q.T, v.T, a.T, tau.T)
        return tau

    def forward_dynamics(
        self, q: np.ndarray, v: np.ndarray, tau: np.ndarray
    ) -> np.ndarray:
        """M⁻¹ (tau - C v - G) per row [rad/s²], shape (B, nv)."""
        q, v, tau = (np.ascontiguousarray(x, dtype=float) for x in (q, v, tau))
        self._check(q, v, tau)
        a = np.empty_like(tau)
        pin.abaInParallel(self.threads, self._pool, q.T, v.T, tau.T, a.T)
        return a


def batch_forward_dynamics(model: RobotModel) -> BatchForwardDynamics:
    """Forward dynamics of B states at once, for any :class:`RobotModel`.

    A :class:`PinocchioModel` gets :class:`BatchDynamics` (one
    ``abaInParallel`` call, the serial ``aba`` numbers bit for bit); another
    model is evaluated row by row with its own ``forward_dynamics``.
    """
    if isinstance(model, PinocchioModel):
        return BatchDynamics(model).forward_dynamics
    forward = model.forward_dynamics

    def rows(q: np.ndarray, v: np.ndarray, tau: np.ndarray) -> np.ndarray:
        return np.array([forward(*row) for row in zip(q, v, tau)]).reshape(tau.shape)

    return rows


def batchable(model: RobotModel, what: str = "simulate_batch") -> PinocchioModel:
    """``model`` as the :class:`PinocchioModel` batched control needs.

    Raises:
        InvalidParameter: another model (batched ``rnea`` is Pinocchio's).
    """
    if not isinstance(model, PinocchioModel):
        raise InvalidParameter(
            f"{what} needs a PinocchioModel (the controllers' batched rnea), got "
            f"{type(model).__name__}; simulate its runs one by one"
        )
    return model

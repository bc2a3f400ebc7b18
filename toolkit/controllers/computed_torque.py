r"""Computed-torque control: PD on the error plus the model feed-forward.

.. math:: \tau = M(q)\,(\ddot q_d - k_d \dot e - k_p e) + C(q, \dot q)\dot q + G(q)

The classical baseline: with an exact model the error obeys
:math:`\ddot e + k_d \dot e + k_p e = 0`; it has no switching term, hence no
chattering and no robustness beyond what the PD gains give.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .controller import Controller, gain_vector, per_joint


@dataclass(frozen=True)
class ComputedTorqueGains:
    """Gains of :class:`ComputedTorque` (critically damped at 10 rad/s).

    Attributes:
        kp: Stiffness in [1/s^2].
        kd: Damping in [1/s].
    """

    kp: np.ndarray = 100.0
    kd: np.ndarray = 20.0

    def __post_init__(self):
        """Validate: positive gains."""
        for name in ("kp", "kd"):
            object.__setattr__(
                self,
                name,
                gain_vector(getattr(self, name), "ComputedTorqueGains", name),
            )


class ComputedTorque(Controller):
    """PD + feed-forward (inverse dynamics) controller."""

    name = "ct"

    def _bind(self, nv: int) -> None:
        self._kp = per_joint(self.gains.kp, nv, "ComputedTorqueGains", "kp")
        self._kd = per_joint(self.gains.kd, nv, "ComputedTorqueGains", "kd")
        self._ratio = self._kp / self._kd

    def acceleration(self, t, e, de, a_d):
        """q̈* = q̈_d - kd ė - kp e; reports s = ė + (kp/kd) e."""
        return a_d - self._kd * de - self._kp * e, de + self._ratio * e, None

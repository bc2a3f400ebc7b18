r"""Computed-torque control: PD on the error plus the model feed-forward.

.. math:: \tau = M(q)\,(\ddot q_d - k_d \dot e - k_p e) + C(q, \dot q)\dot q + G(q)

The classical baseline: with an exact model the error obeys
:math:`\ddot e + k_d \dot e + k_p e = 0`; it has no switching term, hence no
chattering and no robustness beyond what the PD gains give.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy.typing as npt

from .controller import Acceleration, Controller
from .description import ControllerInfo
from .gains import Gains, positive


@dataclass(frozen=True, eq=False)
class ComputedTorqueGains(Gains):
    """Gains of :class:`ComputedTorque` (critically damped at 10 rad/s).

    Attributes:
        kp: Stiffness in [1/s^2].
        kd: Damping in [1/s].
    """

    kp: npt.ArrayLike = positive(100.0)
    kd: npt.ArrayLike = positive(20.0)


class ComputedTorque(Controller[ComputedTorqueGains]):
    """PD + feed-forward (inverse dynamics) controller."""

    name = "ct"
    gains_type = ComputedTorqueGains
    info = ControllerInfo(
        label="CT",
        color="#7f7f7f",  # matplotlib's tab:gray
        surface="s = ė + (kp/kd)e, reported only",
        surface_unit="rad/s",
    )

    @classmethod
    def sliding_curve(cls, gains, joint, nv, e):
        """ė = -(kp/kd)e, where the reported s vanishes."""
        ratio = gains.per_joint("kp", nv) / gains.per_joint("kd", nv)
        return -ratio[joint] * e

    def _bind(self, nv: int) -> None:
        self._kp = self._joint("kp")
        self._kd = self._joint("kd")
        self._ratio = self._kp / self._kd

    def acceleration(self, t, e, de, a_d, terms=None) -> Acceleration:
        """q̈* = q̈_d - kd ė - kp e; reports s = ė + (kp/kd) e."""
        return Acceleration(
            a_d - self._kd * de - self._kp * e, de + self._ratio * e, None
        )

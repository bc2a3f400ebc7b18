"""A user's control law in one module: a PD + feed-forward law with a
saturated switching term (the example of docs/own_law.md)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from toolkit.control import Acceleration, Controller, ControllerInfo, Gains
from toolkit.control.gains import layer_width, positive, switching_law
from toolkit.control.sampled_layer import LayerCondition


@dataclass(frozen=True, eq=False)
class PDSatGains(Gains):
    """Gains of :class:`PDSat`.

    Attributes:
        kp: Stiffness in [1/s^2].
        kd: Damping in [1/s].
        k: Switching gain in [rad/s^2].
        switching: ``sat`` (default), ``tanh`` or ``sign``.
        phi: Layer width in units of s = ė + (kp/kd)e [rad/s].
    """

    kp: npt.ArrayLike = positive(100.0)
    kd: npt.ArrayLike = positive(20.0)
    k: npt.ArrayLike = positive(2.0)
    switching: str = switching_law("sat")
    phi: npt.ArrayLike = layer_width(0.05)


class PDSat(Controller[PDSatGains]):
    """q̈* = q̈_d - kd ė - kp e - k sat(s/φ), s = ė + (kp/kd) e."""

    name = "pdsat"
    gains_type = PDSatGains
    info = ControllerInfo(
        label="PD-sat",
        color="#bc3c9f",
        surface="s = ė + (kp/kd)e",
        surface_unit="rad/s",
    )

    @classmethod
    def sliding_curve(cls, gains, joint, nv, e) -> np.ndarray:
        """ė = -(kp/kd) e."""
        return -(gains.per_joint("kp", nv) / gains.per_joint("kd", nv))[joint] * e

    @classmethod
    def layer_condition(cls, gains) -> LayerCondition:
        """In the layer ë = -(kd + k/φ) ė - (kp + kλ/φ) e with λ = kp/kd.

        Jury's P(-1) > 0 on its zero-order-hold loop needs Ts(kd + k/φ) < 2
        (P(1) > 0 always, |P(0)| < 1 follows): λ + k of the condition is kd.
        """
        kp, kd, k = (
            np.asarray(getattr(gains, n), dtype=float) for n in ("kp", "kd", "k")
        )
        lam = kp / kd
        return LayerCondition(slope=lam, reach=kd - lam, switch=k)

    def _bind(self, nv: int) -> None:
        self._kp, self._kd, self._k = (self._joint(n) for n in ("kp", "kd", "k"))

    def acceleration(self, t, e, de, a_d, terms=None) -> Acceleration:
        """The PD + feed-forward law plus the switching term."""
        s = de + self._kp / self._kd * e
        a = a_d - self._kd * de - self._kp * e - self._k * self.switching(s)
        return Acceleration(a, s, None)

r"""Nonsingular terminal sliding mode control (answers the paper's Remark 1).

The surface is the nonsingular terminal sliding surface of Feng, Yu & Man
(Automatica 2002), with no fast (linear) term, hence the name NTSMC (the
command line keeps ``nftsmc`` as an alias): the fractional power is on the
velocity error instead of the position error,

.. math::
    s = e + \beta^{-1}\,\mathrm{sig}(\dot e)^{\gamma}, \qquad
    \gamma = p/q \in (1, 2)\ (p, q \text{ odd}),

and the reaching law :math:`\dot s = -\tfrac{\gamma}{\beta}|\dot e|^{\gamma-1}
(k s + \eta\,\mathrm{sign}(s))` gives

.. math::
    \ddot q^* = \ddot q_d - \tfrac{\beta}{\gamma}\,\mathrm{sig}(\dot e)^{2-\gamma}
        - k s - \eta\,\mathrm{sign}(s),

which stays finite everywhere, e = 0 and ė = 0 included, because 2 - γ > 0:
no guard is needed, unlike FTSMC's |e|^(a/b - 1). On s = 0 the error reaches
zero in finite time, ė = -sig(β e)^(1/γ).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..exceptions import InvalidGains
from .controller import Acceleration, Controller
from .description import ControllerInfo
from .gains import Gains, layer_width, odd_integer, positive, switching_law
from .sliding_surfaces import odd_power


@dataclass(frozen=True, eq=False)
class NTSMCGains(Gains):
    """Gains of :class:`NTSMC`.

    Attributes:
        beta: Surface gain β in [rad^(γ-1) s^-γ].
        p: Numerator of γ = p/q, positive odd integer.
        q: Denominator of γ, positive odd integer, with 1 < p/q < 2.
        k: Proportional reaching gain in [1/s^2] (acts like k1).
        eta: Switching gain in [rad/s^2].
        switching: ``sign``, ``sat`` or ``tanh``.
        phi: Boundary-layer width, in units of s [rad].
    """

    beta: npt.ArrayLike = positive(10.0)
    p: int = odd_integer(5)
    q: int = odd_integer(3)
    k: npt.ArrayLike = positive(50.0)
    eta: npt.ArrayLike = positive(5.0)
    switching: str = switching_law()
    phi: npt.ArrayLike = layer_width()

    def validate(self) -> None:
        """Require 1 < p/q < 2."""
        if not 1 < self.p / self.q < 2:
            raise InvalidGains(
                f"NTSMCGains needs 1 < p/q < 2, got p = {self.p}, q = {self.q}"
            )

    @property
    def exponent(self) -> float:
        """γ = p/q, in (1, 2)."""
        return self.p / self.q


class NTSMC(Controller[NTSMCGains]):
    """Nonsingular terminal sliding mode controller."""

    name = "ntsmc"
    gains_type = NTSMCGains
    info = ControllerInfo(
        label="NTSMC",
        color="#9467bd",  # matplotlib's tab:purple
        surface="s = e + sig(ė)^γ / β",
        surface_unit="rad",
    )

    @classmethod
    def sliding_curve(cls, gains, joint, nv, e):
        """ė = -sig(βe)^(1/γ).

        No sampled-layer condition is derived: s is not linear in ė at
        ė = 0 (γ > 1), so the layer's loop has no linearisation there.
        """
        beta = gains.per_joint("beta", nv)[joint]
        return -np.sign(e) * np.abs(beta * e) ** (1.0 / gains.exponent)

    def _bind(self, nv: int) -> None:
        g = self.gains
        self._beta = self._joint("beta")
        self._k = self._joint("k")
        self._eta = self._joint("eta")
        self._gamma = g.exponent
        self._inv_beta = 1.0 / self._beta
        self._beta_gamma = self._beta / self._gamma

    def acceleration(self, t, e, de, a_d, terms=None) -> Acceleration:
        """Commanded acceleration and s of the nonsingular terminal surface."""
        s = e + self._inv_beta * odd_power(de, self._gamma)
        a = (
            a_d
            - self._beta_gamma * odd_power(de, 2.0 - self._gamma)
            - self._k * s
            - self._eta * self.switching(s)
        )
        return Acceleration(a, s, None)

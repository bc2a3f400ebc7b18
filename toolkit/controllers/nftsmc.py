r"""Nonsingular fast terminal sliding mode control (answers the paper's Remark 1).

The surface puts the fractional power on the velocity error instead of the
position error (Feng, Yu & Man, Automatica 2002):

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

from ..exceptions import InvalidGains
from ..sliding_surfaces import odd_power
from .controller import (
    Controller,
    check_switching,
    gain_vector,
    odd_integer,
    per_joint,
)


@dataclass(frozen=True)
class NFTSMCGains:
    """Gains of :class:`NFTSMC`.

    Attributes:
        beta: Surface gain β in [rad^(1-γ) s^-γ].
        p: Numerator of γ = p/q, positive odd integer.
        q: Denominator of γ, positive odd integer, with 1 < p/q < 2.
        k: Proportional reaching gain in [1/s^2·s] (acts like k1).
        eta: Switching gain in [rad/s^2].
        switching: ``sign``, ``sat`` or ``tanh``.
        phi: Boundary-layer width, in units of s [rad].
    """

    beta: np.ndarray = 10.0
    p: int = 5
    q: int = 3
    k: np.ndarray = 50.0
    eta: np.ndarray = 5.0
    switching: str = "sign"
    phi: np.ndarray = 0.05

    def __post_init__(self):
        """Validate: positive gains; p, q positive odd integers, 1 < p/q < 2."""
        check_switching(self, "NFTSMCGains")
        for name in ("beta", "k", "eta"):
            object.__setattr__(
                self, name, gain_vector(getattr(self, name), "NFTSMCGains", name)
            )
        for name in ("p", "q"):
            object.__setattr__(
                self, name, odd_integer(getattr(self, name), "NFTSMCGains", name)
            )
        if not 1 < self.p / self.q < 2:
            raise InvalidGains(
                f"NFTSMCGains needs 1 < p/q < 2, got p = {self.p}, q = {self.q}"
            )

    @property
    def exponent(self) -> float:
        """γ = p/q, in (1, 2)."""
        return self.p / self.q


class NFTSMC(Controller):
    """Nonsingular fast terminal sliding mode controller."""

    name = "nftsmc"

    def _bind(self, nv: int) -> None:
        g = self.gains
        self._beta = per_joint(g.beta, nv, "NFTSMCGains", "beta")
        self._k = per_joint(g.k, nv, "NFTSMCGains", "k")
        self._eta = per_joint(g.eta, nv, "NFTSMCGains", "eta")
        self._gamma = g.exponent
        self._inv_beta = 1.0 / self._beta
        self._beta_gamma = self._beta / self._gamma

    def acceleration(self, t, e, de, a_d):
        """Commanded acceleration and s of the NFTSM surface."""
        s = e + self._inv_beta * odd_power(de, self._gamma)
        a = (
            a_d
            - self._beta_gamma * odd_power(de, 2.0 - self._gamma)
            - self._k * s
            - self._eta * self.switching(s)
        )
        return a, s, None

r"""Fast terminal sliding mode control (paper §3.2, eqs. 36-44).

.. math::
    s = \dot e + \alpha e + \beta\,\mathrm{sig}(e)^{a/b}, \qquad
    \ddot q^* = \ddot q_d - \alpha\dot e
        - \beta\tfrac{a}{b}\max(|e|, \epsilon)^{a/b - 1}\dot e
        - k_3 s - k_4\,\mathrm{sign}(s)

with :math:`\mathrm{sig}(e)^{p} = \mathrm{sign}(e)|e|^{p}` (the real odd root
the paper writes :math:`e^{a/b}`) and torque :math:`\tau = M\ddot q^* + C\dot
q + G` (eq. 44). The term :math:`|e|^{a/b-1}` is infinite at e = 0 (a < b):
the guard ε caps it (see :func:`toolkit.sliding_surfaces.odd_power_slope`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..exceptions import InvalidGains
from .controller import (
    Controller,
    check_switching,
    gain_vector,
    odd_integer,
    per_joint,
    positive_scalar,
)


@dataclass(frozen=True)
class FTSMCGains:
    """Gains of :class:`FTSMC`; defaults are the paper's Table 2.

    Attributes:
        alpha: Linear surface gain α in [1/s].
        beta: Terminal surface gain β in [rad^(1-a/b)/s].
        a: Numerator of the exponent a/b, positive odd integer, a < b.
        b: Denominator of the exponent, positive odd integer.
        k3: Proportional reaching gain in [1/s].
        k4: Switching gain in [rad/s^2].
        guard: Error ε [rad] below which |e|^(a/b-1) is frozen at
            ε^(a/b-1) (not in the paper, which leaves it singular).
        switching: Switching law: ``sign`` (paper), ``sat`` or ``tanh``.
        phi: Boundary-layer width of ``sat``/``tanh``, in units of s.
    """

    alpha: np.ndarray = 10.0
    beta: np.ndarray = 3.0
    a: int = 5
    b: int = 7
    k3: np.ndarray = 5.0
    k4: np.ndarray = 5.0
    guard: float = 1e-6
    switching: str = "sign"
    phi: np.ndarray = 0.05

    def __post_init__(self):
        """Validate: positive gains, a < b positive odd integers."""
        check_switching(self, "FTSMCGains")
        for name in ("alpha", "beta", "k3", "k4"):
            object.__setattr__(
                self, name, gain_vector(getattr(self, name), "FTSMCGains", name)
            )
        for name in ("a", "b"):
            object.__setattr__(
                self, name, odd_integer(getattr(self, name), "FTSMCGains", name)
            )
        if not self.a < self.b:
            raise InvalidGains(
                f"FTSMCGains needs a < b, got a = {self.a}, b = {self.b}"
            )
        object.__setattr__(
            self, "guard", positive_scalar(self.guard, "FTSMCGains", "guard")
        )

    @property
    def exponent(self) -> float:
        """Terminal exponent a/b, in (0, 1)."""
        return self.a / self.b


class FTSMC(Controller):
    """Fast terminal sliding mode controller."""

    name = "ftsmc"

    def _bind(self, nv: int) -> None:
        g = self.gains
        self._alpha = per_joint(g.alpha, nv, "FTSMCGains", "alpha")
        self._beta = per_joint(g.beta, nv, "FTSMCGains", "beta")
        self._k3 = per_joint(g.k3, nv, "FTSMCGains", "k3")
        self._k4 = per_joint(g.k4, nv, "FTSMCGains", "k4")
        self._p = g.exponent
        self._beta_p = self._beta * self._p
        self._guard = np.full(nv, g.guard)

    def acceleration(self, t, e, de, a_d):
        """Commanded acceleration of eq. (44) and s of eq. (36).

        Fused form of :func:`~toolkit.sliding_surfaces.fast_terminal_surface`
        and :func:`~toolkit.sliding_surfaces.odd_power_slope` (|e| and
        |e|^(a/b) computed once; the tests check both agree).
        """
        abs_e = np.abs(e)
        s = de + self._alpha * e + self._beta * np.copysign(abs_e**self._p, e)
        slope = self._beta_p * np.maximum(abs_e, self._guard) ** (self._p - 1.0)
        a = (
            a_d
            - (self._alpha + slope) * de
            - self._k3 * s
            - self._k4 * self.switching(s)
        )
        return a, s, None

r"""Fast terminal sliding mode control (paper §3.2, eqs. 36-44).

.. math::
    s = \dot e + \alpha e + \beta\,\mathrm{sig}(e)^{a/b}, \qquad
    \ddot q^* = \ddot q_d - \alpha\dot e
        - \beta\tfrac{a}{b}\max(|e|, \epsilon)^{a/b - 1}\dot e
        - k_3 s - k_4\,\mathrm{sign}(s)

with :math:`\mathrm{sig}(e)^{p} = \mathrm{sign}(e)|e|^{p}` (the real odd root
the paper writes :math:`e^{a/b}`) and torque :math:`\tau = M\ddot q^* + C\dot
q + G` (eq. 44). The term :math:`|e|^{a/b-1}` is infinite at e = 0 (a < b):
the guard ε caps it (see
:func:`toolkit.control.sliding_surfaces.odd_power_slope`); inside |e| < ε,
ṡ = -k₃s - k₄ sign(s) holds only up to that term (docs/theory.md).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..exceptions import InvalidGains
from .controller import Acceleration, Controller
from .description import ControllerInfo
from .gains import (
    Gains,
    layer_width,
    odd_integer,
    positive,
    positive_number,
    switching_law,
)
from .sampled_layer import LayerCondition


@dataclass(frozen=True, eq=False)
class FTSMCGains(Gains):
    """Gains of :class:`FTSMC`; defaults are the paper's Table 2.

    Attributes:
        alpha: Linear surface gain α in [1/s].
        beta: Terminal surface gain β in [rad^(1-a/b)/s].
        a: Numerator of the exponent a/b, positive odd integer, a < b.
        b: Denominator of the exponent, positive odd integer.
        k3: Proportional reaching gain in [1/s].
        k4: Switching gain in [rad/s^2].
        guard: Error ε [rad] below which |e|^(a/b-1) is frozen at
            ε^(a/b-1) (not in the paper, which leaves it singular). Inside
            |e| < ε the reaching law is not exact: one zero crossing adds at
            most 2β(1-a/b)ε^(a/b) = 8.9e-5 to s, under 2 % of the sign band
            k4·Ts = 5e-3. 1e-6 keeps Ts times the capped slope at 0.11 (much
            smaller ε breaks the sampled loop: 5.7 at 1e-12) and the
            per-crossing defect far below k4·Ts (which it reaches at 2.8e-4).
        switching: Switching law: ``sign`` (paper), ``sat`` or ``tanh``.
        phi: Boundary-layer width of ``sat``/``tanh``, in units of s.
    """

    alpha: npt.ArrayLike = positive(10.0)
    beta: npt.ArrayLike = positive(3.0)
    a: int = odd_integer(5)
    b: int = odd_integer(7)
    k3: npt.ArrayLike = positive(5.0)
    k4: npt.ArrayLike = positive(5.0)
    guard: float = positive_number(1e-6)
    switching: str = switching_law()
    phi: npt.ArrayLike = layer_width()

    def validate(self) -> None:
        """Require a < b (a terminal exponent below 1)."""
        if not self.a < self.b:
            raise InvalidGains(
                f"FTSMCGains needs a < b, got a = {self.a}, b = {self.b}"
            )

    @property
    def exponent(self) -> float:
        """Terminal exponent a/b, in (0, 1)."""
        return self.a / self.b


class FTSMC(Controller[FTSMCGains]):
    """Fast terminal sliding mode controller."""

    name = "ftsmc"
    gains_type = FTSMCGains
    info = ControllerInfo(
        label="FTSMC",
        color="#2ca02c",  # matplotlib's tab:green
        surface="s = ė + αe + β sig(e)^(a/b)",
        surface_unit="rad/s",
    )

    @classmethod
    def sliding_curve(cls, gains, joint, nv, e):
        """ė = -αe - β sig(e)^(a/b)."""
        alpha = gains.per_joint("alpha", nv)[joint]
        beta = gains.per_joint("beta", nv)[joint]
        p = gains.exponent
        return -alpha * e - beta * np.sign(e) * np.abs(e) ** p

    @classmethod
    def layer_condition(cls, gains):
        r"""λ = α + βp ε^(p-1) (the capped slope), k = k₃, g = k₄.

        Derived: with σ(e) = αe + β sig(e)^p and s = ė + σ(e) the law gives
        ë = -σ'(e) ė - (k₃ + k₄/φ) s, the SMC loop with λ = σ'(e). The slope
        is largest, and the condition Ts (σ' + k₃ + k₄/φ) < 2 strictest, at
        the guard's cap σ' = α + βp ε^(p-1) (121 1/s for Table 2 and ε =
        1e-6: φ > 0.00267 at Ts = 1 ms). It is a frozen-slope (local)
        condition, and not exact even inside the guard: there the ė
        coefficient is the cap exactly, but s still holds β sig(e)^p, whose
        slope βp|e|^(p-1) is not capped and exceeds the cap, so the e term
        of the loop is not linear; above φ* the sampled loop keeps a
        residual band (under 5 % of φ, ``tests/control/test_sampled_layer.py``)
        that this condition does not describe. Outside the guard σ' is
        below the cap and the condition is conservative.
        """
        p = gains.exponent
        alpha, beta, k3, k4 = (
            np.asarray(getattr(gains, n), dtype=float)
            for n in ("alpha", "beta", "k3", "k4")
        )
        return LayerCondition(alpha + beta * p * gains.guard ** (p - 1.0), k3, k4)

    def _bind(self, nv: int) -> None:
        g = self.gains
        self._alpha = self._joint("alpha")
        self._beta = self._joint("beta")
        self._k3 = self._joint("k3")
        self._k4 = self._joint("k4")
        self._p = g.exponent
        self._beta_p = self._beta * self._p
        self._guard = np.full(nv, g.guard)

    def acceleration(self, t, e, de, a_d, terms=None) -> Acceleration:
        """Commanded acceleration of eq. (44) and s of eq. (36).

        Fused form of :func:`~toolkit.control.sliding_surfaces.fast_terminal_surface`
        and :func:`~toolkit.control.sliding_surfaces.odd_power_slope` (|e| and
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
        return Acceleration(a, s, None)

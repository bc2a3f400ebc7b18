r"""Sliding mode control with a linear surface (paper §3.1, eqs. 26-35).

.. math::
    s = \dot e + \lambda e, \qquad
    \tau = M(q)\,(\ddot q_d - \lambda\dot e - k_1 s - k_2\,\mathrm{sign}(s))
        + C(q, \dot q)\dot q + G(q)

which is eq. (35), :math:`u = -g^{-1}[f - \ddot q_d + \lambda\dot e + k_1 s
+ k_2 \mathrm{sign}(s)]`, and gives :math:`\dot s = -k_1 s - k_2
\mathrm{sign}(s)` on the exact model.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .controller import Acceleration, Controller
from .description import ControllerInfo
from .gains import Gains, layer_width, positive, switching_law
from .sampled_layer import LayerCondition
from .sliding_surfaces import linear_surface


@dataclass(frozen=True, eq=False)
class SMCGains(Gains):
    """Gains of :class:`SMC`; defaults are the paper's Table 2.

    Each is a positive scalar (all joints) or one value per joint.

    Attributes:
        lam: Surface slope λ in [1/s].
        k1: Proportional reaching gain in [1/s].
        k2: Switching gain in [rad/s^2].
        switching: Switching law: ``sign`` (paper), ``sat`` or ``tanh``.
        phi: Boundary-layer width of ``sat``/``tanh``, in units of s.
    """

    lam: npt.ArrayLike = positive(10.0)
    k1: npt.ArrayLike = positive(5.0)
    k2: npt.ArrayLike = positive(5.0)
    switching: str = switching_law()
    phi: npt.ArrayLike = layer_width()


class SMC(Controller[SMCGains]):
    """Classical sliding mode controller."""

    name = "smc"
    gains_type = SMCGains
    info = ControllerInfo(
        label="SMC", color="#1f77b4", surface="s = ė + λe", surface_unit="rad/s"
    )  # matplotlib's tab:blue

    @classmethod
    def sliding_curve(cls, gains, joint, nv, e):
        """ė = -λe."""
        return -gains.per_joint("lam", nv)[joint] * e

    @classmethod
    def layer_condition(cls, gains):
        r"""Inside the layer ṡ = -(k₁ + k₂/φ)s: λ = λ, k = k₁, g = k₂.

        Derived: ë = -λė - (k₁ + k₂/φ)(ė + λe) (exact, the law is linear in
        the layer), so the zero-order-hold loop needs Ts (λ + k₁ + k₂/φ) < 2,
        φ > 0.00252 for Table 2's gains at Ts = 1 ms.
        """
        return LayerCondition(
            *(np.asarray(getattr(gains, n), dtype=float) for n in ("lam", "k1", "k2"))
        )

    def _bind(self, nv: int) -> None:
        self._lam = self._joint("lam")
        self._k1 = self._joint("k1")
        self._k2 = self._joint("k2")

    def acceleration(self, t, e, de, a_d, terms=None) -> Acceleration:
        """Commanded acceleration of eq. (35) and s of eq. (26)."""
        s = linear_surface(e, de, self._lam)
        a = a_d - self._lam * de - self._k1 * s - self._k2 * self.switching(s)
        return Acceleration(a, s, None)

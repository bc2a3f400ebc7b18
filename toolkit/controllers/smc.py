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

from ..sliding_surfaces import linear_surface
from .controller import Controller, check_switching, gain_vector, per_joint


@dataclass(frozen=True)
class SMCGains:
    """Gains of :class:`SMC`; defaults are the paper's Table 2.

    Each is a positive scalar (all joints) or one value per joint.

    Attributes:
        lam: Surface slope λ in [1/s].
        k1: Proportional reaching gain in [1/s].
        k2: Switching gain in [rad/s^2].
        switching: Switching law: ``sign`` (paper), ``sat`` or ``tanh``.
        phi: Boundary-layer width of ``sat``/``tanh``, in units of s.
    """

    lam: np.ndarray = 10.0
    k1: np.ndarray = 5.0
    k2: np.ndarray = 5.0
    switching: str = "sign"
    phi: np.ndarray = 0.05

    def __post_init__(self):
        """Validate: every gain positive."""
        check_switching(self, "SMCGains")
        for name in ("lam", "k1", "k2"):
            object.__setattr__(
                self, name, gain_vector(getattr(self, name), "SMCGains", name)
            )


class SMC(Controller):
    """Classical sliding mode controller."""

    name = "smc"

    def _bind(self, nv: int) -> None:
        g = self.gains
        self._lam = per_joint(g.lam, nv, "SMCGains", "lam")
        self._k1 = per_joint(g.k1, nv, "SMCGains", "k1")
        self._k2 = per_joint(g.k2, nv, "SMCGains", "k2")

    def acceleration(self, t, e, de, a_d):
        """Commanded acceleration of eq. (35) and s of eq. (26)."""
        s = linear_surface(e, de, self._lam)
        a = a_d - self._lam * de - self._k1 * s - self._k2 * self.switching(s)
        return a, s, None

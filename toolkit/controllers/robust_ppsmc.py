r"""PPSMC with a switching term that keeps its margin as the envelope closes.

Under a torque disturbance d, the paper's PPSMC gives (docs/robustness.md)

.. math:: \dot s = -k_5 s - k_6\,\mathrm{sign}(s) + r\,M^{-1} d,

where r = δ/(ψ(δ² - ν²)) ≥ 1/(δψ) grows to 1/(δψ∞) = 625 s/rad with Table 2's
values: the switching gain k₆ = 20 is worth only k₆/r ≈ 0.03 rad/s² of joint
acceleration once the envelope has closed, and a quasi-static balance exists
only while |M⁻¹d|ᵢ < max_z (k₅ c z + k₆) δψ / cosh² z (0.73 rad/s² at
ψ∞). Larger disturbances push the error out of its bound.

This variant adds a switching term in joint acceleration,

.. math:: \ddot q^* = \ddot q^*_{\text{PPSMC}} - \eta\,\mathrm{sw}(s),

so that :math:`\dot s = -k_5 s - k_6\,\mathrm{sign}(s) - r(\eta\,\mathrm{sw}(s)
- M^{-1}d)`: with η > sup|M⁻¹d|ᵢ, V = ½ sᵀs decreases whatever r is, the
sliding surface is reached and held, z stays finite and the error stays
inside ±δψ(t). A boundary layer (``switching="sat"``) bounds the chattering
this costs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .controller import gain_vector, per_joint
from .ppsmc import PPSMC, PPSMCGains


@dataclass(frozen=True)
class RobustPPSMCGains(PPSMCGains):
    """PPSMC gains plus η, the switching gain in joint acceleration.

    Attributes:
        eta: [rad/s^2], above the largest |M⁻¹ d| expected. Default 20: the
            paper disturbance on the paper arm has sup|M⁻¹d| = 3.6 and 4.9
            rad/s² on the two joints. The default switching is sat(s/φ), φ = 10.
    """

    eta: np.ndarray = 20.0
    switching: str = "sat"
    phi: np.ndarray = 10.0

    def __post_init__(self):
        """Validate the PPSMC gains and η > 0."""
        super().__post_init__()
        object.__setattr__(
            self, "eta", gain_vector(self.eta, "RobustPPSMCGains", "eta")
        )


class RobustPPSMC(PPSMC):
    """Prescribed performance SMC with an acceleration-level switching term."""

    name = "rppsmc"

    def _bind(self, nv: int) -> None:
        super()._bind(nv)
        self._eta = per_joint(self.gains.eta, nv, "RobustPPSMCGains", "eta")

    def acceleration(self, t, e, de, a_d):
        """The PPSMC law minus η sw(s)."""
        a, s, bound = super().acceleration(t, e, de, a_d)
        return a - self._eta * self.switching(s), s, bound

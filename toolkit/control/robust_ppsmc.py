r"""PPSMC with a switching term that keeps its margin as the envelope closes.

Under a torque disturbance d, the paper's PPSMC gives (docs/robustness.md)

.. math:: \dot s = -k_5 s - k_6\,\mathrm{sign}(s) + r\,M^{-1} d,

where r = δ/(ψ(δ² - ν²)) ≥ 1/(δψ) grows to 1/(δψ∞) = 625 1/rad with Table 2's
values: the switching gain k₆ = 20 is worth only k₆/r ≤ k₆δψ∞ = 0.032 rad/s²
of joint acceleration once the envelope has closed, and a balance under a
constant d exists only while |M⁻¹d|ᵢ < max_z (k₅ c z + k₆) δψ / cosh² z
(0.735 rad/s² at ψ∞). Larger disturbances push the error out of its bound.

This variant adds a switching term in joint acceleration,

.. math:: \ddot q^* = \ddot q^*_{\text{PPSMC}} - \eta\,\mathrm{sw}(s).

PPSMC's k₆ term uses the same switching function, so with the default
``switching="sat"``

.. math:: \dot s = -k_5 s - (k_6 + r\eta)\,\mathrm{sat}(s/\phi) + r\,M^{-1} d.

With η > sup|M⁻¹d|ᵢ, V = ½ sᵀs decreases outside the layer |sᵢ| ≤ φ whatever
r is: the layer, not s = 0, is reached and held; s settles near φ M⁻¹d/η, z
stays finite and the error stays inside ±δψ(t). The argument covers an
additive d on an exact model; under model mismatch the error enters
multiplied by q̈*, as (M_p⁻¹M̂ − I) q̈*, and that η = 20 covers the study's
mismatch is shown by simulation only.

Sampling bounds φ from below: inside the layer the loop gain of s is about
Ts (1 + c Ts/2)(k₅ + (k₆ + r η)/φ), which must stay below 2 (φ > 6.61 at ψ∞
with Table 2's values, η = 20, Ts = 1 ms; a run chatters like sign up to
φ = 6.58). :func:`layer_loop_gain` computes it; the experiment warns with
:class:`DiscreteTimeWarning` when it is 2 or more.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .controller import Acceleration
from .gains import layer_width, positive, switching_law
from .ppsmc import PPSMC, PPSMCGains


@dataclass(frozen=True, eq=False)
class RobustPPSMCGains(PPSMCGains):
    """PPSMC gains plus η, the switching gain in joint acceleration.

    Attributes:
        eta: [rad/s^2], above the largest |M⁻¹ d| expected. Default 20: the
            paper disturbance on the paper arm has sup|M⁻¹d| = 3.6 and 4.9
            rad/s² on the two joints. The default switching is sat(s/φ),
            φ = 10: its sampled loop gain at Ts = 1 ms is 1.33 (below 2, see
            :func:`layer_loop_gain`); below φ ≈ 6.6 the sampled layer
            chatters like sign(s).
    """

    eta: npt.ArrayLike = positive(20.0)
    switching: str = switching_law("sat")
    phi: npt.ArrayLike = layer_width(10.0)


class RobustPPSMC(PPSMC):
    """Prescribed performance SMC with an acceleration-level switching term."""

    name = "rppsmc"
    gains_type = RobustPPSMCGains

    def _bind(self, nv: int) -> None:
        super()._bind(nv)
        self._eta = self._joint("eta")

    def acceleration(self, t, e, de, a_d, terms=None) -> Acceleration:
        """The PPSMC law minus η sw(s)."""
        a, s, bound = super().acceleration(t, e, de, a_d, terms)
        return Acceleration(a - self._eta * self.switching(s), s, bound)


class DiscreteTimeWarning(UserWarning):
    """A gain the loop sampled at Ts cannot follow: s will chatter."""


def layer_loop_gain(gains: RobustPPSMCGains, dt: float) -> float:
    """Loop gain of s inside the boundary layer once the envelope has closed.

    Ts (1 + c Ts/2)(k₅ + (k₆ + η r∞)/φ) with r∞ = 1/(δψ∞), the largest over
    the joints: the sampled layer is stable only below 2 (docs/robustness.md).
    Infinite for ``switching="sign"`` (no layer).

    Args:
        gains: The gains.
        dt: Control period Ts in [s].
    """
    if gains.switching == "sign":
        return float("inf")
    g = {
        name: np.asarray(getattr(gains, name), dtype=float)
        for name in ("delta", "psi_inf", "eta", "phi", "c", "k5", "k6")
    }
    r_inf = 1.0 / (g["delta"] * g["psi_inf"])
    gain = (
        dt * (1 + g["c"] * dt / 2) * (g["k5"] + (g["k6"] + g["eta"] * r_inf) / g["phi"])
    )
    return float(np.max(gain))

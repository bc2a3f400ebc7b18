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

Sampling bounds φ from below. Inside the layer, once the envelope has
closed (ψ = ψ∞, r = r∞ = 1/(δψ∞)) and linearised at e = 0, s = r(ė + ce)
and the law gives ë = -cė - (k₅ + (k₆ + r∞η)/φ)(ė + ce). Held over each
period Ts (zero-order hold) this loop of (e, ė) is stable iff (Jury's
conditions, :mod:`toolkit.control.sampled_layer`)

.. math:: T_s\left(c + k_5 + \frac{k_6 + \eta r_\infty}{\phi}\right) < 2,

φ > 6.624 with Table 2's values, η = 20, Ts = 1 ms (the first-order estimate
Ts(1 + cTs/2)(k₅ + (k₆ + ηr∞)/φ) < 2 used before gave 6.608). Below, a pole
leaves the unit circle at -1 and s chatters like sign(s).

Which instant is worst: while the envelope closes, the ė coefficient also
has PPSMC's 2|ψ̇/ψ| = 2μ(1 - ψ∞/ψ) (:meth:`PPSMC.layer_condition`), and at
e = 0, r = 1/(δψ); the sum 2μ + (η/(δφ) - 2μψ∞)/ψ is monotone in 1/ψ, so
the worst case is one of the ends, ψ = ψ∞ (r∞) or t₀ (ψ0, 2μ(1 - ψ∞/ψ0)):
both are checked (ψ∞ decides for Table 2: φ* = 0.055 at t₀). r∞ is the
largest r only at e = 0: r = δ/(ψ(δ² - ν²)), ν = e/ψ, grows with |e|, and
linearised about a point of s = 0 at |e| = 0.7 δψ∞ (ψ = ψ∞) the default
φ = 10 is locally unstable (sampled flip pole -1.32, against -0.33 at e = 0;
``tests/control/test_sampled_layer.py``): a loop pushed that far from e = 0 chatters
until it comes back, a transient this frozen check does not cover.
:func:`layer_loop_gain` computes the left-hand side at the worse end; the experiment
warns with :class:`DiscreteTimeWarning` (naming the φ needed) when the
worse end reaches 2.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from .controller import Acceleration
from .description import ControllerInfo
from .gains import layer_width, positive, switching_law
from .ppsmc import PPSMC, PPSMCGains
from .sampled_layer import DiscreteTimeWarning, LayerCondition

__all__ = [
    "DiscreteTimeWarning",
    "RobustPPSMC",
    "RobustPPSMCGains",
    "layer_loop_gain",
]


@dataclass(frozen=True, eq=False)
class RobustPPSMCGains(PPSMCGains):
    """PPSMC gains plus η, the switching gain in joint acceleration.

    Attributes:
        eta: [rad/s^2], above the largest |M⁻¹ d| expected. Default 20: the
            paper disturbance on the paper arm has sup|M⁻¹d| = 3.6 and 4.9
            rad/s² on the two joints. The default switching is sat(s/φ),
            φ = 10: its sampled loop gain at Ts = 1 ms is 1.36 (below 2, see
            :func:`layer_loop_gain`); below φ = 6.624 the sampled layer
            chatters like sign(s).
    """

    eta: npt.ArrayLike = positive(20.0)
    switching: str = switching_law("sat")
    phi: npt.ArrayLike = layer_width(10.0)


class RobustPPSMC(PPSMC):
    """Prescribed performance SMC with an acceleration-level switching term."""

    name = "rppsmc"
    gains_type = RobustPPSMCGains
    info = ControllerInfo(
        label="RPPSMC",
        color="#ff7f0e",  # matplotlib's tab:orange
        surface="s = ż + cz of the transformed error",
        surface_unit="1/s",
        prescribed=True,
    )

    @classmethod
    def layer_condition(cls, gains):
        """The loop at ψ∞ and, as ``also``, at t₀ (module docstring).

        At ψ∞: λ = c, k = k₅, g = k₆ + η r∞ (r∞ = 1/(δψ∞)); at t₀:
        k = k₅ + 2μ(1 - ψ∞/ψ0), g = k₆ + η/(δψ0).
        """
        c, k5, k6, eta, delta, psi_inf, psi0, mu = (
            np.asarray(getattr(gains, n), dtype=float)
            for n in ("c", "k5", "k6", "eta", "delta", "psi_inf", "psi0", "mu")
        )
        start = LayerCondition(
            c, k5 + 2.0 * mu * (1.0 - psi_inf / psi0), k6 + eta / (delta * psi0)
        )
        return LayerCondition(c, k5, k6 + eta / (delta * psi_inf), also=start)

    def _bind(self, nv: int) -> None:
        super()._bind(nv)
        self._eta = self._joint("eta")

    def acceleration(self, t, e, de, a_d, terms=None) -> Acceleration:
        """The PPSMC law minus η sw(s)."""
        a, s, bound = super().acceleration(t, e, de, a_d, terms)
        return Acceleration(a - self._eta * self.switching(s), s, bound)


def layer_loop_gain(gains: RobustPPSMCGains, dt: float) -> float:
    """Loop gain of s inside the boundary layer at the envelope's worse end.

    Ts (c + k₅ + (k₆ + η r∞)/φ) with r∞ = 1/(δψ∞) (ψ∞, the worse end for
    Table 2; or its value at t₀, module docstring), the largest over the
    joints: the sampled layer is stable only below 2 (module docstring).
    Infinite for ``switching="sign"`` (no layer).

    Args:
        gains: The gains.
        dt: Control period Ts in [s].
    """
    layer = RobustPPSMC.boundary_layer(gains)
    if layer is None:
        return float("inf")
    condition = RobustPPSMC.layer_condition(gains)
    return float(np.max(condition.loop_gain(dt, layer.phi)))

r"""Integral sliding mode control: s(0) = 0, no reaching phase (Utkin & Shi 1996).

With the linear surface :math:`\sigma = \dot e + \lambda e` and the nominal
loop :math:`\dot\sigma = -k_1\sigma`, the integral surface is

.. math::
    s = \sigma + z, \qquad \dot z = k_1\sigma, \qquad z(0) = -\sigma(0),

so s(0) = 0 whatever the initial error, and the law

.. math::
    \ddot q^* = \ddot q_d - \lambda\dot e - k_1\sigma - k_2\,\mathrm{sw}(s)

gives :math:`\dot s = -k_2\,\mathrm{sw}(s) + \delta` on the model: the sliding
mode holds from t = 0 for |δ| < k₂, and σ follows the nominal
σ̇ = -k₁σ (Utkin & Shi, "Integral sliding mode in systems operating under
uncertainty conditions", CDC 1996). ``sw`` is ``sign`` or ``sat``/``tanh``.

Zero-order hold: z is the law's state, z_{k+1} = z_k + Ts k₁ σ_k (the held
σ_k over the period, forward Euler); so the discrete s stays O(Ts) of zero
rather than exactly zero between samples.

Saturation (anti-windup by back-calculation). Where a limit clips the
torque, the plant gets a* + Δ with Δ = M⁻¹(q)(τ_applied − τ), the
acceleration the limit took away, so without a correction
ṡ = -k₂ sw(s) + δ + Δ: s absorbs Δ while the limit binds (it winds up) and
comes back at a rate of at most k₂ - |δ| once it releases, a reaching phase
of |s|/(k₂ - |δ|) (seconds for a small k₂). The loop passes the applied
torque (``advance(dt, applied)``) and z integrates what was achieved,

.. math::
    \dot z = k_1\sigma - \Delta,

so ṡ = -k₂ sw(s) + δ holds on the model whether or not the limit binds.
What ISMC then guarantees:

- without saturation: s(t) = 0 from t₀ for |δ| < k₂ (up to the sampling
  error of z, O(Ts)),
  and σ follows the nominal σ̇ = -k₁σ, whatever δ;
- with saturation: still s = 0 from t₀ for |δ| < k₂ (no reaching phase
  after the limit releases), but σ follows σ̇ = -k₁σ + Δ (Δ includes
  whatever share of the switching term was clipped): the saturated
  nominal loop, not the nominal decay, while the limit binds, and the
  nominal decay e^{-k₁(t - t_r)} from where the limit left σ once it
  releases at t_r. Whether the saturated nominal loop converges is the
  limit's business (large enough for the reference), not the law's.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from .controller import Acceleration, Controller, Held
from .description import ControllerInfo
from .gains import Gains, layer_width, positive, switching_law
from .sampled_layer import LayerCondition
from .sliding_surfaces import linear_surface


class ISMCState(NamedTuple):
    """Integral SMC's state."""

    z: np.ndarray
    """The integral term z of s = σ + z [rad/s], shape (nv,) or (B, nv)."""


@dataclass(frozen=True, eq=False)
class ISMCGains(Gains):
    """Gains of :class:`ISMC`; each a positive scalar or one value per joint.

    Attributes:
        lam: Surface slope λ [1/s].
        k1: Nominal decay rate of σ = ė + λe [1/s].
        k2: Switching gain [rad/s^2].
        switching: ``sign`` (default), ``sat`` or ``tanh``.
        phi: Boundary-layer width of ``sat``/``tanh`` [rad/s].
    """

    lam: npt.ArrayLike = positive(10.0, unit="1/s")
    k1: npt.ArrayLike = positive(5.0, unit="1/s")
    k2: npt.ArrayLike = positive(5.0, unit="rad/s^2")
    switching: str = switching_law()
    phi: npt.ArrayLike = layer_width()


class ISMC(Controller[ISMCGains]):
    """Integral sliding mode controller."""

    name = "ismc"
    gains_type = ISMCGains
    info = ControllerInfo(
        label="ISMC",
        color="#e377c2",  # matplotlib's tab:pink
        surface="s = ė + λe + z, ż = k₁(ė + λe)",
        surface_unit="rad/s",
    )
    stateful = True
    state_type = ISMCState

    @classmethod
    def layer_condition(cls, gains):
        """λ, k = k₁, g = k₂ and the integral k_I = k₁ of z.

        Derived: inside the layer ë = -λė - k₁σ - (k₂/φ)(σ + z), ż = k₁σ,
        σ = ė + λe; held over Ts, the loop of (e, ė, z) flips through -1
        iff Ts (λ + k₁ + (k₂/φ)(1 - Ts k₁/2)) >= 2 (det(A + I) = 2(4 -
        2Ts(λ + k₁ + k₂/φ) + Ts² k₁ k₂/φ); :mod:`.sampled_layer`): φ >
        0.00252 for the defaults at Ts = 1 ms.
        """
        lam, k1, k2 = (
            np.asarray(getattr(gains, n), dtype=float) for n in ("lam", "k1", "k2")
        )
        return LayerCondition(lam, k1, k2, integral=k1)

    def _bind(self, nv: int) -> None:
        self._lam = self._joint("lam")
        self._k1 = self._joint("k1")
        self._k2 = self._joint("k2")

    def initial_state(self, e, de) -> ISMCState:
        """Start at z = -σ(0), so s(0) = 0."""
        return ISMCState(-linear_surface(e, de, self._lam))

    def next_state(self, state: ISMCState, held: Held, dt: float) -> ISMCState:
        """Return z + Ts (k₁ σ_k - Δ_k), Δ_k the limit's shortfall (0 unclipped)."""
        sigma = held.s - state.z
        rate = self._k1 * sigma
        if held.shortfall is not None:  # back-calculation: what was achieved
            rate = rate - held.shortfall
        return ISMCState(state.z + dt * rate)

    def acceleration(self, t, e, de, a_d, terms=None) -> Acceleration:
        """Equivalent control, nominal -k₁σ and -k₂ sw(s)."""
        sigma = linear_surface(e, de, self._lam)
        s = sigma + self.state.z
        a = a_d - self._lam * de - self._k1 * sigma - self._k2 * self.switching(s)
        return Acceleration(a, s, None)

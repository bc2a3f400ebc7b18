r"""The boundary layer of a sampled loop: when sat(s/φ) is stable at period Ts.

Inside the layer |s| < φ the laws here reduce, linearised at e = 0 on the
exact model, to one joint's loop

.. math:: \ddot e = -\lambda\dot e - K\,(\dot e + \lambda e),
    \qquad K = k + g/\phi,

with s proportional to ė + λe (SMC: λ, k₁, k₂; PPSMC: c, k₅, k₆; RobustPPSMC:
c, k₅, k₆ + η r∞; FTSMC: α plus the capped terminal slope, k₃, k₄). A law
that commands ë* at the samples and holds it (zero-order hold) over Ts gives
the exact discrete loop of x = (e, ė)

.. math:: x_{k+1} = \begin{pmatrix} 1 - T^2 K\lambda/2 & T - T^2(\lambda + K)/2
    \\ -T K\lambda & 1 - T(\lambda + K)\end{pmatrix} x_k

(:func:`layer_matrix`), whose characteristic polynomial is
:math:`z^2 - (2 - T(\lambda + K) - T^2K\lambda/2) z + 1 - T(\lambda + K) +
T^2K\lambda/2`. Jury's conditions: P(1) = T²Kλ > 0 always; P(-1) = 4 -
2T(λ + K) > 0, and then |P(0)| < 1 follows. So the layer is stable iff

.. math:: T_s\,(\lambda + k + g/\phi) < 2
    \iff \phi > \phi^* = \frac{g}{2/T_s - \lambda - k},

and for φ < φ* a pole leaves the unit circle through -1: s alternates in
sign every period and grows until it leaves the layer, where the law acts
like sign(s) (chattering). The same holds locally for tanh(s/φ), whose slope
at 0 is 1/φ. The tests check the poles against this closed form and a
sampled one-joint loop at φ* ± 0.002.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt


def layer_matrix(dt: float, slope: float, gain: float) -> np.ndarray:
    """Discrete loop matrix of (e, ė) inside the layer, shape (2, 2).

    Args:
        dt: Control period Ts in [s].
        slope: Surface slope λ in [1/s].
        gain: Loop gain K = k + g/φ in [1/s].
    """
    t, lam, k = dt, slope, gain
    return np.array(
        [
            [1 - t * t * k * lam / 2, t - t * t * (lam + k) / 2],
            [-t * k * lam, 1 - t * (lam + k)],
        ]
    )


@dataclass(frozen=True)
class LayerCondition:
    """Linearised loop of s inside the layer: ë = -λė - (k + g/φ)(ė + λe).

    Each field is a scalar or one value per joint.

    Only the ė coefficient λ + k + g/φ enters the flip condition (P(-1) =
    4 - 2Ts(λ + k + g/φ) for any e coefficient), so a law whose linearised
    ė coefficient has another form states it as λ + k + g/φ, with the
    extra terms in ``reach`` (PPSMC: 2|ψ̇/ψ|).

    Attributes:
        slope: λ, the surface slope in [1/s].
        reach: k, the proportional reaching gain in [1/s].
        switch: g, the switching gain over the layer (s = φ gives g) in the
            units of ė + λe per second, over the units of s per φ.
        integral: k_I [1/s] of an integral state inside s, s = σ + z with
            ż = k_I σ, σ = ė + λe (ISMC: k_I = k₁), else 0. The loop of
            (e, ė, z) is third order; its flip condition det(A + I) > 0 is
            4 - 2Ts(λ + k + g/φ) + Ts² k_I g/φ > 0, i.e. g/φ counts
            (1 - Ts k_I/2) times (for Ts k_I < 2).
        also: Another instant of the same loop that must be stable too
            (RobustPPSMC: its envelope at t₀ beside ψ = ψ∞), or None; the
            loop gain and φ* are the worse of the two.
    """

    slope: npt.ArrayLike
    reach: npt.ArrayLike
    switch: npt.ArrayLike
    integral: npt.ArrayLike = 0.0
    also: LayerCondition | None = None

    def _switch(self, dt: float) -> np.ndarray:
        """The switching gain as the sampled loop feels it, g (1 - Ts k_I/2)."""
        integral = np.asarray(self.integral, dtype=float)
        return np.asarray(self.switch, dtype=float) * (1.0 - dt * integral / 2.0)

    def loop_gain(self, dt: float, phi: npt.ArrayLike) -> np.ndarray:
        """Ts (λ + k + g/φ) per joint: the layer is stable below 2.

        With an integral state, g counts g (1 - Ts k_I/2).
        """
        gain = dt * (
            np.asarray(self.slope, dtype=float)
            + np.asarray(self.reach, dtype=float)
            + self._switch(dt) / np.asarray(phi, dtype=float)
        )
        if self.also is not None:
            gain = np.maximum(gain, self.also.loop_gain(dt, phi))
        return gain

    def min_width(self, dt: float) -> np.ndarray:
        """φ* = g / (2/Ts - λ - k) per joint (inf where no φ is enough)."""
        room = (
            2.0 / dt
            - np.asarray(self.slope, dtype=float)
            - np.asarray(self.reach, dtype=float)
        )
        switch = self._switch(dt)
        with np.errstate(divide="ignore"):
            need = np.where(room > 0, switch / np.where(room > 0, room, 1.0), np.inf)
        if self.also is not None:
            need = np.maximum(need, self.also.min_width(dt))
        return need


def round_up(value: float, digits: int = 3) -> float:
    """``value`` > 0 rounded up to ``digits`` significant digits (6.6243 -> 6.63)."""
    decimals = digits - 1 - math.floor(math.log10(value))
    scale = 10.0**decimals
    return round(math.ceil(value * scale * (1 - 1e-12)) / scale, max(decimals, 0))


class DiscreteTimeWarning(UserWarning):
    """A gain the loop sampled at Ts cannot follow: s will chatter."""

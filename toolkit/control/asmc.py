r"""Adaptive-gain sliding mode control (Plestan et al. 2010).

On :math:`s = \dot e + \lambda e`, per joint,

.. math::
    \ddot q^* = \ddot q_d - \lambda\dot e - k_1 s - K(t)\,\mathrm{sw}(s),
    \qquad \dot K = \begin{cases} \bar k\,|s|\,\mathrm{sign}(|s| - \varepsilon)
        & K > K_{\min} \\ \mu & K \le K_{\min}\end{cases}

(Plestan, Shtessel, Brégeault & Poznyak, "New methodologies for adaptive
sliding mode control", Int. J. Control 83(9), 2010), with the gain clipped to
[K_min, K_max]: outside the layer |s| > ε it grows as fast as |s| asks, inside
it shrinks, and it never leaves its bounds. It does not settle: under a
constant δ it oscillates about the least gain that holds |s| at ε, where
K + k₁ε balances |δ| (K ≈ |δ| - k₁ε), shrinking while |s| < ε until s
drifts out, growing until it is back; with the defaults and δ = 2 rad/s²
from e = 0 (one joint, exact model) K cycles over 1.49-2.01 rad/s² about
1.75 and |s| > ε 48 % of the time, a band about ε rather than a sliding
mode (``tests/docs/test_law_statements.py``). ``sw`` is
``sign`` (the paper) or ``sat``/``tanh`` with layer φ (boundary-layer
variants).

Zero-order hold: K is the law's state; over a period the held |s_k| gives
K_{k+1} = clip(K_k + Ts k̄ |s_k| sign(|s_k| - ε), K_min, K_max) (forward Euler
of the held rate, exact for it; μ is folded into the lower clip).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from ..exceptions import InvalidGains
from .controller import Acceleration, Controller, Held
from .description import ControllerInfo
from .gains import Gains, layer_width, positive, switching_law
from .sampled_layer import LayerCondition
from .sliding_surfaces import linear_surface


class ASMCState(NamedTuple):
    """Adaptive SMC's state."""

    gain: np.ndarray
    """The switching gain K [rad/s^2], shape (nv,) or (B, nv)."""


@dataclass(frozen=True, eq=False)
class ASMCGains(Gains):
    """Gains of :class:`ASMC`; each a positive scalar or one value per joint.

    Attributes:
        lam: Surface slope λ [1/s].
        k1: Proportional reaching gain [1/s].
        rate: Adaptation rate k̄ [rad/s^2 per (rad/s) per s = rad/s^2 / rad].
        k_min: Lower bound of K [rad/s^2] (also its initial value).
        k_max: Upper bound of K [rad/s^2].
        eps: Adaptation layer ε: K shrinks when |s| < ε [rad/s].
        switching: ``sign`` (default), ``sat`` or ``tanh``.
        phi: Boundary-layer width of ``sat``/``tanh`` [rad/s].
    """

    lam: npt.ArrayLike = positive(10.0, unit="1/s")
    k1: npt.ArrayLike = positive(5.0, unit="1/s")
    rate: npt.ArrayLike = positive(200.0, unit="1/s^2")
    k_min: npt.ArrayLike = positive(0.5, unit="rad/s^2")
    k_max: npt.ArrayLike = positive(10.0, unit="rad/s^2")
    eps: npt.ArrayLike = positive(0.05, unit="rad/s")
    switching: str = switching_law()
    phi: npt.ArrayLike = layer_width()

    def validate(self) -> None:
        """Require k_min < k_max per joint."""
        low, high = np.broadcast_arrays(self.k_min, self.k_max)
        if not np.all(low < high):
            raise InvalidGains(
                f"ASMCGains needs k_min < k_max, got k_min = {low.tolist()}, "
                f"k_max = {high.tolist()}"
            )


class ASMC(Controller[ASMCGains]):
    """Sliding mode controller with an adaptive, bounded switching gain."""

    name = "asmc"
    gains_type = ASMCGains
    info = ControllerInfo(
        label="ASMC", color="#8c564b", surface="s = ė + λe", surface_unit="rad/s"
    )  # matplotlib's tab:brown
    stateful = True
    state_type = ASMCState

    @classmethod
    def sliding_curve(cls, gains, joint, nv, e):
        """ė = -λe."""
        return -gains.per_joint("lam", nv)[joint] * e

    @classmethod
    def layer_condition(cls, gains):
        """λ, k = k₁, g = K_max: SMC's loop at the largest gain K can reach.

        Inside the layer ë = -λė - (k₁ + K/φ)(ė + λe) with K frozen (it
        moves by at most Ts k̄ |s| a period); K ≤ K_max, so Ts (λ + k₁ +
        K_max/φ) < 2 holds the layer whatever K does: φ > 0.00504 for the
        defaults at Ts = 1 ms.
        """
        lam, k1, k_max = (
            np.asarray(getattr(gains, n), dtype=float) for n in ("lam", "k1", "k_max")
        )
        return LayerCondition(lam, k1, k_max)

    def _bind(self, nv: int) -> None:
        self._lam = self._joint("lam")
        self._k1 = self._joint("k1")
        self._rate = self._joint("rate")
        self._k_min = self._joint("k_min")
        self._k_max = self._joint("k_max")
        self._eps = self._joint("eps")

    def initial_state(self, e, de) -> ASMCState:
        """K = K_min."""
        return ASMCState(np.broadcast_to(self._k_min, np.shape(de)).copy())

    def next_state(self, state: ASMCState, held: Held, dt: float) -> ASMCState:
        """K + Ts k̄ |s| sign(|s| - ε), clipped to [K_min, K_max]."""
        size = np.abs(held.s)
        gain = state.gain + dt * self._rate * size * np.sign(size - self._eps)
        return ASMCState(np.clip(gain, self._k_min, self._k_max))

    def acceleration(self, t, e, de, a_d, terms=None) -> Acceleration:
        """Equivalent control, -k₁s and -K sw(s)."""
        s = linear_surface(e, de, self._lam)
        a = a_d - self._lam * de - self._k1 * s - self.state.gain * self.switching(s)
        return Acceleration(a, s, None)

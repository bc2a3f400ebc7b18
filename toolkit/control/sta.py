r"""Super-twisting control on the linear surface (a continuous second-order SMC).

Per joint, on :math:`s = \dot e + \lambda e`, the equivalent control plus
the super-twisting algorithm (Levant 1993):

.. math::
    \ddot q^* = \ddot q_d - \lambda\dot e - k_1 |s|^{1/2}\mathrm{sign}(s) + w,
    \qquad \dot w = -k_2\,\mathrm{sign}(s),

so that on the model, with a matched perturbation δ(t) in [rad/s²],
:math:`\dot s = -k_1|s|^{1/2}\mathrm{sign}(s) + w + \delta`. The torque is
continuous (sign(s) only enters through the integral w), and s, ṡ reach zero
in finite time when :math:`|\dot\delta| \le L`.

Gain conditions (the quadratic Lyapunov function of Moreno & Osorio, "Strict
Lyapunov functions for the super-twisting algorithm", IEEE TAC 57(4), 2012):
with ζ = (sig(s)^½, w + δ) the closed loop is
:math:`\dot\zeta = \frac{1}{2|\zeta_1|}(A\zeta + e_2\varrho)`,
:math:`A = \begin{pmatrix}-k_1 & 1\\ -2k_2 & 0\end{pmatrix}`, with
:math:`\varrho = 2|\zeta_1|\dot\delta`, so :math:`|\varrho| \le 2L|\zeta_1|`
when :math:`|\dot\delta| \le L`. Their function
:math:`V = \zeta^\top P\zeta`, :math:`P = \tfrac12\begin{pmatrix}4k_2 +
k_1^2 & -k_1\\ -k_1 & 2\end{pmatrix}` (V = 2k₂|s| + ½w² + ½(k₁ sig(s)^½ - w)²
unperturbed) decreases for every such ϱ iff, for some ε > 0 (S-procedure),

.. math::
    \begin{pmatrix} A^\top P + PA + 4\varepsilon L^2 e_1e_1^\top & Pe_2 \\
    e_2^\top P & -\varepsilon\end{pmatrix} \prec 0.

This has a closed form. AᵀP + PA = -k₁[[k₁² + 2k₂, -k₁], [-k₁, 1]] and
Pe₂ = (-k₁/2, 1); by the Schur complement on -ε, with x = 1/(k₁ε), the
condition is 0 < x < 1 and k₂ > k₁²x/(8(1 - x)) + 2L²/(k₁²x), whose least
right-hand side over x (at x/(1 - x) = 4L/k₁²) is

.. math:: k_2 > L + \frac{2L^2}{k_1^2}

(k₂ > L follows). :func:`lyapunov_certified` is this inequality and
:func:`certificate_multiplier` the ε that proves it; :class:`STA` warns
(:class:`GainConditionWarning`) when its gains fail it for the stated
``lipschitz`` L. Moreno & Osorio's own published condition with this P,
k₂ > 3L + 2L²/k₁², is more conservative: the defaults k₁ = 10, k₂ = 30,
L = 10 pass the S-procedure (30 > 12) but not the published bound
(30 < 32). The check is sufficient, not necessary: Levant's classic
setting k₁ = 1.5√L, k₂ = 1.1L fails it (1.1L < 1.89L) and is nonetheless
proven to converge (Seeber & Horn, "Stability proof for a well-established
super-twisting parameter setting", Automatica 84, 2017), by another
Lyapunov function than this quadratic one.

What the certificate covers: an external perturbation δ(t) with
|δ̇| ≤ L on an exact model. A model mismatch is not such a δ: with the
plant's M_p ≠ M, δ = (M_p⁻¹M - I) q̈* + M_p⁻¹(h - h_p), and q̈* contains
-k₁ sig(s)^½, whose rate k₁ṡ/(2|s|^½) is unbounded each time s crosses 0
with ṡ ≠ 0, so no L bounds it; that a mismatched run converges is shown by
simulation only.

Zero-order hold: over [t_k, t_k + Ts) the torque and sign(s_k) are held, so
w_{k+1} = w_k - k₂ sign(s_k) Ts is the exact integral of ẇ over the period
(the law's state, advanced once per period by the loop).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import numpy.typing as npt

from .controller import Acceleration, Controller, Held
from .description import ControllerInfo
from .gains import Gains, positive
from .sliding_surfaces import linear_surface


class GainConditionWarning(UserWarning):
    """Gains that do not meet a law's stated convergence condition."""


class STAState(NamedTuple):
    """Super-twisting's state."""

    w: np.ndarray
    """The integral term w [rad/s^2], shape (nv,) or (B, nv)."""


@dataclass(frozen=True, eq=False)
class STAGains(Gains):
    """Gains of :class:`STA`; each a positive scalar or one value per joint.

    Attributes:
        lam: Surface slope λ [1/s].
        k1: Gain of |s|^½ sign(s) [rad^½ s^-3/2].
        k2: Gain of ẇ = -k₂ sign(s) [rad/s^3].
        lipschitz: The stated bound L on |dδ/dt| of the perturbation in
            acceleration units [rad/s^3], for the gain check only.
    """

    lam: npt.ArrayLike = positive(10.0, unit="1/s")
    k1: npt.ArrayLike = positive(10.0, unit="rad^0.5/s^1.5")
    k2: npt.ArrayLike = positive(30.0, unit="rad/s^3")
    lipschitz: npt.ArrayLike = positive(10.0, unit="rad/s^3")


def lyapunov_certified(
    k1: npt.ArrayLike, k2: npt.ArrayLike, lipschitz: npt.ArrayLike
) -> np.ndarray:
    """Per joint: is k₂ > L + 2L²/k₁² (the S-procedure condition, exactly)?

    The module docstring derives it from Moreno & Osorio's quadratic
    Lyapunov function; :func:`certificate_multiplier` gives the ε that makes
    the S-procedure matrix negative definite when it holds.

    Args:
        k1: Gain k₁ [rad^½ s^-3/2], > 0.
        k2: Gain k₂ [rad/s^3].
        lipschitz: Bound L on |dδ/dt| [rad/s^3]; the three broadcast to one
            shape.

    Returns:
        Booleans, the broadcast shape.
    """
    k1, k2, big_l = np.broadcast_arrays(
        *(np.asarray(x, dtype=float) for x in (k1, k2, lipschitz))
    )
    return np.asarray(k2 > least_k2(k1, big_l))


def least_k2(k1: npt.ArrayLike, lipschitz: npt.ArrayLike) -> np.ndarray:
    """L + 2L²/k₁² [rad/s^3]: k₂ must exceed it (module docstring)."""
    k1, big_l = np.asarray(k1, dtype=float), np.asarray(lipschitz, dtype=float)
    return big_l + 2.0 * big_l * big_l / (k1 * k1)


def certificate_multiplier(k1: npt.ArrayLike, lipschitz: npt.ArrayLike) -> np.ndarray:
    """The S-procedure's ε for (k₁, L): (1 + y)/(k₁y), y = 4L/k₁².

    At this ε the matrix of the module docstring is negative definite for
    every k₂ > L + 2L²/k₁² (it minimises the k₂ needed); for no ε when
    k₂ is at or below that bound.
    """
    k1, big_l = np.asarray(k1, dtype=float), np.asarray(lipschitz, dtype=float)
    y = 4.0 * big_l / (k1 * k1)
    return (1.0 + y) / (k1 * y)


def _shown(value: npt.ArrayLike) -> str:
    array = np.asarray(value, dtype=float).reshape(-1)
    return f"{array[0]:g}" if array.size == 1 else ",".join(f"{x:g}" for x in array)


class STA(Controller[STAGains]):
    """Super-twisting sliding mode controller (continuous torque)."""

    name = "sta"
    gains_type = STAGains
    info = ControllerInfo(
        label="STA", color="#17becf", surface="s = ė + λe", surface_unit="rad/s"
    )  # matplotlib's tab:cyan
    stateful = True
    state_type = STAState

    @classmethod
    def sliding_curve(cls, gains, joint, nv, e):
        """ė = -λe."""
        return -gains.per_joint("lam", nv)[joint] * e

    @classmethod
    def gain_warning(cls, gains: STAGains) -> str | None:
        """Why the gains are not proven to converge for their L, or None."""
        ok = lyapunov_certified(gains.k1, gains.k2, gains.lipschitz)
        if np.all(ok):
            return None
        need = least_k2(gains.k1, gains.lipschitz)
        return (
            f"super-twisting gains k1 = {_shown(gains.k1)}, k2 = {_shown(gains.k2)} "
            "do not meet the S-procedure condition k2 > L + 2 L^2/k1^2 on Moreno & "
            f"Osorio's Lyapunov function for lipschitz L = {_shown(gains.lipschitz)} "
            f"rad/s^3; use k2 > {_shown(need)} or raise k1 (docs/controllers.md)"
        )

    def _bind(self, nv: int) -> None:
        self._lam = self._joint("lam")
        self._k1 = self._joint("k1")
        self._k2 = self._joint("k2")
        if self.batch_size is None:
            message = self.gain_warning(self.gains)
            if message is not None:
                warnings.warn(message, GainConditionWarning, stacklevel=4)

    def initial_state(self, e, de) -> STAState:
        """Start at w = 0."""
        return STAState(np.zeros_like(de))

    def next_state(self, state: STAState, held: Held, dt: float) -> STAState:
        """Return w + ∫ẇ over the hold: w - k₂ sign(s_k) Ts (exact under ZOH)."""
        return STAState(state.w - dt * self._k2 * np.sign(held.s))

    def acceleration(self, t, e, de, a_d, terms=None) -> Acceleration:
        """Equivalent control plus -k₁|s|^½ sign(s) + w."""
        s = linear_surface(e, de, self._lam)
        twist = -self._k1 * np.sqrt(np.abs(s)) * np.sign(s) + self.state.w
        return Acceleration(a_d - self._lam * de + twist, s, None)

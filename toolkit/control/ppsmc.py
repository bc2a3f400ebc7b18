r"""Prescribed performance sliding mode control (paper §3.3, eqs. 47-62).

With the transformed error z of :mod:`toolkit.prescribed_performance`, the
surface is :math:`s = \dot z + c z` (eq. 55) and the law makes
:math:`\dot s = -k_5 s - k_6\,\mathrm{sign}(s)`:

.. math::
    \ddot q^* = \ddot q_d - \vartheta_2
        + r^{-1}\left(-\dot r\vartheta_1 - c\dot z - k_5 s
        - k_6\,\mathrm{sign}(s)\right), \qquad
    \tau = M\ddot q^* + C\dot q + G

which is eqs. (61)-(62) with the corrected ϑ2 and ṙ (eq. 65 as printed has
c z for c ż and the wrong sign on k5, k6; see docs/errata.md).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ..exceptions import BoundViolation, InitialConditionError, InvalidGains
from .controller import Acceleration, Controller
from .description import ControllerInfo
from .gains import Gains, fraction, layer_width, positive, switching_law
from .prescribed_performance import EnvelopeTerms, envelope_terms
from .sampled_layer import LayerCondition


@dataclass(frozen=True, eq=False)
class PPSMCGains(Gains):
    """Gains of :class:`PPSMC`; defaults are the paper's Table 2.

    Attributes:
        psi0: Envelope at t = 0, ψ0 > ψ∞ [rad].
        psi_inf: Envelope as t → ∞, ψ∞ > 0 [rad].
        delta: Bound scale, 0 < δ < 1; the error stays in ±δψ(t).
        mu: Envelope decay rate μ in [1/s].
        c: Surface slope in [1/s].
        k5: Proportional reaching gain in [1/s].
        k6: Switching gain in [1/s^2] (s is dimensionless per second).
        switching: Switching law of the k6 term: ``sign`` (paper), ``sat`` or
            ``tanh``; RobustPPSMC applies the same function to its η term.
        phi: Boundary-layer width of ``sat``/``tanh``, in units of s.
    """

    psi0: npt.ArrayLike = positive(0.3)
    psi_inf: npt.ArrayLike = positive(0.002)
    delta: npt.ArrayLike = fraction(0.8)
    mu: npt.ArrayLike = positive(10.0)
    c: npt.ArrayLike = positive(100.0)
    k5: npt.ArrayLike = positive(10.0)
    k6: npt.ArrayLike = positive(20.0)
    switching: str = switching_law()
    phi: npt.ArrayLike = layer_width()

    def validate(self) -> None:
        """Require ψ0 > ψ∞ (joint by joint)."""
        psi0, psi_inf = np.asarray(self.psi0), np.asarray(self.psi_inf)
        if psi0.size != psi_inf.size and 1 not in (psi0.size, psi_inf.size):
            return  # a length mismatch is reported when bound to a robot
        if np.any(psi0 <= psi_inf):
            raise InvalidGains(
                "PPSMCGains needs psi0 > psi_inf, got psi0 = "
                f"{psi0.tolist()}, psi_inf = {psi_inf.tolist()}"
            )


#: Longest grid :meth:`PPSMC.precompute` tabulates (about 1 KB an instant);
#: longer runs compute the terms at each step instead (about 4 µs more).
MAX_TABLE = 200_000


class PPSMC(Controller[PPSMCGains]):
    """Prescribed performance sliding mode controller.

    The law is evaluated in a fused form (fewer array operations than
    composing :mod:`toolkit.control.prescribed_performance`; the tests check
    both agree). Its time-only terms (:class:`EnvelopeTerms`) are computed
    from t, or taken from :meth:`precompute` on a fixed grid.
    """

    name = "ppsmc"
    gains_type = PPSMCGains
    info = ControllerInfo(
        label="PPSMC",
        color="#d62728",  # matplotlib's tab:red
        surface="s = ż + cz of the transformed error",
        surface_unit="1/s",
        prescribed=True,
        drawn_last=True,
    )

    @classmethod
    def bound_fraction(cls, gains, nv):
        """δ per joint: the error stays inside ±δψ(t)."""
        return gains.per_joint("delta", nv)

    @classmethod
    def layer_condition(cls, gains):
        r"""λ = c, k = k₅ + 2μ(1 - ψ∞/ψ0), g = k₆: the worst instant, t₀.

        Derived: at e = 0 the transformed error is z = r e with r = 1/(δψ),
        so s = r(ė + (c - ρ)e) with ρ = ψ̇/ψ, and the law (frozen at one
        instant) is ë = -(c + k₅ + k₆/φ - 2ρ)ė - b e (r cancels; b > 0
        changes nothing below). Sampled with zero-order hold the loop flips
        through -1 iff Ts times the ė coefficient reaches 2, so the layer
        needs Ts (c + k₅ + k₆/φ + 2|ρ|) < 2 at every instant. |ρ| =
        μ(ψ - ψ∞)/ψ falls from μ(1 - ψ∞/ψ0) at t₀ (19.87/2 1/s for Table 2)
        to 0 as ψ → ψ∞, so t₀ is the worst case: φ > φ* = 0.010694 for
        Table 2 at Ts = 1 ms (0.010582 once the envelope has closed, which
        a φ between the two passes only after a chattering transient).
        (The sliding curve is not drawn: s = 0 moves with ψ(t).)
        """
        c, k5, k6, mu, psi0, psi_inf = (
            np.asarray(getattr(gains, n), dtype=float)
            for n in ("c", "k5", "k6", "mu", "psi0", "psi_inf")
        )
        return LayerCondition(c, k5 + 2.0 * mu * (1.0 - psi_inf / psi0), k6)

    def _bind(self, nv: int) -> None:
        self._psi0 = self._joint("psi0")
        self._psi_inf = self._joint("psi_inf")
        self._delta = self._joint("delta")
        self._mu = self._joint("mu")
        self._c = self._joint("c")
        self._k5 = self._joint("k5")
        self._k6 = self._joint("k6")
        self._delta_sq = self._delta * self._delta
        self._inv_delta = 1.0 / self._delta

    def envelope(self, t: npt.ArrayLike) -> EnvelopeTerms:
        """Time-only terms at the loop's t [s] (ψ at t - :attr:`t0`).

        Shapes (nv,), or (N, nv) for N instants.

        Raises:
            InvalidParameter: a time before :attr:`t0` (or not finite).
        """
        return self._envelope(self._law_times(t))

    def _law_times(self, t: npt.ArrayLike) -> np.ndarray:
        """The loop's times as the law's, t - t0, checked to be >= 0."""
        t = np.asarray(t, dtype=float)
        law = t - self.t0
        if not np.all(law >= 0.0) or not np.all(np.isfinite(law)):
            ok = (law >= 0.0) & np.isfinite(law)
            bad = float(t.reshape(-1)[~ok.reshape(-1)][0])
            raise self._before_start(bad)
        return law

    def _envelope(self, t: np.ndarray) -> EnvelopeTerms:
        """Time-only terms at the law's time t - t0 [s]."""
        if t.ndim:
            t = t[:, None]
        return envelope_terms(t, self._psi0, self._psi_inf, self._mu, self._delta)

    def precompute(self, times: npt.ArrayLike) -> Sequence[EnvelopeTerms] | None:
        """:meth:`envelope` at each instant, as a list indexed like ``times``.

        The instants are on the loop's clock: the table holds the terms at
        t - :attr:`t0`.

        A batch whose runs share the envelope (ψ0, ψ∞, μ, δ) gets the table
        of one run; otherwise None, and the terms are computed at each step
        (a table of B runs would take N x B x nv x 7 floats); None too for
        grids longer than :data:`MAX_TABLE`.
        """
        t = self._law_times(np.asarray(times, dtype=float).reshape(-1))
        if len(t) > MAX_TABLE:
            return None
        if self.batch_size is None:
            grid = self._envelope(t)
        else:
            params = (self._psi0, self._psi_inf, self._mu, self._delta)
            if not all(np.all(p == p[0]) for p in params):
                return None
            psi0, psi_inf, mu, delta = (p[0] for p in params)
            grid = envelope_terms(t[:, None], psi0, psi_inf, mu, delta)
        return [EnvelopeTerms(*row) for row in zip(*grid)]

    def bound(self, t: float) -> np.ndarray:
        """Error bound δψ per joint [rad] at the loop's t [s], shape (nv,).

        Raises:
            InvalidParameter: a time before :attr:`t0`.
        """
        return self.envelope(t).bound

    def check_initial_state(self, e0: np.ndarray, de0: np.ndarray) -> None:
        """Require |e_i(0)| < δψ0 for every joint (eq. 48 at t = 0).

        Raises:
            InitialConditionError: naming the joint and a ψ0 that works.
        """
        e0 = np.asarray(e0, dtype=float)
        if not np.all(np.isfinite(e0)):
            raise InitialConditionError(
                f"PPSMC initial error {e0.tolist()} is not finite; check q0"
            )
        limit = np.broadcast_to(self._delta * self._psi0, e0.shape)
        bad = np.argwhere(np.abs(e0) >= limit)
        if bad.size:
            where = tuple(int(x) for x in bad[0])
            run = f"run {where[0]}: " if e0.ndim == 2 else ""
            rows = e0[where[0]] if e0.ndim == 2 else e0
            delta = self._delta[where[0]] if self._delta.ndim == 2 else self._delta
            need = float(np.max(np.abs(rows) / delta))
            raise InitialConditionError(
                f"{run}PPSMC initial error of joint q{where[-1] + 1} is "
                f"{e0[where]:+.4f} rad, outside the bound ±delta*psi0 = "
                f"±{limit[where]:.4f} rad; use psi0 above {need:.4f} (e.g. "
                f"ppsmc.psi0={1.25 * need:.3g})"
            )

    def acceleration(self, t, e, de, a_d, terms=None) -> Acceleration:
        r"""Commanded acceleration of eqs. (61)-(62), s of eq. (55).

        With ρ = ψ̇/ψ, g = δ² - ν² and 1/r = ψ g / δ, eqs. (61)-(62) with the
        corrected ϑ2 and ṙ reduce to

        .. math:: \ddot q^* = \ddot q_d + e(\ddot\psi/\psi - 2\rho^2)
            + 2\rho\dot e - \vartheta_1 (2\nu\vartheta_1/(\psi g) + c)
            - (k_5 s + k_6 \mathrm{sign}(s)) / r

        Raises:
            BoundViolation: if some |e_i| >= δψ(t), where z is undefined (a
                batch gives NaN rows instead).
        """
        env = self._envelope(np.asarray(t, dtype=float)) if terms is None else terms
        nu = e * env.inv_psi
        gap = self._delta_sq - nu * nu  # δ² - ν², > 0 inside the bound
        if self.batch_size is None and not all(x > 0.0 for x in gap.tolist()):
            i = int(np.argmin(np.where(np.isnan(gap), -np.inf, gap)))
            raise BoundViolation(t, i, float(e[i]), float(env.bound[i]))
        th1 = de - e * env.rate
        inv_r = env.psi_over_delta * gap
        s = th1 / inv_r + self._c * np.arctanh(nu * self._inv_delta)
        reach = self._k5 * s + self._k6 * self.switching(s)
        a = (
            a_d
            + e * env.curvature
            + env.two_rate * de
            - th1 * (nu * th1 * env.two_inv_psi / gap + self._c)
            - reach * inv_r
        )
        return Acceleration(a, s, env.bound)

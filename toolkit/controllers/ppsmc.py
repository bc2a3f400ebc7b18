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

from dataclasses import dataclass

import numpy as np

from ..exceptions import InitialConditionError, InvalidGains, SimulationDiverged
from ..prescribed_performance import performance_envelope
from .controller import Controller, check_switching, gain_vector, per_joint


@dataclass(frozen=True)
class PPSMCGains:
    """Gains of :class:`PPSMC`; defaults are the paper's Table 2.

    Attributes:
        psi0: Envelope at t = 0, ψ0 > ψ∞ [rad].
        psi_inf: Envelope as t → ∞, ψ∞ > 0 [rad].
        delta: Bound scale, 0 < δ < 1; the error stays in ±δψ(t).
        mu: Envelope decay rate μ in [1/s].
        c: Surface slope in [1/s].
        k5: Proportional reaching gain in [1/s].
        k6: Switching gain in [1/s^2] (s is dimensionless per second).
        switching: Switching law: ``sign`` (paper), ``sat`` or ``tanh``.
        phi: Boundary-layer width of ``sat``/``tanh``, in units of s.
    """

    psi0: np.ndarray = 0.3
    psi_inf: np.ndarray = 0.002
    delta: np.ndarray = 0.8
    mu: np.ndarray = 10.0
    c: np.ndarray = 100.0
    k5: np.ndarray = 10.0
    k6: np.ndarray = 20.0
    switching: str = "sign"
    phi: np.ndarray = 0.05

    def __post_init__(self):
        """Validate: ψ0 > ψ∞ > 0, 0 < δ < 1, μ, c, k5, k6 positive."""
        check_switching(self, "PPSMCGains")
        for name in ("psi0", "psi_inf", "delta", "mu", "c", "k5", "k6"):
            object.__setattr__(
                self, name, gain_vector(getattr(self, name), "PPSMCGains", name)
            )
        if np.any(self.delta >= 1.0):
            raise InvalidGains(
                f"PPSMCGains.delta must satisfy 0 < delta < 1, got "
                f"{self.delta.tolist()}"
            )
        psi0, psi_inf = np.broadcast_arrays(self.psi0, self.psi_inf)
        if np.any(psi0 <= psi_inf):
            raise InvalidGains(
                "PPSMCGains needs psi0 > psi_inf, got psi0 = "
                f"{self.psi0.tolist()}, psi_inf = {self.psi_inf.tolist()}"
            )


class PPSMC(Controller):
    """Prescribed performance sliding mode controller.

    The law is evaluated in a fused form (fewer array operations than
    composing :mod:`toolkit.prescribed_performance`; the tests check both
    agree). Terms that depend on time only are tabulated by :meth:`prepare`
    for the simulator's control instants; other times compute them directly.
    """

    name = "ppsmc"

    def _bind(self, nv: int) -> None:
        g = self.gains
        for name in ("psi0", "psi_inf", "delta", "mu", "c", "k5", "k6"):
            value = per_joint(getattr(g, name), nv, "PPSMCGains", name)
            setattr(self, "_" + name, value)
        self._delta_sq = self._delta * self._delta
        self._inv_delta = 1.0 / self._delta
        self._table: dict[float, tuple[np.ndarray, ...]] = {}

    def _time_terms(self, t) -> tuple[np.ndarray, ...]:
        """δψ, 1/ψ, ψ/δ, ψ̇/ψ, ψ̈/ψ - 2(ψ̇/ψ)², 2ψ̇/ψ and 2/ψ at time(s) t."""
        env = performance_envelope(t, self._psi0, self._psi_inf, self._mu)
        inv_psi = 1.0 / env.psi
        rate = env.dpsi * inv_psi
        return (
            self._delta * env.psi,
            inv_psi,
            env.psi * self._inv_delta,
            rate,
            env.ddpsi * inv_psi - 2.0 * rate * rate,
            2.0 * rate,
            2.0 * inv_psi,
        )

    def prepare(self, times: np.ndarray) -> None:
        """Tabulate the time-only terms at the given instants [s]."""
        times = np.asarray(times, dtype=float)
        columns = self._time_terms(times[:, None])  # each (N, nv)
        self._table = {
            t: tuple(c[k] for c in columns) for k, t in enumerate(times.tolist())
        }

    def bound(self, t: float) -> np.ndarray:
        """Error bound δψ(t) per joint, shape (nv,)."""
        return self._time_terms(t)[0]

    def check_initial_state(self, e0: np.ndarray, de0: np.ndarray) -> None:
        """Require |e_i(0)| < δψ0 for every joint (eq. 48 at t = 0).

        Raises:
            InitialConditionError: naming the joint and a ψ0 that works.
        """
        limit = self._delta * self._psi0
        bad = np.flatnonzero(np.abs(e0) >= limit)
        if bad.size:
            i = int(bad[0])
            need = float(np.max(np.abs(e0) / self._delta))
            raise InitialConditionError(
                f"PPSMC initial error of joint q{i + 1} is {e0[i]:+.4f} rad, "
                f"outside the bound ±delta*psi0 = ±{limit[i]:.4f} rad; "
                f"use psi0 above {need:.4f} (e.g. --set ppsmc.psi0="
                f"{1.25 * need:.3g})"
            )

    def acceleration(self, t, e, de, a_d):
        r"""Commanded acceleration of eqs. (61)-(62), s of eq. (55).

        With ρ = ψ̇/ψ, g = δ² - ν² and 1/r = ψ g / δ, eqs. (61)-(62) with the
        corrected ϑ2 and ṙ reduce to

        .. math:: \ddot q^* = \ddot q_d + e(\ddot\psi/\psi - 2\rho^2)
            + 2\rho\dot e - \vartheta_1 (2\nu\vartheta_1/(\psi g) + c)
            - (k_5 s + k_6 \mathrm{sign}(s)) / r

        Raises:
            SimulationDiverged: if some |e_i| >= δψ(t), where z is undefined.
        """
        terms = self._table.get(t)
        if terms is None:
            terms = self._time_terms(t)
        bound, inv_psi, psi_delta, rate, curv, two_rate, two_inv_psi = terms
        nu = e * inv_psi
        gap = self._delta_sq - nu * nu  # δ² - ν², > 0 inside the bound
        if min(gap.tolist()) <= 0.0:
            i = int(np.argmin(gap))
            raise SimulationDiverged(
                t,
                i,
                f"PPSMC error {e[i]:+.3e} rad left its bound ±{bound[i]:.3e} rad",
            )
        th1 = de - e * rate
        inv_r = psi_delta * gap
        s = th1 / inv_r + self._c * np.arctanh(nu * self._inv_delta)
        reach = self._k5 * s + self._k6 * self.switching(s)
        a = (
            a_d
            + e * curv
            + two_rate * de
            - th1 * (nu * th1 * two_inv_psi / gap + self._c)
            - reach * inv_r
        )
        return a, s, bound

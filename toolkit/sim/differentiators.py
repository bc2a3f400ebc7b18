r"""Velocity from measured positions: Levant's differentiator and a filtered FD.

Both are small objects a loop calls once per sample: ``reset(q0)``, then
``update(q) -> v_hat`` at every period ``dt``. They work on any array shape,
one arm (nv,) or a batch (B, nv), element by element.

:class:`LevantDifferentiator` is the robust exact (sliding-mode)
differentiator of order n = 1 or 2 in its recursive homogeneous form
(Levant 2003, eq. 6), for a signal f whose (n+1)-th derivative is bounded by
the Lipschitz constant L:

.. math::

    v_0 = -λ_n L^{1/(n+1)} ⌊z_0 - f⌉^{n/(n+1)} + z_1, \quad
    v_i = -λ_{n-i} L^{1/(n+1-i)} ⌊z_i - v_{i-1}⌉^{(n-i)/(n+1-i)} + z_{i+1},
    \quad v_n = -λ_0 L \operatorname{sign}(z_n - v_{n-1}),

with ⌊x⌉^p = |x|^p sign(x) and the standard gains λ = (1.1, 1.5, 2.0). It is
discretised at the sample period τ = dt with the Taylor terms that keep it
exact on polynomials (Livne & Levant 2014): z_i ← z_i + τ v_i +
Σ_{j≥2} τ^j / j! z_{i+j}. After a finite-time transient, with exact samples
its errors are |z_i - f^{(i)}| <= μ_i L τ^{n+1-i}, and with noise of size
ε they are O(L^{i/(n+1)} ε^{(n+1-i)/(n+1)}). The velocity estimate it
returns is v_0, the derivative of z_0 corrected by the current sample.

:class:`FilteredDifference` is the backward difference (q_k - q_k-1) / τ
through a first-order low-pass of cutoff f_c, discretised exactly for a
held input: v ← v + α (Δq/τ - v), α = 1 - exp(-2π f_c τ). It is exact on
ramps after the filter settles and lags a signal of frequency f by about
atan(f / f_c).
"""

from __future__ import annotations

import math

import numpy as np
import numpy.typing as npt

from ..exceptions import DimensionMismatch, InvalidParameter

#: Levant's standard gains λ_0, λ_1, λ_2 of the recursive form.
LEVANT_GAINS = (1.1, 1.5, 2.0)


def _positive(owner: str, name: str, value: npt.ArrayLike) -> np.ndarray:
    array = np.array(value, dtype=float)
    if array.size == 0 or not (np.isfinite(array).all() and (array > 0).all()):
        raise InvalidParameter(
            f"{owner}.{name} must be finite and > 0, got {np.asarray(value).tolist()}"
        )
    array.setflags(write=False)
    return array


def _signed_power(x: np.ndarray, p: float) -> np.ndarray:
    """⌊x⌉^p = |x|^p sign(x), elementwise."""
    return np.copysign(np.abs(x) ** p, x)


class LevantDifferentiator:
    """Levant's robust exact differentiator of order 1 or 2 (module docstring).

    Args:
        dt: Sample period τ [s], > 0.
        lipschitz: L, bound of |f^(n+1)| [rad/s^(n+1)], > 0; a scalar or an
            array broadcast against the samples (one per joint, shape (nv,)).
        order: n, 1 (velocity) or 2 (velocity and acceleration).
        gains: λ_0 .. λ_n, > 0; default :data:`LEVANT_GAINS`.

    Raises:
        InvalidParameter: a setting out of range, naming it.
    """

    def __init__(
        self,
        dt: float,
        lipschitz: npt.ArrayLike,
        order: int = 2,
        gains: tuple[float, ...] | None = None,
    ):
        """Validate the settings; the state is set by :meth:`reset`."""
        owner = type(self).__name__
        self.dt = float(_positive(owner, "dt", dt))
        self.lipschitz = _positive(owner, "lipschitz", lipschitz)
        if isinstance(order, bool) or order not in (1, 2):
            raise InvalidParameter(f"{owner}.order must be 1 or 2, got {order!r}")
        self.order = int(order)
        lam = LEVANT_GAINS[: order + 1] if gains is None else gains
        lam_array = _positive(owner, "gains", lam)
        if lam_array.shape != (order + 1,):
            raise InvalidParameter(
                f"{owner}.gains must be {order + 1} numbers (λ_0 .. λ_{order}), "
                f"got {np.asarray(lam).tolist()}"
            )
        self.gains = tuple(float(x) for x in lam_array)
        n, L = self.order, self.lipschitz
        # k_i of v_i: λ_{n-i} L^{1/(n+1-i)}, and the powers (n-i)/(n+1-i).
        self._k = [self.gains[n - i] * L ** (1.0 / (n + 1 - i)) for i in range(n + 1)]
        self._p = [(n - i) / (n + 1 - i) for i in range(n)]
        self._z: np.ndarray | None = None

    def reset(self, q0: npt.ArrayLike, v0: npt.ArrayLike | None = None) -> None:
        """Start from the sample q0 (any shape), with velocity v0 (default 0)."""
        q0 = np.array(q0, dtype=float)
        z = np.zeros((self.order + 1, *q0.shape))
        z[0] = q0
        if v0 is not None:
            z[1] = v0
        self._z = z

    @property
    def estimates(self) -> np.ndarray:
        """(z_0, .., z_n): position, velocity[, acceleration] now, (n+1, ...)."""
        if self._z is None:
            raise InvalidParameter("call reset(q0) before update or estimates")
        return self._z.copy()

    def update(self, q: npt.ArrayLike) -> np.ndarray:
        """Take the sample q (the shape of q0); return the velocity estimate v_0.

        Raises:
            InvalidParameter: before :meth:`reset`.
            DimensionMismatch: q not of the shape given to :meth:`reset`.
        """
        z = self._z
        if z is None:
            raise InvalidParameter("call reset(q0) before update or estimates")
        q = np.asarray(q, dtype=float)
        if q.shape != z.shape[1:]:
            raise DimensionMismatch(
                f"{type(self).__name__}.update: q has shape {q.shape}, the state "
                f"{z.shape[1:]} (from reset)"
            )
        k, p, tau = self._k, self._p, self.dt
        v0 = z[1] - k[0] * _signed_power(z[0] - q, p[0])
        if self.order == 1:
            v1 = -k[1] * np.sign(z[1] - v0)
            z[0] += tau * v0
            z[1] += tau * v1
            return v0
        v1 = z[2] - k[1] * _signed_power(z[1] - v0, p[1])
        v2 = -k[2] * np.sign(z[2] - v1)
        z[0] += tau * v0 + (tau * tau / 2.0) * z[2]
        z[1] += tau * v1
        z[2] += tau * v2
        return v0


class FilteredDifference:
    """Backward difference through a first-order low-pass (module docstring).

    Args:
        dt: Sample period τ [s], > 0.
        cutoff: f_c, the low-pass cutoff [Hz], > 0 (scalar or per joint).

    Raises:
        InvalidParameter: a setting out of range, naming it.
    """

    def __init__(self, dt: float, cutoff: npt.ArrayLike):
        """Validate; the state is set by :meth:`reset`."""
        owner = type(self).__name__
        self.dt = float(_positive(owner, "dt", dt))
        self.cutoff = _positive(owner, "cutoff", cutoff)
        self.alpha = 1.0 - np.exp(-2.0 * math.pi * self.cutoff * self.dt)
        self._q: np.ndarray | None = None
        self._v: np.ndarray | None = None

    def reset(self, q0: npt.ArrayLike, v0: npt.ArrayLike | None = None) -> None:
        """Start from the sample q0 (any shape), with velocity v0 (default 0)."""
        self._q = np.array(q0, dtype=float)
        self._v = np.zeros_like(self._q) if v0 is None else np.array(v0, dtype=float)

    def update(self, q: npt.ArrayLike) -> np.ndarray:
        """Take the sample q (the shape of q0); return the velocity estimate.

        Raises:
            InvalidParameter: before :meth:`reset`.
            DimensionMismatch: q not of the shape given to :meth:`reset`.
        """
        if self._q is None or self._v is None:
            raise InvalidParameter("call reset(q0) before update")
        q = np.asarray(q, dtype=float)
        if q.shape != self._q.shape:
            raise DimensionMismatch(
                f"{type(self).__name__}.update: q has shape {q.shape}, the state "
                f"{self._q.shape} (from reset)"
            )
        raw = (q - self._q) / self.dt
        self._v = self._v + self.alpha * (raw - self._v)
        self._q = q.copy()
        return self._v.copy()

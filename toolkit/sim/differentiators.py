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


def _numbers(owner: str, name: str, value: object) -> np.ndarray:
    """``value`` as a float array; text, None or booleans are refused."""
    try:
        array = np.array(value, dtype=float)
        kind = np.asarray(value).dtype.kind
    except (TypeError, ValueError):
        kind = "O"
    if kind not in "iuf":
        raise InvalidParameter(f"{owner}.{name} must be numbers, got {value!r}")
    return array


def _positive(owner: str, name: str, value: npt.ArrayLike) -> np.ndarray:
    array = _numbers(owner, name, value)
    if array.size == 0 or not (np.isfinite(array).all() and (array > 0).all()):
        raise InvalidParameter(
            f"{owner}.{name} must be finite and > 0, got {np.asarray(value).tolist()}"
        )
    array.setflags(write=False)
    return array


def _period(owner: str, dt: object) -> float:
    """The sample period: one finite number > 0 [s]."""
    array = _positive(owner, "dt", dt)  # type: ignore[arg-type]
    if array.ndim != 0:
        raise InvalidParameter(f"{owner}.dt must be one period [s], got {dt!r}")
    return float(array)


def _start(
    owner: str,
    parameters: tuple[tuple[str, np.ndarray], ...],
    q0: npt.ArrayLike,
    v0: npt.ArrayLike | None,
) -> tuple[np.ndarray, np.ndarray]:
    """The checked start (q0, v0) of :meth:`reset`, float arrays of one shape.

    Raises:
        InvalidParameter: q0 or v0 not finite numbers.
        DimensionMismatch: v0 of another shape than q0, or a setting (one
            per joint) that does not broadcast to q0's shape.
    """
    q = _numbers(owner, "reset: q0", q0).copy()
    v = np.zeros_like(q) if v0 is None else _numbers(owner, "reset: v0", v0).copy()
    for name, value in (("q0", q), ("v0", v)):
        if not np.isfinite(value).all():
            raise InvalidParameter(
                f"{owner}.reset: {name} must be finite, got {value.tolist()}"
            )
    if v.shape != q.shape:
        raise DimensionMismatch(
            f"{owner}.reset: v0 has shape {v.shape}, q0 {q.shape}; give them one shape"
        )
    for name, value in parameters:
        try:
            fits = np.broadcast_shapes(value.shape, q.shape) == q.shape
        except ValueError:
            fits = False
        if not fits:
            raise DimensionMismatch(
                f"{owner}.{name} has shape {value.shape}, which does not fit "
                f"samples of shape {q.shape} (give a scalar or one per joint)"
            )
    return q, v


def _sample(owner: str, q: npt.ArrayLike, shape: tuple[int, ...]) -> np.ndarray:
    """The checked sample of :meth:`update`: finite numbers of the state's shape.

    Raises:
        InvalidParameter: q not numbers, or not finite (the state is kept).
        DimensionMismatch: q not of the shape given to ``reset``.
    """
    try:
        sample = np.asarray(q, dtype=float)
    except (TypeError, ValueError):
        raise InvalidParameter(
            f"{owner}.update: q must be numbers, got {q!r}"
        ) from None
    if sample.shape != shape:
        raise DimensionMismatch(
            f"{owner}.update: q has shape {sample.shape}, the state {shape} "
            "(from reset)"
        )
    if not np.isfinite(sample).all():
        raise InvalidParameter(
            f"{owner}.update: q must be finite, got {sample.tolist()} (the "
            "estimate is kept; feed finite samples)"
        )
    return sample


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
        self.dt = _period(owner, dt)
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
        """Start from the sample q0 (any shape), with velocity v0 (default 0).

        Raises:
            InvalidParameter: q0 or v0 not finite numbers.
            DimensionMismatch: v0 not of q0's shape, or L not broadcast to it.
        """
        owner = type(self).__name__
        q, v = _start(owner, (("lipschitz", self.lipschitz),), q0, v0)
        z = np.zeros((self.order + 1, *q.shape))
        z[0] = q
        z[1] = v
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
            InvalidParameter: before :meth:`reset`, or q not finite numbers
                (the state is kept as it was).
            DimensionMismatch: q not of the shape given to :meth:`reset`.
        """
        z = self._z
        if z is None:
            raise InvalidParameter("call reset(q0) before update or estimates")
        q = _sample(type(self).__name__, q, z.shape[1:])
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
        self.dt = _period(owner, dt)
        self.cutoff = _positive(owner, "cutoff", cutoff)
        self.alpha = 1.0 - np.exp(-2.0 * math.pi * self.cutoff * self.dt)
        self._q: np.ndarray | None = None
        self._v: np.ndarray | None = None

    def reset(self, q0: npt.ArrayLike, v0: npt.ArrayLike | None = None) -> None:
        """Start from the sample q0 (any shape), with velocity v0 (default 0).

        Raises:
            InvalidParameter: q0 or v0 not finite numbers.
            DimensionMismatch: v0 not of q0's shape, or f_c not broadcast to it.
        """
        owner = type(self).__name__
        self._q, self._v = _start(owner, (("cutoff", self.cutoff),), q0, v0)

    def update(self, q: npt.ArrayLike) -> np.ndarray:
        """Take the sample q (the shape of q0); return the velocity estimate.

        Raises:
            InvalidParameter: before :meth:`reset`, or q not finite numbers
                (the state is kept as it was).
            DimensionMismatch: q not of the shape given to :meth:`reset`.
        """
        if self._q is None or self._v is None:
            raise InvalidParameter("call reset(q0) before update")
        q = _sample(type(self).__name__, q, self._q.shape)
        raw = (q - self._q) / self.dt
        self._v = self._v + self.alpha * (raw - self._v)
        self._q = q.copy()
        return self._v.copy()

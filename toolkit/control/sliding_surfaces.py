r"""Pure functions for sliding surfaces and switching laws (element-wise).

All arrays have shape (nv,) unless stated; gains broadcast against them.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

#: A switching law maps the sliding variable s to a bounded vector.
SwitchingFunction = Callable[[np.ndarray], np.ndarray]

#: The paper's switching law, sign(s).
sign: SwitchingFunction = np.sign

#: Names of the switching laws :func:`switching_function` builds.
SWITCHING_LAWS = ("sign", "sat", "tanh")


def switching_function(kind: str = "sign", phi=0.05) -> SwitchingFunction:
    r"""Switching law by name: ``sign``, ``sat`` (sat(s/φ)) or ``tanh`` (tanh(s/φ)).

    The boundary layers trade a residual error of order φ (in units of s)
    for a continuous control. ``phi`` may be a scalar or per joint.
    """
    if kind == "sign":
        return sign
    inv_phi = 1.0 / np.asarray(phi, dtype=float)
    if kind == "sat":
        return lambda s: np.clip(s * inv_phi, -1.0, 1.0)
    if kind == "tanh":
        return lambda s: np.tanh(s * inv_phi)
    raise ValueError(f"unknown switching law {kind!r}")


def linear_surface(e: np.ndarray, de: np.ndarray, lam: np.ndarray) -> np.ndarray:
    r"""Linear sliding variable :math:`s = \dot e + \lambda e` (eq. 26)."""
    return de + lam * e


def odd_power(e: np.ndarray, exponent: float) -> np.ndarray:
    r"""Real odd power :math:`\mathrm{sign}(e)\,|e|^{p}`.

    For p = a/b with a, b odd this is the real root the paper writes as
    :math:`e^{a/b}`; unlike ``e ** p`` it is defined for negative e.
    """
    return np.sign(e) * np.abs(e) ** exponent


def odd_power_slope(e: np.ndarray, exponent: float, guard: float) -> np.ndarray:
    r"""Derivative of :func:`odd_power`, :math:`p\,\max(|e|, \epsilon)^{p-1}`.

    For p < 1 the exact slope :math:`p|e|^{p-1}` is infinite at e = 0. The
    guard ε (in the units of e) caps it at :math:`p\,\epsilon^{p-1}`.
    """
    return exponent * np.maximum(np.abs(e), guard) ** (exponent - 1.0)


def fast_terminal_surface(
    e: np.ndarray,
    de: np.ndarray,
    alpha: np.ndarray,
    beta: np.ndarray,
    exponent: float,
) -> np.ndarray:
    r"""Fast terminal sliding variable (eq. 36).

    .. math:: s = \dot e + \alpha e + \beta\,\mathrm{sign}(e)|e|^{a/b}
    """
    return de + alpha * e + beta * odd_power(e, exponent)


def fast_terminal_reaching_time(
    e0: np.ndarray, alpha: np.ndarray, beta: np.ndarray, exponent: float
) -> np.ndarray:
    r"""Time for e to reach 0 on s = 0 from e(0) = e0, in [s] (eq. 37, fixed).

    On the surface, :math:`\dot e = -\alpha e - \beta\,\mathrm{sign}(e)
    |e|^{p}` with p = a/b reaches zero at

    .. math:: t_s = \frac{1}{\alpha (1 - p)}
        \ln\frac{\alpha |e_0|^{1 - p} + \beta}{\beta}

    which is eq. (37) with the exponent sign corrected ((b - a)/b, not
    (a - b)/b).
    """
    e0 = np.abs(np.asarray(e0, dtype=float))
    return np.log((alpha * e0 ** (1.0 - exponent) + beta) / beta) / (
        alpha * (1.0 - exponent)
    )

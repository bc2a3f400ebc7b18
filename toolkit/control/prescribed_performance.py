r"""Pure functions of prescribed performance control (paper §3.3.1, fixed).

The tracking error e of each joint is kept inside :math:`\pm\delta\psi(t)`
with the envelope :math:`\psi(t) = (\psi_0 - \psi_\infty) e^{-\mu t} +
\psi_\infty` (eq. 47). The transformed error is

.. math:: z = \tfrac12 \ln\frac{\nu + \delta}{\delta - \nu}
          = \operatorname{artanh}(\nu / \delta), \qquad \nu = e / \psi,

and its derivatives are :math:`\dot z = r\,\vartheta_1` and
:math:`\ddot z = \dot r\,\vartheta_1 + r\,(\ddot e + \vartheta_2)` with the
corrected :math:`\vartheta_2` and :math:`\dot r` below (see docs/errata.md).
All functions are element-wise over arrays of matching shapes.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np


class Envelope(NamedTuple):
    """Performance function and its time derivatives at one instant."""

    psi: np.ndarray
    """ψ(t), in the units of e."""
    dpsi: np.ndarray
    """ψ̇(t), per second."""
    ddpsi: np.ndarray
    """ψ̈(t), per second squared."""


def performance_envelope(t, psi0, psi_inf, mu) -> Envelope:
    r"""ψ, ψ̇, ψ̈ of :math:`\psi(t) = (\psi_0 - \psi_\infty)e^{-\mu t} + \psi_\infty`.

    Args:
        t: Time in [s] (scalar or array).
        psi0: Initial value ψ0.
        psi_inf: Final value ψ∞, with 0 < ψ∞ < ψ0.
        mu: Decay rate μ in [1/s].
    """
    decay = (psi0 - psi_inf) * np.exp(-mu * t)
    return Envelope(decay + psi_inf, -mu * decay, mu * mu * decay)


def transform_error(e, psi, delta):
    r"""Transformed error :math:`z = \operatorname{artanh}(e / (\delta\psi))`."""
    return np.arctanh(e / (delta * psi))


def transform_gain(e, psi, delta):
    r""":math:`r = \partial z/\partial e = \dfrac{\delta}{\psi(\delta^2 - \nu^2)}`.

    Equal to the paper's :math:`\frac{1}{2\psi}(\frac{1}{\nu+\delta} -
    \frac{1}{\nu-\delta})`.
    """
    nu = e / psi
    return delta / (psi * (delta * delta - nu * nu))


def theta1(e, de, psi, dpsi):
    r""":math:`\vartheta_1 = \dot e - e\dot\psi/\psi = \psi\,\dot\nu`."""
    return de - e * dpsi / psi


def theta2(e, de, psi, dpsi, ddpsi):
    r"""Corrected :math:`\vartheta_2 = \dot\vartheta_1 - \ddot e`.

    .. math:: \vartheta_2 = -\frac{\dot e\dot\psi}{\psi}
        - \frac{e\ddot\psi}{\psi} + \frac{e\dot\psi^2}{\psi^2}
    """
    return (-de * dpsi - e * ddpsi + e * dpsi * dpsi / psi) / psi


def transform_gain_rate(e, de, psi, dpsi, delta):
    r"""Corrected :math:`\dot r`, the time derivative of :func:`transform_gain`.

    .. math:: \dot r = r\left(-\frac{\dot\psi}{\psi}
        + \frac{2\nu\vartheta_1}{\psi(\delta^2 - \nu^2)}\right)
    """
    nu = e / psi
    gap = delta * delta - nu * nu
    r = delta / (psi * gap)
    return r * (-dpsi / psi + 2.0 * nu * theta1(e, de, psi, dpsi) / (psi * gap))


class EnvelopeTerms(NamedTuple):
    """Time-only terms of the fused PPSMC law at one instant (or a grid).

    Each has the shape of the gains broadcast against t: (nv,) at one
    instant, (N, nv) on a grid of N instants.
    """

    bound: np.ndarray
    """δψ, the error bound [rad]."""
    inv_psi: np.ndarray
    """1/ψ [1/rad]."""
    psi_over_delta: np.ndarray
    """ψ/δ [rad]."""
    rate: np.ndarray
    """ψ̇/ψ [1/s]."""
    curvature: np.ndarray
    """ψ̈/ψ - 2(ψ̇/ψ)² [1/s²]."""
    two_rate: np.ndarray
    """2ψ̇/ψ [1/s]."""
    two_inv_psi: np.ndarray
    """2/ψ [1/rad]."""


def envelope_terms(t, psi0, psi_inf, mu, delta) -> EnvelopeTerms:
    """The :class:`EnvelopeTerms` of the envelope (ψ0, ψ∞, μ) and bound δ at t [s]."""
    env = performance_envelope(t, psi0, psi_inf, mu)
    inv_psi = 1.0 / env.psi
    rate = env.dpsi * inv_psi
    return EnvelopeTerms(
        bound=delta * env.psi,
        inv_psi=inv_psi,
        psi_over_delta=env.psi / delta,
        rate=rate,
        curvature=env.ddpsi * inv_psi - 2.0 * rate * rate,
        two_rate=2.0 * rate,
        two_inv_psi=2.0 * inv_psi,
    )

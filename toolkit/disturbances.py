"""Additive joint-torque disturbances d(t) for M q̈ + C q̇ + G = τ + d.

A disturbance is any callable ``d(t) -> (nv,)`` in [N m]. This module builds
the common ones: sums of sinusoids with offsets, steps, and the ``paper``
disturbance (the paper's Figure 10 is missing from its text, so the built-in
choice is ours: d1 = 2 sin(πt) + 1 N m, d2 = sin(πt) N m on the 2-DoF arm).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from .exceptions import InvalidParameter

Disturbance = Callable[[float], np.ndarray]


@dataclass(frozen=True)
class Sinusoid:
    """d_i(t) = offset_i + amplitude_i sin(2π frequency_i t + phase_i).

    Attributes:
        amplitude: [N m], shape (nv,).
        frequency: [Hz], shape (nv,).
        phase: [rad], shape (nv,).
        offset: [N m], shape (nv,).
    """

    amplitude: np.ndarray
    frequency: np.ndarray
    phase: np.ndarray
    offset: np.ndarray

    def __call__(self, t: float) -> np.ndarray:
        """Disturbance torque at time t [s]."""
        return self.offset + self.amplitude * np.sin(
            2.0 * math.pi * self.frequency * t + self.phase
        )


@dataclass(frozen=True)
class Step:
    """d(t) = value for t >= time, else 0 (value in [N m], shape (nv,))."""

    time: float
    value: np.ndarray

    def __call__(self, t: float) -> np.ndarray:
        """Disturbance torque at time t [s]."""
        return self.value if t >= self.time else np.zeros_like(self.value)


@dataclass(frozen=True)
class Sum:
    """The sum of several disturbances."""

    parts: tuple[Disturbance, ...]

    def __call__(self, t: float) -> np.ndarray:
        """Disturbance torque at time t [s]."""
        total = self.parts[0](t)
        for part in self.parts[1:]:
            total = total + part(t)
        return total


def paper_disturbance(scale: Sequence[float] | None = None, nv: int = 2) -> Sinusoid:
    """Our choice for the paper's §4.2 disturbance, scaled per joint.

    Joint 1 gets 2 sin(πt) + 1 N m and every other joint sin(πt) N m (the
    2-DoF arm: d1 = 2 sin(πt) + 1, d2 = sin(πt)), each times ``scale[i]``.
    """
    scale = np.ones(nv) if scale is None else np.asarray(scale, dtype=float)
    amplitude = np.where(np.arange(nv) == 0, 2.0, 1.0) * scale
    offset = np.where(np.arange(nv) == 0, 1.0, 0.0) * scale
    return Sinusoid(amplitude, np.full(nv, 0.5), np.zeros(nv), offset)


def paper_scale(model, q0, reference_model=None, reference_q0=None) -> np.ndarray:
    """Per-joint scale giving another arm the paper arm's acceleration disturbance.

    s_i = M_ii(q0) / M_jj of the paper arm at its q0 (j = 1 for i = 1, else
    j = 2), so d_i / M_ii matches the 2-DoF case. Ones for the paper arm.
    """
    if reference_model is None:
        return np.ones(model.nv)
    diag = np.diag(model.mass_matrix(q0))
    ref = np.diag(reference_model.mass_matrix(reference_q0))
    return diag / np.where(np.arange(model.nv) == 0, ref[0], ref[1])


def parse_disturbance(spec: str, nv: int, scale=None) -> Disturbance | None:
    """Disturbance from a command-line spec.

    ``none``; ``paper``; ``sin:A1,A2/F1,F2[/OFF1,OFF2]`` (amplitudes [N m],
    frequencies [Hz], offsets [N m]); ``step:T/V1,V2`` (time [s], values
    [N m]); several joined by ``+``. One value applies to every joint.

    Raises:
        InvalidParameter: naming the spec and the expected form.
    """
    spec = spec.strip()
    if spec in ("", "none"):
        return None
    if spec == "paper":
        return paper_disturbance(scale, nv)
    parts = []
    for term in spec.split("+"):
        kind, _, body = term.partition(":")
        try:
            fields = [
                np.array([float(x) for x in f.split(",")]) for f in body.split("/")
            ]
            fields = [
                np.broadcast_to(f, (nv,)).astype(float) if f.size in (1, nv) else None
                for f in fields
            ]
            if any(f is None for f in fields):
                raise ValueError
            if kind == "sin" and len(fields) in (2, 3):
                offset = fields[2] if len(fields) == 3 else np.zeros(nv)
                parts.append(Sinusoid(fields[0], fields[1], np.zeros(nv), offset))
            elif kind == "step" and len(fields) == 2:
                parts.append(Step(float(fields[0][0]), fields[1]))
            else:
                raise ValueError
        except ValueError:
            raise InvalidParameter(
                f"bad disturbance '{term}': use none, paper, sin:A/F[/OFFSET] or "
                f"step:TIME/VALUE with 1 or {nv} comma-separated values, joined by +"
            ) from None
    return parts[0] if len(parts) == 1 else Sum(tuple(parts))

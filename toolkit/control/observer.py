r"""A disturbance observer for any law: its estimate d̂ is fed forward.

Every law here commands an acceleration a* and turns it into torque with the
nominal model, so on the plant the error obeys ë = a* - q̈_d + δ, with δ the
lumped disturbance in acceleration units (M⁻¹ times a torque disturbance,
plus the model mismatch). The nonlinear disturbance observer of Chen,
Ballance, Gawthrop & O'Reilly ("A nonlinear disturbance observer for robotic
manipulators", IEEE TIE 47(4), 2000), with p(ė) = L ė, is

.. math::
    \hat\delta = z + L\dot e, \qquad \dot z = -L\,(a^* - \ddot q_d + \hat\delta),

so :math:`\dot{\hat\delta} = L(\delta - \hat\delta)`: the estimate of a
constant δ converges as e^{-Lt}, time constant 1/L (``observer_gain`` L in
[1/s]), independently of the law. The observed law commands
a* = a*_law - δ̂, so the switching gain only has to cover δ - δ̂. "A
constant disturbance" means a constant δ in joint acceleration [rad/s²]; a
constant torque d gives δ = M⁻¹(q) d, which varies with q.

Zero-order hold: z is part of the law's state, advanced once per period by
z_{k+1} = z_k - Ts L (a*_k - q̈_d,k + δ̂_k), which makes the discrete estimate
the first-order filter δ̂_{k+1} = δ̂_k + L Ts (δ̄_k - δ̂_k) of the period's
mean δ̄_k, pole 1 - L Ts. What is required: 0 < L Ts < 2 (|pole| < 1; closed
loops at L Ts = 1.5 and 1.9 converge, 2.1 diverges). What the toolkit
enforces: L Ts < 1, a pole in [0, 1), so the estimate approaches δ without
alternating; for 1 < L Ts < 2 the pole is negative and δ̂ - δ changes sign
every period, a Nyquist-rate oscillation fed straight into the torque.
:meth:`~_Observed.check_sampling` refuses L Ts >= 1, and every loop calls
it before its first step (:func:`~toolkit.sim.simulate`,
:func:`~toolkit.sim.simulate_batch`, hence ``toolkit.run``, and
:func:`~toolkit.realtime.run_loop`).

:func:`with_observer` turns any controller class into its observed version
(``smc`` -> ``smc+dob``), whose gains are the law's plus ``observer_gain``.
"""

from __future__ import annotations

import functools
from collections import namedtuple
from dataclasses import dataclass, field, fields
from typing import Any

import numpy as np

from ..exceptions import InvalidParameter
from .controller import Acceleration, Controller, Held
from .gains import Gains

#: Suffix of an observed law's name.
SUFFIX = "+dob"

#: Default observer gain L [1/s] (time constant 50 ms).
DEFAULT_GAIN = 20.0


def estimate(z: np.ndarray, de: np.ndarray, gain: np.ndarray) -> np.ndarray:
    """δ̂ = z + L ė [rad/s^2] from the observer state and the velocity error."""
    return z + gain * de


@functools.cache
def with_observer(cls: type[Controller]) -> type[Controller]:
    """The law ``cls`` with the disturbance observer fed forward.

    The class is named ``cls.name + "+dob"``; its gains class adds
    ``observer_gain`` (L [1/s], keyword, default :data:`DEFAULT_GAIN`) to the
    law's; its state is the law's fields plus ``dob_z`` (δ̂ = dob_z + L ė).
    The same class is returned for the same law.

    Raises:
        InvalidParameter: not a Controller subclass, or already observed.
    """
    if not (isinstance(cls, type) and issubclass(cls, Controller)):
        raise InvalidParameter(f"with_observer takes a Controller class, got {cls!r}")
    if cls.name.endswith(SUFFIX):
        raise InvalidParameter(f"{cls.name} already has a disturbance observer")
    gains_type: type[Gains] = dataclass(frozen=True, eq=False)(
        type(
            cls.gains_type.__name__.removesuffix("Gains") + "DOBGains",
            (cls.gains_type,),
            {
                "__annotations__": {"observer_gain": "npt.ArrayLike"},
                "__module__": __name__,
                "__doc__": f"{cls.gains_type.__name__} plus the observer gain "
                "observer_gain L [1/s].",
                "observer_gain": field(
                    default=DEFAULT_GAIN,
                    kw_only=True,
                    metadata={"kind": "positive", "unit": "1/s"},
                ),
            },
        )
    )
    inner_fields = () if cls.state_type is None else tuple(cls.state_type._fields)
    state_type = namedtuple(  # type: ignore[misc]  # noqa: PYI024
        f"{cls.__name__}DOBState", (*inner_fields, "dob_z")
    )
    info = cls.description()
    return type(
        f"{cls.__name__}DOB",
        (_Observed, cls),
        {
            "name": cls.name + SUFFIX,
            "gains_type": gains_type,
            "info": type(info)(
                label=info.label + "+DOB",
                color=info.color,
                surface=info.surface,
                surface_unit=info.surface_unit,
                prescribed=info.prescribed,
                drawn_last=False,
            ),
            "stateful": True,
            "state_type": state_type,
            "law": cls,
            "__module__": __name__,
        },
    )


class _Observed(Controller):
    """Mixin of :func:`with_observer`: the law, then -δ̂ fed forward."""

    #: The law without the observer.
    law: type[Controller]

    def _bind(self, nv: int) -> None:
        self.law._bind(self, nv)
        self._observer_gain = self._joint("observer_gain")

    @property
    def observer_gain(self) -> np.ndarray:
        """The observer's gain L [1/s] per joint, shape (nv,) (or (B, nv))."""
        return self._observer_gain

    def check_sampling(self, dt: float) -> None:
        """Raise unless L Ts < 1 (the discrete observer's pole in [0, 1)).

        Stability needs only L Ts < 2; below 1 the estimate also does not
        alternate in sign every period (module docstring).

        Raises:
            InvalidParameter: naming the largest L that works.
        """
        super().check_sampling(dt)
        worst = float(np.max(self._observer_gain)) * dt
        if not worst < 1.0:
            raise InvalidParameter(
                f"observer gain L = {float(np.max(self._observer_gain)):g} 1/s is too "
                f"high for Ts = {dt:g} s (L Ts = {worst:g} >= 1: the estimate would "
                f"alternate each period, or diverge from 2); use L < {1 / dt:g}"
            )

    def initial_state(self, e, de) -> Any:
        """The law's state and z = -L ė (δ̂ = 0)."""
        inner = self.law.initial_state(self, e, de)
        fields = () if inner is None else tuple(inner)
        return self.state_type(*fields, -self._observer_gain * de)

    def next_state(self, state: Any, held: Held, dt: float) -> Any:
        """Return the law's next state and z - Ts L (a - q̈_d + δ̂).

        a is the acceleration the torque gave on the model: a*, or
        a* + Δ (:attr:`~toolkit.control.controller.Held.shortfall`) where a
        limit clipped it, so δ̂ estimates δ, not the limit's shortfall.
        """
        d_hat = estimate(state.dob_z, held.de, self._observer_gain)
        a = held.a if held.shortfall is None else held.a + held.shortfall
        z = state.dob_z - dt * self._observer_gain * (a - held.a_d + d_hat)
        inner = self.law.next_state(self, state, held, dt)
        fields = () if self.law.state_type is None else tuple(inner)
        return self.state_type(*fields, z)

    def acceleration(self, t, e, de, a_d, terms=None) -> Acceleration:
        """The law's acceleration minus δ̂."""
        a, s, bound = self.law.acceleration(self, t, e, de, a_d, terms)
        return Acceleration(
            a - estimate(self.state.dob_z, de, self._observer_gain), s, bound
        )


def observed_gains(
    cls: type[Controller],
    gains: Gains | None = None,
    observer_gain: float = DEFAULT_GAIN,
) -> Gains:
    """Gains of ``with_observer(cls)``.

    The law's ``gains`` (default: its defaults) plus ``observer_gain`` L [1/s].
    """
    gains = cls.gains_type() if gains is None else gains
    values = {f.name: getattr(gains, f.name) for f in fields(gains)}
    observed = with_observer(cls).gains_type
    return observed(**values, observer_gain=observer_gain)  # type: ignore[call-arg]

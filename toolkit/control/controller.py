r"""The controller contract: every law is a commanded acceleration plus ``rnea``.

Every controller here computes a commanded joint acceleration a* from the
tracking error and turns it into torque with the model's inverse dynamics,
:math:`\tau = M(q) a^* + C(q, \dot q)\dot q + G(q)` (one ``rnea`` call, equal
to ``crba(q) @ a* + nonLinearEffects(q, v)``). The paper's laws (eqs. 35, 44,
61-62) all have this form, with g(x) = M⁻¹ and f(x) = -M⁻¹ (C q̇ + G).

Contract of :meth:`Controller.compute`:

- The clock: ``t`` is the loop's time in [s]. :meth:`Controller.start`
  (``t0``, default 0) sets the law's time origin, so a law with a
  time-varying part (PPSMC's envelope ψ) evaluates ψ(t - t0): ψ(t0) = ψ0.
  Everything else a caller sees is on the loop's clock: ``PPSMC.bound(t)``,
  :meth:`Controller.precompute` (its entry k is for the loop's t_k) and the
  time of a :class:`~toolkit.exceptions.BoundViolation`. ``compute`` at a
  time before ``t0`` raises :class:`~toolkit.exceptions.InvalidParameter`
  (the law is not defined there). :func:`~toolkit.sim.simulate` (and so
  ``toolkit.run``) starts the clock itself at the reference's first instant,
  so a controller restarted elsewhere is restarted again there.
- Arrays: ``q``, ``q_d`` shape (nq,); ``v``, ``v_d``, ``a_d`` shape (nv,);
  lists are accepted and converted. ``compute`` checks the shapes, that t,
  ``q`` and ``v`` are finite and that t >= t0, raising
  :class:`~toolkit.exceptions.DimensionMismatch` or
  :class:`~toolkit.exceptions.InvalidParameter` naming the argument.
  :meth:`Controller.compute_unchecked` is the same law without these checks,
  for a loop whose states are already checked (the simulator's; a batched
  controller, :meth:`Controller.batched`, skips them too). The pair is
  spelled as a plant's ``step`` / ``step_unchecked``; ``advance`` is only the
  law's state update (below). ``evaluate``, the unchecked call's old name,
  still works for one release (a DeprecationWarning).
- It returns :class:`ControlOutput` (torque, sliding variable, bound) and
  changes no state (a stateful law's first call after :meth:`start` only
  creates it): the same inputs and :attr:`Controller.state` give the same
  torque.
- It raises :class:`~toolkit.exceptions.BoundViolation` when the law is
  undefined at the given error (PPSMC's error outside ±δψ(t)).

A law also describes itself, at class level, so that figures, the viewer and
the experiment never switch on its name: :attr:`Controller.name`, ``info``
and the classmethods it inherits from
:class:`~toolkit.control.description.Presentation` (``description``,
``sliding_curve``, ``boundary_layer``, ``bound_fraction``,
``layer_condition``, ``sampled_layer_warning``; every one has a default).
The checks of the gains, the clock and the inputs are in
:mod:`toolkit.control.validation`.

State (laws with memory: super-twisting's w, an adaptive gain, ∫e, d̂):

- A law's state is a small :class:`~typing.NamedTuple` of arrays, shape
  (nv,) per field, or (B, nv) in a batch (one row per run). It is created
  by :meth:`Controller.initial_state` from the error at the first
  :meth:`compute` after :meth:`start` (ISMC needs e(t0) for s(t0) = 0);
  :meth:`start` (and :meth:`reset_state`) drop it. Stateless laws have
  none (:attr:`Controller.state` stays None).
- :meth:`compute` evaluates the law from :attr:`Controller.state` at t_k and
  does not change it, so it stays a function of its inputs plus that
  explicit state (calling it twice at one instant gives one torque).
- :meth:`advance` moves the state to t_k + Ts, once per control period,
  with :meth:`Controller.next_state` from the inputs of the last
  :meth:`compute` (:class:`Held`), held over the period as the torque is
  (zero-order hold). The closed loop (:func:`~toolkit.sim.simulate`) calls
  it after every compute, before the plant step, and logs
  :attr:`Controller.state` next to s.
- Saturation: a loop that limits the torque passes what the actuators gave,
  ``advance(dt, applied)`` (the simulator and
  :func:`~toolkit.realtime.run_loop` do), so a law that integrates can stop
  winding up: :attr:`Held.shortfall` is the acceleration the limit took
  away, M⁻¹(q)(τ_applied − τ), from the model's forward dynamics
  (:meth:`Controller.shortfall`).
  Keeping the update out of :meth:`compute` is what makes a loop that
  computes, checks and saturates before holding the torque advance the law
  exactly once, and a batch equal to its serial runs bit for bit.
"""

from __future__ import annotations

import abc
from collections.abc import Sequence
from typing import Any, ClassVar, Generic, NamedTuple, TypeVar

import numpy as np
import numpy.typing as npt

from ..exceptions import (
    BoundViolation,
    InvalidParameter,
    adopt_old_name,
    renamed_method,
)
from ..robot.model import PinocchioModel, RobotModel
from .description import BoundaryLayer as BoundaryLayer  # its home until now
from .description import Presentation
from .gains import Gains
from .sliding_surfaces import SwitchingFunction, sign, switching_function
from .validation import before_start, check_gains, checked_inputs, start_time


class Acceleration(NamedTuple):
    """What a control law gives before inverse dynamics."""

    a: np.ndarray
    """Commanded joint acceleration a* in [rad/s^2], shape (nv,)."""
    s: np.ndarray
    """Sliding variable, shape (nv,), in the law's unit
    (``description().surface_unit``: rad/s for SMC, FTSMC and CT, rad for
    NTSMC, 1/s for PPSMC and RobustPPSMC)."""
    bound: np.ndarray | None
    """Error bound δψ(t) per joint for prescribed performance, else None."""


class ControlOutput(NamedTuple):
    """What a controller returns at one control instant."""

    tau: np.ndarray
    """Joint torque in [N m], shape (nv,)."""
    s: np.ndarray
    """Sliding variable, shape (nv,), in the law's unit
    (``description().surface_unit``: rad/s for SMC, FTSMC and CT, rad for
    NTSMC, 1/s for PPSMC and RobustPPSMC)."""
    bound: np.ndarray | None
    """Error bound δψ(t) [rad] per joint for prescribed performance, else None."""


class Held(NamedTuple):
    """The inputs of the last :meth:`Controller.compute`, held over the period."""

    e: np.ndarray
    """Position error q - q_d [rad], shape (nv,) or (B, nv)."""
    de: np.ndarray
    """Velocity error v - v_d [rad/s], same shape."""
    s: np.ndarray
    """Sliding variable, same shape."""
    a: np.ndarray
    """Commanded acceleration a* [rad/s^2], same shape."""
    v: np.ndarray
    """Measured velocity v [rad/s], same shape."""
    a_d: np.ndarray
    """Desired acceleration [rad/s^2], same shape."""
    q: np.ndarray | None = None
    """Measured configuration [rad], shape (nq,) or (B, nq)."""
    tau: np.ndarray | None = None
    """The law's torque rnea(q, v, a*) [N m], shape (nv,) or (B, nv)."""
    shortfall: np.ndarray | None = None
    """The acceleration a limit took away over the period [rad/s^2],
    M⁻¹(q)(τ_applied − τ), shape of ``a`` (0 on an unclipped row of a
    batch); None when nothing was clipped (see :meth:`Controller.advance`)."""


G = TypeVar("G", bound=Gains)


class Controller(Presentation, abc.ABC, Generic[G]):
    """Joint-space tracking controller over a :class:`RobotModel`.

    Args:
        model: Model the controller uses (need not be the plant's).
        gains: Frozen gains of the concrete controller; default: its
            ``gains_type()`` (the paper's Table 2 where the paper has one).
        switching: Switching law applied to s; default: the one the gains
            name (``sign``, as the paper, unless ``switching``/``phi`` are set).

    Raises:
        InvalidGains: gains of the wrong type.
        DimensionMismatch: a per-joint gain of neither 1 nor nv values.
    """

    #: Short name used in tables and on the command line.
    name: ClassVar[str] = "controller"
    #: The gains class this controller takes.
    gains_type: ClassVar[type[Gains]] = Gains

    def __init__(
        self,
        model: RobotModel,
        gains: G | None = None,
        switching: SwitchingFunction | None = None,
    ):
        """Bind the gains to the model's dimension."""
        if gains is None:
            gains = self.gains_type()  # type: ignore[assignment]
        self._setup(model, [gains], switching, batched=False)  # type: ignore[list-item]

    @classmethod
    def batched(cls, model: PinocchioModel, gains: Sequence[G]) -> Controller[G]:
        """One controller that evaluates B runs at once, one gains per run.

        Its :meth:`compute` takes states of shape (B, nq) and (B, nv) and
        returns torques of shape (B, nv), through the same law as the serial
        controller (gains become (B, nv) arrays) and Pinocchio's batched
        ``rnea``. The model must be a vector space (no continuous joints).
        Where a run's law is undefined (PPSMC outside its bound) its row is
        NaN instead of an exception; :func:`~toolkit.sim.simulate_batch`
        reports it.

        Raises:
            InvalidParameter: no gains, a model that is not a vector space, or
                gains that differ in a field that cannot vary per joint
                (exponents, switching law).
        """
        from ..robot.batch import BatchDynamics

        if not gains:
            raise InvalidParameter("a batch needs the gains of at least one run")
        if not model.is_vector_space:
            raise InvalidParameter(
                "batched control needs a model whose configuration is a vector "
                "(no continuous or spherical joints); use the serial controller"
            )
        controller = cls.__new__(cls)
        controller._setup(model, list(gains), None, batched=True)
        dynamics = BatchDynamics(model)
        controller._inverse_dynamics = dynamics.inverse_dynamics
        controller._forward_dynamics = dynamics.forward_dynamics
        return controller

    def _setup(
        self,
        model: RobotModel,
        gains: list[G],
        switching: SwitchingFunction | None,
        batched: bool,
    ) -> None:
        check_gains(type(self).__name__, self.gains_type, gains)
        first = gains[0]
        self.model = model
        self.gains: G = first
        #: Number of runs evaluated at once, or None for a serial controller.
        self.batch_size: int | None = len(gains) if batched else None
        self._gains = gains
        nv = model.nv
        if switching is None:
            kind = getattr(first, "switching", None)
            switching = (
                sign if kind is None else (switching_function(kind, self._joint("phi")))
            )
        self.switching: SwitchingFunction = switching
        self._inverse_dynamics = model.inverse_dynamics
        self._forward_dynamics = model.forward_dynamics
        self._difference = model.difference
        self._vector_space = model.is_vector_space
        #: Time [s] the law's clock starts at (see :meth:`start`).
        self.t0 = 0.0
        self.reset_state()
        #: Shapes of (q, v, q_d, v_d, a_d) compute checks; None: a batch.
        self._shapes = None if batched else ((model.nq,), (nv,)) * 2 + ((nv,),)
        self._bind(nv)

    def _joint(self, name: str) -> np.ndarray:
        """Gain ``name`` per joint: shape (nv,), or (B, nv) for a batch."""
        nv = self.model.nv
        if self.batch_size is None:
            return self._gains[0].per_joint(name, nv)
        return np.stack([g.per_joint(name, nv) for g in self._gains])

    @abc.abstractmethod
    def _bind(self, nv: int) -> None:
        """Store per-joint gain arrays of shape (nv,)."""

    @abc.abstractmethod
    def acceleration(
        self,
        t: float,
        e: np.ndarray,
        de: np.ndarray,
        a_d: np.ndarray,
        terms: Any = None,
    ) -> Acceleration:
        """Commanded acceleration, sliding variable and bound (or None).

        Args:
            t: Time on the law's clock, t - :attr:`t0` [s] (>= 0).
            e: Position error q - q_d, shape (nv,).
            de: Velocity error v - v_d, shape (nv,).
            a_d: Desired acceleration, shape (nv,).
            terms: This instant's entry of :meth:`precompute`, or None to
                compute the time-only terms from t.
        """

    def start(self, t0: float = 0.0) -> None:
        """Start (or restart) the law's clock at time ``t0`` [s].

        ``compute(t, ...)`` then evaluates the law at t - t0: PPSMC's
        envelope begins again at ψ0, so a loop that starts tracking a new
        reference at t0 (or resets after a fault) gets the law as at t = 0.
        Call :meth:`check_initial_state` with the error at t0 first.
        """
        t0 = start_time(t0)
        self.t0 = t0
        self.reset_state()

    def _before_start(self, t: float) -> InvalidParameter:
        """The error of a time t [s] before the law's start (or not a time)."""
        return before_start(t, self.t0)

    def precompute(self, times: npt.ArrayLike) -> Sequence[Any] | None:
        """Time-only terms of the law at the given instants, one per instant.

        A loop on a fixed grid passes entry k to :meth:`compute` at t_k and
        saves their evaluation; None when the law has no time-only terms.
        """
        return None

    def check_sampling(self, dt: float) -> None:  # noqa: B027
        """Raise if the law cannot run at control period ``dt`` [s] (default: never).

        Every loop calls it before its first step (the simulator, a batch,
        :func:`~toolkit.realtime.run_loop`); the observer refuses L Ts >= 1.

        Raises:
            InvalidParameter: naming what would work.
        """

    def check_initial_state(self, e0: np.ndarray, de0: np.ndarray) -> None:  # noqa: B027
        """Raise if the law is undefined at t = 0 for this error (default: never).

        Raises:
            InitialConditionError: naming the joint and what would work.
        """

    def error(self, q: npt.ArrayLike, q_d: npt.ArrayLike) -> np.ndarray:
        """Position error e = q - q_d, shape (nv,) (``difference`` off R^n)."""
        q, q_d = np.asarray(q, dtype=float), np.asarray(q_d, dtype=float)
        return q - q_d if self._vector_space else self._difference(q_d, q)

    def compute(
        self,
        t: float,
        q: np.ndarray,
        v: np.ndarray,
        q_d: np.ndarray,
        v_d: np.ndarray,
        a_d: np.ndarray,
        terms: Any = None,
    ) -> ControlOutput:
        """Joint torque for state (q, v) and reference (q_d, v_d, a_d).

        Args:
            t: The loop's time [s], >= :attr:`t0`.
            q: Configuration, shape (nq,).
            v: Joint velocity in [rad/s], shape (nv,).
            q_d: Desired configuration, shape (nq,).
            v_d: Desired velocity in [rad/s], shape (nv,).
            a_d: Desired acceleration in [rad/s^2], shape (nv,).
            terms: Entry of :meth:`precompute` for this instant (computed on
                the same clock, times since :attr:`t0`), or None.

        Raises:
            BoundViolation: if the law is undefined at this error.
            DimensionMismatch: an array of the wrong shape (serial controller).
            InvalidParameter: a non-finite t, q or v, or t before :attr:`t0`.
        """
        q, v, q_d, v_d, a_d = self.check_inputs(t, q, v, q_d, v_d, a_d)
        return self.compute_unchecked(t, q, v, q_d, v_d, a_d, terms)

    def check_inputs(
        self, t: float, q: Any, v: Any, q_d: Any, v_d: Any, a_d: Any
    ) -> tuple[np.ndarray, ...]:
        """The checks :meth:`compute` makes: (q, v, q_d, v_d, a_d) as arrays.

        Raises:
            DimensionMismatch: an array of the wrong shape (serial controller).
            InvalidParameter: a non-finite t, q or v, or t before :attr:`t0`.
        """
        if self._shapes is None:  # a batch's states are the simulator's
            return q, v, q_d, v_d, a_d
        return checked_inputs(
            t, self.t0, (q, v, q_d, v_d, a_d), self._shapes, self.model
        )

    def compute_unchecked(
        self,
        t: float,
        q: np.ndarray,
        v: np.ndarray,
        q_d: np.ndarray,
        v_d: np.ndarray,
        a_d: np.ndarray,
        terms: Any = None,
    ) -> ControlOutput:
        """:meth:`compute` without its boundary checks, for a checked loop.

        The simulator's loop calls this every step (its states come from
        the plant and were checked at the start); arrays must already have
        the contract's shapes, be finite, and t >= :attr:`t0`.
        """
        # self.error(q, q_d) without the conversions: this runs every step.
        e = q - q_d if self._vector_space else self._difference(q_d, q)
        de = v - v_d
        if self.stateful and self.state is None:
            self.state = self.initial_state(e, de)
        try:
            a, s, bound = self.acceleration(t - self.t0, e, de, a_d, terms)
        except BoundViolation as err:  # report the loop's time, not the law's
            if not self.t0:
                raise
            raise BoundViolation(t, err.joint, err.value, err.bound) from None
        tau = self._inverse_dynamics(q, v, a)
        if self.stateful:
            self._held = Held(e, de, s, a, v, a_d, q, tau)
        return ControlOutput(tau, s, bound)

    #: The old name of :meth:`compute_unchecked` (DeprecationWarning).
    evaluate = renamed_method(compute_unchecked, "evaluate", "compute_unchecked")

    def __init_subclass__(cls, **kwargs: Any) -> None:
        """Keep a law written for the old name ``evaluate`` working.

        A subclass that overrides ``evaluate`` (and not ``compute_unchecked``)
        gets its override as ``compute_unchecked``, with a DeprecationWarning
        at its definition; a subclass that overrides ``compute_unchecked``
        gets the old name as a deprecated alias of its own method, so
        ``super().evaluate`` in a subclass of it still reaches it.
        """
        super().__init_subclass__(**kwargs)
        adopt_old_name(cls, "evaluate", "compute_unchecked")

    # --- State (laws with memory; see the module docstring) -------------------

    #: The law keeps state between control periods (it overrides
    #: :meth:`initial_state` and :meth:`next_state`).
    stateful: ClassVar[bool] = False
    #: The NamedTuple class of the law's state (None when stateless).
    state_type: ClassVar[Any] = None
    #: The law's state at the current instant (a NamedTuple of arrays), or
    #: None (stateless, or not yet created); set by :meth:`reset_state`.
    state: Any
    _held: Held | None

    def initial_state(self, e: np.ndarray, de: np.ndarray) -> Any:
        """The law's state at its start, from the error there (default None).

        Args:
            e: Position error [rad], shape (nv,) or (B, nv).
            de: Velocity error [rad/s], same shape.
        """
        return None

    def next_state(self, state: Any, held: Held, dt: float) -> Any:
        """The state at t_k + ``dt`` from ``state`` at t_k and the held inputs.

        Default: unchanged. A law integrates its state's ODE exactly or
        consistently over the hold (its inputs are constant over it).
        """
        return state

    def reset_state(self) -> None:
        """Drop the state: the next :meth:`compute` creates it afresh."""
        self.set_state(None)

    def set_state(self, state: Any) -> None:
        """Give the law ``state`` (its ``state_type``, or None) as if it had reached it.

        The inputs of the last :meth:`compute` are dropped: the next
        :meth:`advance` needs a compute first.
        """
        self.state = state
        self._held = None

    def advance(self, dt: float, applied: npt.ArrayLike | None = None) -> None:
        """Move the state over one control period of ``dt`` [s] (once per period).

        Uses the inputs of the last :meth:`compute`; a no-op for stateless
        laws or before the first compute.

        Args:
            dt: The control period [s].
            applied: The torque the actuators gave over the period [N m],
                the shape of the last compute's, when a limit may have
                clipped it (None: the law's own torque was applied).
        """
        held = self._held
        if held is not None:
            if applied is not None:
                held = held._replace(shortfall=self.shortfall(held, applied))
            self.state = self.next_state(self.state, held, dt)
            self._held = None

    def shortfall(self, held: Held, applied: npt.ArrayLike) -> np.ndarray | None:
        """The acceleration a limit took away from ``held.a`` [rad/s^2].

        M⁻¹(q)(τ_applied − τ) = aba(q, v, τ_applied) − a* on the controller's
        model, shape of ``held.a``; exactly 0 on a run (row of a batch) whose
        torque was not clipped; None when nothing was clipped. Laws that
        integrate what they commanded (ISMC's z, the observer's δ̂) use it
        against wind-up (:attr:`Held.shortfall`).

        Args:
            held: The inputs of the last :meth:`compute`.
            applied: The torque the actuators gave [N m], shape of ``held.tau``.
        """
        applied = np.asarray(applied, dtype=float)
        if held.tau is None or held.q is None:
            return None
        clipped = np.any(applied != held.tau, axis=-1)
        if not np.any(clipped):
            return None
        lost = self._forward_dynamics(held.q, held.v, applied) - held.a
        if lost.ndim == 2:  # a batch: rows without a clip lose nothing
            lost[~clipped] = 0.0
        return lost

    def state_fields(self) -> tuple[str, ...]:
        """Names of the state's fields (empty for a stateless law)."""
        return () if self.state_type is None else tuple(self.state_type._fields)

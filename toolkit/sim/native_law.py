"""A toolkit controller's law compiled, one control cycle at a time.

:class:`NativeLaw` wraps a serial :class:`~toolkit.control.controller.Controller`
whose law has a native version (the mapping of :mod:`toolkit.sim.native`:
SMC, FTSMC, PPSMC, RobustPPSMC, NTSMC, ComputedTorque, STA, ASMC, ISMC, each
with or without the disturbance observer, ``sign``/``sat``/``tanh``
switching, on a :class:`~toolkit.robot.PinocchioModel` whose q is a vector).
It evaluates that law in C++ (``toolkit/native/cycle_law.hpp``, on the laws
of ``laws.hpp`` that the compiled closed loop runs too), with its own model
and data and the law's state: the real-time runner
(:func:`~toolkit.realtime.run_loop`) calls it every cycle through its
``Law`` protocol, ``compute(t, q, v, q_d, v_d, a_d)`` ->
:class:`~toolkit.control.controller.ControlOutput` then ``advance(dt,
applied)``. The compiled law runs no Python, so no other Python thread can
take the GIL in the middle of it; by default it keeps the GIL for its few
microseconds (``release_gil=True`` releases it: other threads then run
meanwhile, but the cycle waits for the GIL again afterwards, up to the
interpreter's switch interval behind a busy thread; docs/deploy.md has both
measured). The Python law stays the specification: the torque, s, the bound
and the state agree with it to 1e-12 relative (tests/native/test_native_realtime.py);
bad input raises what the Python controller raises, and a left bound its
:class:`~toolkit.exceptions.BoundViolation`.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import numpy.typing as npt

from .. import native
from ..control.controller import Controller, ControlOutput
from ..exceptions import BoundViolation, InvalidParameter
from .native import EXPONENT, GAINS, _rows, native_law

#: What the compiled compute returns for an input it refuses (loop.cpp's
#: CYCLE_BAD_INPUT); -1 is success, a joint >= 0 a left bound.
_BAD_INPUT = -2
_OK = -1
_NONE = np.empty(0)


def native_law_reason(controller: Any) -> str | None:
    """Why ``controller`` has no :class:`NativeLaw`, or None when it has one."""
    if not isinstance(controller, Controller):
        return f"a {type(controller).__name__} is not a toolkit controller"
    if controller.batch_size is not None:
        return "a batched controller runs in simulate_batch, not one cycle at a time"
    mapped = native_law(controller)
    return mapped if isinstance(mapped, str) else None


class NativeLaw:
    """``controller``'s law, compiled, with the runner's ``compute``/``advance``.

    The law's clock starts at ``controller.t0`` (:meth:`start` restarts it)
    and its state is the controller's (None: created at the first compute);
    the controller's own is left as it is until :meth:`write_state` hands
    this law's back. The inputs a compute left for ``advance`` are not
    carried over: advance the controller before making its NativeLaw.

    Args:
        controller: A serial toolkit controller with a native version.
        release_gil: Release the GIL while the law computes (default: keep
            it, so the cycle never waits to take it back).

    Raises:
        InvalidParameter: the controller has no native version (the message
            says why) or the extension is not available.
    """

    def __init__(self, controller: Controller, release_gil: bool = False):
        """Build the compiled law from the controller's gains and model."""
        reason = native_law_reason(controller)
        mapped = reason if reason is not None else native_law(controller)
        if isinstance(mapped, str):
            raise InvalidParameter(
                f"the native law cannot run this controller: {mapped}",
                fix=("loop", "python"),
            )
        law, observer, (code, inv_phi) = mapped
        nv = controller.model.nv
        gains = np.ascontiguousarray(
            np.stack([_rows(getattr(controller, n), 1, nv)[0] for n in GAINS[law]])
        )
        extension = native.extension()
        assert extension is not None  # native_law_reason checked it
        self._law = extension.CycleLaw(
            controller.model.model.saveToString(),  # type: ignore[attr-defined]
            native.LAWS[law.name],
            code,
            gains,
            _rows(1.0 if inv_phi is None else inv_phi, 1, nv)[0],
            float(getattr(controller, EXPONENT.get(law, ""), 0.0)),
            float(controller.t0),
            _rows(observer, 1, nv)[0] if observer.size else _NONE,
        )
        self._law.release_gil = bool(release_gil)
        if controller.stateful and controller.state is not None:
            self._law.set_state([np.asarray(x, dtype=float) for x in controller.state])
        #: The controller this law was made from (its gains, model, checks).
        self.controller = controller
        self._nv = nv
        self._bounded = bool(self._law.bounded)

    @property
    def t0(self) -> float:
        """Time [s] the law's clock starts at."""
        return float(self._law.t0)

    def start(self, t0: float = 0.0) -> None:
        """Start (or restart) the law's clock at ``t0`` [s]; drop its state.

        Raises:
            InvalidParameter: ``t0`` not a finite number of seconds.
        """
        self.controller.start(t0)  # its checks, and its clock for the messages
        self._law.start(self.controller.t0)

    def check_sampling(self, dt: float) -> None:
        """The controller's check of the control period ``dt`` [s]."""
        self.controller.check_sampling(dt)

    def compute(
        self,
        t: float,
        q: np.ndarray,
        v: np.ndarray,
        q_d: np.ndarray,
        v_d: np.ndarray,
        a_d: np.ndarray,
    ) -> ControlOutput:
        """The controller's ``compute``, in C++.

        Raises:
            BoundViolation: the law is undefined at this error.
            DimensionMismatch: an array of the wrong shape.
            InvalidParameter: a non-finite t, q or v, or t before :attr:`t0`.
        """
        tau, s = np.empty(self._nv), np.empty(self._nv)
        bound = np.empty(self._nv) if self._bounded else _NONE
        try:
            code = self._law.compute(t, q, v, q_d, v_d, a_d, tau, s, bound)
        except TypeError:  # not arrays of numbers (lists, objects): convert
            q, v, q_d, v_d, a_d = self._checked(t, q, v, q_d, v_d, a_d)
            code = self._law.compute(t, q, v, q_d, v_d, a_d, tau, s, bound)
        if code == _OK:
            return ControlOutput(tau, s, bound if self._bounded else None)
        if code == _BAD_INPUT:
            self._checked(t, q, v, q_d, v_d, a_d)  # raises the Python law's error
            raise InvalidParameter(  # pragma: no cover - the checks agree
                f"the native law refused its input at t = {t!r}"
            )
        e = float(np.asarray(q, dtype=float)[code] - np.asarray(q_d, dtype=float)[code])
        raise BoundViolation(float(t), int(code), e, float(bound[code]))

    def _checked(self, t, q, v, q_d, v_d, a_d) -> tuple[np.ndarray, ...]:
        """The controller's checks; its arrays as contiguous floats."""
        arrays = self.controller.check_inputs(t, q, v, q_d, v_d, a_d)
        return tuple(np.ascontiguousarray(x, dtype=float) for x in arrays)

    def advance(self, dt: float, applied: npt.ArrayLike | None = None) -> None:
        """The controller's ``advance``: the state over one period of ``dt`` [s].

        Args:
            dt: The control period [s].
            applied: The torque the actuators gave over the period [N m],
                shape (nv,), when a limit may have clipped it (None: the
                law's own torque was applied).
        """
        given = _NONE if applied is None else np.ascontiguousarray(applied, dtype=float)
        self._law.advance(float(dt), given)

    @property
    def state(self) -> Any:
        """The law's state, the controller's ``state_type``; None if it has none."""
        fields = self._law.state()
        if not fields:
            return None
        return self.controller.state_type(*(np.array(x) for x in fields))

    def write_state(self) -> None:
        """Give the controller this law's state (as the native closed loop does)."""
        self.controller.set_state(self.state)

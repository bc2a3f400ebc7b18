"""Exceptions raised by the toolkit, all derived from :class:`ToolkitError`.

Also the one warning of a renamed name (:func:`warn_renamed`,
:func:`renamed_method`): an old public name keeps working for one release
and says its new one.
"""

from __future__ import annotations

import functools
import warnings
from collections.abc import Callable
from typing import Any


class ToolkitError(Exception):
    """Base class of every error the toolkit raises on purpose.

    Attributes:
        fix: (parameter, value) that would fix it, or None; a program adds its
            own spelling of the parameter (the CLI: ``--lock base``).
    """

    def __init__(self, *args: object, fix: tuple[str, str] | None = None):
        """Store the message and the fix."""
        super().__init__(*args)
        self.fix = fix


class InvalidParameter(ToolkitError, ValueError):
    """A parameter (gain, scenario setting, option) has an invalid value."""


class InvalidGains(InvalidParameter):
    """Controller gains violate their stated constraints."""


class DimensionMismatch(InvalidParameter):
    """An array does not have the shape the robot model requires."""


class URDFLoadError(ToolkitError):
    """A URDF file is missing, malformed or unusable for control."""


class FrameNotFound(ToolkitError, KeyError):
    """A frame name is not in the model; the message lists those that are."""

    def __init__(self, frame: str, available: list[str]):
        """Store the missing name and the available frame names."""
        self.frame = frame
        self.available = available
        super().__init__(frame)

    def __reduce__(self):
        """Pickle with the constructor's arguments (results cross processes)."""
        return (type(self), (self.frame, self.available))

    def __str__(self) -> str:
        """Name the missing frame and list the available ones."""
        return f"unknown frame '{self.frame}'; available frames: " + ", ".join(
            self.available
        )


class UnreachableTarget(ToolkitError):
    """Inverse kinematics cannot reach a point of the reference trajectory."""


class InitialConditionError(InvalidParameter):
    """The initial state violates a controller's requirement at t = 0."""


class SimulationDiverged(ToolkitError):
    """A closed-loop run left the valid state space (non-finite, bound left).

    Attributes:
        time: Simulated time of the event, in [s].
        joint: Index of the offending joint (0-based).
        reason: Short description of what happened.
    """

    def __init__(self, time: float, joint: int, reason: str):
        """Store when, where and why the run diverged."""
        self.time = time
        self.joint = joint
        self.reason = reason
        super().__init__(f"diverged at t = {time:.4f} s, joint q{joint + 1}: {reason}")

    def __reduce__(self):
        """Pickle with the constructor's arguments (results cross processes)."""
        return (type(self), (self.time, self.joint, self.reason))


class BoundViolation(SimulationDiverged):
    """A prescribed-performance error left its bound: the law is undefined.

    Raised by a controller's ``compute``; a robot loop can catch it to stop
    or fall back, and :func:`~toolkit.sim.simulate` reports it as the
    divergence of the run.

    Attributes:
        time: Time of the event, in [s].
        joint: Index of the offending joint (0-based).
        value: The joint error e_i [rad].
        bound: The bound δψ_i(t) it reached [rad].
    """

    def __init__(self, time: float, joint: int, value: float, bound: float):
        """Store when, where and by how much the bound was left."""
        self.value = value
        self.bound = bound
        super().__init__(
            time, joint, f"PPSMC error {value:+.3e} rad left its bound ±{bound:.3e} rad"
        )

    def __reduce__(self):
        """Pickle with the constructor's arguments (results cross processes)."""
        return (type(self), (self.time, self.joint, self.value, self.bound))


class SweepError(ToolkitError):
    """Base class of the errors a sweep (or a tuning) raises on purpose."""


class SchedulerUnreachable(SweepError):
    """No Dask scheduler answers at the given address within the timeout.

    Attributes:
        address: The scheduler's address (``tcp://HOST:PORT``).
        reason: What happened (``no Dask scheduler answered within 2 s (...)``).
    """

    def __init__(self, address: str, reason: str):
        """Store the address and the reason."""
        self.address = address
        self.reason = reason
        super().__init__(f"{address}: {reason}")

    def __reduce__(self):
        """Pickle with the constructor's arguments."""
        return (type(self), (self.address, self.reason))


class MissingDependency(SweepError):
    """An optional package the sweep needs (Dask, pyarrow) is not installed."""


class ViewerError(ToolkitError):
    """The viewer cannot be shown: bad host, missing meshes, server failure."""


def warn_renamed(old: str, new: str, stacklevel: int = 3) -> None:
    """Warn that ``old`` is the old name of ``new`` (a DeprecationWarning).

    Args:
        old: The old name, as the caller wrote it (``Experiment.engine``).
        new: The name to use instead.
        stacklevel: Frames up to the caller's line (3: the caller of the
            function that calls this).
    """
    warnings.warn(
        f"{old} is the old name of {new}; use {new} (the old name goes in the "
        "next release)",
        DeprecationWarning,
        stacklevel=stacklevel,
    )


def renamed_method(method: Callable, old: str, new: str) -> Callable:
    """``method`` under its old name ``old``: it warns, then calls ``method``.

    Calling the function itself (not ``self.<new>``) keeps ``super().<old>``
    in a subclass's override of the old name from reaching that override.
    """

    @functools.wraps(method)
    def alias(self: Any, *args: Any, **kwargs: Any) -> Any:
        warn_renamed(f"{type(self).__name__}.{old}", new)
        return method(self, *args, **kwargs)

    alias.__name__ = alias.__qualname__ = old
    alias.__doc__ = f"Deprecated: the old name of :meth:`{new}`."
    return alias


def adopt_old_name(cls: type, old: str, new: str) -> None:
    """Keep a subclass written for a method's old name working (one release).

    For ``__init_subclass__``: a class that defines ``old`` and not ``new``
    gets its ``old`` as ``new`` (warned at its definition); a class that
    defines ``new`` and not ``old`` gets ``old`` as a deprecated alias of its
    own ``new``, so the two names agree at every level of the hierarchy.
    """
    own = cls.__dict__
    if old in own and new not in own:
        warnings.warn(
            f"{cls.__qualname__}.{old} is the old name of {new}: rename the "
            "method (the old name goes in the next release)",
            DeprecationWarning,
            stacklevel=3,
        )
        setattr(cls, new, own[old])
    elif new in own and old not in own:
        setattr(cls, old, renamed_method(own[new], old, new))

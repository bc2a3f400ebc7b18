"""Exceptions raised by the toolkit, all derived from :class:`ToolkitError`."""

from __future__ import annotations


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

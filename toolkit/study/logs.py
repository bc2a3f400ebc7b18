"""Metrics and the JSON entry from the logs of any loop (yours, on any plant).

A loop that logs, at its control instants, the time, the measured q and q̇
and the applied torque gets from :func:`run_from_logs` the same
:class:`~toolkit.study.Run` that :func:`~toolkit.study.run` gives for a
simulation: the logs become a :class:`~toolkit.sim.SimulationResult` (the
reference looked up at the logged times), evaluated by the same
:func:`~toolkit.study.metrics.evaluate`. :func:`entry_from_logs` gives its
JSON entry, the shape of ``circle_tracking.py --json``'s ``results``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence

import numpy as np
import numpy.typing as npt

from ..exceptions import DimensionMismatch, InvalidParameter, SimulationDiverged
from ..robot.model import RobotModel
from ..sim.simulation import SimulationResult
from ..task.reference import JointTrajectory
from .experiment import Run
from .metrics import evaluate
from .report import result_entry


def _array(value: npt.ArrayLike, shape: tuple[int, ...], name: str) -> np.ndarray:
    try:
        array = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidParameter(f"{name} must be numbers") from None
    if array.shape != shape:
        raise DimensionMismatch(f"{name} must have shape {shape}, got {array.shape}")
    if not np.all(np.isfinite(array)):
        raise InvalidParameter(f"{name} must be finite")
    return array


def _axes(axes: object) -> dict[str, tuple[float, ...]]:
    """The reported axes: at least one label -> a unit vector of the world."""
    if not isinstance(axes, Mapping) or not axes:
        raise InvalidParameter(
            "axes must map at least one label to a world unit vector (e.g. the "
            f"scenario's axes, {{'x': (1, 0, 0)}}), got {axes!r}"
        )
    checked = {}
    for label, vector in axes.items():
        if not isinstance(label, str) or not label.strip():
            raise InvalidParameter(f"axes: a label must be a name, got {label!r}")
        unit = _array(vector, (3,), f"axes[{label!r}]")
        if abs(float(np.linalg.norm(unit)) - 1.0) > 1e-6:
            raise InvalidParameter(
                f"axes[{label!r}] must be a unit vector, got {unit.tolist()} "
                f"(norm {np.linalg.norm(unit):.6g})"
            )
        checked[label] = tuple(float(x) for x in unit)
    return checked


def run_from_logs(  # noqa: PLR0913 - one argument per array a loop logs
    model: RobotModel,
    reference: JointTrajectory,
    t: npt.ArrayLike,
    q: npt.ArrayLike,
    v: npt.ArrayLike,
    tau: npt.ArrayLike,
    axes: Mapping[str, Sequence[float]],
    bound: npt.ArrayLike | None = None,
    controller: str = "own loop",
    divergence: SimulationDiverged | None = None,
) -> Run:
    """A logged run and its metrics, as :func:`~toolkit.study.run` gives them.

    Args:
        model: The robot model (forward kinematics of the tracked frame).
        reference: The desired trajectory, looked up at each logged time
            with :meth:`~toolkit.task.JointTrajectory.at` (exact at its
            samples) and :meth:`~toolkit.task.JointTrajectory.position_at`;
            it must name its frame and hold its positions (as
            :func:`~toolkit.task.track_circle` gives it).
        t: Control instants [s], increasing, shape (K,), K >= 2, inside the
            reference (t[0] is the start of the metrics' window).
        q: Measured configurations at t, shape (K, nq).
        v: Measured velocities at t [rad/s], shape (K, nv).
        tau: Torque applied from each t on [N m], shape (K, nv).
        axes: Reported Cartesian axes, label -> world unit vector, e.g. the
            scenario's ``axes`` (the planar arm: ``x`` = world x, ``y`` =
            world z).
        bound: The controllers' ``ControlOutput.bound`` per instant [rad],
            (K, nv), for the count of bound violations; None, or the K
            Nones a law without a bound returns, for none.
        controller: Name stored in the result.
        divergence: What stopped the loop early (e.g. a caught
            :class:`~toolkit.exceptions.BoundViolation`); the run then has
            no metrics, like a diverged simulation.

    Returns:
        The run: ``result`` holds the logs, ``metrics`` the metrics (None
        when ``divergence`` is given).

    Raises:
        DimensionMismatch: arrays of the wrong shape.
        InvalidParameter: non-finite logs, times not increasing or outside
            the reference, a reference without frame positions, or axes
            that are not at least one label with a unit vector.
    """
    axes = _axes(axes)
    try:
        times = np.array(t, dtype=float).reshape(-1)
    except (TypeError, ValueError):
        raise InvalidParameter("t must be numbers (times [s])") from None
    count = len(times)
    if count < 2 or not np.all(np.diff(times) > 0):
        raise InvalidParameter("t must hold at least two increasing times")
    if reference.frame is None or reference.position is None:
        raise InvalidParameter(
            "the reference names no frame with positions (use track_circle's)"
        )
    nq, nv = model.nq, model.nv
    q_log = _array(q, (count, nq), "q")
    v_log = _array(v, (count, nv), "v")
    tau_log = _array(tau, (count, nv), "tau")
    if bound is not None and all(b is None for b in np.asarray(bound, dtype=object)):
        bound = None
    bound_log = None if bound is None else _array(bound, (count, nv), "bound")
    q_d = np.empty((count, nq))
    v_d = np.empty((count, nv))
    p_d = np.empty((count, 3))
    for k, tk in enumerate(times):
        q_d[k], v_d[k], _ = reference.at(tk)
        p_d[k] = reference.position_at(tk)
    frame = reference.frame
    p = np.array([model.frame_position(qk, frame) for qk in q_log]).reshape(count, 3)
    result = SimulationResult(
        controller=controller,
        t=times,
        q=q_log,
        v=v_log,
        q_d=q_d,
        v_d=v_d,
        tau=tau_log,
        s=np.full((count, nv), np.nan),
        bound=bound_log,
        dt=float(times[1] - times[0]),
        duration=float(times[-1]),
        divergence=divergence,
        ee_position=p,
        ee_desired=p_d,
    )
    metrics = None if divergence is not None else evaluate(result, model, axes)
    return Run(result, metrics)


def entry_from_logs(  # noqa: PLR0913 - run_from_logs's arguments
    model: RobotModel,
    reference: JointTrajectory,
    t: npt.ArrayLike,
    q: npt.ArrayLike,
    v: npt.ArrayLike,
    tau: npt.ArrayLike,
    axes: Mapping[str, Sequence[float]],
    bound: npt.ArrayLike | None = None,
    divergence: SimulationDiverged | None = None,
) -> dict:
    """The JSON entry of logged arrays: :func:`run_from_logs`, then ``result_entry``.

    Same arguments as :func:`run_from_logs`; the entry has the keys of a
    ``circle_tracking.py --json`` result (``rmse``, ``max_error``,
    ``settling_time_s``, ``peak_torque``, ``chattering_index``,
    ``bound_violations``, ``diverged``, ``diverged_at_s``, ``divergence``).
    """
    run = run_from_logs(
        model, reference, t, q, v, tau, axes, bound, divergence=divergence
    )
    return result_entry(run)

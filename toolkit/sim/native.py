"""The closed loop on the compiled extension, when every part of a run has it.

:func:`native_plan` looks at a run (or batch) of :func:`~toolkit.sim.loop.closed_loop`
and returns what the compiled loop (``toolkit/native/loop.cpp``) needs, or
the one reason it cannot take it; :func:`run_native` runs it and returns the
same :class:`~toolkit.sim.loop.Logs` the Python loop gives (to 1e-12
relative: tests/native/test_native_loop.py). Native parts, for now: the SMC, FTSMC,
PPSMC, RobustPPSMC, NTSMC, ComputedTorque, STA, ASMC and ISMC laws
(``sign``/``sat``/``tanh`` switching, exactly those classes) on a
:class:`~toolkit.robot.PinocchioModel` whose q is a vector, the
:class:`~toolkit.sim.plants.PinocchioPlant` with its own plant model (a
mismatch), friction and disturbance (sinusoids, steps and their sums),
measurement noise arrays,
torque limits and the velocity estimators (Levant's, the filtered
difference). Another law (a registered one, an
a subclass) or another plant keeps the Python loop. The laws with a state
(STA, ASMC, ISMC: one field each) and the disturbance observer on any of
these laws (``<law>+dob``: its z) log their state as the Python loop does.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from .. import native
from ..control import sliding_surfaces
from ..control.asmc import ASMC
from ..control.computed_torque import ComputedTorque
from ..control.controller import Controller
from ..control.ftsmc import FTSMC
from ..control.ismc import ISMC
from ..control.ntsmc import NTSMC
from ..control.observer import _Observed, with_observer
from ..control.ppsmc import PPSMC
from ..control.robust_ppsmc import RobustPPSMC
from ..control.smc import SMC
from ..control.sta import STA
from ..exceptions import BoundViolation, SimulationDiverged
from ..robot.model import PinocchioModel, RobotModel
from .differentiators import FilteredDifference, LevantDifferentiator
from .disturbances import Sinusoid, Step, Sum
from .plants import PinocchioPlant, Plant

#: The law classes with a native version, and their gain arrays in order.
GAINS: dict[type, tuple[str, ...]] = {
    SMC: ("_lam", "_k1", "_k2"),
    FTSMC: ("_alpha", "_beta", "_k3", "_k4", "_guard"),
    PPSMC: ("_psi0", "_psi_inf", "_delta", "_mu", "_c", "_k5", "_k6"),
    ComputedTorque: ("_kp", "_kd"),
    NTSMC: ("_beta", "_k", "_eta"),
    RobustPPSMC: ("_psi0", "_psi_inf", "_delta", "_mu", "_c", "_k5", "_k6", "_eta"),
    STA: ("_lam", "_k1", "_k2"),
    ASMC: ("_lam", "_k1", "_rate", "_k_min", "_k_max", "_eps"),
    ISMC: ("_lam", "_k1", "_k2"),
}
#: The exponent each law's loop takes (FTSMC's a/b, NTSMC's p/q), else 0.
EXPONENT = {FTSMC: "_p", NTSMC: "_gamma"}


@dataclass
class NativePlan:
    """The arrays of one call of the compiled loop (see loop.cpp)."""

    args: dict[str, Any]
    batched: bool
    law: str
    state_fields: tuple[str, ...] = ()
    estimator: tuple[int, int, float, float, np.ndarray] = (0, 0, 0.0, 0.0, np.empty(0))
    observer: np.ndarray = dataclasses.field(default_factory=lambda: np.empty(0))


def _switching(fn: Callable) -> tuple[int, np.ndarray | None] | None:
    """(code, 1/φ) of a switching law from ``switching_function``, else None."""
    if fn is sliding_surfaces.sign:
        return native.SWITCHING["sign"], None
    if (
        getattr(fn, "__module__", None) != sliding_surfaces.__name__
        or getattr(fn, "__qualname__", "") != "switching_function.<locals>.<lambda>"
        or fn.__closure__ is None
        or len(fn.__closure__) != 1
    ):
        return None
    names = fn.__code__.co_names
    inv_phi = np.asarray(fn.__closure__[0].cell_contents, dtype=float)
    if "clip" in names:
        return native.SWITCHING["sat"], inv_phi
    if "tanh" in names:
        return native.SWITCHING["tanh"], inv_phi
    return None


def _rows(x: Any, size: int, nv: int) -> np.ndarray:
    """``x`` broadcast to a C-contiguous (size, nv) float array."""
    return np.ascontiguousarray(np.broadcast_to(np.asarray(x, dtype=float), (size, nv)))


def _pinocchio(model: RobotModel) -> bool:
    return isinstance(model, PinocchioModel) and model.is_vector_space


#: The fields of a Sinusoid, in the rows loop.cpp reads.
SINUSOID = ("amplitude", "frequency", "offset", "phase")


def disturbance_parts(d: Any, nv: int) -> list[tuple[int, np.ndarray]] | None:
    """A disturbance as loop.cpp's parts (kind, rows (n, nv)), or None if it has none.

    Sinusoid: kind 1, rows amplitude, frequency, offset, phase; Step: kind 2,
    rows value, time; a Sum of those: its parts in order; None: no part.
    """
    if d is None:
        return []
    if type(d) is Sinusoid:
        return [(1, np.stack([_rows(getattr(d, f), 1, nv)[0] for f in SINUSOID]))]
    if type(d) is Step:
        value = _rows(d.value, 1, nv)[0]
        return [(2, np.stack([value, np.full(nv, float(d.time))]))]
    if type(d) is Sum:
        parts: list[tuple[int, np.ndarray]] = []
        for part in d.parts:
            inner = disturbance_parts(part, nv)
            if inner is None or not inner:
                return None
            parts.extend(inner)
        return parts
    return None


def _disturbance_arrays(
    plant: PinocchioPlant,
    size: int,
    nv: int,
    batched: bool,
    run_disturbances: Sequence[Any] | None,
) -> tuple[np.ndarray, np.ndarray] | str:
    """Each run's disturbance parts, (B, P, 4, nv) and kinds (B, P), or why not."""
    disturbances = (
        list(run_disturbances)
        if batched and run_disturbances is not None
        else [plant.disturbance] * size
    )
    if batched and run_disturbances is None and plant.disturbance is not None:
        if type(plant.disturbance).__name__ != "_StackedSinusoid":
            return "the batch's disturbances are not known run by run"
        stacked = plant.disturbance
        disturbances = [
            Sinusoid(*(getattr(stacked, f)[r] for f in SINUSOID)) for r in range(size)
        ]
    runs = [disturbance_parts(d, nv) for d in disturbances]
    for d, parts_of_run in zip(disturbances, runs):
        if parts_of_run is None:
            return f"the disturbance is a {type(d).__name__}, not a Sinusoid or Step"
    count = max(len(x) for x in runs)  # type: ignore[arg-type]
    dist = np.zeros((size, count, 4, nv))
    dist_kind = np.zeros((size, count), dtype=np.int64)
    for r, parts_of_run in enumerate(runs):
        for j, (kind, rows) in enumerate(parts_of_run):  # type: ignore[arg-type]
            dist_kind[r, j], dist[r, j, : len(rows)] = kind, rows
    return dist, dist_kind


def _plant_parts(
    plant: Plant,
    size: int,
    nv: int,
    run_models: Sequence[RobotModel] | None,
    run_disturbances: Sequence[Any] | None = None,
) -> dict[str, Any] | str:
    """The plant's models, friction and disturbance as arrays, or why not."""
    if type(plant) is not PinocchioPlant:
        return f"the plant is a {type(plant).__name__}, not a PinocchioPlant"
    batched = plant.run_count > 1
    models = list(run_models) if batched and run_models is not None else [plant.model]
    if batched and len(models) != size:
        return "the batch's plant models are not known run by run"
    if not all(_pinocchio(m) for m in models):
        return "a plant model is not a PinocchioModel whose q is a vector"
    first: dict[int, int] = {}
    texts: list[str] = []
    index: list[int] = []
    for m in models:
        key = id(m)
        if key not in first:
            first[key] = len(texts)
            texts.append(m.model.saveToString())  # type: ignore[attr-defined]
        index.append(first[key])
    if len(index) == 1 and size > 1:
        index = index * size
    empty = np.empty(0)
    viscous = coulomb = empty
    friction = plant.friction
    if friction is not None:
        viscous, coulomb = (
            _rows(friction.viscous, size, nv),
            _rows(friction.coulomb, size, nv),
        )
    disturbance = _disturbance_arrays(plant, size, nv, batched, run_disturbances)
    if isinstance(disturbance, str):
        return disturbance
    dist, dist_kind = disturbance
    return {
        "plant_models": texts,
        "plant_index": np.asarray(index, dtype=np.int64),
        "viscous": viscous,
        "coulomb": coulomb,
        "dist": dist,
        "dist_kind": dist_kind,
        "substeps": int(plant.substeps),
    }


def _estimator(
    estimator: Any, size: int, nv: int
) -> tuple[int, int, float, float, np.ndarray] | str:
    """(kind, Levant's order, its powers p0, p1, parameters (B, 3, nv)), or why not.

    Levant's parameters are its k_0..k_n, the filtered difference's its
    alpha (row 0); the measured velocity has none.
    """
    if estimator is None:
        return 0, 0, 0.0, 0.0, np.empty(0)
    params = np.zeros((size, 3, nv))
    if type(estimator) is LevantDifferentiator:
        for i, k in enumerate(estimator._k):
            params[:, i] = np.broadcast_to(np.asarray(k, dtype=float), (size, nv))
        powers = [*estimator._p, 0.0]
        return 1, estimator.order, float(powers[0]), float(powers[1]), params
    if type(estimator) is FilteredDifference:
        params[:, 0] = np.broadcast_to(np.asarray(estimator.alpha), (size, nv))
        return 2, 0, 0.0, 0.0, params
    return f"the velocity estimator is a {type(estimator).__name__}"


def _references(desired: Any, size: int) -> tuple[np.ndarray, ...]:
    """(K, R, n) rows of q_d, v_d, a_d and each run's row (one shared: R = 1)."""
    arrays = (desired.q, desired.v, desired.a)
    if all(x.ndim == 2 for x in arrays):
        rows = tuple(np.ascontiguousarray(x[:, None, :]) for x in arrays)
        return (*rows, np.zeros(size, dtype=np.int64))
    if all(x.ndim == 3 and x.strides[1] == 0 for x in arrays):
        rows = tuple(np.ascontiguousarray(x[:, :1, :]) for x in arrays)
        return (*rows, np.zeros(size, dtype=np.int64))
    count = len(desired.t)
    rows = tuple(
        np.ascontiguousarray(
            np.broadcast_to(
                x.reshape(count, -1, x.shape[-1]), (count, size, x.shape[-1])
            )
        )
        for x in arrays
    )
    return (*rows, np.arange(size, dtype=np.int64))


def native_law(
    controller: Controller,
) -> tuple[type[Controller], np.ndarray, tuple[int, np.ndarray | None]] | str:
    """The law class with a native version, the observer's gain, the switching.

    (law, L (empty without an observer), (switching code, 1/φ or None)), or
    the one reason the compiled code cannot evaluate this controller's law
    (the closed loop and the real-time runner's :mod:`~toolkit.sim.native_law`
    share this mapping).
    """
    if native.extension() is None:
        return native.unavailable() or "the native loop is not available"
    law, observer = type(controller), np.empty(0)
    if issubclass(law, _Observed) and law is with_observer(law.law):
        law = law.law  # the disturbance observer on a law with a native version
        observer = controller.observer_gain  # type: ignore[attr-defined]
    if law not in GAINS:
        return (
            f"{law.__name__} has no native version (SMC, FTSMC, PPSMC, "
            "RobustPPSMC, NTSMC, ComputedTorque, STA, ASMC and ISMC have)"
        )
    if law.stateful and len(law.state_type._fields) != 1:
        return f"{law.__name__}'s state has {len(law.state_type._fields)} fields"
    if not _pinocchio(controller.model):
        return "the controller's model is not a PinocchioModel whose q is a vector"
    switching = _switching(controller.switching)
    if switching is None:
        return "the switching law is not sign, sat or tanh"
    return law, observer, switching


def native_plan(
    plant: Plant,
    controller: Controller,
    desired: Any,
    q: np.ndarray,
    v: np.ndarray,
    arrays: Any,
    run_models: Sequence[RobotModel] | None = None,
    run_disturbances: Sequence[Any] | None = None,
) -> NativePlan | str:
    """What the compiled loop needs for this run, or the reason it cannot run it.

    Args:
        plant: The plant, as :func:`~toolkit.sim.loop.closed_loop` takes it.
        controller: The controller (serial or batched).
        desired: The reference samples (a :class:`~toolkit.sim.loop.Desired`).
        q: Initial configurations, (nq,) or (B, nq).
        v: Initial velocities, (nv,) or (B, nv).
        arrays: The :class:`~toolkit.sim.loop.LoopArrays`.
        run_models: The plant model of each run of a batch (a batched
            :class:`~toolkit.sim.plants.PinocchioPlant` keeps only their
            dynamics).
        run_disturbances: The disturbance of each run of a batch, likewise.
    """
    mapped = native_law(controller)
    if isinstance(mapped, str):
        return mapped
    law, observer, switching = mapped
    batched = q.ndim == 2
    size = len(q) if batched else 1
    nv = controller.model.nv
    estimator = _estimator(arrays.velocity, size, nv)
    if isinstance(estimator, str):
        return estimator
    parts = _plant_parts(plant, size, nv, run_models, run_disturbances)
    if isinstance(parts, str):
        return parts
    code, inv_phi = switching
    gains = np.ascontiguousarray(
        np.stack([_rows(getattr(controller, n), size, nv) for n in GAINS[law]], axis=1)
    )
    qd, vd, ad, ref_index = _references(desired, size)
    empty = np.empty(0)
    count = len(desired.t)
    noise_q = noise_v = empty
    if arrays.noise_q is not None:
        noise_q = np.ascontiguousarray(np.reshape(arrays.noise_q, (count, size, nv)))
        noise_v = np.ascontiguousarray(np.reshape(arrays.noise_v, (count, size, nv)))
    torque_limit = arrays.torque_limit
    limit = empty if torque_limit is None else _rows(torque_limit, size, nv)
    args = dict(
        control_model=controller.model.model.saveToString(),  # type: ignore[attr-defined]
        **{k: parts[k] for k in ("plant_models", "plant_index")},
        law=native.LAWS[law.name],
        switching=code,
        gains=gains,
        inv_phi=_rows(1.0 if inv_phi is None else inv_phi, size, nv),
        exponent=float(getattr(controller, EXPONENT.get(law, ""), 0.0)),
        t=np.ascontiguousarray(desired.t, dtype=float),
        t0=float(controller.t0),
        qd=qd,
        vd=vd,
        ad=ad,
        ref_index=ref_index,
        q0=_rows(q, size, nv),
        v0=_rows(v, size, nv),
        substeps=parts["substeps"],
        limit=limit,
        viscous=parts["viscous"],
        coulomb=parts["coulomb"],
        dist=parts["dist"],
        dist_kind=parts["dist_kind"],
        noise_q=noise_q,
        noise_v=noise_v,
    )
    fields = controller.state_fields() if controller.stateful else ()
    plan = NativePlan(args, batched, law.name, fields, estimator)
    plan.observer = _rows(observer, size, nv) if observer.size else np.empty(0)
    return plan


def run_native(
    plan: NativePlan,
    logs_type: type,
    undefined_law: Callable,
    too_fast: Callable,
    threads: int = 1,
):
    """Run the compiled loop; the :class:`~toolkit.sim.loop.Logs` of every run.

    ``undefined_law`` and ``too_fast`` are the Python loop's reasons, so a
    run that stops says what the Python loop says. A batch runs its runs on
    ``threads`` threads (the GIL released; the same numbers on any count).
    """
    args = plan.args
    t = args["t"]
    count, (size, nv) = len(t), args["v0"].shape
    # Run-major in memory, (B, K, nv): each thread writes its own runs' cache
    # lines and a run's rows are contiguous; seen as the loop's (K, B, nv).
    logs = [np.empty((size, count, nv)) for _ in range(5)]
    reached = np.empty(size, dtype=np.int64)
    stop = np.empty(size, dtype=np.int64)
    joint = np.empty(size, dtype=np.int64)
    stop_rows = [np.zeros((size, nv)) for _ in range(4)]
    fields = plan.state_fields
    state_log = np.full((len(fields), size, count, nv), np.nan)
    native.extension().closed_loop(  # type: ignore[union-attr]
        *args.values(),
        *logs,
        reached,
        stop,
        joint,
        *stop_rows,
        state_log,
        *plan.estimator,
        plan.observer,
        threads,
    )
    stop_tau, stop_e, stop_v, stop_bound = stop_rows
    bounded = plan.law in ("ppsmc", "rppsmc")
    divergence: list[SimulationDiverged | None] = []
    for r in range(size):
        k, why = int(reached[r]), int(stop[r])
        if why == native.STOP_BOUND:
            j = int(joint[r])
            divergence.append(
                BoundViolation(
                    float(t[k]), j, float(stop_e[r, j]), float(stop_bound[r, j])
                )
            )
        elif why == native.STOP_NONFINITE:
            bound = stop_bound[r] if bounded else None
            divergence.append(undefined_law(float(t[k]), stop_e[r], stop_tau[r], bound))
        elif why == native.STOP_TOO_FAST:
            divergence.append(too_fast(float(t[k]), stop_v[r]))
        else:
            divergence.append(None)
    has_bound = bounded and (
        plan.batched or not (int(reached[0]) == 0 and int(stop[0]) == native.STOP_BOUND)
    )
    q_log, v_log, tau_log, s_log, bound_log = (log.transpose(1, 0, 2) for log in logs)
    state_log = state_log.transpose(0, 2, 1, 3)
    return logs_type(
        q_log,
        v_log,
        tau_log,
        s_log,
        bound_log,
        reached.astype(int),
        divergence,
        has_bound,
        {name: state_log[i] for i, name in enumerate(fields)} if fields else None,
        "native",
    )

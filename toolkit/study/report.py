"""Result tables and the JSON document of a circle-tracking study."""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Callable, Mapping

import numpy as np

from ..sim.conditions import Conditions
from ..sim.disturbances import DisturbanceValue
from ..sim.sensing import LEVANT_ORDER
from .experiment import Run
from .metrics import TrackingMetrics
from .scenario import Scenario

#: The paper's Table 3 (RMSE and max error, units m and rad), by controller.
PAPER_TABLE3 = {
    "rmse": {
        "ppsmc": {"x": 7.8e-4, "y": 6.2e-4, "q1": 2.8e-3, "q2": 2.0e-3},
        "ftsmc": {"x": 2.8e-3, "y": 2.3e-3, "q1": 9.9e-3, "q2": 6.1e-3},
        "smc": {"x": 6.2e-3, "y": 4.8e-3, "q1": 2.3e-2, "q2": 1.6e-2},
    },
    "max_error": {
        "ppsmc": {"x": 5.0e-2, "y": 4.0e-2, "q1": 1.8e-1, "q2": 1.8e-1},
        "ftsmc": {"x": 5.0e-2, "y": 4.0e-2, "q1": 1.8e-1, "q2": 1.8e-1},
        "smc": {"x": 5.0e-2, "y": 4.0e-2, "q1": 5.0e-1, "q2": 5.0e-1},
    },
}

_UNITS = {"x": "m", "y": "m", "z": "m"}


def _jsonable(value):
    if isinstance(value, np.ndarray):
        return _jsonable(value.tolist())
    if isinstance(value, np.generic):
        return _jsonable(value.item())
    if isinstance(value, Mapping):
        return {k: _jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [_jsonable(v) for v in value]
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if hasattr(value, "__fspath__"):
        return str(value)
    return value


def result_entry(run: Run) -> dict:
    """JSON entry of one run: the metrics, or nulls and the divergence."""
    div = run.result.divergence
    entry = {
        "rmse": None,
        "max_error": None,
        "settling_time_s": None,
        "peak_torque": None,
        "chattering_index": None,
        "bound_violations": None,
        "diverged": div is not None,
        "diverged_at_s": None if div is None else div.time,
        "divergence": None if div is None else str(div),
    }
    if run.metrics is not None:
        entry.update(dataclasses.asdict(run.metrics))
    return entry


def state_entry(run: Run) -> dict:
    """``{"state": summary}`` for a law with state, else ``{}`` (no key).

    The summary gives, per state field and joint, its value at the start and
    at the end and its min and max over the run.
    """
    state = run.result.state
    if state is None:
        return {}
    joints = [f"q{j + 1}" for j in range(run.result.s.shape[1])]
    summary = {}
    for field_name, values in state.items():
        summary[field_name] = {
            stat: dict(zip(joints, pick(values).tolist()))
            for stat, pick in (
                ("initial", lambda x: x[0]),
                ("final", lambda x: x[-1]),
                ("min", lambda x: x.min(axis=0)),
                ("max", lambda x: x.max(axis=0)),
            )
        }
    return {"state": summary}


#: Writes a disturbance value as text (the programs' ``--disturbance`` form:
#: :func:`toolkit.cli.parsing.format_disturbance`).
DisturbanceText = Callable[[DisturbanceValue], str]


def conditions_document(
    conditions: Conditions, disturbance_text: DisturbanceText
) -> dict:
    """The conditions as JSON values: saturate 0/1, the disturbance as text.

    Args:
        conditions: The run conditions.
        disturbance_text: Writes the disturbance (``none`` when there is none).
    """
    document: dict = {}
    for name in Conditions.field_names():
        value = getattr(conditions, name)
        if name == "disturbance":
            value = "none" if value is None else disturbance_text(value)
        elif name == "saturate":
            value = int(value)
        document[name] = value
    return document


def study_document(
    scenario: Scenario,
    runs: Mapping[str, Run],
    q0=None,
    v0=None,
    *,
    disturbance_text: DisturbanceText,
) -> dict:
    """The ``--json`` document: scenario, gains, results, paper values.

    ``q0``/``v0`` are the initial state actually used (default: the
    scenario's). A scenario with a path other than the circle adds
    ``scenario.path`` (its spec), one that tracks the orientation
    ``scenario.orientation``; its results then hold ``rmse.rot`` and
    ``max_error.rot`` [rad]. A velocity estimated from q adds
    ``scenario.velocity`` (the source and its settings). The conditions'
    disturbance is written by ``disturbance_text`` (the command line's form).
    """
    where = scenario.path_placement  # the circle, or where the arm's circle is
    document = _jsonable(
        {
            "scenario": {
                "robot": scenario.robot.name,
                "urdf": scenario.robot.urdf.name,
                "frame": scenario.robot.frame,
                "locked_joints": scenario.robot.lock,
                "duration_s": scenario.timing.duration,
                "dt_s": scenario.timing.dt,
                "substeps": scenario.timing.substeps,
                "q0": scenario.start.q0 if q0 is None else q0,
                "v0": scenario.start.v0 if v0 is None else v0,
                "axes": dict(scenario.axes),
                "conditions": conditions_document(
                    scenario.conditions, disturbance_text
                ),
                "circle": {
                    "center": where.start,
                    "radius": where.size,
                    "frequency": where.frequency,
                    "axis_u": where.axis_u,
                    "axis_w": where.axis_w,
                    "normal": np.cross(where.axis_u, where.axis_w),
                },
            },
            "gains": {
                name: dataclasses.asdict(scenario.gains_for(name)) for name in runs
            },
            "results": {
                name: {**result_entry(run), **state_entry(run)}
                for name, run in runs.items()
            },
            "paper_table3": PAPER_TABLE3,
        }
    )
    # Keys only where the scenario leaves the paper's (its document stays as it was).
    if scenario.path.kind != "circle":
        document["scenario"]["path"] = _jsonable(scenario.path.spec())
    if scenario.tracks_orientation:
        document["scenario"]["orientation"] = _jsonable(scenario.orientation)
    if not scenario.sensing.exact:
        document["scenario"]["velocity"] = _jsonable(velocity_document(scenario))
    return document


def velocity_document(scenario: Scenario) -> dict:
    """The scenario's velocity sensing as JSON: the source and its setting."""
    sensing = scenario.sensing
    document: dict = {"source": sensing.velocity}
    if sensing.velocity == "levant":
        document["lipschitz"] = list(sensing.levant_lipschitz)
        document["order"] = LEVANT_ORDER
    else:
        document["cutoff_hz"] = sensing.fd_cutoff
    return document


def _num(value: float | None) -> str:
    if value is None:
        return "-"
    return f"{value:.2e}" if value != 0 else "0"


_WIDTH = 20


def _error_rows(runs: Mapping[str, Run], labels: list[str], paper: bool) -> list[str]:
    """RMSE and max-error blocks: one row per axis and joint, one column each."""
    names = list(runs)
    width = _WIDTH
    head = f"{'':{width}}" + "".join(f"{n.upper():>22}" for n in names)
    sub = f"{'':{width}}" + "".join(f"{'ours':>11}{'paper':>11}" for _ in names)
    lines = []
    for metric in ("rmse", "max_error"):
        title = "RMSE" if metric == "rmse" else "Max error"
        lines += ["", title, head, sub] if paper else ["", title, head]
        for label in labels:
            unit = _UNITS.get(label, "rad")
            row = f"{label.upper() if unit == 'm' else label} ({unit})"
            row = f"{row:{width}}"
            for name in names:
                m = runs[name].metrics
                ours = _num(getattr(m, metric)[label]) if m else "-"
                if paper:
                    ref = PAPER_TABLE3[metric].get(name, {}).get(label)
                    row += f"{ours:>11}{_num(ref):>11}"
                else:
                    row += f"{ours:>22}"
            lines.append(row)
    return lines


def _settle(m: TrackingMetrics) -> str:
    return "never" if m.settling_time_s is None else f"{m.settling_time_s:.3f}"


def _other_rows(runs: Mapping[str, Run], joints: list[str]) -> list[str]:
    """Settling, peak torque, chattering, bound violations, divergence rows."""

    def row(title: str, cell: Callable[[TrackingMetrics], str]) -> str:
        cells = (cell(r.metrics) if r.metrics else "-" for r in runs.values())
        return f"{title:{_WIDTH}}" + "".join(f"{c:>22}" for c in cells)

    lines = [row("settling time (s)", _settle)]
    for j in joints:
        lines.append(row(f"peak |tau| {j} (N m)", _formatted("peak_torque", j, ".2f")))
    for j in joints:
        cell = _formatted("chattering_index", j, ".1f")
        lines.append(row(f"chattering {j} (N m/s)", cell))
    lines.append(row("bound violations", lambda m: str(m.bound_violations)))
    divergences = [r.result.divergence for r in runs.values()]
    lines.append(
        f"{'diverged':{_WIDTH}}"
        + "".join(
            f"{('no' if d is None else f'at {d.time:.3f} s'):>22}" for d in divergences
        )
    )
    for name, div in zip(runs, divergences):
        if div is not None:
            lines.append(
                f"{name.upper()} diverged at t = {div.time:.4f} s ({div.reason}, "
                f"joint q{div.joint + 1}): no metrics"
            )
    return lines


def _formatted(metric: str, joint: str, fmt: str) -> Callable[[TrackingMetrics], str]:
    """Cell of a per-joint metric (``peak_torque``, ...) formatted with ``fmt``."""
    return lambda m: format(getattr(m, metric)[joint], fmt)


def format_table(
    runs: Mapping[str, Run], axes: list[str], nv: int, paper: bool = True
) -> str:
    """Table 3 layout (ours beside the paper's when ``paper``) plus more metrics.

    Args:
        runs: Runs by controller name.
        axes: Reported Cartesian axis labels.
        nv: Number of joints (labelled q1..qn); a ``rot`` row [rad] follows
            them when the runs tracked the orientation.
        paper: Show the paper's Table 3 beside ours (only for its scenario).
    """
    joints = [f"q{i + 1}" for i in range(nv)]
    tracked = any(r.metrics and "rot" in r.metrics.rmse for r in runs.values())
    lines = _error_rows(runs, list(axes) + joints + ["rot"] * tracked, paper)
    lines += [
        "",
        "Other metrics (not in the paper)" if paper else "Other metrics",
        f"{'':{_WIDTH}}" + "".join(f"{n.upper():>22}" for n in runs),
    ]
    lines += _other_rows(runs, joints)
    if paper:
        lines.append(
            "paper = Table 3 of the paper (T = 10 s, Table 2 gains): "
            "comparable only on the default scenario"
        )
    else:
        lines.append(
            "(the paper's Table 3 is not shown: this is not the paper's scenario)"
        )
    return "\n".join(lines[1:])

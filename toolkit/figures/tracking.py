"""PNG figures of a circle-tracking study, after the paper's Figs 4-9 and more.

:func:`make_figures` builds every figure as a :class:`matplotlib.figure.Figure`
that pyplot does not manage (the user's backend and pyplot state are never
touched); :func:`save_figures` writes them. A run that stopped early is
marked where it stopped (a vertical line at that instant, a cross at the
last state) and why, in its legend label.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from pathlib import Path

import numpy as np

from ..control.gains import Gains
from ..control.registry import controller_class, describe
from ..exceptions import BoundViolation
from ..study.experiment import Run
from ..study.metrics import SETTLING_TOLERANCE
from ..study.scenario import Scenario
from ..task.paths.base import plane_of
from ..task.paths.joints import JointPath
from .style import (
    DIVERGENCE_GID,
    LOG_FLOOR,
    color_of,
    figure_legend,
    mark_stop,
    new_figure,
    plain_ticks,
    run_label,
    save_figure,
    switching_width,
)

#: Length of the torque inset, from t = 0 [s].
INSET_SECONDS = 0.3


def _vector(v: np.ndarray) -> str:
    return "(" + ", ".join(f"{x:.2f}".replace("-0.00", "0.00") for x in v) + ")"


def _axis_name(scenario: Scenario, axis: np.ndarray, fallback: str) -> str:
    """A reported axis's name when ``axis`` is one, else ``fallback`` + vector."""
    for name, vector in scenario.axes.items():
        if np.allclose(vector, axis, atol=1e-9):
            return f"{name.upper()} = {fallback}"
    return f"{fallback} {_vector(axis)}"


def in_plane(points: np.ndarray, scenario: Scenario) -> np.ndarray:
    """World points (K, 3) on the (u, w) axes of the scenario's placement [m], (K, 2).

    The circle's own axes when the path is the circle.
    """
    where = scenario.path_placement
    return points @ np.stack([where.axis_u, where.axis_w]).T


def desired_positions(runs: Mapping[str, Run], scenario: Scenario) -> np.ndarray:
    """The frame's desired positions [m] on the scenario's grid, (K, 3).

    The path's own for a Cartesian path (the whole of it when a run stopped
    early); a joint path's from the runs' logs.
    """
    path = scenario.reference_path
    if not isinstance(path, JointPath):
        return np.atleast_2d(path.position(scenario.timing.times))
    logged = [r.result.ee_desired for r in runs.values()]
    found = [d for d in logged if d is not None]
    return max(found, key=len) if found else np.zeros((1, 3))


#: Smallest spread [m] off its best plane that makes a path three-dimensional.
PLANAR_TOLERANCE = 1e-6


def path_plane_axes(
    scenario: Scenario, desired: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | None:
    """(origin, u, w, normal) of the plane the desired path lies in; None if none.

    The circle's and the lemniscate's own axes; otherwise the principal axes
    of the desired points (a line lies in many planes: its direction is u),
    when they are within :data:`PLANAR_TOLERANCE` of that plane. A path with
    a duration is judged on the whole of it (a short run sees only its start).
    """
    path = scenario.path
    plane = plane_of(path)
    if plane is not None:
        u, w = plane
        return np.asarray(path.center), u, w, np.cross(u, w)  # type: ignore[union-attr]
    duration = getattr(path, "duration", None)
    if not isinstance(path, JointPath) and duration is not None:
        whole = path.position(np.linspace(0.0, duration, 400))
        desired = np.vstack([desired, whole])
    origin = desired.mean(axis=0)
    _, sigma, vt = np.linalg.svd(desired - origin, full_matrices=True)
    off = np.abs((desired - origin) @ vt[2]).max() if len(desired) > 2 else 0.0
    if off > PLANAR_TOLERANCE:
        return None
    spread = np.abs((desired - origin) @ vt[1]).max() if len(desired) > 1 else 0.0
    if spread > PLANAR_TOLERANCE:
        return origin, vt[0], vt[1], vt[2]
    # A line (or a point): the plane through it that holds the circle's w,
    # where the start offset is (see experiment.start_axes).
    u = vt[0]
    where = scenario.placement
    other = where.axis_w if abs(where.axis_w @ u) < 0.99 else where.axis_u
    w = other - (other @ u) * u
    w = w / np.linalg.norm(w)
    return origin, u, w, np.cross(u, w)


def path_figure(runs: Mapping[str, Run], scenario: Scenario):
    """Fig. 4: end-effector path in the path's plane, equal aspect.

    A path that lies in no plane (beyond :data:`PLANAR_TOLERANCE`) is drawn
    in three views instead: x-y, x-z and y-z.
    """
    desired_world = desired_positions(runs, scenario)
    plane = path_plane_axes(scenario, desired_world)
    if plane is None:
        return _three_views(runs, desired_world)
    origin, axis_u, axis_w, normal = plane
    basis = np.stack([axis_u, axis_w]).T
    desired = desired_world @ basis
    fig = new_figure((6, 6.2))
    ax = fig.subplots()
    ax.plot(desired[:, 0], desired[:, 1], "k--", lw=1, label="desired")
    off_plane = 0.0
    for name, r in runs.items():
        if r.result.ee_position is None:
            continue
        c = color_of(name)
        p = r.result.ee_position @ basis
        off = (r.result.ee_position - origin) @ normal
        off_plane = max(off_plane, float(np.abs(off).max()))
        ax.plot(p[:, 0], p[:, 1], color=c, lw=1.2, label=run_label(name, r))
        ax.plot(p[0, 0], p[0, 1], "o", color=c, ms=4)
        if r.result.diverged:
            ax.plot(p[-1, 0], p[-1, 1], "x", color=c, ms=9, mew=2, gid=DIVERGENCE_GID)
    ax.set_xlabel(f"{_axis_name(scenario, axis_u, 'u')} [m]")
    ax.set_ylabel(f"{_axis_name(scenario, axis_w, 'w')} [m]")
    ax.set_aspect("equal", adjustable="datalim")
    ax.locator_params(nbins=6)
    where = (
        "the circle's plane" if scenario.path.kind == "circle" else "the path's plane"
    )
    ax.set_title(
        f"End-effector path in {where} (dot: start)\n"
        f"largest distance from the plane: {off_plane:.1e} m",
        fontsize=10,
    )
    figure_legend(fig, ncol=2)
    return fig


#: The three views of a path in space: (title, world axis indices).
VIEWS = (("x-y", (0, 1)), ("x-z", (0, 2)), ("y-z", (1, 2)))


def _three_views(runs: Mapping[str, Run], desired: np.ndarray):
    fig = new_figure((12, 4.6))
    axes = fig.subplots(1, 3)
    for ax, (title, (i, j)) in zip(axes, VIEWS):
        ax.plot(desired[:, i], desired[:, j], "k--", lw=1, label="desired")
        for name, r in runs.items():
            p = r.result.ee_position
            if p is None:
                continue
            c = color_of(name)
            ax.plot(p[:, i], p[:, j], color=c, lw=1.2, label=run_label(name, r))
            ax.plot(p[0, i], p[0, j], "o", color=c, ms=4)
            if r.result.diverged:
                ax.plot(
                    p[-1, i], p[-1, j], "x", color=c, ms=9, mew=2, gid=DIVERGENCE_GID
                )
        ax.set_xlabel(f"{'xyz'[i]} [m]")
        ax.set_ylabel(f"{'xyz'[j]} [m]")
        ax.set_aspect("equal", adjustable="datalim")
        ax.locator_params(nbins=5)
        ax.set_title(title, fontsize=10)
    fig.suptitle("End-effector path in space, three views (dot: start)", fontsize=10)
    figure_legend(fig)
    return fig


def cartesian_figure(runs: Mapping[str, Run], scenario: Scenario):
    """Figs. 5-6: position on each reported axis and its error (linear)."""
    labels = list(scenario.axes)
    proj = scenario.projection
    t_ref = scenario.timing.times
    desired = desired_positions(runs, scenario) @ proj.T
    t_ref = t_ref[: len(desired)]
    fig = new_figure((10, 2.4 * len(labels) + 0.6))
    axes = fig.subplots(len(labels), 2, squeeze=False, sharex=True)
    for i, label in enumerate(labels):
        axes[i, 0].plot(t_ref, desired[:, i], "k--", lw=1, label="desired")
        for name, r in runs.items():
            res = r.result
            if res.ee_position is None or res.ee_desired is None:
                continue
            p, d = res.ee_position @ proj.T, res.ee_desired @ proj.T
            c = color_of(name)
            axes[i, 0].plot(res.t, p[:, i], color=c, lw=1, label=run_label(name, r))
            axes[i, 1].plot(res.t, p[:, i] - d[:, i], color=c, lw=1)
            mark_stop(axes[i, 0], r, c, p[-1, i])
            mark_stop(axes[i, 1], r, c, p[-1, i] - d[-1, i])
        axes[i, 0].set_ylabel(f"{label.upper()} [m]")
        axes[i, 1].set_ylabel(f"error {label.upper()} [m]")
        for ax in axes[i]:
            plain_ticks(ax)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    axes[0, 1].set_title("linear scale: see cartesian_error_log.png", fontsize=9)
    figure_legend(fig)
    return fig


def _log(values: np.ndarray) -> np.ndarray:
    return np.maximum(np.abs(values), LOG_FLOOR)


def cartesian_log_figure(runs: Mapping[str, Run], scenario: Scenario):
    """|e_i(t)| per reported axis and the end-effector error norm, log scale."""
    labels = list(scenario.axes)
    proj = scenario.projection
    fig = new_figure((9, 2.0 * (len(labels) + 1) + 0.6))
    axes = fig.subplots(len(labels) + 1, 1, squeeze=False, sharex=True)[:, 0]
    for name, r in runs.items():
        res = r.result
        if res.ee_position is None or res.ee_desired is None:
            continue
        c = color_of(name)
        err = res.ee_position - res.ee_desired
        on_axes = err @ proj.T
        for i in range(len(labels)):
            axes[i].semilogy(res.t, _log(on_axes[:, i]), color=c, lw=0.8)
            mark_stop(axes[i], r, c, float(_log(on_axes[-1:, i])[0]))
        norm = np.linalg.norm(err, axis=1)
        axes[-1].semilogy(res.t, _log(norm), color=c, lw=0.8, label=run_label(name, r))
        mark_stop(axes[-1], r, c, float(_log(norm[-1:])[0]))
    for i, label in enumerate(labels):
        axes[i].set_ylabel(f"|e {label.upper()}| [m]")
    axes[-1].axhline(
        SETTLING_TOLERANCE, color="k", ls="--", lw=0.8, label="settling tolerance 1 mm"
    )
    axes[-1].set_ylabel("‖e_EE‖ [m]")
    axes[-1].set_xlabel("t [s]")
    axes[0].set_title("End-effector errors (log scale)", fontsize=10)
    figure_legend(fig)
    return fig


def joint_figure(runs: Mapping[str, Run], scenario: Scenario):
    """Figs. 7-8: joint tracking and errors, with the PPSMC bounds ±δψ(t)."""
    first = next(iter(runs.values())).result
    nv = first.v.shape[1]
    fig = new_figure((13, 2.3 * nv + 0.6))
    axes = fig.subplots(nv, 3, squeeze=False, sharex="col")
    for j in range(nv):
        axes[j, 0].plot(first.t, first.q_d[:, j], "k--", lw=1, label="desired")
        for name, r in runs.items():
            res, c = r.result, color_of(name)
            e = r.error[:, j]
            axes[j, 0].plot(res.t, res.q[:, j], color=c, lw=1, label=run_label(name, r))
            mark_stop(axes[j, 0], r, c, res.q[-1, j])
            for ax in axes[j, 1:]:
                ax.plot(res.t, e, color=c, lw=1)
                if res.bound is not None:
                    ax.plot(res.t, res.bound[:, j], ":", color=c, lw=1)
                    ax.plot(res.t, -res.bound[:, j], ":", color=c, lw=1)
                mark_stop(ax, r, c, _stop_value(r, j, e[-1]))
        axes[j, 0].set_ylabel(f"q{j + 1} [rad]")
        axes[j, 1].set_ylabel(f"e{j + 1} [rad]")
        for ax in axes[j]:
            plain_ticks(ax)
    axes[0, 2].set_xlim(0, min(1.0, scenario.timing.duration))
    axes[0, 2].set_title("first second; dotted: ±δψ(t)", fontsize=9)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    figure_legend(fig)
    return fig


def _stop_value(run: Run, joint: int, last: float) -> float:
    """Where to put a run's stop cross on joint ``joint``'s error panel."""
    div = run.result.divergence
    if isinstance(div, BoundViolation) and div.joint == joint:
        return div.value
    return last


def _inset_peak(ax, t, tau, color, limit: float | None) -> None:
    """Inset of the first INSET_SECONDS with the true peak annotated."""
    window = t <= INSET_SECONDS
    inset = ax.inset_axes((0.56, 0.52, 0.42, 0.44), label="peak inset")
    inset.plot(t[window], tau[window], color=color, lw=0.8)
    k = int(np.argmax(np.abs(tau)))
    inset.plot(t[k], tau[k], "v" if tau[k] > 0 else "^", color="k", ms=5)
    inset.text(
        0.97,
        0.93,
        f"first {INSET_SECONDS:g} s\npeak {tau[k]:.4g} N m\nat t = {t[k]:.3f} s",
        transform=inset.transAxes,
        fontsize=6.5,
        ha="right",
        va="top",
    )
    if limit is not None:
        for sign in (1, -1):
            inset.axhline(sign * limit, color="k", ls="--", lw=0.6)
    inset.set_xlim(0, INSET_SECONDS)
    inset.tick_params(labelsize=6)


def torque_figure(runs: Mapping[str, Run], scenario: Scenario):
    """Fig. 9: torques, one panel per joint and controller, with the peak inset.

    The main panel's y range covers the 0.25-99.75th percentiles (the steady
    part); the inset shows the first :data:`INSET_SECONDS` with the true peak.
    """
    names = list(runs)
    nv = next(iter(runs.values())).result.tau.shape[1]
    limits = scenario.conditions.torque_limit
    fig = new_figure((4.2 * len(names), 2.3 * nv + 0.8))
    axes = fig.subplots(nv, len(names), squeeze=False, sharex=True)
    for col, name in enumerate(names):
        r = runs[name]
        res, c = r.result, color_of(name)
        axes[0, col].set_title(run_label(name, r), fontsize=9)
        for j in range(nv):
            ax, tau = axes[j, col], res.tau[:, j]
            ax.plot(res.t, tau, color=c, lw=0.6)
            lo, hi = np.percentile(tau, [0.25, 99.75])
            span = max(hi - lo, 1e-6 * max(1.0, abs(hi)))
            # Data in the lower half: the inset sits in the upper right.
            ax.set_ylim(lo - 0.1 * span, hi + 1.3 * span)
            limit = None
            if limits:
                limit = float(limits[j] if len(limits) > 1 else limits[0])
            _inset_peak(ax, res.t, tau, c, limit)
            mark_stop(ax, r, c, tau[-1])
            plain_ticks(ax)
            if col == 0:
                ax.set_ylabel(f"τ{j + 1} [N m]")
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    fig.suptitle(
        "Control torques: main panels 0.25-99.75th percentile range, insets the "
        "true peak",
        fontsize=10,
    )
    return fig


def sliding_figure(runs: Mapping[str, Run], scenario: Scenario):
    """|s_i(t)| on a log axis, one panel per joint and controller (units differ)."""
    names = list(runs)
    nv = next(iter(runs.values())).result.s.shape[1]
    fig = new_figure((3.6 * len(names) + 0.5, 1.9 * nv + 1.1))
    axes = fig.subplots(nv, len(names), squeeze=False, sharex=True)
    for col, name in enumerate(names):
        r = runs[name]
        res, c = r.result, color_of(name)
        phi = switching_width(name, scenario.gains_for(name))
        axes[0, col].set_title(
            f"{run_label(name, r)}\n[{describe(name).surface_text}]", fontsize=9
        )
        for j in range(nv):
            ax = axes[j, col]
            ax.semilogy(res.t, _log(res.s[:, j]), color=c, lw=0.6)
            if phi is not None:
                ax.axhline(phi, color="k", ls="--", lw=0.8, label="boundary layer φ")
            mark_stop(ax, r, c, float(_log(res.s[-1:, j])[0]))
            if col == 0:
                ax.set_ylabel(f"|s{j + 1}|")
            ax.tick_params(labelsize=7)
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    fig.suptitle("Sliding variables |s(t)| (log scale)", fontsize=10)
    figure_legend(fig)
    return fig


def _prescribed(runs: Mapping[str, Run]) -> dict[str, Run]:
    return {n: r for n, r in runs.items() if r.result.bound is not None}


def normalised_error_figure(runs: Mapping[str, Run], scenario: Scenario):
    """PPSMC's ν(t) = e/ψ against ±δ (linear) and |ν| against δ (log)."""
    prescribed = _prescribed(runs)
    nv = next(iter(prescribed.values())).result.v.shape[1]
    fig = new_figure((11, 2.0 * nv + 1.0))
    axes = fig.subplots(nv, 2, squeeze=False, sharex=True)
    for name, r in prescribed.items():
        res, c = r.result, color_of(name)
        delta = controller_class(name).bound_fraction(scenario.gains_for(name), nv)
        assert res.bound is not None and delta is not None  # filtered above
        nu = delta * r.error / res.bound  # ψ = bound / δ
        for j in range(nv):
            label = run_label(name, r) if j == 0 else None
            axes[j, 0].plot(res.t, nu[:, j], color=c, lw=0.8, label=label)
            axes[j, 1].semilogy(res.t, _log(nu[:, j]), color=c, lw=0.8)
            for sign in (1, -1):
                axes[j, 0].axhline(sign * delta[j], color=c, ls="--", lw=0.8)
            axes[j, 1].axhline(delta[j], color=c, ls="--", lw=0.8)
            div = res.divergence
            y = nu[-1, j]
            if isinstance(div, BoundViolation) and div.joint == j:
                y = float(np.sign(div.value) * delta[j])
            mark_stop(axes[j, 0], r, c, y)
            mark_stop(axes[j, 1], r, c, abs(y))
            axes[j, 0].set_ylabel(f"ν{j + 1} = e{j + 1}/ψ{j + 1}")
            axes[j, 1].set_ylabel(f"|ν{j + 1}|")
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    axes[0, 0].set_title(
        "normalised error; dashed: ±δ (the law needs |ν| < δ)", fontsize=9
    )
    axes[0, 1].set_title("|ν| on a log scale; dashed: δ", fontsize=9)
    figure_legend(fig)
    return fig


def sliding_curve(name: str, gains: Gains, joint: int, nv: int, e: np.ndarray):
    """ė on the surface s = 0 as a function of e, or None (the law's own curve).

    See :meth:`~toolkit.control.Controller.sliding_curve`.
    """
    return controller_class(name).sliding_curve(gains, joint, nv, e)


def phase_figure(runs: Mapping[str, Run], scenario: Scenario):
    """Phase portraits e-ė per joint and controller, with the sliding line."""
    names = list(runs)
    nv = next(iter(runs.values())).result.v.shape[1]
    fig = new_figure((3.3 * len(names) + 0.5, 2.5 * nv + 0.9))
    axes = fig.subplots(nv, len(names), squeeze=False)
    for col, name in enumerate(names):
        r = runs[name]
        res, c = r.result, color_of(name)
        gains = scenario.gains_for(name)
        title = run_label(name, r)
        if sliding_curve(name, gains, 0, nv, np.zeros(1)) is None:
            title += (
                "\ns = 0 moves with ψ(t): not drawn"
                if describe(name).prescribed
                else "\nno sliding surface"
            )
        axes[0, col].set_title(title, fontsize=9)
        for j in range(nv):
            ax = axes[j, col]
            e = r.error[:, j]
            de = res.v[:, j] - res.v_d[:, j]
            ax.plot(e, de, color=c, lw=0.8)
            ax.plot(e[0], de[0], "o", color=c, ms=4, label="start")
            if res.diverged:
                ax.plot(e[-1], de[-1], "x", color=c, ms=9, mew=2, gid=DIVERGENCE_GID)
            e_span = max(float(np.ptp(e)), 1e-12)
            d_span = max(float(np.ptp(de)), 1e-12)
            xlim = (e.min() - 0.08 * e_span, e.max() + 0.08 * e_span)
            ylim = (de.min() - 0.08 * d_span, de.max() + 0.08 * d_span)
            grid = np.linspace(*xlim, 401)
            curve = sliding_curve(name, gains, j, nv, grid)
            if curve is not None:
                ax.plot(grid, curve, "k--", lw=0.8, label="sliding line s = 0")
            ax.set_xlim(*xlim)
            ax.set_ylim(*ylim)
            ax.ticklabel_format(style="sci", scilimits=(-2, 3), useOffset=False)
            ax.locator_params(nbins=5)
            ax.tick_params(labelsize=7)
            if col == 0:
                ax.set_ylabel(f"ė{j + 1} [rad/s]")
            ax.set_xlabel(f"e{j + 1} [rad]", fontsize=8)
    figure_legend(fig, ncol=2)
    return fig


#: Figure builders by file name; the PPSMC-only ones are skipped without PPSMC.
def _stateful(runs: Mapping[str, Run]) -> dict[str, Run]:
    return {n: r for n, r in runs.items() if r.result.state is not None}


def state_figure(runs: Mapping[str, Run], scenario: Scenario):
    """Each stateful law's state next to its s(t): one row per law.

    Left: s_i(t) of every joint; right: every field of the law's state
    (super-twisting's w, the adaptive gain, ISMC's z, the observer's dob_z).
    """
    stateful = _stateful(runs)
    fig = new_figure((9.0, 2.4 * len(stateful) + 0.9))
    axes = fig.subplots(len(stateful), 2, squeeze=False, sharex=True)
    for row, (name, r) in enumerate(stateful.items()):
        res, c = r.result, color_of(name)
        left, right = axes[row]
        nv = res.s.shape[1]
        for j in range(nv):
            shade = 0.35 + 0.65 * (j + 1) / nv
            left.plot(
                res.t, res.s[:, j], color=c, alpha=shade, lw=0.7, label=f"s{j + 1}"
            )
        left.set_ylabel(f"{run_label(name, r)}\ns [{describe(name).surface_unit}]")
        styles = ("-", "--", ":", "-.")
        state = res.state or {}
        for k, (field_name, values) in enumerate(state.items()):
            for j in range(nv):
                right.plot(
                    res.t,
                    values[:, j],
                    color=c,
                    ls=styles[k % len(styles)],
                    alpha=0.35 + 0.65 * (j + 1) / nv,
                    lw=0.8,
                    label=f"{field_name}{j + 1}",
                )
        right.set_ylabel("state")
        for ax in (left, right):
            ax.tick_params(labelsize=7)
            ax.legend(fontsize=6, ncol=min(nv, 4), loc="upper right")
    for ax in axes[-1]:
        ax.set_xlabel("t [s]")
    fig.suptitle("The laws' state next to s(t)", fontsize=10)
    return fig


FIGURES: Mapping[str, Callable] = {
    "ee_path.png": path_figure,
    "cartesian_tracking.png": cartesian_figure,
    "cartesian_error_log.png": cartesian_log_figure,
    "joint_tracking.png": joint_figure,
    "torques.png": torque_figure,
    "sliding_variable.png": sliding_figure,
    "normalised_error.png": normalised_error_figure,
    "phase_portrait.png": phase_figure,
    "law_state.png": state_figure,
}


def make_figures(runs: Mapping[str, Run], scenario: Scenario) -> dict:
    """Every figure by file name.

    ``normalised_error.png`` needs a PPSMC run, ``law_state.png`` a law with
    state (STA, ASMC, ISMC, an observer).
    """
    figures = {}
    for file_name, build in FIGURES.items():
        if build is normalised_error_figure and not _prescribed(runs):
            continue
        if build is state_figure and not _stateful(runs):
            continue
        figures[file_name] = build(runs, scenario)
    return figures


def save_figures(
    runs: Mapping[str, Run], scenario: Scenario, folder: str | Path
) -> list[Path]:
    """Write every figure of :func:`make_figures` to ``folder``; return paths."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    return [
        save_figure(fig, folder / name)
        for name, fig in make_figures(runs, scenario).items()
    ]

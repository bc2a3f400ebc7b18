"""The robustness study: controllers × conditions on the paper scenario.

Conditions (all on the paper's 2-DoF arm and circle, 1 ms control period):

- ``nominal``: the paper's experiment;
- ``disturbance``: the ``paper`` torque disturbance (our reading of Fig. 10:
  d1 = 2 sin(πt) + 1 N m, d2 = sin(πt) N m);
- ``mismatch``: plant links 20 % heavier and a 0.5 kg payload at the end
  effector, the controller keeping the nominal model;
- ``noise``: Gaussian measurement noise, 1e-4 rad on q and 1e-3 rad/s on q̇
  (seed 0);
- ``saturation``: actuators limited to 50 N m (SMC's nominal peak is 35 N m);
- ``combined``: all four at once.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from ..control.robust_ppsmc import RobustPPSMCGains
from ..control.smc import SMCGains
from ..sim.conditions import Conditions
from ..sim.disturbances import PaperDisturbance
from .engine import Trial, run_trials
from .experiment import Run
from .metrics import cartesian_error
from .scenario import Scenario, paper_scenario

#: The study's conditions by name.
STUDY_CONDITIONS: Mapping[str, Conditions] = {
    "nominal": Conditions(),
    "disturbance": Conditions(disturbance=PaperDisturbance()),
    "mismatch": Conditions(mass_scale=1.2, payload=0.5),
    "noise": Conditions(noise_q=1e-4, noise_v=1e-3),
    "saturation": Conditions(torque_limit=(50.0,)),
    "combined": Conditions(
        disturbance=PaperDisturbance(),
        mass_scale=1.2,
        payload=0.5,
        noise_q=1e-4,
        noise_v=1e-3,
        torque_limit=(50.0,),
    ),
}

STUDY_CONTROLLERS = ("smc", "ftsmc", "ppsmc", "ntsmc", "rppsmc", "ct")

#: Switching-law variants compared on the nominal run: label -> (name, gains).
SWITCHING_VARIANTS = {
    "smc sign": ("smc", SMCGains()),
    "smc sat φ=0.05": ("smc", SMCGains(switching="sat", phi=0.05)),
    "smc tanh φ=0.05": ("smc", SMCGains(switching="tanh", phi=0.05)),
    "rppsmc sign": ("rppsmc", RobustPPSMCGains(switching="sign")),
    "rppsmc sat φ=10": ("rppsmc", RobustPPSMCGains()),
}


@dataclass
class StudyResult:
    """Every run of a robustness study.

    Attributes:
        scenario: The nominal scenario.
        runs: runs[condition][controller].
        switching: The switching-law comparison, by variant label (nominal,
            at most 3 s), or empty if it was not run.
    """

    scenario: Scenario
    runs: dict[str, dict[str, Run]]
    switching: dict[str, Run]


def study(
    controllers: Iterable[str] = STUDY_CONTROLLERS,
    conditions: Iterable[str] = tuple(STUDY_CONDITIONS),
    duration: float = 10.0,
    progress: Callable[[int, int, str, str], None] | None = None,
    switching: bool = True,
) -> StudyResult:
    """Run every controller under every condition, once each.

    The switching comparison (:data:`SWITCHING_VARIANTS`) runs on the
    nominal scenario over min(duration, 3 s) when ``switching`` is true.
    Everything goes through :func:`~toolkit.study.engine.run_trials`: the
    circle's IK is solved once per time grid, and each controller runs
    under all conditions in one batch. ``progress(i, total, condition,
    controller)`` is called for each run as its batch starts.

    Raises:
        ToolkitError: a run that cannot start (nothing is simulated then).
    """
    paper = paper_scenario()
    base = dataclasses.replace(
        paper, timing=dataclasses.replace(paper.timing, duration=duration)
    )
    cells = [(c, n) for n in controllers for c in conditions]
    trials = [
        Trial(dataclasses.replace(base, conditions=STUDY_CONDITIONS[c]), n)
        for c, n in cells
    ]
    labels = {id(t): cell for t, cell in zip(trials, cells)}
    count = iter(range(1, len(trials) + 1))

    def announce(group: Sequence[Trial]) -> None:
        for trial in group:
            if id(trial) in labels and progress is not None:
                progress(next(count), len(trials), *labels[id(trial)])

    if switching:
        short = dataclasses.replace(
            base, timing=dataclasses.replace(base.timing, duration=min(duration, 3.0))
        )
        trials += [
            Trial(dataclasses.replace(short, gains={name: gains}), name)
            for name, gains in SWITCHING_VARIANTS.values()
        ]
    outcomes = run_trials(trials, strict=True, progress=announce)
    done = [o.run for o in outcomes]
    runs: dict[str, dict[str, Run]] = {c: {} for c in conditions}
    for (c, n), r in zip(cells, done):
        assert r is not None  # strict: every trial ran
        runs[c][n] = r
    compared = {
        label: r
        for label, r in zip(SWITCHING_VARIANTS, done[len(cells) :])
        if r is not None
    }
    return StudyResult(base, runs, compared)


def late_start(t: np.ndarray) -> float:
    """Start of the "late" window: 2 s, or half of a shorter run."""
    return min(2.0, 0.5 * float(t[-1]))


def _fmt(x: float | None, fmt: str = ".2e") -> str:
    return "–" if x is None else format(x, fmt)


def late_error(run: Run, projection: np.ndarray) -> np.ndarray:
    """Largest |error| per reported axis after :func:`late_start` [m]."""
    res = run.result
    axes = {str(i): tuple(row) for i, row in enumerate(projection)}
    err = cartesian_error(res, axes)
    return np.abs(err[res.t >= late_start(res.t)]).max(axis=0)


def markdown_table(result: StudyResult) -> str:
    """One row per (condition, controller); columns for every axis and joint.

    "After 2 s" means the second half for runs shorter than 4 s.
    """
    axes = [a.upper() for a in result.scenario.axes]
    first = next(r for by in result.runs.values() for r in by.values())
    joints = [f"τ{j + 1}" for j in range(first.result.tau.shape[1])]
    ax, jt = ", ".join(axes), ", ".join(joints)
    lines = [
        f"| condition | controller | RMSE {ax} [m] | max error {ax} [m] | "
        f"max error after 2 s {ax} [m] | settling [s] | peak {jt} [N m] | "
        f"chattering {jt} [N m/s] | bound violations | diverged |",
        "|---|---|---|---|---|---|---|---|---|---|",
    ]
    labels = list(result.scenario.axes)
    for cond, by_ctrl in result.runs.items():
        for name, r in by_ctrl.items():
            m, res = r.metrics, r.result
            if m is None:
                div = res.divergence
                when = f"at {div.time:.3f} s" if div else "?"
                lines.append(
                    f"| {cond} | {name} | – | – | – | – | – | – | – | {when} |"
                )
                continue
            late = late_error(r, result.scenario.projection)
            rmse = ", ".join(f"{m.rmse[a]:.2e}" for a in labels)
            worst = ", ".join(f"{m.max_error[a]:.2e}" for a in labels)
            peak = ", ".join(f"{v:.1f}" for v in m.peak_torque.values())
            chat = ", ".join(f"{v:.0f}" for v in m.chattering_index.values())
            lines.append(
                f"| {cond} | {name} | {rmse} | {worst} "
                f"| {', '.join(f'{x:.1e}' for x in late)} "
                f"| {_fmt(m.settling_time_s, '.3f')} | {peak} | {chat} "
                f"| {m.bound_violations} | no |"
            )
    return "\n".join(lines)


def switching_table(result: StudyResult) -> str:
    """Markdown rows of the switching-law comparison."""
    labels = ", ".join(a.upper() for a in result.scenario.axes)
    rows = [
        "| variant | chattering [N m/s] per joint | max error after 2 s "
        f"{labels} [m] |",
        "|---|---|---|",
    ]
    for label, r in result.switching.items():
        m = r.metrics
        if m is None:
            rows.append(f"| {label} | – | diverged |")
            continue
        late = late_error(r, result.scenario.projection)
        chat = ", ".join(f"{v:.0f}" for v in m.chattering_index.values())
        rows.append(f"| {label} | {chat} | {', '.join(f'{x:.1e}' for x in late)} |")
    return "\n".join(rows)

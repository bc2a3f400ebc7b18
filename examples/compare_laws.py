"""Every law tuned under the same 50 N m budget: the chattering-accuracy trade-off.

Tunes each law (the paper's three, NTSMC, RPPSMC, STA, ASMC, ISMC, each with
and without the disturbance observer, and sat boundary-layer variants of the
switching laws) with the toolkit's tuner (differential evolution,
:func:`toolkit.sweep.tuning.tune`) on the paper arm under a 50 N m torque
limit (the tuning runs saturate there and peak |tau| <= 50 N m is a
constraint). The objective is Cartesian RMSE + W x mean chattering index,
on the nominal arm (``--objective nominal``, the default), on the disturbed
case (``disturbed``: the paper disturbance plus a 20 % mass mismatch) or
both. Then runs each objective's gains nominal and disturbed; writes a
table (Markdown: accuracy, chattering, whether s stays in its band after
the transient, :mod:`toolkit.study.sliding`), the Pareto fronts with ties
(:mod:`toolkit.study.pareto`), the diverged runs' time, joint and reason,
a Pareto figure of chattering index against Cartesian RMSE and the tuned
gains (JSON, also the cache: a rerun with the same settings reuses them).

The cache is an input like any other: it is reused only when it was made by
the same settings, budget and toolkit code (version and a digest of the
sources and URDFs that run the tuning), and each gain only when it lies in
its search interval; anything else (not JSON, another shape, a gain out of
bounds) is named on one ``warning:`` line and tuned again. Bad values and
outputs that cannot be written (``--out`` a file, the cache a folder) are
one line and exit 2 before any tuning; a disk that fills later is one line
and exit 2; Ctrl+C 130, SIGTERM 143. The native loop runs each batch on
``--threads`` threads (default: min(2, CPUs); the numbers do not depend on
it).

    python examples/compare_laws.py --out out/compare --objective both
    python examples/compare_laws.py --out out/compare --default-gains
"""

from __future__ import annotations

import argparse
import dataclasses
import hashlib
import json
import math
import os
import sys
import time
from pathlib import Path
from typing import Any

if __name__ == "__main__":  # Ctrl+C or SIGTERM while the toolkit loads: one line
    import _loading  # noqa: F401

import numpy as np

import toolkit
from toolkit.cli.terminal import fail, run_program
from toolkit.control.registry import describe
from toolkit.exceptions import InvalidParameter, ToolkitError
from toolkit.outputs import check_output_dir, check_output_file, write_text
from toolkit.sim.conditions import Conditions
from toolkit.sim.disturbances import PaperDisturbance
from toolkit.sim.loop import MAX_NATIVE_THREADS, using_native_threads
from toolkit.study import paper_scenario, prepare
from toolkit.study.engine import Trial, run_trials
from toolkit.study.parameters import parameter, with_parameters
from toolkit.study.pareto import Membership, Tie, pareto_front
from toolkit.study.sliding import band_width, sliding_summary
from toolkit.sweep import SweepSpec
from toolkit.sweep.tuning import Bound, Evaluator, TuningSpec, tune
from toolkit.task import Timing

LAWS = ("smc", "ftsmc", "ppsmc", "ntsmc", "rppsmc", "sta", "asmc", "ismc")
#: Laws with a sat boundary-layer variant (their gains have switching/phi).
LAYERED = ("smc", "ntsmc", "asmc", "ismc")
#: Width φ of the sat variants' boundary layer (fixed, not tuned).
PHI = 0.05
#: The torque budget [N m], every joint.
LIMIT = 50.0
#: Search interval (field, low, high) of each law's tuned gains.
SEARCH = {
    "smc": (("lam", 1.0, 40.0), ("k1", 0.5, 50.0), ("k2", 0.5, 60.0)),
    "ftsmc": (("alpha", 1.0, 40.0), ("k3", 0.5, 50.0), ("k4", 0.5, 60.0)),
    "ppsmc": (("mu", 0.5, 20.0), ("c", 5.0, 200.0), ("k6", 1.0, 100.0)),
    "ntsmc": (("beta", 1.0, 40.0), ("k", 1.0, 200.0), ("eta", 0.5, 60.0)),
    "rppsmc": (("mu", 0.5, 20.0), ("c", 5.0, 200.0), ("eta", 1.0, 100.0)),
    "sta": (("lam", 1.0, 40.0), ("k1", 1.0, 40.0), ("k2", 1.0, 150.0)),
    "asmc": (("lam", 1.0, 40.0), ("k1", 0.5, 50.0), ("k_max", 1.0, 60.0)),
    "ismc": (("lam", 1.0, 40.0), ("k1", 0.5, 50.0), ("k2", 0.5, 60.0)),
}
#: Search interval of the observer gain L [1/s] of the +dob variants.
OBSERVER_BOUND = ("observer.gain", 2.0, 300.0)
#: Name of the tuned gains (and cache) file in --out.
GAINS_FILE = "tuned_gains.json"


@dataclasses.dataclass(frozen=True)
class Variant:
    """One compared law: its label, controller name and fixed gain values."""

    label: str
    controller: str
    fixed: tuple[tuple[str, Any], ...] = ()
    #: The case it is tuned on, a key of :data:`OBJECTIVES`.
    objective: str = "nominal"

    @property
    def law(self) -> str:
        """The law without the observer (``smc+dob`` -> ``smc``)."""
        return self.controller.removesuffix("+dob")

    def bounds(self) -> tuple[Bound, ...]:
        """The tuned gains' search intervals."""
        own = tuple(Bound(f"{self.law}.{f}", lo, hi) for f, lo, hi in SEARCH[self.law])
        return (*own, Bound(*OBSERVER_BOUND)) if self.law != self.controller else own

    def tuned_on(self, objective: str) -> Variant:
        """The same variant tuned on another objective (a key of OBJECTIVES)."""
        return dataclasses.replace(self, objective=objective)


#: What each objective tunes on besides the budget: the nominal arm, or the
#: disturbed case of the evaluation (the paper disturbance, a 20 % heavier arm).
OBJECTIVES: dict[str, tuple[tuple[str, Any], ...]] = {
    "nominal": (),
    "disturbed": (
        ("scenario.disturbance", PaperDisturbance()),
        ("scenario.mass_scale", 1.2),
    ),
}
#: Where a non-nominal objective's gains (and cache) go, below --out.
OBJECTIVE_FOLDER = "tuned-{objective}"


def variants() -> list[Variant]:
    """Every compared variant, in table order."""
    out = []
    for law in LAWS:
        out += [Variant(law, law), Variant(f"{law}+dob", f"{law}+dob")]
        if law in LAYERED:
            layer = ((f"{law}.switching", "sat"), (f"{law}.phi", (PHI,)))
            out += [Variant(f"{v} sat", v, layer) for v in (law, f"{law}+dob")]
    return out


def gains_folder(out: Path, objective: str) -> Path:
    """The folder of an objective's tuned gains: --out itself for the nominal."""
    return (
        out
        if objective == "nominal"
        else out / OBJECTIVE_FOLDER.format(objective=objective)
    )


@dataclasses.dataclass(frozen=True)
class Settings:
    """The tuning's settings (a cached gain is reused only under equal ones)."""

    duration: float = 3.0
    popsize: int = 6
    maxiter: int = 12
    seed: int = 0
    chattering_weight: float = 1e-6
    #: scipy's stop test off: every variant gets all maxiter populations.
    tol: float = 0.0

    def spec(self, variant: Variant) -> TuningSpec:
        """The tuning of one variant under the budget."""
        fixed = (
            ("scenario.duration", self.duration),
            *variant.fixed,
            *OBJECTIVES[variant.objective],
        )
        return TuningSpec(
            SweepSpec((variant.controller,), fixed=fixed),
            variant.bounds(),
            popsize=self.popsize,
            maxiter=self.maxiter,
            seed=self.seed,
            chattering_weight=self.chattering_weight,
            torque_limit=LIMIT,
            tol=self.tol,
        )


def _entry_key(variant: Variant) -> dict[str, Any]:
    """What a cached entry must match besides the settings."""
    key = {
        "controller": variant.controller,
        "fixed": json.loads(json.dumps(variant.fixed)),
        "bounds": {b.key: [b.low, b.high] for b in variant.bounds()},
    }
    if variant.objective != "nominal":  # nominal entries keep their old key
        key["objective"] = variant.objective
    return key


#: Largest cache file read [bytes]; 24 entries take about 10 kB.
CACHE_BYTES = 1 << 20


def code_version() -> dict[str, Any]:
    """What made a tuning besides its settings: the budget and the toolkit's code.

    The code is the toolkit's version and a digest of the sources and URDFs
    a run goes through (the command lines and the viewer excluded).
    """
    root = Path(toolkit.__file__).resolve().parent
    digest = hashlib.sha256()
    for path in sorted(root.rglob("*")):
        rel = path.relative_to(root)
        if path.suffix in (".py", ".urdf") and rel.parts[0] not in ("cli", "viewer"):
            digest.update(rel.as_posix().encode() + b"\0" + path.read_bytes())
    return {
        "toolkit": toolkit.__version__,
        "sources": digest.hexdigest()[:16],
        "torque_limit": LIMIT,
    }


def _made(made_by: Any) -> str:
    """A cache's ``made_by`` in words."""
    if not isinstance(made_by, dict):
        return "unknown"
    return (
        f"toolkit {made_by.get('toolkit')}, sources {made_by.get('sources')}, "
        f"budget {made_by.get('torque_limit')} N m"
    )


def _warn(path: Path, why: str) -> None:
    print(f"warning: {path}: {why}; tuning again", file=sys.stderr)


def _read_cache(path: Path, settings: Settings) -> dict[str, dict]:
    """The cached entries tuned with these settings and this code ({} if none).

    A cache that cannot be used (unreadable, too large, not a JSON object,
    made with other settings or code) is named on one warning line, and
    its entries are tuned again.
    """
    try:
        if path.stat().st_size > CACHE_BYTES:
            _warn(path, f"larger than {CACHE_BYTES} bytes, not a cache of this program")
            return {}
        document = json.loads(path.read_bytes().decode("utf-8"))
    except FileNotFoundError:
        return {}
    except (OSError, ValueError, RecursionError) as err:
        _warn(path, f"not readable as JSON ({' '.join(str(err).split())})")
        return {}
    if not isinstance(document, dict) or not isinstance(document.get("gains"), dict):
        _warn(path, "not a JSON object with a 'gains' object")
        return {}
    if document.get("settings") != dataclasses.asdict(settings):
        return {}  # other settings: a cache miss, as documented
    made_by = code_version()
    if document.get("made_by") != made_by:
        was, now = _made(document.get("made_by")), _made(made_by)
        _warn(path, f"made by other code ({was}; this is {now})")
        return {}
    return dict(document["gains"])


def _number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _unusable(entry: Any, variant: Variant) -> str | None:
    """Why a cached entry cannot give the variant's gains, or None if it can."""
    if not isinstance(entry, dict):
        return "not a JSON object"
    if {k: entry.get(k) for k in _entry_key(variant)} != _entry_key(variant):
        return "tuned for another controller, fixed values or search bounds"
    best = entry.get("best")
    bounds = {b.key: b for b in variant.bounds()}
    if not isinstance(best, dict) or set(best) != set(bounds):
        return f"its gains are not {', '.join(bounds)}"
    for key, value in best.items():
        low, high = bounds[key].low, bounds[key].high
        if not (_number(value) and low <= value <= high):
            return (
                f"{key} = {value!r} is outside its search interval [{low:g}, {high:g}]"
            )
    if not (_number(entry.get("cost")) and not math.isnan(entry["cost"])):
        return f"cost {entry.get('cost')!r} is not a number"
    if not isinstance(entry.get("feasible"), bool):
        return "feasible is not true or false"
    if not (_number(entry.get("evaluations")) and entry["evaluations"] >= 0):
        return "evaluations is not a count"
    return None


def tuned_gains(
    todo: list[Variant], settings: Settings, folder: Path
) -> dict[str, dict]:
    """Each variant's tuned gains, from the cache in ``folder`` or tuned now.

    The cache (``GAINS_FILE``) is rewritten atomically after every variant;
    an entry that cannot be used is named on one warning line and tuned again.
    """
    path = folder / GAINS_FILE
    cache = _read_cache(path, settings)
    for variant in todo:
        entry = cache.get(variant.label)
        if entry is not None:
            why = _unusable(entry, variant)
            if why is None:
                continue
            _warn(path, f"entry {variant.label!r}: {why}")
        start = time.perf_counter()
        result = tune(settings.spec(variant))
        cache[variant.label] = {
            **_entry_key(variant),
            "best": result.best,
            "cost": result.cost,
            "feasible": result.feasible,
            "evaluations": result.evaluations,
        }
        document = {
            "settings": dataclasses.asdict(settings),
            "made_by": code_version(),
            "gains": cache,
        }
        write_text(path, json.dumps(document, indent=2) + "\n")
        print(
            f"tuned {variant.label}: cost {result.cost:.4g}"
            f"{'' if result.feasible else ' (INFEASIBLE)'}, {result.evaluations} "
            f"runs, {time.perf_counter() - start:.1f} s",
            file=sys.stderr,
        )
    return cache


def scenario_of(base, variant: Variant, best: dict[str, float]):
    """The base scenario with the variant's fixed values and its tuned gains."""
    values = (*variant.fixed, *((k, parameter(k).check(v)) for k, v in best.items()))
    return with_parameters(base, values)


#: End of the transient [s]: the sliding columns read s(t) for t >= AFTER
#: (for t >= half the run in a run shorter than 2 AFTER).
AFTER = 1.0
#: The band |s| <= w of a law without a boundary layer, by the unit of its s:
#: the sat variants' φ for rad/s (and PPSMC's 1/s), 1e-3 rad for NTSMC's s
#: (s ≈ e near the surface). A layered law's band is its own φ.
THRESHOLDS = {"rad/s": PHI, "1/s": PHI, "rad": 1e-3}
#: Ties of the front: RMSE below the table's 0.01 mm, chattering below 1 %
#: (the table's 3 significant digits). The runs are deterministic (a rerun
#: is equal bit for bit), so there is no run-to-run spread to add.
TIES = (Tie(absolute=0.01), Tie(relative=0.01))


def tuned_text(objective: str) -> str:
    """The objective as the table says it: tuned nominal, or default gains."""
    return "default gains" if objective == "default" else f"tuned {objective}"


def divergence_of(outcome) -> str:
    """What stopped a run: when, which joint, why (or why it did not start)."""
    if outcome.run is None:
        return f"did not run: {outcome.error}"
    d = outcome.run.result.divergence
    return f"t = {d.time:.3f} s, q{d.joint + 1}: {d.reason}"


def row(label, case, outcome, objective="nominal", width=PHI):
    """The table row of one run (None entries when it did not run).

    ``width`` is the band of the sliding columns (:func:`band_width`).
    """
    m = None if outcome.run is None else outcome.run.metrics
    if m is None or outcome.run.result.diverged:
        return {
            "law": label, "objective": objective, "case": case, "diverged": True,
            "divergence": divergence_of(outcome),
        }  # fmt: skip
    result = outcome.run.result
    after = min(AFTER, result.duration / 2)
    slide = sliding_summary(result.t, result.s, width, after)
    return {
        "law": label,
        "objective": objective,
        "case": case,
        "rmse_mm": 1e3 * math.hypot(m.rmse["x"], m.rmse["y"]),
        "settling_s": m.settling_time_s,
        "peak_torque": max(m.peak_torque.values()),
        "chattering": float(np.mean(list(m.chattering_index.values()))),
        "violations": m.bound_violations,
        "band": width,
        "inside": float(np.min(slide.inside)),
        "flips": float(np.min(slide.flips_per_s)),
        "median_s": float(np.max(slide.median_abs)),
        "slides": slide.slides,
        "diverged": False,
    }


#: The table's columns after law, tuned on, case.
COLUMNS = (
    "RMSE [mm]", "settling [s]", "peak τ [N m]", "chattering [N m/s]",
    "bound violations", "s in band [%]", "sign changes of s [1/s]", "slides",
)  # fmt: skip


def table(rows):
    """The rows as a Markdown table, the diverged runs' reasons below it.

    The sliding columns are the worst joint's: the least fraction of the
    samples after the transient with |s| <= w and the fewest sign changes.
    """
    lines = [
        "| law | tuned on | case | " + " | ".join(COLUMNS) + " |",
        "|" + "---|" * (3 + len(COLUMNS)),
    ]
    gone = []
    for r in rows:
        start = f"| {r['law']} | {r['objective']} | {r['case']} |"
        if r["diverged"]:
            lines.append(start + " diverged |" + " |" * (len(COLUMNS) - 1))
            gone.append(
                f"- {r['law']} ({tuned_text(r['objective'])}, {r['case']}): "
                f"{r['divergence']}"
            )
            continue
        settle = "-" if r["settling_s"] is None else f"{r['settling_s']:.3f}"
        lines.append(
            f"{start} {r['rmse_mm']:.2f} | {settle} | {r['peak_torque']:.1f} | "
            f"{r['chattering']:.3g} | {r['violations']} | {100 * r['inside']:.0f} | "
            f"{r['flips']:.0f} | {'yes' if r['slides'] else 'no'} |"
        )
    if gone:
        lines += ["", "Diverged (when, which joint, why):", "", *gone]
    return "\n".join(lines)


def gains_table(todo, gains):
    """The tuned gains as a Markdown table (``*``: within 1 % of a search bound)."""
    lines = ["| law | tuned gains | tuning cost | feasible |", "|---|---|---|---|"]
    for variant in todo:
        entry = gains[variant.label]
        cells = []
        for key, value in entry["best"].items():
            low, high = entry["bounds"][key]
            edge = min(value - low, high - value) <= 0.01 * (high - low)
            name = "L" if key == "observer.gain" else key.partition(".")[2]
            cells.append(f"{name} = {value:.3g}{'*' if edge else ''}")
        lines.append(
            f"| {variant.label} | {', '.join(cells)} | {entry['cost']:.4g} | "
            f"{'yes' if entry['feasible'] else 'no'} |"
        )
    return "\n".join(lines)


def pareto(rows):
    """Each run's place on its (objective, case) front, under :data:`TIES`.

    Returns ``{(law, objective, case): Membership}`` for the runs that did
    not diverge (diverged runs are never on a front); RMSE and chattering
    are minimised.
    """
    out = {}
    ran = [r for r in rows if not r["diverged"]]
    groups = sorted({(r.get("objective", "nominal"), r["case"]) for r in ran})
    for objective, case in groups:
        group = [
            r for r in ran if (r.get("objective", "nominal"), r["case"]) == (
                objective, case)
        ]  # fmt: skip
        marks = pareto_front([(r["rmse_mm"], r["chattering"]) for r in group], TIES)
        out.update({(r["law"], objective, case): m for r, m in zip(group, marks)})
    return out


def front_text(front):
    """The fronts as a Markdown list, ties marked."""
    lines = [
        "Pareto fronts (lower RMSE and chattering; ties: RMSE within 0.01 mm, "
        "chattering within 1 %):"
    ]
    keys = sorted(front, key=lambda k: (k[1], k[2], k[0]))
    for objective, case in sorted({(k[1], k[2]) for k in keys}):
        group = [k for k in keys if (k[1], k[2]) == (objective, case)]
        on = [
            k[0] + (" (only by a tie)" if front[k] is Membership.FRONT_BY_TIE else "")
            for k in group
            if front[k].on_front
        ]
        lines.append(f"- {tuned_text(objective)}, {case}: {', '.join(on)}")
        tie_off = [k[0] for k in group if front[k] is Membership.OFF_BY_TIE]
        if tie_off:
            lines.append(
                f"  - off only by the tie rule (exactly, nothing beats them): "
                f"{', '.join(tie_off)}"
            )
    return "\n".join(lines)


#: Top of a panel's RMSE axis, relative to its lowest RMSE (above: off scale).
Y_SPAN = 1.25


def _panel(ax, rows, front, objective, case):
    """One objective and case: every run, the front drawn as a line and numbered.

    Runs above ``Y_SPAN`` x the case's lowest RMSE are drawn on the top edge
    (▲) and named with their RMSE; diverged runs are named; a law on the
    front only by a tie is labelled "(tie)"; × marks a run that does not slide.
    """
    from matplotlib.ticker import NullFormatter

    mine = [r for r in rows if (r["objective"], r["case"]) == (objective, case)]
    ran = [r for r in mine if not r["diverged"]]

    def mark(r):
        return front.get((r["law"], objective, case))

    on = sorted((r for r in ran if mark(r).on_front), key=lambda r: r["chattering"])
    top = Y_SPAN * min((r["rmse_mm"] for r in ran), default=1.0)
    ax.plot([r["chattering"] for r in on], [r["rmse_mm"] for r in on], "k-", lw=0.6)
    for r in ran:
        color = describe(r["law"].split()[0].removesuffix("+dob")).color
        ax.scatter(
            r["chattering"],
            min(r["rmse_mm"], top),
            marker="^" if r["rmse_mm"] > top else "s" if "+dob" in r["law"] else "o",
            s=60 if r in on else 30,
            edgecolors=color,
            facecolors="none" if " sat" in r["law"] else color,
            linewidths=1.5 if r in on else 0.8,
            clip_on=False,
        )
        if not r["slides"]:
            ax.scatter(r["chattering"], min(r["rmse_mm"], top), marker="x",
                       s=14, color="k", linewidths=0.8, clip_on=False)  # fmt: skip
    for i, r in enumerate(on):
        ax.annotate(
            str(i + 1),
            (r["chattering"], r["rmse_mm"]),
            fontsize=7,
            xytext=(5, (-9, 3)[i % 2]),
            textcoords="offset points",
        )
    notes = ["front:"] + [
        f"{i + 1} {r['law']}" + (" (tie)" if mark(r) is Membership.FRONT_BY_TIE else "")
        for i, r in enumerate(on)
    ]
    notes += [
        f"off scale: {r['law']} ({r['rmse_mm']:.1f} mm)"
        for r in ran
        if r["rmse_mm"] > top
    ]
    gone = [r["law"] for r in mine if r["diverged"]]
    if gone:
        notes.append("diverged: " + ", ".join(gone))
    ax.text(0.02, 0.97, "\n".join(notes), fontsize=7, va="top", transform=ax.transAxes)
    ax.set_xscale("log")
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.set_ylim(top / Y_SPAN * 0.98, top * 1.01)
    ax.set_title(f"{tuned_text(objective)}, run {case} (line: front)", fontsize=10)
    ax.set_xlabel("chattering index, mean over joints [N m/s]")


def figure(rows, front, path, gains="tuned gains"):
    """Chattering index against RMSE: a row per objective, a column per case."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    objectives = list(dict.fromkeys(r["objective"] for r in rows))
    fig, axes = plt.subplots(
        len(objectives), 2, figsize=(10, 4.4 * len(objectives)), squeeze=False
    )
    for line, objective in zip(axes, objectives):
        for ax, case in zip(line, CASES):
            _panel(ax, rows, front, objective, case)
        line[0].set_ylabel("Cartesian RMSE [mm]")
    fig.legend(
        handles=[
            Line2D([], [], ls="", marker="o", color=describe(law).color, label=law)
            for law in LAWS
        ],
        fontsize=8,
        ncol=len(LAWS),
        loc="lower center",
    )
    fig.suptitle(
        f"Chattering vs accuracy, {gains}, |τ| ≤ {LIMIT:g} N m "
        f"(○ law, □ +dob, hollow: sat φ = {PHI:g}, ×: does not slide after "
        f"{AFTER:g} s)",
        fontsize=10,
    )
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    fig.savefig(path, dpi=100)
    plt.close(fig)


CASES = {
    "nominal": Conditions(torque_limit=(LIMIT,)),
    "disturbed": Conditions(
        torque_limit=(LIMIT,), disturbance=PaperDisturbance(), mass_scale=1.2
    ),
}


def evaluate(todo, gains, duration):
    """The rows of every variant's gains, nominal and disturbed.

    ``gains`` maps each objective to its tuned gains by label (``{}``: the
    laws' defaults).
    """
    base = dataclasses.replace(paper_scenario(), timing=Timing(duration))
    trials, keys = [], []
    for objective, tuned in gains.items():
        for case, conditions in CASES.items():
            for variant in todo:
                best = tuned.get(variant.label, {}).get("best", {})
                scenario = scenario_of(base, variant, best)
                trials.append(
                    Trial(
                        dataclasses.replace(scenario, conditions=conditions),
                        variant.controller,
                    )
                )
                threshold = THRESHOLDS[describe(variant.law).surface_unit]
                width = band_width(scenario.gains_for(variant.controller), threshold)
                keys.append((variant.label, case, objective, width))
    outcomes = run_trials(trials)
    return [
        row(label, case, o, objective, width)
        for (label, case, objective, width), o in zip(keys, outcomes)
    ]


#: --threads' default: both cores of a 2-core machine (a batch of 256 runs
#: 1.8x faster on two threads than on one, docs/performance.md), no more.
DEFAULT_THREADS = min(2, os.cpu_count() or 1)


def build_parser() -> argparse.ArgumentParser:
    """The command line."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", required=True, help="folder for the outputs")
    parser.add_argument(
        "--duration", type=float, default=10.0, help="evaluation runs [s] (default 10)"
    )
    parser.add_argument(
        "--default-gains", action="store_true", help="no tuning: the laws' defaults"
    )
    d = Settings()
    parser.add_argument(
        "--tune-duration", type=float, default=d.duration, help="tuning runs [s]"
    )
    parser.add_argument("--popsize", type=int, default=d.popsize, help="per gain")
    parser.add_argument("--maxiter", type=int, default=d.maxiter, help="generations")
    parser.add_argument("--seed", type=int, default=d.seed, help="of the evolution")
    parser.add_argument(
        "--chattering-weight",
        type=float,
        default=d.chattering_weight,
        help="W [m per N m/s] in the objective RMSE + W x chattering",
    )
    parser.add_argument(
        "--only", help="comma-separated labels (smc,smc+dob sat,...): a subset"
    )
    parser.add_argument(
        "--objective",
        choices=(*OBJECTIVES, "both"),
        default="nominal",
        help="the case the tuning runs (default nominal; both: two tunings, "
        "the disturbed one's gains in --out/tuned-disturbed)",
    )
    parser.add_argument(
        "--threads",
        type=int,
        default=DEFAULT_THREADS,
        help="threads the native loop runs each batch's runs on (default "
        f"{DEFAULT_THREADS}: min(2, CPUs); the same numbers on any count)",
    )
    return parser


def _selected(only: str | None) -> list[Variant]:
    every = variants()
    if only is None:
        return every
    labels = [x.strip() for x in only.split(",") if x.strip()]
    known = {v.label for v in every}
    unknown = [x for x in labels if x not in known]
    if unknown or not labels:
        raise InvalidParameter(
            f"--only {only}: unknown label(s) {', '.join(unknown) or '-'}; "
            f"known: {', '.join(v.label for v in every)}"
        )
    return [v for v in every if v.label in labels]


def _runs_of(option: str, value: float, runs: int) -> None:
    """Runs of ``value`` [s] prepare, ``runs`` logged at once (memory checked)."""
    try:
        base = with_parameters(paper_scenario(), {"scenario.duration": value})
        prepare(base, runs)
    except ToolkitError as err:
        raise InvalidParameter(f"{option} {value:g}: {err}") from None


def _checked(args: argparse.Namespace) -> tuple[list[Variant], Settings, Path]:
    """Every value, every tuning and every output checked, before any run."""
    todo = _selected(args.only)
    if args.seed < 0:
        raise InvalidParameter(f"--seed must be >= 0, got {args.seed} (use --seed 0)")
    if args.threads < 1:
        raise InvalidParameter(
            f"--threads must be >= 1, got {args.threads} (use --threads 1)"
        )
    if args.threads > MAX_NATIVE_THREADS:
        raise InvalidParameter(
            f"--threads must be <= {MAX_NATIVE_THREADS}, got {args.threads} "
            "(use --threads 2 on a 2-core machine)"
        )
    settings = Settings(
        args.tune_duration, args.popsize, args.maxiter, args.seed,
        args.chattering_weight,
    )  # fmt: skip
    objectives = _objectives(args)
    # every tuning of every objective checked before any run
    specs = [settings.spec(v.tuned_on(o)) for v in todo for o in objectives]
    if not args.default_gains:
        _runs_of("--tune-duration", settings.duration, max(
            s.popsize * len(s.bounds) for s in specs
        ))  # fmt: skip
        for spec in specs:
            Evaluator(spec)  # its scenario and the ends of every search interval
    _runs_of("--duration", args.duration, len(CASES) * len(todo))
    out = check_output_dir(args.out, "--out")
    for name in ("table.md", "pareto.png"):
        check_output_file(out / name, f"--out's {name}")
    for objective in () if args.default_gains else objectives:
        folder = gains_folder(out, objective)
        name = GAINS_FILE if folder == out else f"{folder.name}/{GAINS_FILE}"
        if folder != out:
            check_output_dir(folder, f"--out's {folder.name}")
        check_output_file(folder / GAINS_FILE, f"--out's {name}")
    return todo, settings, out


def _objectives(args: argparse.Namespace) -> tuple[str, ...]:
    """The objectives to tune on: ``--objective``, ``both`` meaning every one."""
    return tuple(OBJECTIVES) if args.objective == "both" else (args.objective,)


def main(argv=None) -> int:
    """Tune (or not), run every variant in both cases; write the outputs."""
    args = build_parser().parse_args(argv)
    try:
        todo, settings, out = _checked(args)
    except ToolkitError as err:  # one line, before any run
        return fail(err)
    with using_native_threads(args.threads):  # restored for a caller of main
        _compare(args, todo, settings, out)
    return 0


def _compare(args, todo, settings, out) -> None:
    """Tune, run and write the outputs (``main`` after its checks)."""
    objectives = _objectives(args)
    for objective in () if args.default_gains else objectives:
        gains_folder(out, objective).mkdir(parents=True, exist_ok=True)
    gains = (
        {"default": {}}
        if args.default_gains
        else {
            o: tuned_gains(
                [v.tuned_on(o) for v in todo], settings, gains_folder(out, o)
            )
            for o in objectives
        }
    )
    rows = evaluate(todo, gains, args.duration)
    front = pareto(rows)
    text = table(rows) + "\n\n" + front_text(front)
    for objective, tuned in gains.items():
        if tuned:
            text += f"\n\nTuned gains, tuned {objective} (L: observer.gain [1/s]):\n\n"
            text += gains_table(todo, tuned)
    write_text(out / "table.md", text + "\n")
    what = "default gains" if args.default_gains else "tuned gains"
    figure(rows, front, out / "pareto.png", what)
    print(text)
    print(f"wrote {out / 'table.md'} and {out / 'pareto.png'}", file=sys.stderr)


def program(argv=None) -> int:
    """:func:`main`; a write that fails after the checks (a full disk): exit 2."""
    try:
        return main(argv)
    except BrokenPipeError:  # stdout's reader left: run_program's case
        raise
    except OSError as err:
        return fail(InvalidParameter(f"writing the outputs failed: {err}"))


if __name__ == "__main__":
    run_program(program, "during the tuning or the runs")

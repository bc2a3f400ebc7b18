"""The scenario options the three programs share, and what they build.

``circle_tracking``, ``sweep`` and ``tune`` take the robot (``--robot``,
``--ee-frame``, ``--lock``, ``--package-dir``), the time grid
(``--duration``, ``--dt``, ``--substeps``), the path (``--path``,
``--orientation``), ``--set`` and ``--list-keys``,
and (circle_tracking) the condition options (``--disturbance``,
``--mismatch``, ``--noise``, ``--saturate``, ``--torque-limit``,
``--seed``, ``--velocity``; sweep and tune set the velocity sensing with
``--set sensing.velocity=...``). Each option is declared once here, with
each program's help text and default (a contract: extend, never rename);
:func:`add_options` adds them in the program's order.
:func:`build_scenario` (circle_tracking) and :func:`timing_values` /
:func:`sweep_spec` (sweep, tune) turn them into typed values.
"""

from __future__ import annotations

import argparse
import dataclasses
from collections.abc import Mapping
from typing import Any

from ..control.registry import controller_class
from ..exceptions import InvalidParameter
from ..study.scenario import Scenario, robot_scenario
from ..sweep.spec import SweepSpec
from ..task.timing import Timing
from .parsing import apply_overrides, with_condition_options
from .path_options import parse_orientation, parse_path, with_path_options

#: Programs that share the options.
PROGRAMS = ("circle_tracking", "sweep", "tune")

_SET_HELP = {
    "circle_tracking": "change a gain or scenario parameter, repeatable, e.g. "
    "ppsmc.psi0=0.25, smc.k2=5,5 (see --list-keys)",
    "sweep": "a gain or scenario parameter every run shares (repeatable)",
    "tune": "a gain or scenario parameter, as circle_tracking --set",
}

#: Option -> program -> add_argument keywords (the program's help and default).
OPTIONS: Mapping[str, Mapping[str, dict[str, Any]]] = {
    "--robot": {
        "circle_tracking": {
            "default": "planar_2dof",
            "help": "planar_2dof, an example-robot-data arm (ur5, panda, ...) or a "
            "URDF path (default: %(default)s)",
        },
        "sweep": {"help": "robot name or URDF (default: planar_2dof)"},
        "tune": {"default": "planar_2dof", "help": "robot or URDF"},
    },
    "--ee-frame": {
        "circle_tracking": {"help": "tracked frame (default: per robot)"},
        "sweep": {"help": "tracked frame (default: per robot)"},
    },
    "--lock": {
        "circle_tracking": {
            "help": "JOINT,... joints to lock (default: per robot, e.g. grippers)"
        },
        "sweep": {"help": "JOINT,... joints to lock (default: per robot)"},
    },
    "--package-dir": {
        "circle_tracking": {
            "action": "append",
            "default": [],
            "help": "folder where package:// meshes resolve (repeatable)",
        },
        "sweep": {"action": "append", "default": [], "help": "package:// folder"},
    },
    "--duration": {
        "circle_tracking": {
            "type": float,
            "default": 10.0,
            "help": "simulated time [s] (default: 10)",
        },
        "sweep": {"type": float, "help": "simulated time per run [s] (default: 10)"},
        "tune": {"type": float, "help": "simulated time [s] (default: 10)"},
    },
    "--dt": {
        "circle_tracking": {
            "type": float,
            "default": 1e-3,
            "help": "control period Ts [s] (default: 1e-3)",
        },
        "sweep": {"type": float, "help": "control period [s] (default: 1e-3)"},
        "tune": {"type": float, "help": "control period [s]"},
    },
    "--substeps": {
        "circle_tracking": {
            "type": int,
            "default": 1,
            "help": "RK4 steps per period (default: 1)",
        },
        "sweep": {"type": int, "help": "RK4 steps per period"},
    },
    "--path": {
        program: {
            "help": "what the frame tracks: circle (default, the paper's), "
            "lemniscate, line, waypoints:FILE (x,y,z [m] in the base frame, "
            "optional t, roll,pitch,yaw) or joints:FILE (t and one column per "
            "joint [rad], no IK); path.* keys change it (see --list-keys)"
        }
        for program in PROGRAMS
    },
    "--orientation": {
        program: {
            "help": "the frame's orientation: free (default, position only), hold "
            "(its start orientation), path (the waypoints' roll,pitch,yaw) or "
            "R,P,Y in rad; not free needs an arm with at least 6 joints"
        }
        for program in PROGRAMS
    },
    "--set": {
        program: {
            "dest": "overrides",
            "action": "append",
            "default": [],
            "metavar": "KEY=VALUE",
            "help": text,
        }
        for program, text in _SET_HELP.items()
    },
    "--list-keys": {
        "circle_tracking": {
            "action": "store_true",
            "help": "print every --set key and exit",
        },
        "sweep": {"action": "store_true", "help": "print every key and exit"},
    },
    "--disturbance": {
        "circle_tracking": {
            "help": "joint torque disturbance: none, paper, sin:A/F[/OFF[/PHASE]], "
            "step:T/V, joined by + (default: none)"
        },
    },
    "--mismatch": {
        "circle_tracking": {
            "help": "SCALE[,PAYLOAD]: plant masses x SCALE, + PAYLOAD kg at the end "
            "effector"
        },
    },
    "--noise": {
        "circle_tracking": {
            "help": "STD_Q[,STD_V]: measurement noise [rad, rad/s] (default: none)"
        },
    },
    "--saturate": {
        "circle_tracking": {
            "action": "store_true",
            "help": "saturate at the URDF effort limits",
        },
    },
    "--torque-limit": {
        "circle_tracking": {"help": "saturate at LIMIT[,...] N m"},
    },
    "--seed": {
        "circle_tracking": {
            "type": int,
            "help": "seed of the measurement noise, >= 0 (default: 0)",
        },
    },
    "--velocity": {
        "circle_tracking": {
            "metavar": "{exact,levant,fd}",
            "help": "the velocity the controller sees: exact (the plant's, "
            "default), levant (Levant's order-2 differentiator) or fd (filtered "
            "difference), both fed the measured q (after --noise) every Ts; "
            "settings: --set sensing.levant_lipschitz=L [rad/s^3], "
            "sensing.fd_cutoff=F [Hz]",
        },
    },
}

#: The robot options, in their order.
ROBOT = ("--robot", "--ee-frame", "--lock", "--package-dir")
#: The time-grid options, in their order.
TIMING = ("--duration", "--dt", "--substeps")
#: The path options, in their order.
PATH = ("--path", "--orientation")
#: The condition options of circle_tracking, in their order.
CONDITIONS = (
    "--disturbance",
    "--mismatch",
    "--noise",
    "--saturate",
    "--torque-limit",
    "--seed",
    "--velocity",
)


def add_options(parser: argparse.ArgumentParser, program: str, *names: str) -> None:
    """Add the named shared options, as ``program`` declares them, in order."""
    for name in names:
        parser.add_argument(name, **OPTIONS[name][program])


def lock_of(args: argparse.Namespace) -> tuple[str, ...] | None:
    """``--lock JOINT,...`` as names, or None for the robot's default."""
    if args.lock is None:
        return None
    return tuple(filter(None, args.lock.split(",")))


def build_scenario(args: argparse.Namespace) -> Scenario:
    """The scenario circle_tracking's options describe (robot, timing, --set).

    Raises:
        ToolkitError: for any bad value, with a one-line message.
    """
    scenario = robot_scenario(
        args.robot, args.ee_frame, lock_of(args), tuple(args.package_dir)
    )
    try:
        timing = Timing(args.duration, args.dt, args.substeps)
    except InvalidParameter as err:
        raise InvalidParameter(f"--duration/--dt/--substeps: {err}") from None
    conditions = with_condition_options(
        scenario.conditions,
        args.disturbance,
        args.mismatch,
        args.noise,
        args.saturate,
        args.torque_limit,
        args.seed,
    )
    scenario = dataclasses.replace(scenario, timing=timing, conditions=conditions)
    scenario = with_velocity_option(scenario, getattr(args, "velocity", None))
    scenario = with_path_options(
        scenario, getattr(args, "path", None), getattr(args, "orientation", None)
    )
    return apply_overrides(scenario, args.overrides)


def with_velocity_option(scenario: Scenario, velocity: str | None) -> Scenario:
    """The scenario with ``--velocity exact|levant|fd`` (None: left as it is).

    Raises:
        InvalidParameter: an unknown source, naming the option.
    """
    if velocity is None:
        return scenario
    try:
        sensing = dataclasses.replace(scenario.sensing, velocity=velocity)
    except InvalidParameter as err:
        raise InvalidParameter(f"--velocity {velocity}: {err}") from None
    return dataclasses.replace(scenario, sensing=sensing)


def path_values(args: argparse.Namespace) -> tuple[tuple[str, Any], ...]:
    """``--path`` (a built-in kind) and ``--orientation`` as typed key values.

    For the programs whose scenario is made of keys (sweep, tune): a file
    path and a roll-pitch-yaw have no key text, so they are refused here.

    Raises:
        InvalidParameter: a file kind (use circle_tracking for files).
    """
    values: list[tuple[str, Any]] = []
    if getattr(args, "path", None) is not None:
        kind, file = parse_path(args.path)
        if file is not None:
            raise InvalidParameter(
                f"--path {args.path}: a sweep or a tuning varies keys, and a file "
                "is not one; use --path circle|lemniscate|line"
            )
        values.append(("path.kind", kind))
    if getattr(args, "orientation", None) is not None:
        orientation = parse_orientation(args.orientation)
        key = "path.orientation" if isinstance(orientation, str) else "path.rpy"
        values.append((key, orientation))
    return tuple(values)


def timing_values(args: argparse.Namespace) -> tuple[tuple[str, Any], ...]:
    """The given ``--duration/--dt/--substeps`` as typed scenario values."""
    given = (
        ("scenario.duration", args.duration),
        ("scenario.dt", args.dt),
        ("scenario.substeps", getattr(args, "substeps", None)),
    )
    return tuple((key, value) for key, value in given if value is not None)


def sweep_spec(kwargs: dict[str, Any], seed_option: str = "--seed") -> SweepSpec:
    """``SweepSpec(**kwargs)``, the counts checked first with their options.

    Args:
        kwargs: The spec's fields.
        seed_option: The option its ``seed`` came from (smc-tune's
            ``--sample-seed``).

    Raises:
        InvalidParameter: one line naming the option or the key.
    """
    samples, seed = kwargs.get("samples", 1), kwargs.get("seed", 0)
    if samples < 1:
        raise InvalidParameter(f"--samples must be >= 1, got {samples}")
    if seed < 0:
        raise InvalidParameter(f"{seed_option} must be >= 0, got {seed}")
    if samples > 1 and not kwargs.get("distributions"):
        raise InvalidParameter("--samples needs at least one --sample KEY=DIST")
    controllers = tuple(kwargs.get("controllers", ()))
    try:
        laws = [controller_class(name).name for name in controllers]
    except InvalidParameter as err:
        raise InvalidParameter(f"--ctrl: {err}") from None
    if len(set(laws)) != len(laws):
        repeated = sorted({law for law in laws if laws.count(law) > 1})
        raise InvalidParameter(
            f"--ctrl: repeated controller in {','.join(controllers)} "
            f"({', '.join(repeated)} given twice, an alias counts as its law); "
            "give each law once"
        )
    if "controllers" in kwargs and not controllers:
        raise InvalidParameter("a sweep needs at least one controller (--ctrl)")
    return SweepSpec(**kwargs)

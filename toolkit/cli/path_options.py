"""``--path KIND[:FILE]`` and ``--orientation``: their grammar and the path they build.

``--path`` is ``circle`` (the default, the paper's), ``lemniscate`` or
``line`` (placed where the arm's paths go,
:func:`~toolkit.task.paths.placement.placed_from`),
``waypoints:FILE`` (``x,y,z`` [m] in the robot's base frame, optional ``t``
[s] and ``roll,pitch,yaw`` [rad]) or ``joints:FILE`` (``t`` [s] and one
column per joint [rad], no IK). ``--orientation`` is ``free`` (position
only), ``hold`` (the frame's start orientation), ``path`` (a waypoint
file's ``roll,pitch,yaw``) or ``R,P,Y`` in rad (a fixed orientation).
Every refusal is one line, before any simulation.
"""

from __future__ import annotations

import dataclasses

from ..exceptions import InvalidParameter, UnreachableTarget
from ..study.scenario import Scenario, robot_model, with_path
from ..task.ik.grid import ORIENTATION_MODES, check_reach
from ..task.paths.files import read_joint_trajectory, read_waypoints
from ..task.paths.placement import PLACED_KINDS, placed_from

#: The kinds ``--path`` takes, those with ``:FILE`` last.
PATH_KINDS = (*PLACED_KINDS, "waypoints", "joints")
#: The kinds that read a file.
FILE_KINDS = ("waypoints", "joints")


def parse_path(text: str) -> tuple[str, str | None]:
    """``KIND[:FILE]`` as (kind, file or None).

    Raises:
        InvalidParameter: an unknown kind, a file missing or not wanted.
    """
    kind, _, file = text.partition(":")
    kind = kind.strip().lower()
    if kind not in PATH_KINDS:
        raise InvalidParameter(
            f"--path: unknown kind {kind!r}; use one of circle, lemniscate, line, "
            "waypoints:FILE, joints:FILE"
        )
    if kind in FILE_KINDS and not file:
        raise InvalidParameter(f"--path {kind} needs a file: --path {kind}:FILE.csv")
    if kind not in FILE_KINDS and file:
        raise InvalidParameter(
            f"--path {kind} takes no file (only waypoints:FILE and joints:FILE do)"
        )
    return kind, file or None


def parse_orientation(text: str) -> str | tuple[float, float, float]:
    """``free``, ``hold``, ``path`` or ``R,P,Y`` [rad].

    Raises:
        InvalidParameter: neither a mode nor three finite numbers.
    """
    mode = text.strip().lower()
    if mode in ORIENTATION_MODES:
        return mode
    fields = mode.split(",")
    try:
        angles = [float(f) for f in fields]
    except ValueError:
        angles = []
    if len(angles) != 3 or not all(abs(a) < float("inf") for a in angles):
        raise InvalidParameter(
            f"--orientation must be free, hold, path or roll,pitch,yaw in rad "
            f"(e.g. 3.1416,0,0), got {text!r}"
        )
    return (angles[0], angles[1], angles[2])


def with_path_options(
    scenario: Scenario, path_text: str | None, orientation_text: str | None
) -> Scenario:
    """The scenario tracking ``--path`` with ``--orientation`` (None: defaults).

    Raises:
        InvalidParameter: a bad option, a bad file (one line naming the row
            and the column), an orientation the arm cannot hold (fewer than
            6 joints), a joint file with a Cartesian orientation.
        UnreachableTarget: a waypoint out of reach (the first one, and by
            how much).
    """
    # None is the default; an empty text is refused by the parsers (not "circle").
    kind, file = parse_path("circle" if path_text is None else path_text)
    orientation = parse_orientation(
        "free" if orientation_text is None else orientation_text
    )
    if kind in PLACED_KINDS:
        path = placed_from(scenario.path, scenario.path_placement, kind)
    else:
        path = _file_path(scenario, kind, file)
    if orientation != "free":
        model = robot_model(scenario.robot)
        if kind == "joints":
            raise InvalidParameter(
                "--orientation: a joint path has no Cartesian orientation to "
                "track; drop --orientation (or use --orientation free)"
            )
        if model.nv < 6:
            raise InvalidParameter(
                f"--orientation {orientation_text}: {scenario.robot.name} has "
                f"{model.nv} moving joints, holding an orientation needs at least 6; "
                "use --orientation free"
            )
    return dataclasses.replace(with_path(scenario, path), orientation=orientation)


def _file_path(scenario: Scenario, kind: str, file: str | None):
    assert file is not None  # parse_path: a file kind has its file
    model = robot_model(scenario.robot)
    try:
        if kind == "joints":
            _check_one_coordinate_per_joint(scenario, model)
            lower = model.lower_limits.copy()
            upper = model.upper_limits.copy()
            lower[~model.bounded_coordinates] = -float("inf")
            upper[~model.bounded_coordinates] = float("inf")
            return read_joint_trajectory(file, model.coordinate_joints, lower, upper)
        path = read_waypoints(file)
        check_reach(model, scenario.robot.frame, path)
    except UnreachableTarget as err:
        raise UnreachableTarget(f"--path {kind}:{file}: {err}") from None
    except InvalidParameter as err:
        raise InvalidParameter(f"--path: {err}") from None  # it names the file
    return path


def _check_one_coordinate_per_joint(scenario: Scenario, model) -> None:
    """Refuse a joint file for an arm with continuous joints (two coordinates)."""
    names = model.coordinate_joints
    continuous = sorted({n for n in names if names.count(n) > 1})
    if continuous:
        raise InvalidParameter(
            f"{scenario.robot.name} has continuous joint(s) {', '.join(continuous)} "
            "(two coordinates each, cos and sin): a joint file gives one angle per "
            "joint; use a Cartesian path (waypoints:FILE) for this arm"
        )

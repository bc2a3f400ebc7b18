"""The scene of one or more runs and its baked animation.

:func:`build_scene` records (see :mod:`toolkit.viewer.recorder`) every run's
arm side by side, tinted in its controller's colour and labelled above its
bounding box, with the desired path dashed, the actual path revealed as the
end effector draws it, a ring on the moving target, a legend and readouts of
the time and of each arm's Cartesian error. Everything sent to the browser is
decimated to the animation's frame rate.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from types import MappingProxyType
from typing import Any

import meshcat
import meshcat.geometry as mg
import meshcat.transformations as mtf
import numpy as np
from meshcat.animation import Animation

from ..control.registry import CONTROLLERS, describe
from ..exceptions import InvalidParameter
from ..sim.simulation import SimulationResult
from . import layout, text
from .geometry import VisualRobot, arm_geometries, node_name, shade
from .recorder import SceneRecorder

#: Colour of each built-in law (RGB in [0, 1]): its description's colour, the
#: one the plots use (a snapshot; the scene calls :func:`arm_color`).
COLORS: Mapping[str, tuple[float, float, float]] = MappingProxyType(
    {name: cls.description().rgb for name, cls in CONTROLLERS.items()}
)
FPS = 30.0  # animation frames per second of playback [1/s]
_READOUT_EVERY = 3  # frames between readout updates (10 Hz)
_TRAIL_SEGMENTS = 150  # most segments of an actual path
_MESH_MARGIN = 0.08  # [m] how far meshes reach beyond their origins
_DARK = 0x333333

Arms = Mapping[str, tuple[VisualRobot, SimulationResult]]


def arm_color(name: str) -> tuple[float, float, float]:
    """RGB of a controller's arm: its law's colour (a spare one if unknown)."""
    return describe(name.lower()).rgb


@dataclass
class Scene:
    """A recorded scene.

    Attributes:
        recorder: The recorded meshcat commands (HTML or live replay).
        animation: The baked animation (its clips, for tests).
        offsets: World translation of each arm's root [m], by arm name.
        fps: Animation frame rate [1/s].
    """

    recorder: SceneRecorder
    animation: Animation
    offsets: dict[str, np.ndarray]
    fps: float


@dataclass
class _Arm:
    name: str
    visual: Any  # pin.GeometryModel
    result: SimulationResult
    rgb: tuple[float, float, float]
    frames: np.ndarray  # sample index at each animation frame, (F,)
    placements: list[list[np.ndarray]]  # per frame, per geometry (4, 4)
    node_names: list[str]


def _check_speed(playback_speed: float) -> None:
    if not (math.isfinite(playback_speed) and playback_speed > 0):
        raise InvalidParameter(
            f"playback_speed must be finite and > 0, got {playback_speed}"
        )


def _prepare(arms: Arms, playback_speed: float) -> list[_Arm]:
    prepared = []
    for name, (model, result) in arms.items():
        t = np.asarray(result.t, dtype=float)
        frames = layout.frame_indices(t, playback_speed, FPS)
        visual = model.visual_model()
        placements = model.visual_placements(visual, np.asarray(result.q)[frames])
        names = [node_name(g) for g in visual.geometryObjects]
        rgb = arm_color(name)
        prepared.append(_Arm(name, visual, result, rgb, frames, placements, names))
    return prepared


def _decimated(result: SimulationResult, frames: np.ndarray) -> tuple[Any, Any]:
    actual = None if result.ee_position is None else result.ee_position[frames]
    desired = None if result.ee_desired is None else result.ee_desired[frames]
    return actual, desired


def _origins(arm: _Arm) -> np.ndarray:
    return np.array([m[:3, 3] for frame in arm.placements for m in frame])


def build_scene(arms: Arms, playback_speed: float = 1.0) -> Scene:
    """Record the scene of ``arms`` side by side, with its animation.

    Args:
        arms: Controller name -> (model, result) of its run. The model gives
            ``visual_model()`` and ``visual_placements()`` (a
            :class:`~toolkit.viewer.geometry.VisualRobot`); the result ``.t``, ``.q``,
            ``.ee_position``, ``.ee_desired`` and ``.divergence``.
        playback_speed: Simulated seconds per second of playback (0.1 plays
            ten times slower than real time).

    Raises:
        InvalidParameter: playback_speed not finite and > 0, or no arms.
        URDFLoadError, ViewerError: visual geometry that cannot be drawn.
    """
    _check_speed(playback_speed)
    if not arms:
        raise InvalidParameter("build_scene needs at least one run")
    prepared = _prepare(arms, playback_speed)
    desired_paths: dict[str, np.ndarray] = {}
    paths = []
    for arm in prepared:
        actual, desired = _decimated(arm.result, arm.frames)
        if desired is not None:
            # A run shorter than a lap still shows its whole desired circle.
            full = layout.complete_circle(desired)
            desired_paths[arm.name] = desired if full is None else full
        paths += [p for p in (actual, desired_paths.get(arm.name)) if p is not None]
    path_points = np.vstack(paths) if paths else _origins(prepared[0])
    desired_path = next(iter(desired_paths.values()), path_points)
    toward, side = layout.viewing_axes(desired_path)
    origins = np.vstack([_origins(a) for a in prepared])
    along = np.vstack([origins, path_points]) @ side
    half_width = float(np.max(np.abs(along))) + _MESH_MARGIN
    width = float(along.max() - along.min()) + 2 * _MESH_MARGIN
    placed = layout.side_by_side(len(prepared), path_points, width, toward, side)
    direction = layout.camera_direction(toward)
    size = 0.3 * max(0.3, half_width)

    vis = meshcat.Visualizer(window=SceneRecorder())
    vis["/Background"].set_property("top_color", [1.0, 1.0, 1.0])
    vis["/Background"].set_property("bottom_color", [0.88, 0.9, 0.93])
    vis["/Grid"].set_property("visible", False)  # no horizon line across circles
    vis["/Axes"].set_property("visible", False)
    facing = np.eye(4)
    facing[:3, :3] = layout.facing_rotation(direction)

    frame_points = []
    readouts = {}
    for arm, offset in zip(prepared, placed.offsets):
        root = vis[arm.name]
        root.set_transform(mtf.translation_matrix(offset))
        _draw_arm(root, arm)
        if arm.name in desired_paths:
            _draw_desired(root["desired"], desired_paths[arm.name])
        _draw_markers(root, arm, facing, size)
        local = np.vstack([_origins(arm), path_points, np.zeros((1, 3))])
        top = float(local[:, 2].max()) + _MESH_MARGIN + 0.6 * size
        anchor = 0.5 * np.array([*local[:, :2].mean(axis=0), 0.0])
        anchor[2] = top
        readouts[arm.name] = _draw_label(root["label"], arm, anchor, facing, size)
        frame_points.append(local + offset)
        frame_points.append(anchor + offset + [0.0, 0.0, 0.5 * size])
        for sign in (-1.0, 1.0):  # the label's plate and readout
            frame_points.append(anchor + offset + sign * 0.5 * size * placed.side)
    everything = np.vstack(frame_points)
    clock, overlay = _draw_legend_and_clock(
        vis, prepared, everything, placed.side, facing, size
    )
    everything = np.vstack([everything, overlay])

    animation = _bake(vis, prepared, readouts, clock)
    vis.set_animation(animation, play=True, repetitions=1)
    # meshcat 0.3.2 orbits the world origin and cannot move its target, so
    # the scene moves instead: its centre (in the camera's axes) goes to the
    # origin, and the eye to the distance where everything fits. The
    # "rotated" node is three.js's y-up frame: (x, z, -y) of the world.
    target = layout.frame_target(everything, direction)
    vis.set_transform(mtf.translation_matrix(-target))
    eye = layout.camera_eye(everything - target, direction)
    camera = vis["/Cameras/default/rotated/<object>"]
    camera.set_property("fov", layout.CAMERA_FOV)
    camera.set_property("position", [float(eye[0]), float(eye[2]), float(-eye[1])])
    vis["/ready"].set_object(mg.Sphere(1e-4), mg.MeshBasicMaterial(opacity=0))
    offsets = {a.name: o - target for a, o in zip(prepared, placed.offsets)}
    window = vis.window
    assert isinstance(window, SceneRecorder)
    return Scene(window, animation, offsets, FPS)


def _draw_arm(root: Any, arm: _Arm) -> None:
    for g, (node, geometry) in enumerate(arm_geometries(arm.visual)):
        # Alternate two shades so the links stay distinct in one colour.
        material = mg.MeshLambertMaterial(color=shade(arm.rgb, 1.0 if g % 2 else 0.78))
        root[node].set_object(geometry, material)
        root[node].set_transform(arm.placements[0][g])


def _draw_desired(node: Any, desired: np.ndarray) -> None:
    """Dashed desired path: every other piece of equal arc length."""
    steps = np.linalg.norm(np.diff(desired, axis=0), axis=1)
    length = np.concatenate([[0.0], np.cumsum(steps)])
    if length[-1] <= 0:
        node.set_object(mg.Sphere(0.004), mg.MeshLambertMaterial(color=_DARK))
        return
    dash = max(length[-1] / 400, 0.004)
    count = int(length[-1] / dash) // 2 * 2
    s = np.linspace(0.0, count * dash, count + 1)[: count or 1]
    points = np.column_stack([np.interp(s, length, desired[:, i]) for i in range(3)])
    points = points[: len(points) // 2 * 2]
    node.set_object(
        mg.LineSegments(
            mg.PointsGeometry(points.astype(np.float32).T),
            mg.LineBasicMaterial(color=_DARK),
        )
    )


def _draw_markers(root: Any, arm: _Arm, facing: np.ndarray, size: float) -> None:
    actual, desired = _decimated(arm.result, arm.frames)
    radius = 0.12 * size
    if desired is not None:
        angle = np.linspace(0, 2 * np.pi, 48, endpoint=False)
        ring = np.vstack([radius * np.cos(angle), radius * np.sin(angle), 0 * angle])
        root["target/ring"].set_object(
            mg.LineLoop(
                mg.PointsGeometry(ring.astype(np.float32)),
                mg.LineBasicMaterial(color=_DARK),
            )
        )
        root["target/ring"].set_transform(facing)
        root["target/halo"].set_object(
            mg.Sphere(radius),
            mg.MeshLambertMaterial(color=_DARK, opacity=0.18, transparent=True),
        )
    if actual is not None:
        root["end_effector"].set_object(
            mg.Sphere(0.45 * radius), mg.MeshLambertMaterial(color=shade(arm.rgb, 0.6))
        )
        per = max(1, math.ceil(len(actual) / _TRAIL_SEGMENTS))
        for j, start in enumerate(range(0, max(len(actual) - 1, 1), per)):
            piece = actual[start : start + per + 1]
            if len(piece) < 2:
                piece = np.vstack([piece, piece])
            root[f"trail/s{j:03d}"].set_object(
                mg.Line(
                    mg.PointsGeometry(piece.astype(np.float32).T),
                    mg.LineBasicMaterial(color=shade(arm.rgb, 0.8)),
                )
            )


def _draw_label(
    node: Any, arm: _Arm, anchor: np.ndarray, facing: np.ndarray, size: float
) -> text.Readout | None:
    placement = facing.copy()
    placement[:3, 3] = anchor
    node.set_transform(placement)
    node["plate"].set_object(text.plate(0.9 * size, 0.3 * size, shade(arm.rgb, 1.0)))
    node["name"].set_object(text.text_object(arm.name.upper(), size, font_size=72))
    # The canvas puts the baseline at the square's centre: lower the glyphs
    # by half their height to centre them on the plate.
    node["name"].set_transform(mtf.translation_matrix([0.0, -0.1 * size, 0.0]))
    if arm.result.divergence is not None:
        note = node["diverged"]
        note.set_object(text.text_object("diverged", size, font_size=40))
        note.set_transform(mtf.translation_matrix([0.0, -0.55 * size, 0.0]))
    if arm.result.ee_position is None or arm.result.ee_desired is None:
        return None
    row = node["error"]
    row.set_transform(mtf.translation_matrix([0.0, -0.3 * size, 0.0]))
    row["unit_e"].set_object(text.text_object("|e| =", 0.5 * size, font_size=90))
    row["unit_e"].set_transform(mtf.translation_matrix([-0.5 * size, 0.0, 0.0]))
    row["unit_mm"].set_object(text.text_object("mm", 0.5 * size, font_size=90))
    row["unit_mm"].set_transform(mtf.translation_matrix([0.5 * size, 0.0, 0.0]))
    return text.Readout(row["digits"], 0.25 * size)


def _draw_legend_and_clock(
    vis: Any,
    arms: Sequence[_Arm],
    points: np.ndarray,
    side: np.ndarray,
    facing: np.ndarray,
    size: float,
) -> tuple[text.Readout, np.ndarray]:
    """Legend at the top left, clock at the top centre, above ``points``.

    Returns:
        The clock's readout, and corners [m] of the legend's and the clock's
        boxes, shape (4, 3), for the framing.
    """
    up = facing[:3, 1]
    top = points[np.argmax(points @ up)] @ up
    left = points[np.argmin(points @ side)] @ side
    right = points[np.argmax(points @ side)] @ side
    legend = vis["legend"]
    placement = facing.copy()
    corner = left * side + (top + 1.2 * size) * up  # first swatch's centre
    placement[:3, 3] = corner
    legend.set_transform(placement)
    entries = [(a.name.upper(), shade(a.rgb, 1.0)) for a in arms]
    entries += [("desired - -", _DARK), ("actual ——", _DARK), ("target ◯", _DARK)]
    row = 0.22 * size
    for i, (label, color) in enumerate(entries):
        y = -row * i
        legend[f"e{i}/swatch"].set_object(text.plate(0.12 * size, 0.12 * size, color))
        legend[f"e{i}/swatch"].set_transform(mtf.translation_matrix([0.0, y, 0.0]))
        legend[f"e{i}/text"].set_object(
            text.text_object(label, 0.9 * size, font_size=56)
        )
        legend[f"e{i}/text"].set_transform(
            mtf.translation_matrix([0.5 * size, y - 0.06 * size, 0.0])
        )
    clock = vis["clock"]
    placement = facing.copy()
    # Centred over the arms, but clear of the legend (one narrow arm).
    middle = max(0.5 * (left + right), left + 1.8 * size) * side
    clock_at = middle + (top + 0.35 * size) * up
    placement[:3, 3] = clock_at
    clock.set_transform(placement)
    clock["t"].set_object(text.text_object("t =", 0.5 * size, font_size=90))
    clock["t"].set_transform(mtf.translation_matrix([-0.45 * size, 0.0, 0.0]))
    clock["s"].set_object(text.text_object("s", 0.5 * size, font_size=90))
    clock["s"].set_transform(mtf.translation_matrix([0.42 * size, 0.0, 0.0]))
    # Text fills the middle of its square: about 0.22 of its side per line,
    # as wide as the string (the legend's longest entry: 0.9 size wide).
    overlay = np.array(
        [
            corner - 0.1 * size * side + 0.15 * size * up,
            corner + 0.97 * size * side - (row * (len(entries) - 1) + 0.15 * size) * up,
            clock_at - 0.7 * size * side + 0.15 * size * up,
            clock_at + 0.7 * size * side - 0.15 * size * up,
        ]
    )
    return text.Readout(clock["digits"], 0.25 * size), overlay


def _bake(
    vis: Any,
    arms: Sequence[_Arm],
    readouts: Mapping[str, text.Readout | None],
    clock: text.Readout,
) -> Animation:
    animation = Animation(default_framerate=FPS)
    count = max(len(a.frames) for a in arms)
    longest = max(arms, key=lambda a: len(a.frames))
    for i in range(count):
        with animation.at_frame(vis, i) as frame:
            for arm in arms:
                f = min(i, len(arm.frames) - 1)
                k = int(arm.frames[f])
                root = frame[arm.name]
                for node, matrix in zip(arm.node_names, arm.placements[f]):
                    root[node].set_transform(matrix)
                result = arm.result
                if result.ee_desired is not None:
                    root["target"].set_transform(
                        mtf.translation_matrix(result.ee_desired[k])
                    )
                if result.ee_position is not None:
                    root["end_effector"].set_transform(
                        mtf.translation_matrix(result.ee_position[k])
                    )
                    per = max(1, math.ceil(len(arm.frames) / _TRAIL_SEGMENTS))
                    if i == 0:
                        for j in range(math.ceil(max(len(arm.frames) - 1, 1) / per)):
                            root[f"trail/s{j:03d}"].set_property(
                                "visible", "boolean", j == 0
                            )
                    elif f == i and i % per == 0 and i < len(arm.frames) - 1:
                        root[f"trail/s{i // per:03d}"].set_property(
                            "visible", "boolean", True
                        )
                readout = readouts.get(arm.name)
                desired, actual = result.ee_desired, result.ee_position
                due = i % _READOUT_EVERY == 0 or f == i == count - 1
                if readout is not None and desired is not None and due:
                    assert actual is not None  # a readout needs both paths
                    error = float(np.linalg.norm(desired[k] - actual[k]))
                    readout.key(frame[f"{arm.name}/label/error/digits"], 1e3 * error)
            if i % _READOUT_EVERY == 0 or i == count - 1:
                k = int(longest.frames[min(i, len(longest.frames) - 1)])
                clock.key(frame["clock/digits"], float(longest.result.t[k]))
    return animation

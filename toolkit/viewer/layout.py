"""Where things go: the viewing direction, the arms' spacing, the camera.

Pure numpy: nothing here talks to meshcat.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: meshcat's default camera: vertical field of view [deg], image aspect.
CAMERA_FOV = 75.0
CAMERA_ASPECT = 4.0 / 3.0
#: How far the camera looks down on the circle's plane [rad].
CAMERA_ELEVATION = np.radians(18.0)


def frame_indices(t: np.ndarray, playback_speed: float, fps: float) -> np.ndarray:
    """Sample index shown at each animation frame.

    Args:
        t: Sample instants [s], shape (K,), increasing.
        playback_speed: Simulated seconds per second of animation.
        fps: Animation frame rate [1/s].

    Returns:
        Indices into ``t``, shape (F,): frame i shows the sample nearest to
        ``t[0] + i * playback_speed / fps``.
    """
    duration = float(t[-1] - t[0])
    count = int(np.floor(duration / playback_speed * fps + 1e-9)) + 1
    times = t[0] + np.arange(count) * (playback_speed / fps)
    after = np.clip(np.searchsorted(t, times), 1, max(len(t) - 1, 1))
    before = after - 1
    nearer_after = np.abs(t[np.minimum(after, len(t) - 1)] - times) < np.abs(
        t[before] - times
    )
    return np.where(nearer_after, after, before).clip(0, len(t) - 1)


def viewing_axes(path: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(toward camera, side) unit vectors for a path lying in a plane.

    The plane's normal is the least-variance direction of the path's 3×3
    covariance (memory O(1) in the number of samples). The camera looks
    along it from in front of the robot (the side away from the base at the
    origin) when the plane faces the base, from -y when the base lies in the
    plane (the planar arm). Several arms are spread along ``side``,
    horizontal and in the plane.

    Args:
        path: Points [m], shape (N, 3).
    """
    points = np.asarray(path, dtype=float)
    center = points.mean(axis=0)
    deviation = points - center
    covariance = deviation.T @ deviation / max(len(points), 1)
    _, vectors = np.linalg.eigh(covariance)  # ascending eigenvalues
    normal = vectors[:, 0]
    if abs(normal @ center) > 0.3 * np.linalg.norm(center):
        normal = normal if normal @ center > 0 else -normal
    elif normal[1] > 0 or (normal[1] == 0 and normal[0] < 0):
        normal = -normal
    side = np.cross([0.0, 0.0, 1.0], normal)
    if np.linalg.norm(side) < 1e-6:
        side = np.array([1.0, 0.0, 0.0])
    side /= np.linalg.norm(side)
    if side @ [1.0, 1.0, 0.0] < 0:
        side = -side
    return normal, side


def camera_direction(toward_camera: np.ndarray) -> np.ndarray:
    """Unit vector from the scene to the eye, raised by CAMERA_ELEVATION."""
    horizontal = np.array([toward_camera[0], toward_camera[1], 0.0])
    if np.linalg.norm(horizontal) < 1e-6:
        horizontal = np.array([0.0, -1.0, 0.0])
    horizontal /= np.linalg.norm(horizontal)
    return np.cos(CAMERA_ELEVATION) * horizontal + [0.0, 0.0, np.sin(CAMERA_ELEVATION)]


def facing_rotation(direction: np.ndarray) -> np.ndarray:
    """Rotation (3, 3) turning an object's +z toward ``direction``, +y up."""
    toward = np.asarray(direction, dtype=float) / np.linalg.norm(direction)
    right = np.cross([0.0, 0.0, 1.0], toward)
    right /= np.linalg.norm(right)
    up = np.cross(toward, right)
    return np.column_stack([right, up, toward])


def camera_eye(
    points: np.ndarray, direction: np.ndarray, margin: float = 1.1
) -> np.ndarray:
    """Eye position [m] that frames ``points`` (centred on the origin).

    The camera choice lives here: meshcat's orbit controls look at the
    origin, so the scene is centred there and the eye is placed along
    ``direction`` at the distance where every point fits the field of view.

    Args:
        points: What must be visible [m], shape (N, 3).
        direction: Unit vector from the origin toward the eye.
        margin: Extra room around the points (1.1 = 10 %).
    """
    right = np.cross(direction, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, direction)
    half_v = np.tan(np.radians(CAMERA_FOV) / 2)
    half_h = half_v * CAMERA_ASPECT
    depth = points @ direction  # toward the eye
    needed = (
        np.maximum(np.abs(points @ right) / half_h, np.abs(points @ up) / half_v)
        * margin
        + depth
    )
    return float(max(np.max(needed), 0.3)) * direction


@dataclass(frozen=True)
class Layout:
    """Placement of the arms side by side, the scene centred on the origin.

    Attributes:
        offsets: World translation of each arm's root [m], shape (n, 3).
        toward_camera: Unit normal of the circle's plane, toward the eye.
        side: Unit horizontal direction along which the arms are spread.
    """

    offsets: np.ndarray
    toward_camera: np.ndarray
    side: np.ndarray


def side_by_side(
    count: int,
    paths: np.ndarray,
    half_width: float,
    toward_camera: np.ndarray,
    side: np.ndarray,
) -> Layout:
    """Spread ``count`` copies of an arm so their circles do not overlap.

    Args:
        count: Number of arms.
        paths: Every point any arm's end effector visits [m], shape (N, 3).
        half_width: Largest distance [m] of an arm's geometry from its base
            along the spreading direction, over the whole run.
        toward_camera: Unit normal of the circle's plane, from viewing_axes.
        side: Unit spreading direction, from viewing_axes.
    """
    spacing = max(0.3, 2.0 * half_width + 0.1)
    points = np.vstack([paths, np.zeros((1, 3))])
    center = 0.5 * (points.min(axis=0) + points.max(axis=0))
    offsets = np.array(
        [(i - (count - 1) / 2) * spacing * side - center for i in range(count)]
    )
    return Layout(offsets.reshape(count, 3), toward_camera, side)

"""Where things go: the viewing direction, the arms' spacing, the camera.

Pure numpy: nothing here talks to meshcat.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: Vertical field of view the scene sets [deg] (meshcat's default is 75, whose
#: perspective bends the outer arms' circles), and the image aspect.
CAMERA_FOV = 40.0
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


def camera_axes(direction: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(right, up) unit vectors of the image for a camera along ``direction``."""
    right = np.cross([0.0, 0.0, 1.0], direction)
    right /= np.linalg.norm(right)
    return right, np.cross(direction, right)


def frame_target(points: np.ndarray, direction: np.ndarray) -> np.ndarray:
    """Orbit target [m]: the centre of the points' box in the camera's axes.

    meshcat 0.3.2 orbits the world origin and offers no way to move its
    target, so the scene is translated by minus this point to centre the
    image on what is shown.

    Args:
        points: What must be visible [m], shape (N, 3).
        direction: Unit vector from the scene toward the eye.
    """
    right, up = camera_axes(direction)
    basis = np.stack([right, up, np.asarray(direction, dtype=float)])  # rows
    coords = np.asarray(points, dtype=float) @ basis.T
    return 0.5 * (coords.min(axis=0) + coords.max(axis=0)) @ basis


def camera_eye(
    points: np.ndarray, direction: np.ndarray, margin: float = 1.08
) -> np.ndarray:
    """Eye position [m], relative to the orbit target, that frames ``points``.

    The eye is placed along ``direction`` at the distance where every point
    fits the field of view (perspective included: a point nearer the eye
    needs more room).

    Args:
        points: What must be visible [m], relative to the target, (N, 3).
        direction: Unit vector from the target toward the eye.
        margin: Extra room around the points (1.08 = 8 %).
    """
    right, up = camera_axes(direction)
    half_v = np.tan(np.radians(CAMERA_FOV) / 2)
    half_h = half_v * CAMERA_ASPECT
    depth = points @ direction  # toward the eye
    needed = (
        np.maximum(np.abs(points @ right) / half_h, np.abs(points @ up) / half_v)
        * margin
        + depth
    )
    return float(max(np.max(needed), 0.3)) * direction


def complete_circle(
    path: np.ndarray, tolerance: float = 1e-4, count: int = 720
) -> np.ndarray | None:
    """The whole circle a partial circular path lies on, or None.

    A run shorter than one lap traces only an arc of its desired circle;
    the viewer shows the whole circle. The circle is fitted in the path's
    plane (least squares, Kåsa's method) and kept only if every point lies
    within ``tolerance`` times the radius of it (and of the plane).

    Args:
        path: Points [m], shape (N, 3).
        tolerance: Largest distance from the fitted circle, relative to its
            radius, for the path to count as circular.
        count: Points of the returned circle.

    Returns:
        Shape (count + 1, 3), closed (first point repeated), starting at the
        path's first point; None for a path that is not a circular arc.
    """
    points = np.asarray(path, dtype=float)
    if len(points) < 5:
        return None
    normal, side = viewing_axes(points)
    other = np.cross(normal, side)
    center = points.mean(axis=0)
    rel = points - center
    a, b, out = rel @ side, rel @ other, rel @ normal
    design = np.column_stack([2 * a, 2 * b, np.ones_like(a)])
    (ca, cb, k), *_ = np.linalg.lstsq(design, a * a + b * b, rcond=None)
    squared = k + ca * ca + cb * cb
    if not squared > 0:
        return None
    radius = float(np.sqrt(squared))
    distance = np.hypot(a - ca, b - cb) - radius
    scale = tolerance * radius
    if np.abs(distance).max() > scale or np.abs(out).max() > scale:
        return None
    start = np.arctan2(b[0] - cb, a[0] - ca)
    angle = start + np.linspace(0.0, 2 * np.pi, count + 1)
    middle = center + ca * side + cb * other
    return (
        middle
        + radius * np.cos(angle)[:, None] * side
        + radius * np.sin(angle)[:, None] * other
    )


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
    width: float,
    toward_camera: np.ndarray,
    side: np.ndarray,
) -> Layout:
    """Spread ``count`` copies of an arm so their circles do not overlap.

    Args:
        count: Number of arms.
        paths: Every point any arm's end effector visits [m], shape (N, 3).
        width: Extent [m] of one arm's geometry and paths along the spreading
            direction, over the whole run; copies are 1.15 widths apart.
        toward_camera: Unit normal of the circle's plane, from viewing_axes.
        side: Unit spreading direction, from viewing_axes.
    """
    spacing = max(0.3, 1.15 * width)
    points = np.vstack([paths, np.zeros((1, 3))])
    center = 0.5 * (points.min(axis=0) + points.max(axis=0))
    offsets = np.array(
        [(i - (count - 1) / 2) * spacing * side - center for i in range(count)]
    )
    return Layout(offsets.reshape(count, 3), toward_camera, side)

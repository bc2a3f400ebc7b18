r"""A joint reference streamed one instant at a time, inside a 1 kHz budget.

:class:`StreamingReference` gives at any time t what
:func:`~toolkit.task.track_circle` gives on a grid, for any path with
``position(t)``, ``velocity(t)`` and ``acceleration(t)`` (a
:class:`~toolkit.task.Circle`, or a path of the paths module). It is a
*spline of the reference extended online*:

- **Knots** every ``knot_step`` H [s], t_j = j H, computed ahead of the loop
  with the formulas of ``track_circle``. A redundant arm (UR5, Panda)
  integrates the closed-loop IK field q̇ = J⁺(ṗ_d + K (p_d - p(q))) +
  (I - J⁺J) K_n (q* - q) (warm-started differential IK) with one RK4 step
  from knot to knot, then a *correction step* q += J⁺(p_d - p(q)) puts the
  knot back on the path: the RK4 step leaves a residual of order (K H)^5
  that the field's K term would turn into a q̇ inconsistent with the knots'
  q (without it, H = 4 ms gives q̈ errors of 3e-5 rad/s²). q̈_j is the
  fourth-order difference of the q̇ of the two knots before and after it
  (q̈_0 the field's derivative, as in ``track_circle``). A non-redundant
  arm (the planar arm) solves the exact IK at each knot, warm-started
  from the quadratic extrapolation of the three before, with q̇ = J⁺ṗ and q̈ = J⁺(p̈ - J̇q̇).
- **Between knots**, the quintic Hermite polynomial through q, q̇ and q̈ at
  both ends (as :meth:`~toolkit.task.JointTrajectory.at`): q̇ and q̈ are the
  derivatives of q, continuous across knots.
- **Work in proportion to time**: each call does the units of work (the
  kinematics or the algebra of a field evaluation or of the correction, 10
  a knot) that keep the knots ``lead`` knots ahead of t, about 10 dt / H a
  call (one at H = 10 ms and 1 kHz), so no call pays for a whole knot;
  the path is evaluated for ``chunk`` knots at once, and the knots live in
  a ring of preallocated arrays. Times must not go back more than the ring holds.

Measured by ``benchmarks/streaming_reference.py`` (accuracy checked by
``tests/task/test_streaming_reference.py``): on the 1 ms grid of
``track_circle`` over the
10 s circle, at H = 10 ms (the default), q, q̇, q̈ agree within 1.6e-9 rad,
1.9e-9 rad/s and 9.6e-7 rad/s² for the Panda and 6.1e-11 rad, 1.2e-10 rad/s
and 5e-8 rad/s² for the UR5 (tested: 1e-8, 1e-8, 2e-6; q̈ is the quintic's
interpolation error between knots, 4.8e-9 at the knots), and within
1.9e-14 rad, 2.7e-12 rad/s and 8.7e-10 rad/s² for the planar arm (tested:
1e-12, 1e-9, 1e-7). At H = 5 ms the Panda's are 1e-10, 1.7e-10 and 1.2e-7.
"""

from __future__ import annotations

import math
from collections.abc import Iterator
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from ...exceptions import DimensionMismatch, InvalidParameter, UnreachableTarget
from ...robot.model import RobotModel
from ..paths.base import CartesianPath
from .field import DIFFERENCE_STEP, PositionField, field_rate, rk4_step, run
from .settings import PathIKSettings
from .solve import solve_position_ik, solve_spd

#: Position residual [m] of each exact-IK knot (track_circle's).
_SAMPLE_TOL = 1e-13
#: Time step [s] of the central difference of the field for q̈ at t = 0.
_EPS = DIFFERENCE_STEP
#: The most knots one call of :meth:`StreamingReference.at` computes (about
#: 0.1 s of work on a 7-joint arm): a time farther ahead is refused.
MAX_KNOTS_PER_CALL = 10_000
#: Units of work per knot of the redundant mode: the kinematics and the algebra
#: of each of k2, k3, k4, the correction and v_j+1.
_UNITS_REDUNDANT = 10


def _hermite_matrix() -> np.ndarray:
    """Monomial coefficients (6, 6) of the quintic from [q0, V0, A0, q1, V1, A1].

    V = q̇ H and A = q̈ H² (derivatives in s = (t - t_j) / H); the rows are
    the coefficients of s^0 .. s^5.
    """
    eye = np.eye(6)
    q0, v0, a0, q1, v1, a1 = eye
    d = q1 - q0 - v0 - a0 / 2
    e = v1 - v0 - a0
    f = a1 - a0
    return np.array(
        [
            q0,
            v0,
            a0 / 2,
            10 * d - 4 * e + f / 2,
            -15 * d + 7 * e - f,
            6 * d - 3 * e + f / 2,
        ]
    )


_HERMITE = _hermite_matrix()


def _complete_accelerations(knots: np.ndarray, j: int, ring: int) -> int:
    """Set q̈ H² of the knots that q̇ up to knot j completes; return the knots ready.

    Fourth-order differences of V = q̇ H (rows ``knots[:, 1]``, a ring of
    ``ring`` rows): central, (-V_i+2 + 8 V_i+1 - 8 V_i-1 + V_i-2) / 12, for
    knot i = j - 2 and, once (j = 4), for knot 2, and the one-sided
    (-3 V_0 - 10 V_1 + 18 V_2 - 6 V_3 + V_4) / 12 for knot 1 (knot 0 has the
    field's derivative). Their error is O(H⁴ q⁽⁵⁾), where the central
    second-order difference's O(H² q⁽³⁾) was 1e-6 rad/s² at H = 10 ms.
    """
    vel = knots[:, 1]
    if j == 4:
        v0, v1, v2, v3, v4 = (vel[i % ring] for i in range(5))
        knots[1, 2] = (-3.0 * v0 - 10.0 * v1 + 18.0 * v2 - 6.0 * v3 + v4) / 12.0
    i = j - 2
    knots[i % ring, 2] = (
        8.0 * (vel[(i + 1) % ring] - vel[(i - 1) % ring])
        - vel[(i + 2) % ring]
        + vel[(i - 2) % ring]
    ) / 12.0
    return i + 1


def _positive(value: float, name: str) -> float:
    value = float(value)
    if not (math.isfinite(value) and value > 0.0):
        raise InvalidParameter(
            f"StreamingSettings.{name} must be finite and > 0, got {value!r}"
        )
    return value


def _count(value: int, name: str, least: int) -> int:
    if isinstance(value, bool) or int(value) != value or value < least:
        raise InvalidParameter(
            f"StreamingSettings.{name} must be an integer >= {least}, got {value!r}"
        )
    return int(value)


@dataclass(frozen=True)
class StreamingSettings:
    """How the streaming reference is computed.

    Attributes:
        knot_step: H, time between knots [s]; 10 ms is one unit of work
            (half a field evaluation) a call at 1 kHz (the module docstring
            gives the accuracy).
        singular_tol: Smallest singular value counted as regular [m/rad].
        task_gain: K of the closed-loop IK [1/s] (redundant arms).
        posture_gain: K_n of the null-space posture term [1/s].
        lead: Knots computed ahead of the latest t, >= 3 (a knot's q̈ needs
            the q̇ of the two after it).
        chunk: Knots whose path samples are computed in one call, >= 1.

    Raises:
        InvalidParameter: a setting out of range, naming it.
    """

    knot_step: float = 0.01
    singular_tol: float = 1e-3
    task_gain: float = 50.0
    posture_gain: float = 1.0
    lead: int = 4
    chunk: int = 256

    def __post_init__(self):
        """Validate and normalise the types."""
        # The gains > 0 as PathIKSettings needs them (0 was accepted here and
        # then refused by the redundant mode, naming PathIKSettings).
        for name in ("knot_step", "singular_tol", "task_gain", "posture_gain"):
            object.__setattr__(self, name, _positive(getattr(self, name), name))
        object.__setattr__(self, "lead", _count(self.lead, "lead", 3))
        object.__setattr__(self, "chunk", _count(self.chunk, "chunk", 1))


class StreamingReference:
    """Desired (q, q̇, q̈) of a frame following a path, one instant per call.

    Args:
        model: Robot model with q in R^nv (no continuous joints).
        frame: Name of the tracked frame.
        path: The Cartesian path (:class:`CartesianPath`: a Circle or a
            paths-module path); its methods are called with arrays of times.
        q_init: Configuration near which the first knot is sought, shape
            (nq,); the Jacobian's rank there chooses the mode, and it is the
            posture of the redundant mode's null-space term (as in
            ``track_circle``).
        settings: :class:`StreamingSettings` (default: ``track_circle``'s
            gains, knots every 5 ms).

    Raises:
        DimensionMismatch: q_init of the wrong shape, or a model with
            continuous joints (nq != nv).
        FrameNotFound: unknown frame.
        InvalidParameter: q_init not finite.
        UnreachableTarget: the first knots are out of reach, singular or
            outside the joint limits.
    """

    def __init__(
        self,
        model: RobotModel,
        frame: str,
        path: CartesianPath,
        q_init: npt.ArrayLike,
        settings: StreamingSettings | None = None,
    ):
        """Validate, find the mode and compute the first ``lead`` knots."""
        self.model, self.frame, self.path = model, frame, path
        self.settings = settings = settings or StreamingSettings()
        self.knot_step, self.singular_tol = settings.knot_step, settings.singular_tol
        self.task_gain, self.posture_gain = settings.task_gain, settings.posture_gain
        self.lead, self.chunk = settings.lead, settings.chunk
        singular_tol = self.singular_tol
        q_init = np.array(q_init, dtype=float)
        if q_init.shape != (model.nq,):
            raise DimensionMismatch(
                f"StreamingReference.q_init must have shape ({model.nq},), got "
                f"{q_init.shape}"
            )
        if not np.all(np.isfinite(q_init)):
            raise InvalidParameter(
                f"StreamingReference.q_init must be finite, got {q_init.tolist()}"
            )
        if model.nq != model.nv or not model.is_vector_space:
            raise DimensionMismatch(
                f"StreamingReference interpolates q per coordinate: the model has "
                f"nq = {model.nq}, nv = {model.nv} (continuous joints); use "
                "track_circle and JointTrajectory.at at its samples"
            )
        self.q_init = q_init
        jac = model.frame_jacobian(q_init, frame)
        u_jac, sigma, _ = np.linalg.svd(jac)
        self.rank = max(1, int(np.sum(sigma > singular_tol)))
        self._basis = None if self.rank == 3 else u_jac[:, : self.rank].T.copy()
        self._units = _UNITS_REDUNDANT if self.redundant else 1
        limits = model.bounded_coordinates
        self._lower = np.where(limits, model.lower_limits, -np.inf)
        self._upper = np.where(limits, model.upper_limits, np.inf)
        self._lower_list, self._upper_list = self._lower.tolist(), self._upper.tolist()
        ring = self.lead + 8
        self._ring = ring
        # Knot j at row j % ring: [q, q̇ H, q̈ H²] (vectors of nv).
        self._knots = np.zeros((ring, 3, model.nv))
        self._ready = 0  # knots 0 .. ready-1 complete
        self._done = 0  # units of work done
        self._interval = -1  # knot j of the cached coefficients
        self._coefficients = np.zeros((6, model.nv))
        # Rows d^i/dt^i [1, s, .., s^5], s = (t - t_j) / H; constants set here.
        self._basis_row = np.zeros((3, 6))
        self._basis_row[0, 0] = 1.0
        self._basis_row[1, 1] = 1.0 / self.knot_step
        self._basis_row[2, 2] = 2.0 / self.knot_step**2
        self._oldest = 0  # first knot a call may still ask for
        self._producer: Iterator[None] = (
            self._produce_redundant() if self.redundant else self._produce_exact()
        )
        self._advance_to(self.lead + 1, 0.0)

    @property
    def work_done(self) -> int:
        """Units of work done so far (see the module docstring)."""
        return self._done

    @property
    def redundant(self) -> bool:
        """True when the arm has more joints than the task's rank (CLIK mode)."""
        return self.rank < self.model.nv

    # Path samples, a chunk of knots at a time --------------------------------
    def _path_chunk(self, first: int, stages: bool) -> tuple[np.ndarray, ...]:
        """Path terms at knots first .. first + chunk (and the midpoints)."""
        h, path = self.knot_step, self.path
        times = (first + np.arange(self.chunk + 1)) * h
        if stages:  # p_d and ṗ_d at the knots, then at the midpoints
            both = np.concatenate([times, times + h / 2])
            p, v = path.position(both), path.velocity(both)
            n = self.chunk + 1
            return p[:n], v[:n], p[n:], v[n:]
        return path.position(times), path.velocity(times), path.acceleration(times)

    # Checks -----------------------------------------------------------------
    def _fail(self, t: float, reason: str) -> UnreachableTarget:
        point = ", ".join(f"{x:.4f}" for x in self.path.position(t))
        return UnreachableTarget(
            f"reference at t = {t:.3f} s: point ({point}) m {reason}"
        )

    def _check_knot(self, q: np.ndarray, t: float) -> None:
        # Plain floats: three numpy reductions cost more than the 7 compares.
        limits = zip(q.tolist(), self._lower_list, self._upper_list)
        if any(x < low or x > high for x, low, high in limits):
            i = int(np.flatnonzero((q < self._lower) | (q > self._upper))[0])
            model = self.model
            raise UnreachableTarget(
                f"reference at t = {t:.3f} s: joint {model.coordinate_joints[i]} "
                f"reaches {q[i]:+.3f}, outside its limits "
                f"[{model.lower_limits[i]:+.3f}, {model.upper_limits[i]:+.3f}]"
            )

    def _check_regular(self, jac: np.ndarray, t: float) -> None:
        sigma = np.linalg.svd(jac, compute_uv=False)
        if sigma[self.rank - 1] < self.singular_tol:
            raise self._fail(
                t,
                f"is at a kinematic singularity of frame '{self.frame}' (singular "
                f"value {sigma[self.rank - 1]:.1e} < {self.singular_tol:g})",
            )

    # The redundant arm: closed-loop IK, RK4 from knot to knot -----------------
    def _check_field(self, jac: np.ndarray, det: float, trace: float, t: float):
        """At a knot: the task Jacobian's regularity (exact only when in doubt)."""
        # λ_min(J Jᵀ) >= 4 det / trace² for 3x3: the SVD only below the bound.
        tol_sq = self.singular_tol**2
        if self._basis is not None or 4.0 * det < tol_sq * trace * trace:
            self._check_regular(jac, t)

    def _correction_function(self):
        """One Gauss-Newton step onto the path: q + J⁺(p_d - p(q)).

        Returns ``correct(p_d, q, p, jac)`` from the kinematics at q. The
        exact CLIK solution started on the path stays on it (e = 0); the RK4
        step leaves a residual e of order (K H)^5 that the field would turn
        into a q̇ inconsistent with the knots' q. Projecting each knot back
        makes q̇ = field(q) the derivative of the interpolated q again.
        """
        basis = self._basis

        def correct(
            p_d: np.ndarray, q: np.ndarray, p: np.ndarray, jac: np.ndarray
        ) -> np.ndarray:
            e = p_d - p
            if basis is not None:
                jac, e = basis @ jac, basis @ e
            return q + jac.T @ solve_spd(jac @ jac.T, e)[0]

        return correct

    def _stages(self):
        """Field and correction as two units of work each: kinematics, algebra.

        ``field((p_d, ṗ_d, t), q)`` (the :class:`~.field.PositionField`) and
        ``correct(p_d, q)`` are generators that yield after the kinematics
        (one Pinocchio call) and after the algebra, and return the result
        (``yield from``), so that a call of :meth:`at` does one of the two
        halves; t [s] is not None at a knot, where the Jacobian's regularity
        is checked.
        """
        kinematics, frame = self.model.frame_position_jacobian, self.frame
        settings = PathIKSettings(self.singular_tol, self.task_gain, self.posture_gain)
        clik = PositionField(self.model, frame, self.q_init, settings, self._basis)
        correct_from = self._correction_function()
        check = self._check_field

        def field(target: tuple, q: np.ndarray):
            p, jac = kinematics(q, frame)
            yield
            p_d, pdot_d, t = target
            out, jac_task, det, trace = clik.from_kinematics(p_d, pdot_d, q, p, jac)
            if t is not None:
                check(jac_task, det, trace, t)
            yield
            return out

        def correct(p_d: np.ndarray, q: np.ndarray):
            p, jac = kinematics(q, frame)
            yield
            out = correct_from(p_d, q, p, jac)
            yield
            return out

        return field, correct

    def _produce_redundant(self) -> Iterator[None]:
        """Knots of the CLIK solution; yields after each half field evaluation."""
        h, chunk, knots, ring = self.knot_step, self.chunk, self._knots, self._ring
        field, correct = self._stages()
        path = self.path
        try:
            q = solve_position_ik(
                self.model,
                self.frame,
                path.position(0.0),
                self.q_init,
                tol=_SAMPLE_TOL,
            )
        except UnreachableTarget as err:
            raise UnreachableTarget(f"reference at t = 0.000 s: {err}") from None
        self._check_knot(q, 0.0)
        p_knot, v_knot, p_mid, v_mid = self._path_chunk(0, stages=True)
        v = run(field((p_knot[0], v_knot[0], 0.0), q))
        ends = np.array([_EPS, -_EPS])
        p_eps, v_eps = path.position(ends), path.velocity(ends)
        a = run(
            field_rate(
                field,
                np.add,
                q,
                v,
                (p_eps[0], v_eps[0], None),
                (p_eps[1], v_eps[1], None),
            )
        )
        knots[0, 0], knots[0, 1], knots[0, 2] = q, v * h, a * (h * h)
        j, base = 0, 0
        while True:
            i = j - base
            if i == chunk:
                base = j
                p_knot, v_knot, p_mid, v_mid = self._path_chunk(j, stages=True)
                i = 0
            middle = (p_mid[i], v_mid[i], None)
            end = (p_knot[i + 1], v_knot[i + 1], None)
            q_next = yield from rk4_step(field, np.add, q, v, h, middle, end)
            q = yield from correct(p_knot[i + 1], q_next)
            t_next = (j + 1) * h
            self._check_knot(q, t_next)
            v_next = yield from field((p_knot[i + 1], v_knot[i + 1], t_next), q)
            row = knots[(j + 1) % ring]
            row[0], row[1] = q, v_next * h
            v, j = v_next, j + 1
            if j == 1:
                self._ready = 1
            elif j >= 4:  # q̈ of the knots whose q̇ neighbours are known
                self._ready = _complete_accelerations(knots, j, ring)

    # The non-redundant arm: exact IK at each knot ----------------------------
    def _produce_exact(self) -> Iterator[None]:
        """Knots of the exact IK; yields after each knot."""
        model, frame, h = self.model, self.frame, self.knot_step
        knots, ring, chunk, tol = self._knots, self._ring, self.chunk, self.singular_tol
        q, j, base = self.q_init, 0, 0
        positions, velocities, accelerations = self._path_chunk(0, stages=False)
        while True:
            i = j - base
            if i == chunk:
                base, i = j, 0
                positions, velocities, accelerations = self._path_chunk(j, False)
            t = j * h
            if j >= 3:
                q = 3.0 * (knots[(j - 1) % ring, 0] - knots[(j - 2) % ring, 0])
                q += knots[(j - 3) % ring, 0]
            try:
                q = solve_position_ik(model, frame, positions[i], q, tol=_SAMPLE_TOL)
            except UnreachableTarget as err:
                raise UnreachableTarget(f"reference at t = {t:.3f} s: {err}") from None
            self._check_knot(q, t)
            jac = model.frame_jacobian(q, frame)
            sigma = np.linalg.svd(jac, compute_uv=False)
            if sigma[self.rank - 1] < tol:
                self._check_regular(jac, t)
            pinv = np.linalg.pinv(jac, rcond=tol / sigma[0])
            v = pinv @ velocities[i]
            a = pinv @ (accelerations[i] - model.frame_jdot_v(q, v, frame))
            row = knots[j % ring]
            row[0], row[1], row[2] = q, v * h, a * (h * h)
            j += 1
            self._ready = j
            yield

    # Sampling ---------------------------------------------------------------
    def _advance_to(self, needed: int, t: float) -> None:
        """Complete knots 0 .. needed-1, then the work due by time t."""
        producer = self._producer
        while self._ready < needed:
            next(producer)
            self._done += 1
        # (less a rounding margin: 0.05 / 0.01 is 5.000000000000001)
        work = self._units * (t / self.knot_step + self.lead)
        due = math.ceil(work - 1e-9) - self._done
        for _ in range(due):
            if self._ready >= needed + self._ring - 6:
                break
            next(producer)
            self._done += 1

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Desired (q, q̇, q̈) at time t [s] since the start of the path.

        Args:
            t: Time [s], >= 0 and not before the knot before the latest t
                asked minus a few knots (the ring), e.g. non-decreasing.

        Returns:
            q_d of shape (nq,), v_d [rad/s] and a_d [rad/s^2] of shape (nv,)
            (views of one new array).

        Raises:
            InvalidParameter: t negative, not finite, too far back, or more
                than :data:`MAX_KNOTS_PER_CALL` knots ahead.
            UnreachableTarget: a knot out of reach, at a singularity or
                outside the joint limits.
        """
        h = self.knot_step
        position = t / h
        if not position >= 0.0 or position == math.inf:
            raise InvalidParameter(f"t must be a finite time >= 0 s, got {t!r}")
        j = int(position)
        s = position - j
        if j < self._oldest:
            raise InvalidParameter(
                f"t = {t!r} s is before the knots the streaming reference keeps "
                f"(from {self._oldest * h:g} s): ask for times in order"
            )
        if j + 2 - self._ready > MAX_KNOTS_PER_CALL:
            raise InvalidParameter(
                f"t = {t!r} s is {(j + 2 - self._ready) * h:g} s beyond the knots "
                f"computed (up to {self._ready * h:g} s); a call computes at most "
                f"{MAX_KNOTS_PER_CALL} knots ({MAX_KNOTS_PER_CALL * h:g} s): ask "
                "for times in order"
            )
        self._advance_to(j + 2, t)
        if j != self._interval:
            self._switch(j)
        s2 = s * s
        s3 = s2 * s
        u = s / h  # the rows of q̇ and q̈ in powers of s over h and h²
        u2 = u / h
        b = self._basis_row
        b[0, 1], b[0, 2], b[0, 3], b[0, 4], b[0, 5] = s, s2, s3, s2 * s2, s3 * s2
        b[1, 2], b[1, 3], b[1, 4], b[1, 5] = 2 * u, 3 * u * s, 4 * u * s2, 5 * u * s3
        b[2, 3], b[2, 4], b[2, 5] = 6 * u2, 12 * u2 * s, 20 * u2 * s2
        out = b @ self._coefficients
        return out[0], out[1], out[2]

    def _switch(self, j: int) -> None:
        """Monomial coefficients of interval j (from knots j and j + 1)."""
        ring, knots = self._ring, self._knots
        r = j % ring
        if r + 1 < ring:
            ends = knots[r : r + 2].reshape(6, -1)
        else:
            ends = np.concatenate((knots[r], knots[0]))
        np.matmul(_HERMITE, ends, out=self._coefficients)
        self._interval = j
        self._oldest = max(self._oldest, j - 2)

"""The compiled frame positions (toolkit/native/reference.cpp) are Pinocchio's.

``PinocchioModel.frame_positions`` makes its K forwardKinematics and
updateFramePlacement calls in the native extension when it imports: the same
C++ Pinocchio runs under its Python bindings, so the positions must equal
the Python loop's (and ``frame_position``'s) bit for bit, on the paper arm,
the UR5 and the Panda (its fingers locked: a reduced model). The Cartesian
metrics of a run take them unless the default loop is ``"python"``.
Skipped only when the extension is absent AND SMC_REQUIRE_NATIVE is unset
(then it fails).
"""

from __future__ import annotations

import os

import numpy as np
import pytest

from tests.support.scopes import per_module
from toolkit import native
from toolkit.robot.source import load_robot, resolve_robot
from toolkit.sim.loop import using_loop
from toolkit.sim.simulation import frame_positions_of

REQUIRED = bool(os.environ.get("SMC_REQUIRE_NATIVE"))

pytestmark = pytest.mark.skipif(
    native.extension() is None and not REQUIRED,
    reason=f"{native.unavailable()} (set SMC_REQUIRE_NATIVE=1 to fail instead)",
)

ARMS = ("planar_2dof", "ur5", "panda")


@pytest.fixture(scope=per_module)
def arms():
    """(model, frame) of the paper arm, the UR5 and the Panda."""
    out = {}
    for name in ARMS:
        source = resolve_robot(name)
        out[name] = (load_robot(source), source.frame)
    return out


def _configurations(model, count, seed):
    """``count`` random configurations within the joint limits (finite ones)."""
    rng = np.random.default_rng(seed)
    low = np.where(np.isfinite(model.lower_limits), model.lower_limits, -np.pi)
    high = np.where(np.isfinite(model.upper_limits), model.upper_limits, np.pi)
    return rng.uniform(low, high, size=(count, model.nq))


@pytest.mark.parametrize("name", ARMS)
def test_compiled_positions_are_pinocchios_bit_for_bit(arms, name):
    model, frame = arms[name]
    q = _configurations(model, 500, seed=len(name))
    compiled = model.frame_positions(q, frame)
    python = model.frame_positions(q, frame, compiled=False)
    assert compiled.shape == (500, 3)
    np.testing.assert_array_equal(compiled, python)
    one_by_one = np.array([model.frame_position(qk, frame) for qk in q[:50]])
    np.testing.assert_array_equal(compiled[:50], one_by_one)


@pytest.mark.parametrize("name", ARMS)
def test_every_frame_of_the_model(arms, name):
    """Not only the tracked frame: each frame of the model (a joint's, a
    link's, a fixed one) at the same configurations."""
    model, _ = arms[name]
    q = _configurations(model, 20, seed=7)
    for frame in model.frame_names:
        fid = model.frame_id(frame)
        out = np.empty((len(q), 3))
        native.extension().frame_positions(model.model.saveToString(), fid, q, out)
        np.testing.assert_array_equal(
            out, model.frame_positions(q, frame, compiled=False), err_msg=frame
        )


def test_a_strided_view_and_no_configuration(arms):
    """A batch's log column (not contiguous) and an empty log."""
    model, frame = arms["ur5"]
    logs = _configurations(model, 60, seed=3).reshape(20, 3, model.nq)
    column = logs[:, 1]
    assert not column.flags.c_contiguous
    np.testing.assert_array_equal(
        model.frame_positions(column, frame),
        model.frame_positions(column, frame, compiled=False),
    )
    assert model.frame_positions(np.empty((0, model.nq)), frame).shape == (0, 3)


def test_wrong_shapes_and_frame_ids_are_refused(arms):
    model, _ = arms["planar_2dof"]
    ext, text = native.extension(), model.model.saveToString()
    q = np.zeros((4, model.nq))
    with pytest.raises(ValueError, match="no such frame id"):
        ext.frame_positions(text, len(model.model.frames), q, np.empty((4, 3)))
    with pytest.raises(ValueError, match="out"):
        ext.frame_positions(text, 0, q, np.empty((3, 3)))


def test_the_python_loop_keeps_the_python_calls(arms):
    """``frame_positions_of``: compiled by default, the Python loop's calls
    when the default loop is ``"python"``."""
    model, frame = arms["planar_2dof"]
    with using_loop("auto"):
        assert frame_positions_of(model).keywords == {"compiled": True}
    with using_loop("python"):
        positions = frame_positions_of(model)
    assert positions.keywords == {"compiled": False}
    q = _configurations(model, 10, seed=1)
    np.testing.assert_array_equal(positions(q, frame), model.frame_positions(q, frame))

"""The real-time runner's native law agrees with the Python law, cycle by cycle.

:class:`toolkit.sim.native_law.NativeLaw` is a controller's law compiled
(toolkit/native/cycle_law.hpp on the laws of laws.hpp); the Python law is its
specification. Skipped only when the extension is absent AND
SMC_REQUIRE_NATIVE is unset (CI sets it, so a missing build fails there).
"""

from __future__ import annotations

import os

import numpy as np
import pytest

from toolkit import native
from toolkit.control import PPSMC, TorqueLimit, controller_class
from toolkit.control.observer import SUFFIX, observed_gains
from toolkit.exceptions import BoundViolation, DimensionMismatch, InvalidParameter
from toolkit.realtime import InProcessArm, LoopOptions, OwnLaw, choose_law, run_loop
from toolkit.robot.source import load_robot
from toolkit.sim.native_law import NativeLaw
from toolkit.sim.plants import PinocchioPlant
from toolkit.study import make_controller, paper_scenario, prepare, robot_scenario

REQUIRED = bool(os.environ.get("SMC_REQUIRE_NATIVE"))

pytestmark = pytest.mark.skipif(
    native.extension() is None and not REQUIRED,
    reason=f"{native.unavailable()} (set SMC_REQUIRE_NATIVE=1 to fail instead)",
)

RTOL = 1e-12
CYCLES = 300
DT = 1e-3

#: Every law with a native version, and the observer on each kind of law.
LAWS = ["smc", "ftsmc", "ppsmc", "rppsmc", "ntsmc", "ct", "sta", "asmc", "ismc"]
LAWS += ["smc+dob", "ppsmc+dob", "sta+dob", "ismc+dob"]
#: The laws whose gains choose a switching law (sign, sat, tanh).
SWITCHED = {"smc", "ftsmc", "ppsmc", "rppsmc", "ntsmc", "asmc", "ismc"}


def close(a, b, what):
    """a == b within RTOL relative to the larger magnitude of the arrays."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape, what
    scale = max(float(np.max(np.abs(a), initial=0.0)), 1e-300)
    err = float(np.max(np.abs(a - b), initial=0.0)) / scale
    assert err <= RTOL, f"{what}: relative difference {err:.3g}"


@pytest.fixture(scope="module", params=["planar_2dof", "panda"])
def arm(request):
    """The paper arm (2 joints) and the Panda (7 joints)."""
    if request.param == "planar_2dof":
        return load_robot(paper_scenario().robot)
    return load_robot(robot_scenario("panda").robot)


def pair(model, name, switching):
    """The Python controller and a NativeLaw of a twin, same gains."""
    base = name.removesuffix(SUFFIX)
    cls = controller_class(name)
    law = controller_class(base)
    extra = {}
    if base in SWITCHED and switching != "sign":
        extra = {"switching": switching, "phi": 0.05}
    gains = law.gains_type(**extra)
    if name.endswith(SUFFIX):
        gains = observed_gains(law, gains, observer_gain=40.0)
    python = cls(model, gains)
    return python, NativeLaw(cls(model, gains))


def random_cycle(rng, model, python, t):
    """(q, v, q_d, v_d, a_d) at t: a random reference and a state near it.

    For a prescribed-performance law the error stays inside its bound.
    """
    nv = model.nv
    q_d = rng.uniform(-1.5, 1.5, nv)
    v_d, a_d = rng.uniform(-1, 1, nv), rng.uniform(-3, 3, nv)
    if isinstance(python, PPSMC):
        e = rng.uniform(-0.9, 0.9, nv) * PPSMC.bound(python, t)
    else:
        e = rng.uniform(-0.2, 0.2, nv)
    return q_d + e, v_d + rng.uniform(-0.5, 0.5, nv), q_d, v_d, a_d


CASES = [
    (name, switching)
    for name in LAWS
    for switching in ("sign", "sat", "tanh")
    if switching == "sign" or name.removesuffix(SUFFIX) in SWITCHED
]


@pytest.mark.parametrize("name,switching", CASES)
def test_each_cycle_agrees_with_the_python_law(arm, name, switching):
    """Hundreds of cycles on random states and references: torque, s, bound and
    the state after each advance (clipped by a limit on some cycles), native ==
    Python to 1e-12 relative."""
    python, compiled = pair(arm, name, switching)
    rng = np.random.default_rng(abs(hash((name, switching, arm.nv))) % 2**32)
    for k in range(CYCLES):
        t = k * DT
        inputs = random_cycle(rng, arm, python, t)
        a, b = python.compute(t, *inputs), compiled.compute(t, *inputs)
        what = f"{name}/{switching} cycle {k}"
        close(b.tau, a.tau, f"{what}: tau")
        close(b.s, a.s, f"{what}: s")
        assert (a.bound is None) == (b.bound is None), what
        if a.bound is not None:
            close(b.bound, a.bound, f"{what}: bound")
        applied = None
        if k % 3 == 1:  # a limit clipped some joints: the anti-windup path
            applied = np.clip(a.tau, -0.5 * np.abs(a.tau).max(), np.inf)
        python.advance(DT, applied)
        compiled.advance(DT, applied)
        if python.stateful:
            for field, x, y in zip(python.state_fields(), python.state, compiled.state):
                close(y, x, f"{what}: state {field}")
        else:
            assert python.state is None and compiled.state is None


def test_releasing_the_gil_changes_no_number(arm):
    """release_gil=True (the GIL released while the law computes) gives the
    numbers of the default, which keeps it."""
    python, held = pair(arm, "ppsmc+dob", "tanh")
    released = NativeLaw(python, release_gil=True)
    rng = np.random.default_rng(11)
    for k in range(50):
        inputs = random_cycle(rng, arm, python, k * DT)
        a, b = held.compute(k * DT, *inputs), released.compute(k * DT, *inputs)
        for x, y in zip(a, b):
            np.testing.assert_array_equal(x, y)
        held.advance(DT, a.tau * 0.5)
        released.advance(DT, a.tau * 0.5)
    for x, y in zip(held.state, released.state):
        np.testing.assert_array_equal(x, y)


def test_a_native_law_goes_on_from_the_controller_s_state(arm):
    """Made from a controller that has run, the native law starts from its
    state and goes on as the controller does; write_state hands it back."""
    python, _ = pair(arm, "sta+dob", "sign")
    rng = np.random.default_rng(7)
    for k in range(20):
        python.compute(k * DT, *random_cycle(rng, arm, python, k * DT))
        python.advance(DT)
    compiled = NativeLaw(python)
    for x, y in zip(python.state, compiled.state):
        np.testing.assert_array_equal(x, y)
    for k in range(20, 40):
        inputs = random_cycle(rng, arm, python, k * DT)
        a, b = python.compute(k * DT, *inputs), compiled.compute(k * DT, *inputs)
        close(b.tau, a.tau, f"cycle {k}")
        python.advance(DT)
        compiled.advance(DT)
    expected = python.state
    python.reset_state()
    compiled.write_state()
    for x, y in zip(expected, python.state):
        close(y, x, "written back")


def test_compute_twice_then_advance_uses_the_last_compute(arm):
    """Two computes at one instant, one advance: the state moves once, from the
    last compute, as the Python law's; an advance without compute is a no-op."""
    python, compiled = pair(arm, "ismc+dob", "sat")
    rng = np.random.default_rng(3)
    for law in (python, compiled):
        law.advance(DT)  # before any compute: nothing to advance
    for k in range(20):
        first, second = (random_cycle(rng, arm, python, k * DT) for _ in range(2))
        for law in (python, compiled):
            law.compute(k * DT, *first)
            law.compute(k * DT, *second)
            law.advance(DT)
            law.advance(DT)  # a second advance moves nothing
        for x, y in zip(python.state, compiled.state):
            close(y, x, f"cycle {k}")


def test_a_left_bound_raises_the_python_law_s_error(arm):
    """Outside its envelope the native PPSMC raises the BoundViolation of the
    Python law (time, joint, value, bound); the state is as the Python law's."""
    python, compiled = pair(arm, "ppsmc+dob", "sign")
    q_d = np.full(arm.nq, 0.3)
    zero = np.zeros(arm.nv)
    python.compute(0.0, q_d, zero, q_d, zero, zero)
    compiled.compute(0.0, q_d, zero, q_d, zero, zero)
    q = q_d.copy()
    q[arm.nv - 1] += 5.0  # far outside psi at t = 0.5
    errors = []
    for law in (python, compiled):
        with pytest.raises(BoundViolation) as caught:
            law.compute(0.5, q, zero, q_d, zero, zero)
        errors.append(caught.value)
    a, b = errors
    assert (b.time, b.joint, b.value, b.bound) == (a.time, a.joint, a.value, a.bound)
    assert str(b) == str(a)
    python.advance(DT)
    compiled.advance(DT)
    close(compiled.state.dob_z, python.state.dob_z, "dob_z after the violation")


def test_bad_input_raises_what_the_python_law_raises():
    """Wrong shapes, non-finite states and times before t0: the Python law's
    exceptions and messages; lists are accepted and give the same torque."""
    model = load_robot(paper_scenario().robot)
    python, compiled = pair(model, "smc", "sign")
    q, v = np.array([0.1, -0.2]), np.array([0.3, 0.0])
    good = (q, v, q * 0, v * 0, v * 0)
    cases = [
        (0.0, np.zeros(3), *good[1:]),
        (0.0, q, v, q, v, np.zeros(1)),
        (0.0, np.array([np.nan, 0.0]), *good[1:]),
        (0.0, q, np.array([0.0, np.inf]), *good[2:]),
        (-1.0, *good),
        (float("nan"), *good),
    ]
    for args in cases:
        with pytest.raises(InvalidParameter) as expected:
            python.compute(*args)
        with pytest.raises(type(expected.value)) as got:
            compiled.compute(*args)
        assert str(got.value) == str(expected.value)
    assert isinstance(expected.value, InvalidParameter)
    with pytest.raises(DimensionMismatch):
        compiled.compute(0.0, np.zeros(3), *good[1:])
    listed = [x.tolist() for x in good]
    close(compiled.compute(0.0, *listed).tau, python.compute(0.0, *good).tau, "lists")
    ints = np.array([0, 1])  # integer arrays are converted too
    close(
        compiled.compute(0.0, ints, *good[1:]).tau,
        python.compute(0.0, ints.astype(float), *good[1:]).tau,
        "int arrays",
    )


def test_start_moves_the_clock_and_drops_the_state():
    """start(t0): the law at t0 is the law at 0, its state made afresh."""
    model = load_robot(paper_scenario().robot)
    python, compiled = pair(model, "sta", "sign")
    rng = np.random.default_rng(5)
    inputs = random_cycle(rng, model, python, 0.0)
    for law in (python, compiled):
        law.compute(0.0, *inputs)
        law.advance(DT)
        law.start(2.0)
    assert compiled.t0 == 2.0 and compiled.state is None
    close(compiled.compute(2.0, *inputs).tau, python.compute(2.0, *inputs).tau, "t0")
    with pytest.raises(InvalidParameter):
        compiled.start(float("inf"))


def test_a_law_without_a_native_version_is_refused():
    """A registered law of one's own has no NativeLaw: the reason is named."""
    model = load_robot(paper_scenario().robot)

    class Mine(controller_class("smc")):
        name = "mine"

    with pytest.raises(InvalidParameter, match="Mine has no native version"):
        NativeLaw(Mine(model))
    assert choose_law(Mine(model), "auto").__class__ is Mine
    with pytest.raises(InvalidParameter, match="Mine has no native version"):
        choose_law(Mine(model), "native")


# --- The runner, end to end -------------------------------------------------


def loop_run(experiment, name, loop, limit=None):
    """run_loop unpaced on the Pinocchio plant in process; the controller too."""
    controller = make_controller(experiment, name)
    plant = PinocchioPlant(experiment.model)
    arm = InProcessArm(plant, experiment.q0, experiment.v0, DT)
    options = LoopOptions(rate=1 / DT, duration=0.5, paced=False)
    result = run_loop(
        arm, controller, experiment.reference, options, limit, loop=loop
    )
    return result, controller


@pytest.fixture(scope="module")
def experiment():
    return prepare(paper_scenario())


@pytest.mark.parametrize("name,budget", [("ppsmc", None), ("ismc+dob", 20.0)])
def test_the_runner_with_the_native_law_equals_the_python_law(experiment, name, budget):
    """run_loop with loop="native" (and "auto") runs the native law, says so,
    and gives the Python law's logs and final state to 1e-12 relative (ISMC
    with the observer under a torque limit that clips)."""
    limit = None if budget is None else TorqueLimit.from_model(experiment.model, budget)
    runs = {e: loop_run(experiment, name, e, limit) for e in ("python", "native")}
    (a, ca), (b, cb) = runs["python"], runs["native"]
    assert a.report.law == "python" and b.report.law == "native"
    assert "(native law)" in b.report.lines()[2]
    assert a.error is None and b.error is None
    assert b.report.cycles == a.report.cycles == 500
    if limit is not None:
        assert 0 < b.report.clipped == a.report.clipped
    for field in ("q", "v", "tau", "commanded"):
        close(getattr(b, field), getattr(a, field), field)
    if ca.stateful:
        for x, y in zip(ca.state, cb.state):
            close(y, x, "final state")
    auto, _ = loop_run(experiment, name, "auto")
    assert auto.report.law == "native"


def test_the_runner_refuses_a_law_without_advance(experiment):
    """A law of one's own with compute only is refused before any I/O, naming
    the adapter; in an OwnLaw it runs, and its advance(dt) is called."""

    class Mine:
        def __init__(self, inner):
            self.inner, self.advanced = inner, 0

        def compute(self, *args):
            return self.inner.compute(*args)

    controller = make_controller(experiment, "smc")
    arm = InProcessArm(
        PinocchioPlant(experiment.model), experiment.q0, experiment.v0, DT
    )
    options = LoopOptions(rate=1 / DT, duration=0.05, paced=False)
    with pytest.raises(InvalidParameter, match=r"OwnLaw\(law\)"):
        run_loop(arm, Mine(controller), experiment.reference, options)
    with pytest.raises(InvalidParameter, match="loop must be one of"):
        run_loop(arm, controller, experiment.reference, options, loop="fast")

    class Stateful(Mine):
        def advance(self, dt):
            self.advanced += 1

    mine = Stateful(controller)
    result = run_loop(arm, OwnLaw(mine), experiment.reference, options)
    assert result.report.law == "python" and result.error is None
    assert mine.advanced == result.report.cycles == 50

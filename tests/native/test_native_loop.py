"""The native loop agrees with the Python loop and laws (its specification).

Skipped only when the extension is absent AND SMC_REQUIRE_NATIVE is unset
(CI sets it, so a missing build fails there).
"""

from __future__ import annotations

import dataclasses
import os

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from toolkit import native
from toolkit.control import (
    FTSMC,
    NTSMC,
    PPSMC,
    SMC,
    ComputedTorque,
    ComputedTorqueGains,
    FTSMCGains,
    NTSMCGains,
    PPSMCGains,
    RobustPPSMC,
    RobustPPSMCGains,
    SMCGains,
)
from toolkit.exceptions import InvalidParameter
from toolkit.robot.model import PinocchioModel
from toolkit.robot.planar_arm import paper_urdf
from toolkit.sim import simulate
from toolkit.sim.batch import RunInputs, simulate_batch
from toolkit.sim.conditions import LoopConditions
from toolkit.sim.loop import Desired, LoopArrays, closed_loop, default_loop, using_loop
from toolkit.sim.plants import PinocchioPlant
from toolkit.study import make_controller, prepare, robot_scenario
from toolkit.study.experiment import make_plant
from toolkit.study.metrics import evaluate
from toolkit.task import Timing

REQUIRED = bool(os.environ.get("SMC_REQUIRE_NATIVE"))

pytestmark = pytest.mark.skipif(
    native.extension() is None and not REQUIRED,
    reason=f"{native.unavailable()} (set SMC_REQUIRE_NATIVE=1 to fail instead)",
)

RTOL = 1e-12


def close(a, b, what):
    """a == b within RTOL relative to the larger magnitude of the arrays."""
    a, b = np.asarray(a, dtype=float), np.asarray(b, dtype=float)
    assert a.shape == b.shape, what
    scale = max(float(np.max(np.abs(a), initial=0.0)), 1e-300)
    err = float(np.max(np.abs(a - b), initial=0.0)) / scale
    assert err <= RTOL, f"{what}: relative difference {err:.3g}"


def test_extension_is_built_when_required():
    """With SMC_REQUIRE_NATIVE set the extension imports and matches this pin."""
    assert native.extension() is not None, native.unavailable()


@pytest.fixture(scope="module")
def arm():
    return PinocchioModel.from_urdf(paper_urdf())


def _first_step(controller, model, t, q, v, qd, vd, ad):
    """tau, s, bound of the native loop's first sample at (t, q, v, ref)."""
    times = np.array([t, t + 1e-3])
    desired = Desired(times, np.array([qd, qd]), np.array([vd, vd]), np.array([ad, ad]))
    logs = closed_loop(
        PinocchioPlant(model), controller, desired, q, v, LoopArrays(), loop="native"
    )
    assert logs.loop == "native"
    return logs.tau[0, 0], logs.s[0, 0], logs.bound[0, 0], logs.has_bound


vectors = st.lists(st.floats(-1.0, 1.0), min_size=2, max_size=2).map(np.array)
positive = st.floats(0.1, 50.0)
switching = st.sampled_from(["sign", "sat", "tanh"])


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    law=st.sampled_from(["smc", "ftsmc", "ppsmc", "rppsmc", "ntsmc", "ct"]),
    gains=st.lists(positive, min_size=4, max_size=4),
    kind=switching,
    phi=st.floats(0.005, 0.5),
    state=st.tuples(vectors, vectors, vectors, vectors, vectors),
    t=st.floats(0.0, 2.0),
    fraction=st.lists(st.floats(-0.95, 0.95), min_size=2, max_size=2),
)
def test_each_law_equals_its_python_law(arm, law, gains, kind, phi, state, t, fraction):
    """Torque, s and bound of every native law: native == Python to 1e-12."""
    q, v, qd, vd, ad = state
    g1, g2, g3, g4 = gains
    if law == "smc":
        controller = SMC(arm, SMCGains(g1, g2, g3, switching=kind, phi=phi))
    elif law == "ftsmc":
        controller = FTSMC(
            arm, FTSMCGains(g1, g2 / 10, 5, 7, g3, g4, switching=kind, phi=phi)
        )
    elif law == "ntsmc":
        controller = NTSMC(arm, NTSMCGains(g1, 5, 3, g2, g3, switching=kind, phi=phi))
    elif law == "ct":
        controller = ComputedTorque(arm, ComputedTorqueGains(g1 * g2, g3))
    else:
        envelope = dict(psi0=0.3, psi_inf=0.002, delta=0.8, mu=g1 / 5, c=g2)
        reaching = dict(k5=g3, k6=g4, switching=kind, phi=phi)
        if law == "ppsmc":
            controller = PPSMC(arm, PPSMCGains(**envelope, **reaching))
        else:
            gains = RobustPPSMCGains(**envelope, **reaching, eta=g1)
            controller = RobustPPSMC(arm, gains)
        bound = controller.bound(t)
        q = qd + np.asarray(fraction) * bound  # inside the bound, where it is defined
    expected = controller.compute(t, q, v, qd, vd, ad)
    tau, s, bound, has_bound = _first_step(controller, arm, t, q, v, qd, vd, ad)
    close(tau, expected.tau, "tau")
    close(s, expected.s, "s")
    assert has_bound == (expected.bound is not None)
    if expected.bound is not None:
        close(bound, expected.bound, "bound")


def _metrics_close(a, b, what):
    for field in dataclasses.fields(a):
        x, y = getattr(a, field.name), getattr(b, field.name)
        if isinstance(x, (int, float, np.ndarray)):
            close(x, y, f"{what}: {field.name}")
        elif isinstance(x, dict):
            for key in x:
                close(x[key], y[key], f"{what}: {field.name}[{key}]")


def _logs_close(a, b, what):
    assert len(a.t) == len(b.t), what
    assert (a.divergence is None) == (b.divergence is None), what
    for name in ("q", "v", "tau", "s"):
        close(getattr(a, name), getattr(b, name), f"{what}: {name}")
    assert (a.bound is None) == (b.bound is None)
    if a.bound is not None:
        close(a.bound, b.bound, f"{what}: bound")
    assert (a.state is None) == (b.state is None), what
    if a.state is not None:
        assert a.state.keys() == b.state.keys()
        for name in a.state:
            close(a.state[name], b.state[name], f"{what}: state {name}")


@pytest.fixture(scope="module", params=["planar_2dof", "ur5", "panda"])
def experiment(request):
    """The paper arm over the paper's 10 s; UR5 and Panda over 1 s."""
    scenario = robot_scenario(request.param)
    if request.param != "planar_2dof":
        scenario = dataclasses.replace(scenario, timing=Timing(1.0))
    return prepare(scenario)


LAWS = ["smc", "ftsmc", "ppsmc", "rppsmc", "ntsmc", "ct", "sta", "asmc", "ismc"]
LAWS += ["smc+dob", "ppsmc+dob", "ismc+dob"]  # the disturbance observer on a law


@pytest.mark.parametrize("law", LAWS)
def test_whole_runs_agree_serial(experiment, law):
    """One run per law and arm: every log and metric, native == Python to 1e-12."""
    results = {}
    for loop in ("python", "native"):
        with using_loop(loop):
            controller = make_controller(experiment, law)
            results[loop] = simulate(
                make_plant(experiment),
                controller,
                experiment.reference,
                experiment.q0,
                experiment.v0,
                experiment.loop_conditions,
            )
    py, nat = results["python"], results["native"]
    assert (py.loop, nat.loop) == ("python", "native")
    _logs_close(py, nat, law)
    axes = experiment.scenario.axes
    if not py.diverged:
        _metrics_close(
            evaluate(py, experiment.model, axes),
            evaluate(nat, experiment.model, axes),
            law,
        )


@pytest.mark.parametrize("law", ["smc", "ppsmc", "ntsmc", "ismc"])
def test_whole_runs_agree_batched(experiment, law):
    """A batch of 3 runs (other starts, gains): native == Python to 1e-12."""
    controller = make_controller(experiment, law)
    model = experiment.model
    rng = np.random.default_rng(3)
    runs = []
    for i in range(3):
        gains = controller.gains
        if law == "smc":
            gains = dataclasses.replace(
                gains, k1=float(np.asarray(gains.k1)[0]) * (1 + i)
            )
        runs.append(
            RunInputs(
                gains,
                experiment.q0
                + (0 if law == "ppsmc" else 0.01 * rng.standard_normal(model.nq)),
                experiment.v0,
                experiment.reference,
            )
        )
    results = {}
    for loop in ("python", "native"):
        with using_loop(loop):
            results[loop] = simulate_batch(type(controller), model, runs)
    for r, (py, nat) in enumerate(zip(results["python"], results["native"])):
        assert (py.loop, nat.loop) == ("python", "native")
        _logs_close(py, nat, f"{law} run {r}")


SATURATED = ["ismc", "ismc+dob", "smc+dob", "ppsmc+dob"]  # they integrate a*


def _binding_limit(experiment, law):
    """A torque limit per joint at 60% of the unlimited Python run's peak |tau|."""
    with using_loop("python"):
        free = simulate(
            make_plant(experiment),
            make_controller(experiment, law),
            experiment.reference,
            experiment.q0,
            experiment.v0,
            experiment.loop_conditions,
        )
    return 0.6 * np.max(np.abs(free.tau), axis=0)


def _assert_binds(result, limit, what):
    """The limit clipped the torque (|tau| = limit) in the transient (the
    run's first tenth), and the run went on to its end (all of it compared)."""
    early = result.t <= result.t[-1] / 10
    assert np.any(np.abs(result.tau[early]) == limit), f"{what}: no clip early"
    assert not result.diverged, f"{what}: diverged under the limit"


@pytest.mark.parametrize("law", SATURATED)
def test_saturated_runs_agree_serial(experiment, law):
    """Under a torque limit that binds in the transient, ISMC's back-calculated
    z and the observer's estimate (both from the applied torque's
    acceleration, Held.shortfall): native == Python to 1e-12 in every log."""
    limit = _binding_limit(experiment, law)
    loop = dataclasses.replace(experiment.loop_conditions, torque_limit=limit)
    results = {}
    for name in ("python", "native"):
        with using_loop(name):
            results[name] = simulate(
                make_plant(experiment),
                make_controller(experiment, law),
                experiment.reference,
                experiment.q0,
                experiment.v0,
                loop,
            )
    py, nat = results["python"], results["native"]
    assert (py.loop, nat.loop) == ("python", "native")
    _assert_binds(py, limit, law)
    _logs_close(py, nat, f"{law} saturated")


@pytest.mark.parametrize("law", ["ismc", "smc+dob"])
def test_saturated_runs_agree_batched(experiment, law):
    """A batch of 3 runs, one without a limit and two with binding limits:
    each native run == its Python run to 1e-12 (the unclipped row's state
    is not corrected, the clipped rows' are)."""
    controller = make_controller(experiment, law)
    limit = _binding_limit(experiment, law)
    rng = np.random.default_rng(5)
    limits = [
        None,
        LoopConditions(torque_limit=limit),
        LoopConditions(torque_limit=1.2 * limit),
    ]
    runs = [
        RunInputs(
            controller.gains,
            experiment.q0 + 0.01 * i * rng.standard_normal(experiment.model.nq),
            experiment.v0,
            experiment.reference,
            loop_conditions=limits[i],
        )
        for i in range(3)
    ]
    results = {}
    for name in ("python", "native"):
        with using_loop(name):
            results[name] = simulate_batch(type(controller), experiment.model, runs)
    for r, (py, nat) in enumerate(zip(results["python"], results["native"])):
        assert (py.loop, nat.loop) == ("python", "native")
        if r:
            _assert_binds(py, limits[r].torque_limit, f"{law} run {r}")
        _logs_close(py, nat, f"{law} saturated run {r}")


def test_native_loop_checks_the_sampling_first(arm):
    """The native loop refuses an observer with L Ts >= 1 before a step, as
    the Python loop does (Controller.check_sampling)."""
    from toolkit.control.observer import observed_gains, with_observer

    controller = with_observer(SMC)(arm, observed_gains(SMC, observer_gain=1500.0))
    times = np.array([0.0, 1e-3, 2e-3])
    zeros = np.zeros((3, arm.nv))
    desired = Desired(times, zeros, zeros, zeros)
    with pytest.raises(InvalidParameter, match="L Ts = 1.5 >= 1"):
        closed_loop(
            PinocchioPlant(arm),
            controller,
            desired,
            np.zeros(arm.nq),
            np.zeros(arm.nv),
            LoopArrays(),
            loop="native",
        )


def test_cli_restores_the_default_loop(tmp_path):
    """main(--loop native) leaves the process's default loop as it was."""
    from toolkit.cli.circle_tracking import main

    before = default_loop()
    argv = ["--ctrl", "smc", "--no-viewer", "--duration", "0.05", "--loop", "native"]
    assert main(argv) == 0
    assert default_loop() == before


def test_forced_native_says_why_it_cannot(arm):
    """loop="native" for a law without a native version: one clear error."""

    class MySMC(SMC):
        name = "my_smc"

    controller = MySMC(arm)
    t = np.array([0.0, 1e-3])
    zeros = np.zeros((2, 2))
    with pytest.raises(InvalidParameter, match="MySMC has no native version"):
        closed_loop(
            PinocchioPlant(arm),
            controller,
            Desired(t, zeros, zeros, zeros),
            np.zeros(2),
            np.zeros(2),
            LoopArrays(),
            loop="native",
        )


def test_auto_keeps_python_for_a_law_without_native(arm):
    """loop="auto" runs a law without a native version on the Python loop."""

    class MySMC(SMC):
        name = "my_smc"

    t = np.array([0.0, 1e-3])
    zeros = np.zeros((2, 2))
    logs = closed_loop(
        PinocchioPlant(arm),
        MySMC(arm),
        Desired(t, zeros, zeros, zeros),
        np.zeros(2),
        np.zeros(2),
        LoopArrays(),
        loop="auto",
    )
    assert logs.loop == "python"


def _leaves(doc, path=""):
    """Every number of a JSON document by its path."""
    if isinstance(doc, dict):
        for key, value in doc.items():
            yield from _leaves(value, f"{path}/{key}")
    elif isinstance(doc, list):
        for i, value in enumerate(doc):
            yield from _leaves(value, f"{path}/{i}")
    else:
        yield path, doc


CONDITIONS = [
    [],
    [
        "--mismatch",
        "1.2,0.5",
        "--disturbance",
        "sin:2/1/0.5/0.3",
        "--set",
        "scenario.friction_viscous=0.3",
        "--set",
        "scenario.friction_coulomb=0.2",
    ],
    ["--noise", "1e-4,1e-3", "--torque-limit", "60,20", "--substeps", "2"],
    ["--velocity", "levant"],
    ["--velocity", "fd", "--noise", "1e-5"],
    ["--disturbance", "step:0.5/3+paper+sin:1/2"],
    ["--observer", "dob", "--disturbance", "paper"],
]


@pytest.mark.parametrize(
    "extra",
    CONDITIONS,
    ids=["paper", "plant", "loop", "levant", "fd", "sum", "observer"],
)
def test_cli_json_agrees_and_says_native(tmp_path, extra):
    """circle_tracking --ctrl all: --loop native == --loop python in every JSON
    number to 1e-12 (the plant's mismatch, friction and disturbance, noise,
    torque limit and substeps included), and "loop" says which ran."""
    import json

    from toolkit.cli.circle_tracking import main

    docs = {}
    for loop in ("python", "native"):
        out = tmp_path / f"{loop}.json"
        argv = ["--ctrl", "all", "--no-viewer", "--duration", "2", "--loop", loop]
        assert main([*argv, *extra, "--json", str(out)]) == 0
        docs[loop] = json.loads(out.read_text())
    assert docs["python"].pop("loop") == "python"
    assert docs["native"].pop("loop") == "native"
    py, nat = dict(_leaves(docs["python"])), dict(_leaves(docs["native"]))
    assert py.keys() == nat.keys()
    for key, value in py.items():
        if isinstance(value, float) and not isinstance(value, bool):
            close(value, nat[key], key)
        else:
            assert value == nat[key], key


def test_cli_loop_native_refuses_another_plant(capsys):
    """--loop native on the MuJoCo plant: one error line, exit 2."""
    pytest.importorskip("mujoco")
    from toolkit.cli.circle_tracking import main

    argv = ["--ctrl", "smc", "--plant", "mujoco", "--no-viewer", "--duration", "0.1"]
    code = main([*argv, "--loop", "native"])
    err = capsys.readouterr().err
    assert code == 2
    assert err.startswith("error: the native loop cannot run this: the plant is a ")
    assert len(err.strip().splitlines()) == 1


def test_batch_threads_give_the_same_numbers(experiment):
    """A native batch on 2 threads equals it on 1 thread, bit for bit."""
    from toolkit.sim.loop import set_native_threads

    controller = make_controller(experiment, "smc")
    runs = [
        RunInputs(
            dataclasses.replace(controller.gains, k1=5.0 + i),
            experiment.q0,
            experiment.v0,
            experiment.reference,
        )
        for i in range(5)
    ]
    results = {}
    try:
        for threads in (1, 2):
            set_native_threads(threads)
            with using_loop("native"):
                results[threads] = simulate_batch(SMC, experiment.model, runs)
    finally:
        set_native_threads(1)
    for one, two in zip(results[1], results[2]):
        assert one.loop == two.loop == "native"
        for name in ("q", "v", "tau", "s"):
            np.testing.assert_array_equal(getattr(one, name), getattr(two, name))


def test_a_registered_law_keeps_the_python_loop(arm):
    """A user's law (here a subclass of SMC) runs on the Python loop under auto."""
    from toolkit.control import register, unregister

    @register
    class MySMC(SMC):
        name = "my_smc_native_test"

    try:
        t = np.array([0.0, 1e-3])
        zeros = np.zeros((2, 2))
        logs = closed_loop(
            PinocchioPlant(arm),
            MySMC(arm),
            Desired(t, zeros, zeros, zeros),
            np.zeros(2),
            np.zeros(2),
            LoopArrays(),
        )
        assert logs.loop == "python"
    finally:
        unregister("my_smc_native_test")


def test_refused_under_another_pin(monkeypatch):
    """An extension built against another pin version is refused, saying why."""
    import importlib.metadata

    real = importlib.metadata.version

    def other(name):
        return "0.0.1" if name == "pin" else real(name)

    monkeypatch.setattr(importlib.metadata, "version", other)
    module, reason = native._load()
    assert module is None
    assert reason.startswith(
        f"the native loop was built against pin {native.extension().PIN_VERSION} "
        "but pin 0.0.1 is installed"
    )


def test_a_stateful_law_ends_in_the_python_loops_state(arm):
    """After a native ISMC run the law's state is the Python loop's last one."""
    from toolkit.control import ISMC

    t = np.arange(50) * 1e-3
    qd = np.column_stack([0.1 * np.sin(t), 0.05 * t])
    vd, ad = np.gradient(qd, t, axis=0), np.zeros_like(qd)
    states = {}
    for loop in ("python", "native"):
        controller = ISMC(arm)
        logs = closed_loop(
            PinocchioPlant(arm),
            controller,
            Desired(t, qd, vd, ad),
            np.array([0.02, -0.01]),
            np.zeros(2),
            LoopArrays(),
            loop=loop,
        )
        assert logs.loop == loop
        states[loop] = controller.state.z
    close(states["native"], states["python"], "z")


@pytest.mark.parametrize("velocity", ["levant", "fd"])
def test_estimated_velocity_batches_agree(velocity):
    """A batch with an estimated velocity and noise: native == Python to 1e-12."""
    from toolkit.sim import LoopConditions, Sensing
    from toolkit.sim.noise import MeasurementNoise

    experiment = prepare(dataclasses.replace(robot_scenario(), timing=Timing(1.0)))
    gains = make_controller(experiment, "smc").gains
    runs = [
        RunInputs(
            dataclasses.replace(gains, k2=3.0 + i),
            experiment.q0,
            experiment.v0,
            experiment.reference,
            loop_conditions=LoopConditions(
                noise=MeasurementNoise(1e-5, 1e-4, seed=i), sensing=Sensing(velocity)
            ),
        )
        for i in range(3)
    ]
    results = {}
    for loop in ("python", "native"):
        with using_loop(loop):
            results[loop] = simulate_batch(SMC, experiment.model, runs)
    for r, (py, nat) in enumerate(zip(results["python"], results["native"])):
        assert (py.loop, nat.loop) == ("python", "native")
        _logs_close(py, nat, f"{velocity} run {r}")


def test_batches_of_mixed_disturbances_agree():
    """Runs with a step, a sum, a sinusoid and none: native == Python to 1e-12,
    and a run whose disturbance has no native version keeps the Python loop."""
    from toolkit.sim import PaperDisturbance, PlantConditions, Sinusoid, Step, Sum

    experiment = prepare(dataclasses.replace(robot_scenario(), timing=Timing(1.0)))
    model = experiment.model
    step = Step(0.3, [4.0, -2.0])
    parts = [
        step,
        Sum((step, PaperDisturbance().for_joints(2), Sinusoid(1.0, 3.0))),
        Sinusoid([2.0, 1.0], 1.5, phase=0.2),
        None,
        lambda t: np.array([0.1, 0.0]),  # no native version: the Python loop
    ]
    runs = [
        RunInputs(
            SMCGains(),
            experiment.q0,
            experiment.v0,
            experiment.reference,
            plant_conditions=PlantConditions(model, disturbance=d),
        )
        for d in parts
    ]
    results = {}
    for loop in ("python", "auto"):
        with using_loop(loop):
            results[loop] = simulate_batch(SMC, model, runs)
    loops = [r.loop for r in results["auto"]]
    assert loops == ["native"] * 4 + ["python"]
    for r, (py, nat) in enumerate(zip(results["python"], results["auto"])):
        _logs_close(py, nat, f"run {r}")


def test_not_built_says_so(monkeypatch):
    """Without the compiled module the reason is one line naming the compiler."""
    import importlib.util

    real = importlib.util.find_spec

    def absent(name, *args):
        return None if name == "toolkit.native._native" else real(name, *args)

    monkeypatch.setattr(importlib.util, "find_spec", absent)
    assert native._load() == (
        None,
        "the native loop is not built (no C++ compiler at install time?)",
    )


def test_smc_loop_environment_sets_the_default(tmp_path):
    """SMC_LOOP=python in the environment: runs take the Python loop."""
    import subprocess
    import sys

    code = "from toolkit.sim.loop import default_loop; print(default_loop())"
    env = {**os.environ, "SMC_LOOP": "python"}
    out = subprocess.run(
        [sys.executable, "-c", code],
        env=env,
        capture_output=True,
        text=True,
        check=True,
    )
    assert out.stdout.strip() == "python"


@pytest.mark.parametrize("threads", [0, -1, 257, 10**20, 2.0, True, "2"])
def test_native_threads_out_of_range_are_refused(threads):
    """From 1 to MAX_NATIVE_THREADS: a huge count is the toolkit's one-line
    error, not the extension's TypeError at the first batch; nothing changes."""
    from toolkit.sim.loop import MAX_NATIVE_THREADS, native_threads, set_native_threads

    before = native_threads()
    with pytest.raises(InvalidParameter, match=f"from 1 to {MAX_NATIVE_THREADS}"):
        set_native_threads(threads)
    assert native_threads() == before

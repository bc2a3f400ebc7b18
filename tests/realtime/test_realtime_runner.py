"""The real-time runner against the in-process arm and the out-of-process stand-in."""

from __future__ import annotations

import gc
import os
import time
from multiprocessing import shared_memory

import numpy as np
import pytest

if not os.environ.get("SMC_REQUIRE_MUJOCO"):
    pytest.importorskip("mujoco")

from toolkit.exceptions import BoundViolation, InvalidParameter
from toolkit.mujoco import MuJoCoPlant
from toolkit.realtime import (
    InProcessArm,
    LoopOptions,
    RealtimeSettings,
    StandInArm,
    VelocityFromPosition,
    realtime_settings,
    run_loop,
)
from toolkit.sim.differentiators import FilteredDifference
from toolkit.study import entry_from_logs, make_controller, paper_scenario, prepare

#: Stated agreement of the stand-in's metrics with the in-process run's
#: (relative), when no more than 1 % of the cycles slipped.
RMSE_RTOL, CHATTERING_RTOL = 1e-2, 5e-2
#: Stale inputs of the stand-in run that the tolerances above allow.
MAX_STALE = 5


def fifo_permitted() -> bool:
    try:
        with realtime_settings(RealtimeSettings(priority=1, freeze_gc=False)) as notes:
            return not notes
    except OSError:
        return False


PRIORITY = 50 if fifo_permitted() else None


@pytest.fixture(scope="module")
def experiment():
    return prepare(paper_scenario())


def in_process(experiment):
    plant = MuJoCoPlant(experiment.model)
    return InProcessArm(plant, experiment.q0, experiment.v0, 1e-3)


def metrics(experiment, result):
    entry = entry_from_logs(
        experiment.model,
        experiment.reference,
        **result.logs(),
        axes=experiment.scenario.axes,
    )
    return entry["rmse"], entry["chattering_index"]


class Slow:
    """A controller whose cycle ``index`` takes ``pause`` seconds more."""

    def __init__(self, controller, index, pause):
        self.controller, self.index, self.pause, self.calls = (
            controller,
            index,
            pause,
            0,
        )

    def compute(self, *args):
        self.calls += 1
        if self.calls == self.index + 1:
            time.sleep(self.pause)
        return self.controller.compute(*args)

    def advance(self, dt, applied=None):
        self.controller.advance(dt, applied)


class Failing(Slow):
    """A controller that raises BoundViolation at cycle ``index``."""

    def compute(self, *args):
        self.calls += 1
        if self.calls == self.index + 1:
            raise BoundViolation(0.1, 0, 1.0, 0.5)
        return self.controller.compute(*args)


class RecordingArm(InProcessArm):
    """The in-process arm, counting writes and holds."""

    writes = holds = 0

    def write(self, tau):
        self.writes += 1
        super().write(tau)

    def hold(self):
        self.holds += 1


def check_consistent(report, planned):
    assert report.planned == report.cycles == planned
    assert 0 <= report.missed <= report.cycles
    assert report.miss_fraction == report.missed / report.cycles
    assert 0 <= report.jitter_p50 <= report.jitter_p99 <= report.jitter_max
    assert 0 < report.compute_p50 <= report.compute_p99
    assert len(report.lines()) == 3 + len(report.notes)


class TestLoop:
    def test_every_cycle_runs_and_a_slow_one_is_counted(self, experiment):
        """A 5 ms cycle at 1 kHz is a missed deadline; the loop goes on to the end."""
        controller = Slow(make_controller(experiment, "smc"), index=200, pause=5e-3)
        options = LoopOptions(rate=1000.0, duration=0.5)
        result = run_loop(
            in_process(experiment), controller, experiment.reference, options
        )
        check_consistent(result.report, 500)
        assert result.report.missed >= 1
        assert result.report.jitter_max > 4e-3
        assert result.error is None
        np.testing.assert_allclose(result.t, np.arange(500) * 1e-3, atol=1e-12)

    def test_in_process_matches_the_plain_loop(self, experiment):
        """The in-process arm gives the same torques as stepping the plant by hand
        (the Python law, bit for bit; the native law's agreement to 1e-12 is
        tests/native/test_native_realtime.py's)."""
        controller = make_controller(experiment, "ppsmc")
        options = LoopOptions(rate=1000.0, duration=0.2)
        result = run_loop(
            in_process(experiment),
            controller,
            experiment.reference,
            options,
            loop="python",
        )
        plant = MuJoCoPlant(experiment.model)
        q, v = experiment.q0, experiment.v0
        plant.reset(q, v)
        for k in range(200):
            t = k * 1e-3
            tau = controller.compute(t, q, v, *experiment.reference.at(t)).tau
            np.testing.assert_array_equal(result.tau[k], tau)
            q, v = plant.step(t, tau, 1e-3)

    def test_an_error_stops_the_loop_and_holds(self, experiment):
        """A BoundViolation at cycle 50 ends the loop with it, zero torque commanded."""
        arm = RecordingArm(
            MuJoCoPlant(experiment.model), experiment.q0, experiment.v0, 1e-3
        )
        controller = Failing(make_controller(experiment, "smc"), index=50, pause=0.0)
        result = run_loop(
            arm, controller, experiment.reference, LoopOptions(duration=0.2)
        )
        assert isinstance(result.error, BoundViolation)
        assert result.report.cycles == len(result.t) == arm.writes == 50
        assert arm.holds == 1

    def test_garbage_collector_restored(self, experiment):
        """GC is off inside the loop and back on after it."""
        seen = []

        class Probe(Slow):
            def compute(self, *args):
                seen.append(gc.isenabled())
                return self.controller.compute(*args)

        assert gc.isenabled()
        controller = Probe(make_controller(experiment, "smc"), 0, 0.0)
        run_loop(
            in_process(experiment),
            controller,
            experiment.reference,
            LoopOptions(duration=0.01),
        )
        assert seen and not any(seen)
        assert gc.isenabled()

    @pytest.mark.parametrize(
        "kwargs,field",
        [
            ({"rate": 0.0}, "rate"),
            ({"duration": float("nan")}, "duration"),
            ({"spin": -1.0}, "spin"),
        ],
    )
    def test_bad_options(self, kwargs, field):
        """Options out of range are refused, naming the field."""
        with pytest.raises(InvalidParameter, match=f"LoopOptions.{field} "):
            LoopOptions(**kwargs)

    @pytest.mark.parametrize(
        "kwargs,field",
        [
            ({"priority": 0}, "priority"),
            ({"priority": 100}, "priority"),
            ({"cpus": (-1,)}, "cpus"),
        ],
    )
    def test_bad_settings(self, kwargs, field):
        """Priority outside 1..99 or negative CPUs are refused."""
        with pytest.raises(InvalidParameter, match=f"RealtimeSettings.{field} "):
            RealtimeSettings(**kwargs)

    def test_refused_settings_are_notes(self):
        """A CPU outside the machine is a note, not an error, and nothing changes."""
        before = os.sched_getaffinity(0)
        with realtime_settings(RealtimeSettings(cpus=(4096,))) as notes:
            assert os.sched_getaffinity(0) == before
        assert len(notes) == 1 and notes[0].startswith("CPU affinity [4096] refused")

    @pytest.mark.skipif(PRIORITY is None, reason="SCHED_FIFO not permitted here")
    def test_priority_restored(self):
        """SCHED_FIFO inside the block, the previous policy after."""
        before = os.sched_getscheduler(0)
        with realtime_settings(RealtimeSettings(priority=10, freeze_gc=False)):
            assert os.sched_getscheduler(0) == os.SCHED_FIFO
        assert os.sched_getscheduler(0) == before


class TestStandIn:
    def test_every_cycle_against_the_stand_in(self, experiment):
        """1.5 s at 1 kHz: 1500 cycles, a consistent report, the arm's clock on."""
        controller = make_controller(experiment, "smc")
        # the stale-input limit off: on a machine loaded enough to starve the
        # stand-in for 20 periods it would (rightly) stop the loop
        options = LoopOptions(rate=1000.0, duration=1.5, stale_limit=10**9)
        with StandInArm(experiment.model, experiment.q0, experiment.v0) as arm:
            result = run_loop(arm, controller, experiment.reference, options)
            counters = arm.counters()
        check_consistent(result.report, 1500)
        assert result.error is None
        assert result.report.stale_inputs < 1500
        assert np.all(np.diff(result.t) >= 0.0)
        assert result.t[-1] > 1.0
        assert counters["ticks"] >= result.t[-1] / 1e-3 - 1

    def test_metrics_agree_with_in_process(self, experiment):
        """PPSMC for 1.5 s: RMSE within 1 %, chattering within 5 % of in-process.

        A stale input (the stand-in's state one period old) repeats a cycle's
        input: on an idle machine 0 to 4 of the 1500 cycles are stale, and
        each moves the RMSE by about 3e-4 relative (0.8 % at most in 16 runs
        with 1 to 4). Up to :data:`MAX_STALE` are allowed; more, or a
        watchdog trip (zero torque), and the test is skipped, saying so.
        """
        controller = make_controller(experiment, "ppsmc")
        settings = RealtimeSettings(priority=PRIORITY)
        options = LoopOptions(rate=1000.0, duration=1.5, settings=settings)
        local = run_loop(
            in_process(experiment), controller, experiment.reference, options
        )
        with StandInArm(
            experiment.model,
            experiment.q0,
            experiment.v0,
            priority=None if PRIORITY is None else PRIORITY + 10,
        ) as arm:
            remote = run_loop(arm, controller, experiment.reference, options)
        stale, trips = remote.report.stale_inputs, arm.diagnostics["watchdog_trips"]
        if stale > MAX_STALE or trips:  # zero torque can even end it at the bound
            pytest.skip(
                f"{stale} stale inputs, {trips} watchdog trips: the machine is "
                "too loaded"
            )
        assert remote.error is None
        (rmse_a, chat_a), (rmse_b, chat_b) = (
            metrics(experiment, local),
            metrics(experiment, remote),
        )
        for key in rmse_a:
            assert rmse_b[key] == pytest.approx(rmse_a[key], rel=RMSE_RTOL)
        for key in chat_a:
            assert chat_b[key] == pytest.approx(chat_a[key], rel=CHATTERING_RTOL)

    def test_watchdog_applies_zero_torque(self, experiment):
        """Commands stop: every tick whose command is older than the watchdog (in
        the arm's time) applies zero torque and is a trip; fresh commands end
        the trips, except on the ticks the machine itself made late.

        Held on a loaded machine: the arm's time is counted in ticks, however
        late they run, and the resumed phase allows a trip only where the
        commands were, measured, older than the watchdog.
        """
        model, q0 = experiment.model, experiment.q0
        # a watchdog of 20 ticks: a loaded machine rarely starves the writer
        # that long, so the resumed phase is measured, not skipped
        dt, watchdog = 1e-3, 20e-3
        hold = model.gravity(q0)  # a command that holds the arm still
        with StandInArm(model, q0, np.zeros(model.nv), dt, watchdog) as arm:
            stamp = arm.read()[0]
            arm.write(hold)  # stamped with the arm's time ``stamp``
            end = time.monotonic() + 30.0
            t = stamp
            while t < stamp + watchdog + 0.05 and time.monotonic() < end:
                time.sleep(0.01)
                t, q, v = arm.read()
            trips, ticks = (arm.counters()[k] for k in ("watchdog_trips", "ticks"))
            # trips: the ticks at arm times k dt with k dt - stamp > watchdog,
            # from the first such tick to the last one done (>= the state t read)
            first = round((stamp + watchdog) / dt) + 1
            assert round(t / dt) - first <= trips <= ticks - first + 1
            assert np.abs(v).max() > 1e-3  # it fell: zero torque, not gravity
            s = arm.read()[0]
            arm.write(hold)
            before = arm.counters()
            allowed = 1  # a tick under way when ``before`` was read
            for _ in range(150):
                t = arm.read()[0]
                arm.write(hold)
                # the command stamped s was the latest until this write landed,
                # at an arm time <= the one read after it: trips at most there
                after_t = arm.read()[0]
                allowed += max(0, round((after_t - s - watchdog) / dt) + 1)
                s = t
                time.sleep(2e-4)
            after = arm.counters()
        trips = after["watchdog_trips"] - before["watchdog_trips"]
        ticks = after["ticks"] - before["ticks"]
        if allowed >= ticks / 2:
            pytest.skip(f"the machine starved the loop on {allowed} of {ticks} ticks")
        assert trips <= allowed  # 0 when the machine kept up

    def test_cleaned_up_even_when_the_loop_fails(self, experiment):
        """An exception inside the block still joins the process, unlinks the memory."""
        with pytest.raises(RuntimeError, match="boom"):
            with StandInArm(experiment.model, experiment.q0, experiment.v0) as arm:
                name = arm.name
                raise RuntimeError("boom")
        assert not arm.alive
        with pytest.raises(FileNotFoundError):
            shared_memory.SharedMemory(name=name)

    def test_bad_watchdog(self, experiment):
        """A watchdog of 0 s is refused before any process starts."""
        with pytest.raises(InvalidParameter, match="StandInArm.watchdog "):
            StandInArm(experiment.model, experiment.q0, experiment.v0, watchdog=0.0)


class TestVelocityFromPosition:
    def test_estimate_replaces_the_arm_velocity(self, experiment):
        """v is the estimator's, updated once per new state time."""
        arm = in_process(experiment)
        estimator = FilteredDifference(1e-3, 50.0)
        measured = VelocityFromPosition(arm, estimator)
        t0, q0, v0 = measured.read()
        np.testing.assert_array_equal(v0, np.zeros(2))  # reset(q0), then update(q0)
        tau = experiment.model.gravity(q0) + 1.0
        measured.write(tau)
        t1, q1, v1 = measured.read()
        again = measured.read()[2]
        np.testing.assert_array_equal(again, v1)  # same state: same estimate
        np.testing.assert_allclose(v1, estimator.alpha * (q1 - q0) / 1e-3)
        assert t1 > t0

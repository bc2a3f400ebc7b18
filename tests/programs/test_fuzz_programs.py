"""Fuzzing the programs and the API with hypothesis (issue #19, item 2).

Every outcome of a program is exit 0 with its outputs, or exit 2 with one
error line on stderr (argparse's own refusals: its usage and one error line),
no traceback and no output file (the up-front checks create the folders an
output goes into, so an empty folder may stay); the API returns a result or raises the
toolkit's own error, never numpy's or Python's. A few signals at random
moments end a real run with one line and 130/143.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import random
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, Phase, event, given, settings
from hypothesis import strategies as st

from toolkit.control import PPSMC, SMC
from toolkit.exceptions import BoundViolation, ToolkitError
from toolkit.sim import PinocchioPlant

CHECKOUT = Path(__file__).resolve().parents[2]
#: Small, no shrinking (a run of the program is slow to shrink), no database.
FAST = settings(
    max_examples=12,
    deadline=None,
    database=None,
    phases=[Phase.explicit, Phase.generate],
    suppress_health_check=[HealthCheck.function_scoped_fixture, HealthCheck.too_slow],
)

# --- circle_tracking, in process ------------------------------------------

#: (valid values, hostile values) per option; each example spoils at most one.
OPTIONS = {
    "--duration": (["0.02", "0.05"], ["0", "-1", "nan", "inf", "abc", "1e12", ""]),
    "--dt": (["1e-3", "2e-3"], ["0", "-1e-3", "nan", "0.5", "x"]),
    "--ctrl": (["smc", "ppsmc", "ftsmc", "ntsmc", "ct", "all"], ["nope", ""]),
}
EXTRAS = (
    [
        [],
        ["--set", "smc.k2=5,5"],
        ["--noise", "1e-4"],
        ["--substeps", "2"],
        ["--torque-limit", "50"],
        ["--disturbance", "paper"],
        ["--mismatch", "1.2"],
        ["--saturate"],
        ["--seed", "3"],
    ],
    [
        ["--set", "ppsmc.psi0=-1"],
        ["--set", "nosuch=1"],
        ["--set", "smc.k2"],
        ["--noise", "nan"],
        ["--seed", "-3"],
        ["--substeps", "0"],
        ["--torque-limit", "-5"],
        ["--disturbance", "sin:1/x"],
        ["--mismatch", "0"],
        ["--robot", "nosuch_arm"],
        ["--playback-speed", "0"],
        ["--lock", "nosuch"],
    ],
)
SLOTS = ["none", "none", "none", "--duration", "--dt", "--ctrl", "extra", "outputs"]
#: Output path states: (kind, how to make it under a folder).
PATHS = ["ok", "missing-parent", "a-folder", "a-file-as-folder", "dev-full"]


def output_path(root: Path, state: str, name: str) -> str:
    """A path for an output in one of the :data:`PATHS` states."""
    if state == "ok":
        return str(root / name)
    if state == "missing-parent":
        return str(root / "no" / "such" / name)
    if state == "a-folder":
        (root / name).mkdir()
        return str(root / name)
    if state == "a-file-as-folder":
        (root / "plain.txt").write_text("x")
        return str(root / "plain.txt" / name)
    return "/dev/full"


def in_process(main, argv: list[str]) -> tuple[int, str, str]:
    """(exit status, stdout, stderr) of main(argv); SystemExit is a status."""
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        try:
            code = main(argv)
        except SystemExit as stop:
            code = stop.code if isinstance(stop.code, int) else 2
    return code, out.getvalue(), err.getvalue()


def assert_clean_refusal(code: int, err: str) -> None:
    """Exit 2: one ``error:`` line (argparse: usage + one error), no traceback."""
    assert code == 2, err
    assert "Traceback" not in err
    lines = [x for x in err.splitlines() if x and not x.startswith("warning:")]
    if lines and lines[0].startswith("usage:"):
        assert ": error: " in lines[-1], err
    else:
        assert len(lines) == 1 and lines[0].startswith("error: "), err


@settings(FAST, max_examples=15)
@given(data=st.data(), spoiled=st.sampled_from(SLOTS))
def test_circle_tracking_exits_0_with_outputs_or_2_in_one_line(data, spoiled):
    from toolkit.cli.circle_tracking import main

    def pick(slot, good, bad):
        return data.draw(st.sampled_from(bad if spoiled == slot else good), slot)

    argv = ["--no-viewer"]
    for option, (good, bad) in OPTIONS.items():
        argv += [option, pick(option, good, bad)]
    argv += pick("extra", *EXTRAS)
    states = PATHS if spoiled == "outputs" else ["ok"]
    with tempfile.TemporaryDirectory() as folder:
        root = Path(folder)
        outputs: list[Path] = []
        for option, name in (
            ("--json", "out.json"),
            ("--plots", "plots"),
            ("--html", "r.html"),
        ):
            state = data.draw(st.sampled_from([None, *states]), option)
            if state is not None:
                argv += [option, output_path(root, state, name)]
                outputs.append(Path(argv[-1]))
        before = {p: p.exists() for p in outputs}
        code, _, err = in_process(main, argv)
        event(f"exit {code}")
        if code == 0:
            for path in outputs:
                assert path.exists(), (argv, err)
                assert path.is_dir() or path.stat().st_size > 0, argv
        else:
            assert_clean_refusal(code, err)
            for path in outputs:  # the up-front checks may create folders
                if str(path) == "/dev/full" or before[path]:
                    continue
                assert not path.is_file(), (argv, err)
                if path.is_dir():
                    assert not [p for p in path.rglob("*") if p.is_file()], argv


# --- the API --------------------------------------------------------------

finite = st.floats(-10.0, 10.0, allow_nan=False)
entry = st.one_of(finite, st.just(float("nan")), st.just(float("inf")))


def vectors(sizes=(0, 1, 2, 3)):
    """Arrays or lists of a random length, some with NaN/inf."""
    return st.sampled_from(sizes).flatmap(
        lambda n: st.tuples(st.lists(entry, min_size=n, max_size=n), st.booleans()).map(
            lambda x: x[0] if x[1] else np.array(x[0], dtype=float)
        )
    )


def is_good(x, n: int) -> bool:
    a = np.asarray(x, dtype=float)
    return a.shape == (n,) and bool(np.isfinite(a).all())


@FAST
@given(
    law=st.sampled_from([SMC, PPSMC]),
    t0=st.sampled_from([0.0, 1.0, 5.0]),
    t=st.one_of(st.floats(-1.0, 8.0), st.just(float("nan"))),
    state=st.tuples(vectors(), vectors()),
    desired=st.tuples(vectors((2, 3)), vectors((2,)), vectors((1, 2))),
)
def test_compute_returns_or_raises_the_toolkits_error(
    model, law, t0, t, state, desired
):
    (q, v), (q_d, v_d, a_d) = state, desired
    ctrl = law(model)
    ctrl.start(t0)
    try:
        out = ctrl.compute(t, q, v, q_d, v_d, a_d)
    except BoundViolation:
        return
    except ToolkitError as err:
        assert str(err) and "\n" not in str(err)
        return
    assert out.tau.shape == (2,)
    assert is_good(q, 2) and is_good(v, 2) and t >= t0  # else it had to refuse


@FAST
@given(
    tau=st.one_of(vectors(), finite, st.just(float("nan"))),
    dt=st.sampled_from([1e-3, 0.0, -1e-3, float("nan"), float("inf"), 0.01]),
    q=vectors((1, 2, 3)),
    v=vectors((2, 3)),
)
def test_plant_returns_or_raises_the_toolkits_error(model, tau, dt, q, v):
    plants = [PinocchioPlant(model)]
    with contextlib.suppress(ImportError):
        from toolkit.mujoco import MuJoCoPlant

        plants.append(MuJoCoPlant(model))
    for plant in plants:
        try:
            plant.reset(q, v)
        except ToolkitError:
            assert not (is_good(q, 2) and is_good(v, 2))
            plant.reset(np.array([0.4, -0.6]), np.zeros(2))
        try:
            q1, v1 = plant.step(0.0, tau, dt)
        except ToolkitError as err:
            assert "\n" not in str(err)
            continue
        assert is_good(tau, 2) and 0 < dt < np.inf
        assert q1.shape == (2,) and v1.shape == (2,)


# --- signals at random moments -------------------------------------------


@pytest.mark.parametrize("seed", range(4))
def test_a_signal_at_a_random_moment_is_one_line(tmp_path, seed):
    """SIGINT or SIGTERM at a random time of a real run: 130/143 and one line,
    or the run finished first (exit 0, its JSON written whole)."""
    rng = random.Random(seed)
    sig = (signal.SIGINT, signal.SIGTERM)[seed % 2]
    delay = rng.uniform(0.2, 6.0)
    out = tmp_path / "run.json"
    process = subprocess.Popen(
        [
            sys.executable,
            str(CHECKOUT / "examples/circle_tracking.py"),
            "--no-viewer",
            "--duration",
            "4",
            "--json",
            str(out),
        ],
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        text=True,
        cwd=tmp_path,
        env={**os.environ, "PYTHONPATH": str(CHECKOUT)},
    )
    time.sleep(delay)
    process.send_signal(sig)
    _, err = process.communicate(timeout=300)
    assert "Traceback" not in err, err
    # It had finished (0), or the signal came in the interpreter's teardown
    # after the outputs, where Python has put back the default action.
    if process.returncode in (0, -sig):
        assert process.returncode == 0 or not err, err
        json.loads(out.read_text())  # written whole
        return
    expected = 130 if sig == signal.SIGINT else 143
    assert process.returncode == expected, (delay, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("interrupted"), (delay, err)
    assert not out.exists()


# --- a disk that fills up after the up-front checks ----------------------


@pytest.fixture
def full_disk(tmp_path):
    """A 64 KiB tmpfs, filled to the last block (root only, else skipped)."""
    mount = tmp_path / "disk"
    mount.mkdir()
    made = subprocess.run(
        ["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(mount)],
        capture_output=True,
    )
    if made.returncode != 0:
        pytest.skip("cannot mount a tmpfs here (needs root)")
    try:
        fd = os.open(mount / "filler", os.O_WRONLY | os.O_CREAT)
        with contextlib.suppress(OSError):
            while True:
                os.write(fd, b"x" * 4096)
        os.close(fd)
        yield mount
    finally:
        subprocess.run(["umount", str(mount)], check=False)


@pytest.mark.parametrize("option", ["--json", "--html", "--plots"])
def test_late_full_disk_is_one_line_and_no_half_file(full_disk, option):
    """The checks pass (an empty file fits), the write after the run fails:
    one line, exit 2, and no file (not even a temporary one) is left."""
    from toolkit.cli.circle_tracking import main

    name = {"--json": "out.json", "--html": "replay.html", "--plots": "plots"}
    target = full_disk / name[option]
    code, _, err = in_process(
        main, ["--no-viewer", "--duration", "0.05", option, str(target)]
    )
    assert_clean_refusal(code, err)
    assert "No space left" in err or "writing the outputs failed" in err, err
    left = sorted(str(p.relative_to(full_disk)) for p in full_disk.rglob("*"))
    assert left in (["filler"], ["filler", "plots"]), left  # plots: the folder


# --- every example is a program (issue #26, items 4 and 10) ---------------

EXAMPLES = CHECKOUT / "examples"


def example(name: str):
    """examples/<name> as a module (its __main__ guard not run)."""
    import importlib.util

    if name in ("own_loop.py", "realtime_loop.py", "mujoco_plant.py"):
        pytest.importorskip("mujoco")
    module_name = f"fuzz_{name.removesuffix('.py')}"
    spec = importlib.util.spec_from_file_location(module_name, EXAMPLES / name)
    module = importlib.util.module_from_spec(spec)
    sys.modules[module_name] = module  # its dataclasses look their module up
    spec.loader.exec_module(module)
    return module


#: (program, argv, the refusal says): each refused in one line before it runs.
BAD_VALUES = [
    ("own_loop.py", ["--rate", "1e9"], "--rate must be in (0, 10000] Hz"),
    ("own_loop.py", ["--rate", "0"], "--rate must be in (0, 10000] Hz"),
    ("own_loop.py", ["--rate", "nan"], "--rate must be in"),
    ("own_loop.py", ["--duration", "inf"], "--duration must be in (0, 10] s"),
    ("own_loop.py", ["--duration", "0"], "--duration must be in (0, 10] s"),
    ("own_loop.py", ["--duration", "10.5"], "--duration must be in (0, 10] s"),
    ("own_loop.py", ["--ctrl", "nope"], "unknown controller 'nope'"),
    ("own_loop.py", ["--torque-limit", "inf"], "--torque-limit must be > 0"),
    ("realtime_loop.py", ["--rate", "1e9"], "--rate must be in (0, 10000] Hz"),
    ("realtime_loop.py", ["--duration", "inf"], "--duration must be in (0, 10] s"),
    ("realtime_loop.py", ["--duration", "0"], "--duration must be in (0, 10] s"),
    ("realtime_loop.py", ["--robot", "panda", "--duration", "11"], "(0, 10] s"),
    ("realtime_loop.py", ["--priority", "0"], "priority must be an integer"),
    ("realtime_loop.py", ["--robot", "nosuch_arm"], "unknown robot 'nosuch_arm'"),
    ("velocity_sensing.py", ["--duration", "1e9"], "would log"),
    ("velocity_sensing.py", ["--duration", "0"], "--duration must be > 0"),
    ("velocity_sensing.py", ["--robot", "nosuch_arm"], "unknown robot"),
    ("arms_survey.py", ["--duration", "1e9"], "--robots planar_2dof: 3 runs"),
    ("arms_survey.py", ["--duration", "nan"], "--duration: duration must be"),
    ("arms_survey.py", ["--robots", "planar_2dof", "nosuch_arm"], "unknown robot"),
    ("quickstart.py", ["--duration", "nan"], "--duration must be in (0, 10] s"),
    ("quickstart.py", ["--duration", "1e9"], "--duration must be in (0, 10] s"),
    ("rmse_breakdown.py", ["--from", "0", "11"], "--from must be in [0, 10) s"),
    ("rmse_breakdown.py", ["--from", "nan"], "--from must be in [0, 10) s"),
    ("robustness_study.py", ["--duration", "1e9"], "would log"),
    ("robustness_study.py", ["--duration", "0"], "duration must be positive"),
    ("mujoco_plant.py", ["--ctrl", "nope"], "unknown controller 'nope'"),
]


@pytest.mark.parametrize(("program", "argv", "says"), BAD_VALUES)
def test_a_bad_value_is_one_line_before_anything_runs(tmp_path, program, argv, says):
    """Exit 2 and one line naming the value; the runs never start (some used
    to run minutes, clip silently or show refused runs as diverged)."""
    module = example(program)
    if program == "arms_survey.py" and "--robots" not in argv:
        argv = [*argv, "--robots", "planar_2dof"]
    if program == "robustness_study.py":
        argv = [*argv, "--out", str(tmp_path / "out"), "--no-figures"]
    start = time.perf_counter()
    code, out, err = in_process(module.main, argv)
    assert_clean_refusal(code, err)
    assert says in err, err
    assert out == "" and time.perf_counter() - start < 60, out


@settings(FAST, max_examples=20)
@given(
    rate=st.sampled_from(["500", "0", "-1", "nan", "inf", "1e9", "10000", "1e4x",
                          "10000.5", "1e-300"]),
    duration=st.sampled_from(["0.05", "0", "-0.0", "nan", "inf", "1e9", "10.001",
                              "1e-300", "0.002"]),
)  # fmt: skip
def test_own_loop_runs_within_its_bounds_or_refuses(rate, duration):
    """Any --rate/--duration: exit 0 with its JSON, within (0, 10 kHz] and
    (0, 10 s], or one line and exit 2 (it used to clip inf to 10 s and to
    allocate 3.7 GiB at 1e9 Hz)."""
    module = example("own_loop.py")
    code, out, err = in_process(module.main, ["--rate", rate, "--duration", duration])
    event(f"exit {code}")
    if code == 0:
        assert 0 < float(rate) <= 1e4 and 0 < float(duration) <= 10, err
        assert json.loads(out)["diverged"] is False
    else:
        assert_clean_refusal(code, err)


def start_program(
    name: str, argv: list[str], cwd: Path, buffered=True, loop=None, **streams
):
    """examples/<name> argv in a child process, this checkout's toolkit first;
    stdout buffered as a user's, or not (PYTHONUNBUFFERED=1); ``loop`` sets
    SMC_LOOP (the closed loop every run of the program takes)."""
    env = {**os.environ, "PYTHONPATH": str(CHECKOUT)}
    if loop is not None:
        env["SMC_LOOP"] = loop
    env.pop("PYTHONUNBUFFERED", None)
    if not buffered:
        env["PYTHONUNBUFFERED"] = "1"
    return subprocess.Popen(
        [sys.executable, str(EXAMPLES / name), *argv],
        cwd=cwd,
        stdin=subprocess.DEVNULL,
        env=env,
        **streams,
    )


BUFFERING = pytest.mark.parametrize(
    "buffered", [True, False], ids=["buffered", "unbuffered"]
)


#: Each program's arguments for a run that lasts longer than the signal delay.
LONG = {
    "own_loop.py": ["--realtime"],  # 10 s on the wall clock
    "realtime_loop.py": ["--io", "inprocess", "--duration", "10"],  # paced, 10 s
    "velocity_sensing.py": ["--duration", "10"],
    "compare_laws.py": ["--out", "out", "--only", "smc,sta"],  # minutes of tuning
    "arms_survey.py": [],
    "robustness_study.py": ["--out", "out", "--no-figures"],
}


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["INT", "TERM"])
@pytest.mark.parametrize("program", list(LONG))
def test_a_signal_to_a_program_is_one_line(tmp_path, program, sig):
    """Ctrl+C or SIGTERM at a random moment (its imports, its checks or its
    runs): one ``interrupted`` line and 130/143, never a traceback or a
    silent -15 (own_loop.py died so; compare_laws.py printed 69 lines)."""
    if program in ("own_loop.py", "realtime_loop.py"):
        pytest.importorskip("mujoco")
    # From 0.5 s: Python itself has started (the guard for the imports is in).
    delay = random.Random(f"{program}{sig}").uniform(0.5, 3.0)
    # The Python loop: the compiled one ends these runs before the signal.
    process = start_program(
        program,
        LONG[program],
        tmp_path,
        loop="python",
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
    )
    time.sleep(delay)
    process.send_signal(sig)
    _, err = process.communicate(timeout=120)
    text = err.decode()
    assert "Traceback" not in text, text
    assert process.returncode == (130 if sig == signal.SIGINT else 143), (delay, text)
    progress = ("warning:", "tuned ", "[")  # compare_laws's, robustness_study's
    lines = [x for x in text.splitlines() if not x.startswith(progress)]
    assert len(lines) == 1 and lines[0].startswith("interrupted"), (delay, text)


#: Each program's arguments for a short run that prints to stdout.
SHORT = {
    "circle_tracking.py": ["--no-viewer", "--duration", "0.2"],
    "own_loop.py": ["--duration", "0.2"],
    "realtime_loop.py": ["--io", "inprocess", "--duration", "0.2"],
    "velocity_sensing.py": ["--robot", "planar_2dof", "--duration", "0.05"],
    "quickstart.py": ["--duration", "0.2"],
    "arms_survey.py": ["--robots", "planar_2dof", "--duration", "0.2"],
    "compare_laws.py": ["--out", "out", "--default-gains", "--only", "smc",
                        "--duration", "0.2"],
}  # fmt: skip


def needs(program: str) -> None:
    if program in ("own_loop.py", "realtime_loop.py"):
        pytest.importorskip("mujoco")


@BUFFERING
@pytest.mark.parametrize("program", list(SHORT))
def test_a_closed_pipe_is_a_quiet_exit(tmp_path, program, buffered):
    """stdout's reader is gone before the first write (``| head -1`` at its
    worst): exit 141, no error on stderr (it was "error: writing the outputs
    failed: Broken pipe" or a traceback)."""
    needs(program)
    read, write = os.pipe()
    os.close(read)
    try:
        process = start_program(
            program,
            SHORT[program],
            tmp_path,
            buffered,
            stdout=write,
            stderr=subprocess.PIPE,
        )
    finally:
        os.close(write)
    _, err = process.communicate(timeout=300)
    text = err.decode()
    assert process.returncode == 141, text
    for word in ("Traceback", "error", "Broken pipe", "Exception ignored"):
        assert word not in text, text  # the program's own report lines may stay


def test_a_reader_that_leaves_early_is_quiet(tmp_path):
    """``own_loop.py | head -c 10``: exit 0 (all written before it left) or
    141, and never a traceback."""
    needs("own_loop.py")
    process = start_program(
        "own_loop.py", [], tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE
    )
    assert process.stdout.read(10) == b'{\n  "rmse"'
    process.stdout.close()
    err = process.stderr.read().decode()
    process.wait(timeout=300)
    assert process.returncode in (0, 141), err
    assert "Traceback" not in err and "error" not in err, err


@BUFFERING
@pytest.mark.parametrize("program", list(SHORT))
def test_a_full_stdout_is_one_line(tmp_path, program, buffered):
    """``> /dev/full``: one ``error:`` line naming the full device, exit 2
    (own_loop.py gave a traceback)."""
    needs(program)
    with open("/dev/full", "wb") as full:
        process = start_program(
            program,
            SHORT[program],
            tmp_path,
            buffered,
            stdout=full,
            stderr=subprocess.PIPE,
        )
        _, err = process.communicate(timeout=300)
    text = err.decode()
    lines = text.splitlines()  # the program's report lines, then the error
    assert process.returncode == 2, text
    assert "Traceback" not in text and "Exception ignored" not in text, text
    assert [x for x in lines if "error" in x] == lines[-1:], text
    assert lines[-1].startswith("error: ") and "No space left on device" in text


def test_compare_laws_on_a_disk_that_fills_is_one_line(full_disk):
    """The checks pass, the table's write fails: one line, exit 2, no file."""
    module = example("compare_laws.py")
    out = full_disk / "compare"
    argv = ["--out", str(out), "--default-gains", "--only", "smc", "--duration", "0.2"]
    code, _, err = in_process(module.program, argv)
    assert_clean_refusal(code, err)
    assert "writing the outputs failed" in err and "No space left" in err, err
    assert [p.name for p in out.iterdir()] == [], list(out.iterdir())


def test_robustness_study_on_a_disk_that_fills_is_one_line(full_disk, tmp_path):
    """The study runs, its JSON's write fails: one line, exit 2, no half file."""
    out = full_disk / "robustness"
    argv = ["--out", str(out), "--no-figures", "--duration", "0.1", "--ctrl", "smc",
            "--conditions", "nominal"]  # fmt: skip
    process = start_program(
        "robustness_study.py",
        argv,
        tmp_path,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
    )
    _, err = process.communicate(timeout=300)
    text = err.decode()
    lines = [x for x in text.splitlines() if not x.startswith("[")]  # progress
    assert process.returncode == 2, text
    assert len(lines) == 1 and "No space left on device" in lines[0], text
    assert [p.name for p in out.iterdir()] == [], list(out.iterdir())

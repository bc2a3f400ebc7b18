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

CHECKOUT = Path(__file__).resolve().parent.parent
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

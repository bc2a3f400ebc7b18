"""Every bad input to the circle-tracking command ends before any simulation.

Each case must exit with status 2 and exactly one line on stderr that names
the problem, with no traceback and no output file left behind, in well
under the time a run would take (``--duration 10`` costs seconds).
"""

import os
import stat
import subprocess
import sys
import time
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCRIPT = ROOT / "examples" / "circle_tracking.py"

FLOATING = """<?xml version="1.0"?>
<robot name="flyer">
  <link name="world"/>
  <link name="body"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1"
    izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="arm"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1"
    izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="base" type="floating"><parent link="world"/><child link="body"/>
  </joint>
  <joint name="j1" type="revolute"><parent link="body"/><child link="arm"/>
    <axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="10" velocity="1"/>
  </joint>
</robot>
"""

NEGATIVE_MASS = """<?xml version="1.0"?>
<robot name="bad">
  <link name="base"/>
  <link name="l1"><inertial><mass value="-1"/><inertia ixx="0.1" iyy="0.1"
    izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <link name="l2"><inertial><mass value="1"/><inertia ixx="0.1" iyy="0.1"
    izz="0.1" ixy="0" ixz="0" iyz="0"/></inertial></link>
  <joint name="j1" type="revolute"><parent link="base"/><child link="l1"/>
    <axis xyz="0 1 0"/><limit lower="-3" upper="3" effort="10" velocity="1"/>
  </joint>
  <joint name="j2" type="revolute"><parent link="l1"/><child link="l2"/>
    <origin xyz="0.3 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-3" upper="3" effort="10" velocity="1"/></joint>
  <link name="tip"/>
  <joint name="tip_joint" type="fixed"><parent link="l2"/><child link="tip"/>
    <origin xyz="0.3 0 0"/></joint>
</robot>
"""

LOOP = """<?xml version="1.0"?>
<robot name="loop">
  <link name="a"/><link name="b"/>
  <joint name="ab" type="revolute"><parent link="a"/><child link="b"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <joint name="ba" type="revolute"><parent link="b"/><child link="a"/>
    <axis xyz="0 0 1"/><limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
</robot>
"""


def urdf(tmp_path, text, name="robot.urdf"):
    path = tmp_path / name
    path.write_text(text)
    return str(path)


# (id, arguments (tmp_path -> list), words the one-line message must contain)
CASES = [
    ("json-onto-dir", lambda p: ["--json", str(p)], ["--json", "is a folder"]),
    (
        "json-under-file",
        lambda p: ["--json", str(_file(p) / "x.json")],
        ["--json", "not a folder"],
    ),
    ("json-empty", lambda p: ["--json", ""], ["--json", "empty"]),
    ("json-proc", lambda p: ["--json", "/proc/x/y.json"], ["--json", "/proc/x"]),
    ("json-dev-full", lambda p: ["--json", "/dev/full"], ["not a regular file"]),
    ("plots-onto-file", lambda p: ["--plots", str(_file(p))], ["--plots"]),
    ("html-onto-dir", lambda p: ["--html", str(p)], ["--html", "is a folder"]),
    ("lock-unknown", lambda p: ["--lock", "nothere"], ["nothere"]),
    ("lock-to-1-dof", lambda p: ["--lock", "joint2"], ["at least 2 moving joints"]),
    (
        "floating-base",
        lambda p: ["--robot", urdf(p, FLOATING)],
        ["floating", "(use --lock base)"],
    ),
    ("negative-mass", lambda p: ["--robot", urdf(p, NEGATIVE_MASS)], ["mass", "-1"]),
    ("urdf-dir", lambda p: ["--robot", str(_dir(p, "arm.urdf"))], ["directory"]),
    ("urdf-devnull", lambda p: ["--robot", "/dev/null"], ["not a regular file"]),
    ("urdf-not-robot", lambda p: ["--robot", urdf(p, "<foo/>")], ["<foo>"]),
    ("urdf-loop", lambda p: ["--robot", urdf(p, LOOP)], ["no leaf link"]),
    ("ur3-alias", lambda p: ["--robot", "ur3"], ["ur5", "(use --robot ur5)"]),
    ("q0-nan", lambda p: ["--set", "scenario.q0=nan,0"], ["scenario.q0"]),
    ("posture-nan", lambda p: ["--set", "scenario.posture=nan,nan"], ["posture"]),
    ("v0-nan", lambda p: ["--set", "scenario.v0=nan,0"], ["scenario.v0"]),
    ("offset-nan", lambda p: ["--set", "scenario.start_offset=nan"], ["offset"]),
    ("torque-limit-nan", lambda p: ["--torque-limit", "nan"], ["--torque-limit"]),
    ("torque-limit-3", lambda p: ["--torque-limit", "1,2,3"], ["torque_limit", "3"]),
    ("torque-limit-neg", lambda p: ["--torque-limit", "-5"], ["torque_limit"]),
    ("sin-nan", lambda p: ["--disturbance", "sin:nan,1/0.5"], ["disturbance"]),
    ("step-nan", lambda p: ["--disturbance", "step:nan/1"], ["disturbance"]),
    ("sin-3", lambda p: ["--disturbance", "sin:1,2,3/1"], ["3 values"]),
    ("mismatch-inf", lambda p: ["--mismatch", "inf"], ["--mismatch"]),
    ("mismatch-1-inf", lambda p: ["--mismatch", "1,inf"], ["--mismatch"]),
    ("mismatch-0", lambda p: ["--mismatch", "0"], ["mass_scale"]),
    ("noise-negative", lambda p: ["--noise", "-1,0"], ["noise_q", "-1"]),
    ("seed-negative", lambda p: ["--seed", "-1"], ["seed", "-1"]),
    ("duration-nan", lambda p: ["--duration", "nan"], ["duration"]),
    ("duration-huge", lambda p: ["--duration", "1e9"], ["GiB", "limit"]),
    ("duration-1e5", lambda p: ["--duration", "1e5"], ["GiB", "limit"]),
    ("dt-zero", lambda p: ["--dt", "0"], ["dt"]),
    ("substeps-0", lambda p: ["--substeps", "0"], ["substeps"]),
    ("gain-negative", lambda p: ["--set", "smc.k2=-1"], ["SMCGains.k2"]),
    ("gain-inf", lambda p: ["--set", "ppsmc.c=inf"], ["ppsmc.c"]),
    ("gain-length", lambda p: ["--ctrl", "smc", "--set", "smc.k2=1,2,3"], ["k2"]),
    ("unknown-key", lambda p: ["--set", "smc.nope=1"], ["unknown --set key"]),
    ("psi0-small", lambda p: ["--set", "ppsmc.psi0=0.01"], ["psi0 above"]),
    (
        "viewer-host-bad",
        lambda p: ["--viewer-host", "not.a.host"],
        ["not.a.host", "(use --viewer-host 127.0.0.1)"],
    ),
    ("viewer-host-remote", lambda p: ["--viewer-host", "8.8.8.8"], ["8.8.8.8"]),
    ("playback-zero", lambda p: ["--playback-speed", "0"], ["--playback-speed"]),
    (
        "missing-meshes",
        lambda p: ["--robot", urdf(p, _mesh_urdf()), "--html", str(p / "r.html")],
        ["visual geometry", "package://nope/x.stl", "package dir"],
    ),
]


def _file(tmp_path):
    path = tmp_path / "a_file"
    path.write_text("x")
    return path


def _dir(tmp_path, name):
    path = tmp_path / name
    path.mkdir()
    return path


def _mesh_urdf():
    body = NEGATIVE_MASS.replace('value="-1"', 'value="1"')
    return body.replace(
        '<link name="l2">',
        '<link name="l2"><visual><geometry><mesh filename="package://nope/x.stl"/>'
        "</geometry></visual>",
    )


@pytest.mark.parametrize("case", CASES, ids=[c[0] for c in CASES])
def test_bad_input_fails_fast_with_one_line(case, tmp_path):
    """Exit 2, one stderr line naming the problem, nothing written, fast."""
    _, make_args, words = case
    out = tmp_path / "out"
    out.mkdir()
    args = make_args(out)
    before = sorted(out.rglob("*"))
    start = time.perf_counter()
    proc = subprocess.run(
        [sys.executable, str(SCRIPT), "--no-viewer", "--duration", "10", *args]
        if "--viewer-host" not in args and "--html" not in args
        else [sys.executable, str(SCRIPT), "--duration", "10", *args],
        capture_output=True,
        text=True,
        timeout=120,
        stdin=subprocess.DEVNULL,
    )
    elapsed = time.perf_counter() - start
    lines = proc.stderr.strip().splitlines()
    assert proc.returncode == 2, proc.stderr
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("error: ")
    assert "Traceback" not in proc.stderr
    for word in words:
        assert word in lines[0], lines[0]
    assert sorted(out.rglob("*")) == before  # no output file left behind
    assert elapsed < 30  # a 10 s run would take far longer than the check


def test_failed_write_leaves_no_file(tmp_path):
    """A write that fails part-way leaves neither a half file nor a temp file."""
    from toolkit.outputs import atomic_open

    target = tmp_path / "doc.json"
    target.write_text("old")
    with pytest.raises(RuntimeError), atomic_open(target) as handle:
        handle.write("half")
        raise RuntimeError("disk full")
    assert target.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["doc.json"]


def test_unwritable_folder_is_refused(tmp_path):
    """--json into a folder without write permission is refused up front."""
    if os.geteuid() == 0:
        pytest.skip("root writes everywhere")
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(stat.S_IRUSR | stat.S_IXUSR)
    proc = subprocess.run(
        [sys.executable, str(SCRIPT), "--no-viewer", "--json", str(locked / "a.json")],
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert proc.returncode == 2
    assert "not writable" in proc.stderr


def test_written_files_are_readable_by_others(tmp_path):
    """Atomic writes give the file the umask's mode (0644 here), not mkstemp's 0600."""
    from toolkit.outputs import write_text

    old = os.umask(0o022)
    try:
        path = write_text(tmp_path / "a.json", "{}")
    finally:
        os.umask(old)
    assert stat.S_IMODE(path.stat().st_mode) == 0o644


def test_errors_survive_pickling():
    """Divergences and frame errors cross process boundaries (sweeps) intact."""
    import pickle

    from toolkit.exceptions import BoundViolation, FrameNotFound, SimulationDiverged

    for err in (
        SimulationDiverged(0.5, 1, "joint speed nan"),
        BoundViolation(0.652, 0, -1.9e-3, 1.8e-3),
        FrameNotFound("tool", ["a", "b"]),
    ):
        again = pickle.loads(pickle.dumps(err))
        assert type(again) is type(err) and str(again) == str(err)


@pytest.mark.slow
@pytest.mark.parametrize("sig, code", [("SIGTERM", 143), ("SIGINT", 130)])
def test_signal_during_simulation(tmp_path, sig, code):
    """Ctrl+C or SIGTERM during a run: one line saying where it stopped, exit
    130/143, no traceback and no output file."""
    import signal

    out = tmp_path / "run.json"
    proc = subprocess.Popen(
        [
            sys.executable,
            str(SCRIPT),
            "--ctrl",
            "all",
            "--no-viewer",
            "--duration",
            "300",
            "--loop",
            "python",  # the compiled loop ends the runs before the signal
            "--json",
            str(out),
        ],
        stdin=subprocess.DEVNULL,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    # The 300 s reference (IK) takes several seconds; then the runs start.
    time.sleep(12)
    proc.send_signal(getattr(signal, sig))
    _, stderr = proc.communicate(timeout=60)
    lines = stderr.strip().splitlines()
    assert proc.returncode == code, stderr
    assert len(lines) == 1 and "Traceback" not in stderr
    assert lines[0].startswith("interrupted")
    assert not out.exists() and list(tmp_path.iterdir()) == []


SWEEP_SCRIPT = ROOT / "examples" / "sweep.py"
TUNE_SCRIPT = ROOT / "examples" / "tune_gains.py"


@pytest.mark.parametrize(
    "script, args, line",
    [
        (SWEEP_SCRIPT, ["--grid", "smc.nope=1,2"],
         "error: --grid smc.nope: unknown --set key 'smc.nope' (see --list-keys)"),
        (SWEEP_SCRIPT, ["--grid", "smc.k2=5;5.0"],
         "error: --grid smc.k2: repeated value [5.0]"),
        (SWEEP_SCRIPT, ["--ctrl", "smc", "--grid", "smc.k2=5;-1"],
         "error: --grid smc.k2=-1.0: SMCGains.k2 must be positive and finite, "
         "got [-1.0]"),
        (SWEEP_SCRIPT, ["--set", "circle.radius=x"],
         "error: --set circle.radius=x: expected a number (finite)"),
        (SWEEP_SCRIPT, ["--set", "smc.k2=3", "--grid", "smc.k2=5,8"],
         "error: smc.k2: both fixed and varied (a grid axis)"),
        (SWEEP_SCRIPT, ["--chunk-size", "0"],
         "error: --chunk-size must be an integer >= 1, got 0"),
        (TUNE_SCRIPT, ["--tune", "smc.switching=1:2"],
         "error: --tune smc.switching: not tunable for smc; tunable: smc.k1, "
         "smc.k2, smc.lam, smc.phi"),
        (TUNE_SCRIPT, ["--tune", "smc.k2=2:1"],
         "error: --tune smc.k2: need LOW < HIGH, got 2:1"),
        (TUNE_SCRIPT, ["--tune", "smc.k2=1:2", "--set", "smc.lam=-1"],
         "error: --set smc.lam=-1.0: SMCGains.lam must be positive and finite, "
         "got [-1.0]"),
    ],
)  # fmt: skip
def test_sweep_and_tune_bad_input(script, args, line, tmp_path):
    """A bad key or value of sweep/tune: exit 2, one line naming the option."""
    proc = subprocess.run(
        [sys.executable, str(script), *args, "--workers", "0", "--out", tmp_path]
        if script == SWEEP_SCRIPT
        else [sys.executable, str(script), *args, "--workers", "0"],
        capture_output=True,
        text=True,
        timeout=120,
        stdin=subprocess.DEVNULL,
    )
    assert proc.returncode == 2
    assert proc.stderr.splitlines() == [line]
    assert not (tmp_path / "chunks").exists()

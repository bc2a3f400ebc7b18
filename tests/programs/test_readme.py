"""Every command README.md shows runs as shown and prints what README says.

The commands are read from the README's ``bash`` blocks; each must have an
entry here (the output it is expected to print), so a new command in the
README without a check fails this test.
"""

import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]

#: Set-up and checks that .ci/run runs itself.
RUN_BY_CI = {
    'pip install -e ".[dev]"',
    "pytest",
    "ruff check .",
    "mypy toolkit",
    "lint-imports",
}

#: command -> text its output must contain.
EXPECTED = {
    "python examples/circle_tracking.py --ctrl ppsmc": "stdin is not a terminal",
    "python examples/circle_tracking.py --ctrl all --no-viewer --json out/paper.json"
    " --plots out/plots": "wrote out/plots/torques.png",
    "python examples/circle_tracking.py --ctrl smc --set smc.k2=5,8 --set "
    "circle.radius=0.08 --no-viewer": "not the paper's scenario",
    "python examples/circle_tracking.py --ctrl ppsmc --dt 1e-4 --substeps 2 "
    "--duration 5 --no-viewer": "T = 5 s, Ts = 0.0001 s, RK4 x2",
    "python examples/circle_tracking.py --robot ur5 --ctrl all --no-viewer": (
        "Circle tracking: ur5"
    ),
    "python examples/circle_tracking.py --robot panda --ctrl ppsmc --duration 3 "
    "--no-viewer": "Circle tracking: panda",
    "python examples/circle_tracking.py --path lemniscate --ctrl all --no-viewer "
    "--html out/eight.html --plots out/eight": "wrote out/eight.html",
    "python examples/circle_tracking.py --robot ur5 --path line --orientation hold "
    "--ctrl all --duration 6 --no-viewer": "Path (line) tracking: ur5",
    "python examples/circle_tracking.py --robot panda --path "
    "waypoints:examples/data/pick_and_place.csv --orientation hold --no-viewer": (
        "Path (waypoints) tracking: panda"
    ),
    "python examples/circle_tracking.py --robot ur5 --path "
    "waypoints:examples/data/ur5_tool_turn.csv --orientation path --no-viewer": (
        "rot (rad)"
    ),
    "python examples/circle_tracking.py --robot panda --path "
    "joints:examples/data/panda_joints.csv --no-viewer": (
        "Path (joints) tracking: panda"
    ),
    "python -m toolkit.robot.make_urdf out/arm3.urdf --lengths 0.25 0.2 0.15 "
    "--masses 2 1.5 1": "wrote out/arm3.urdf",
    "python examples/circle_tracking.py --robot out/arm3.urdf --ctrl all --no-viewer": (
        "q3 (rad)"
    ),
    "python examples/robustness_study.py": "wrote out/robustness/robustness.json",
    "python examples/circle_tracking.py --ctrl ppsmc --disturbance paper --mismatch "
    "1.2,0.5 --noise 1e-4,1e-3 --torque-limit 50 --no-viewer": (
        "PPSMC diverged at t = 0.0230 s"
    ),
    "python examples/quickstart.py": "(should be < 1e-6 after 2 s)",
    "python benchmarks/step_cost.py --repeats 3": (
        "Python floor (rnea + 4 aba called from Python)"
    ),
    "python examples/sweep.py --ctrl smc,ppsmc --duration 2 --grid "
    "smc.k2=5,10,20 --grid ppsmc.psi0=0.35,0.5 --plots": (
        "wrote out/sweep/results.csv"
    ),
    "python examples/tune_gains.py --ctrl smc --tune smc.k2=1:40 --tune "
    "smc.lam=1:30 --duration 2 --popsize 4 --maxiter 3": "best rmse.ee = ",
    "python examples/sweep.py --ctrl smc,ppsmc --duration 1 --sample "
    "scenario.payload=uniform:0:1 --sample scenario.seed=uniform:0:99 --set "
    "scenario.noise_q=1e-4 --samples 8 --seed 1 --plots --out out/mc": (
        "wrote out/mc/figures/mc_failure_rate.png"
    ),
    "python examples/tune_gains.py --ctrl ppsmc --tune ppsmc.mu=0.5:10 --tune "
    "ppsmc.c=5:200 --torque-limit 50 --duration 1 --popsize 4 --maxiter 3": (
        "check: python examples/circle_tracking.py --ctrl ppsmc --torque-limit 50.0"
    ),
}


def readme_commands() -> list[str]:
    """Every command line of the README's bash blocks, in order."""
    text = (ROOT / "README.md").read_text()
    commands = []
    for block in re.findall(r"```bash\n(.*?)```", text, flags=re.S):
        for line in block.splitlines():
            line = line.split("  #")[0].strip()
            commands += [part.strip() for part in line.split("&&") if part.strip()]
    return commands


def test_every_command_is_checked():
    """The README shows exactly the commands this test knows."""
    assert set(readme_commands()) == set(EXPECTED) | RUN_BY_CI


def test_first_run_numbers_are_in_the_readme():
    """The README's quick-start row is the one the main job prints."""
    text = (ROOT / "README.md").read_text()
    assert "`X (m) 3.16e-03 7.80e-04`" in text


@pytest.fixture(scope="module")
def workdir(tmp_path_factory):
    """A folder that looks like the checkout (examples/, urdf/ linked), so the
    commands' relative outputs (out/...) land there, never in the checkout;
    shared by the commands in README order (arm3.urdf is made, then used)."""
    folder = tmp_path_factory.mktemp("readme")
    for name in ("examples", "urdf", "benchmarks"):
        (folder / name).symlink_to(ROOT / name, target_is_directory=True)
    return folder


@pytest.mark.slow
@pytest.mark.xdist_group("readme")  # one worker, in order: arm3.urdf is made, then used
@pytest.mark.parametrize("command", list(EXPECTED), ids=range(len(EXPECTED)))
def test_command_runs_as_shown(command, workdir):
    """The command exits 0 and prints what the README says it prints."""
    args = shlex.split(command)
    if args[0] == "python":
        args[0] = sys.executable
    proc = subprocess.run(
        args,
        cwd=workdir,
        capture_output=True,
        text=True,
        timeout=600,
        stdin=subprocess.DEVNULL,
    )
    assert proc.returncode == 0, proc.stderr
    output = proc.stdout + proc.stderr
    assert EXPECTED[command] in output, output[-2000:]
    if "X (m)" in output and "--ctrl ppsmc" in command and len(args) == 4:
        row = next(line for line in output.splitlines() if line.startswith("X (m)"))
        assert row.split()[2:4] == ["3.16e-03", "7.80e-04"]

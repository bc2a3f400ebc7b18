"""Running the example programs and reading their results."""

import subprocess
import sys
from pathlib import Path

import pytest

CHECKOUT = Path(__file__).resolve().parents[2]
EXAMPLES = CHECKOUT / "examples"


def run_example(script, *args, timeout=300):
    """Run ``examples/<script>`` with ``args``; stdout/stderr captured as text."""
    return subprocess.run(
        [sys.executable, str(EXAMPLES / script), *map(str, args)],
        capture_output=True,
        text=True,
        timeout=timeout,
        stdin=subprocess.DEVNULL,
    )


def circle_tracking(*args, cwd=None):
    """Run ``examples/circle_tracking.py --no-viewer *args``; output as text."""
    return subprocess.run(
        [sys.executable, str(EXAMPLES / "circle_tracking.py"), "--no-viewer", *args],
        capture_output=True,
        text=True,
        cwd=cwd,
        timeout=300,
    )


def spawned_children(pid: int) -> list:
    """The processes ``pid`` started through multiprocessing's spawn (Dask's
    workers, the arm stand-in), not its resource tracker; psutil processes."""
    psutil = pytest.importorskip("psutil")
    found = []
    for child in psutil.Process(pid).children(recursive=True):
        try:
            line = " ".join(child.cmdline())
        except psutil.Error:
            continue
        if "multiprocessing.spawn" in line and "resource_tracker" not in line:
            found.append(child)
    return found


def flat_metrics(entry: dict) -> dict:
    """Every number of a JSON result entry, by dotted key (``rmse.x``)."""
    out = {}
    for key, value in entry.items():
        if isinstance(value, dict):
            out.update({f"{key}.{k}": v for k, v in value.items()})
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            out[key] = value
    return out

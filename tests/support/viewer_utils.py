"""Helpers for the viewer tests: sockets, processes, screenshots."""

import io
import os
from pathlib import Path

import numpy as np


def listening_addresses(port: int) -> list[str]:
    """Local addresses of the TCP sockets listening on ``port`` (from /proc)."""
    found = []
    for table, width in (("/proc/net/tcp", 8), ("/proc/net/tcp6", 32)):
        if not os.path.exists(table):
            continue
        for line in Path(table).read_text().splitlines()[1:]:
            fields = line.split()
            address, hex_port = fields[1].split(":")
            if fields[3] == "0A" and int(hex_port, 16) == port:  # 0A = LISTEN
                found.append(_decode(address, width))
    return found


def _decode(address: str, width: int) -> str:
    raw = bytes.fromhex(address)
    if width == 8:
        return ".".join(str(b) for b in raw[::-1])
    words = [raw[i : i + 4][::-1] for i in range(0, 16, 4)]
    data = b"".join(words)
    if data[:12] == b"\0" * 10 + b"\xff\xff":
        return ".".join(str(b) for b in data[12:])
    return ":".join(data[i : i + 2].hex() for i in range(0, 16, 2))


def meshcat_servers(parent: int | None = None, tag: str | None = None) -> list[int]:
    """PIDs of live toolkit.viewer.server processes (children of parent, or
    started under the environment variable SMC_TEST_TAG=tag)."""
    pids = []
    for entry in Path("/proc").iterdir():
        if not entry.name.isdigit():
            continue
        try:
            cmdline = (entry / "cmdline").read_bytes().replace(b"\0", b" ")
            stat = (entry / "stat").read_text()
        except OSError:
            continue
        if b"toolkit.viewer.server" not in cmdline:
            continue
        fields = stat.rsplit(")", 1)[1].split()
        if fields[0] == "Z":
            continue
        if tag is not None:
            try:
                environ = (entry / "environ").read_bytes().split(b"\0")
            except OSError:
                continue
            if f"SMC_TEST_TAG={tag}".encode() not in environ:
                continue
        if parent is None or int(fields[1]) == parent:
            pids.append(int(entry.name))
    return pids


def colour_mask(png: bytes, rgb, tolerance: float = 0.22) -> np.ndarray:
    """Pixels whose colour is near ``rgb`` (shading kept in the hue)."""
    from PIL import Image

    image = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), dtype=float) / 255
    target = np.asarray(rgb, dtype=float)
    # Compare chromaticity and allow shading: scale the pixel to the target's norm.
    norm = np.linalg.norm(image, axis=2, keepdims=True) + 1e-9
    scaled = image / norm * np.linalg.norm(target)
    return np.linalg.norm(scaled - target, axis=2) < tolerance


def arm_pixels(png: bytes, rgb) -> tuple[int, float]:
    """Count of arm-coloured pixels and their mean column (0..1)."""
    mask = colour_mask(png, rgb)
    count = int(mask.sum())
    if count == 0:
        return 0, float("nan")
    columns = np.nonzero(mask)[1]
    return count, float(columns.mean() / mask.shape[1])


def frames_differ(png_a: bytes, png_b: bytes) -> int:
    """Number of pixels that differ noticeably between two screenshots."""
    from PIL import Image

    a = np.asarray(Image.open(io.BytesIO(png_a)).convert("RGB"), dtype=int)
    b = np.asarray(Image.open(io.BytesIO(png_b)).convert("RGB"), dtype=int)
    return int((np.abs(a - b).sum(axis=2) > 60).sum())


def arm_run(robot, controller, duration):
    """(model, SimulationResult) of one short run of an arm's scenario."""
    import dataclasses

    from toolkit.study import make_controller, prepare, robot_scenario, run
    from toolkit.task import Timing

    scenario = dataclasses.replace(robot_scenario(robot), timing=Timing(duration))
    experiment = prepare(scenario)
    result = run(experiment, make_controller(experiment, controller)).result
    return experiment.model, result


def paper_runs(names, samples):
    """{name: (model, result)} of the paper scenario over ``samples`` samples."""
    import dataclasses

    from toolkit.study import make_controller, paper_scenario, prepare, run
    from toolkit.task import Timing

    scenario = paper_scenario()
    dt = scenario.timing.dt
    scenario = dataclasses.replace(scenario, timing=Timing((samples - 1) * dt, dt))
    experiment = prepare(scenario, len(names))
    return {
        name: (
            experiment.model,
            run(experiment, make_controller(experiment, name)).result,
        )
        for name in names
    }

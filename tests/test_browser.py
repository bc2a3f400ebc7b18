"""The viewer in a real browser: Debian's Chromium, driven by Playwright.

Skipped when Chromium or Playwright is missing, unless SMC_REQUIRE_BROWSER=1
(set by .ci/run), which turns their absence into a failure. Set
SMC_SCREENSHOT_DIR to keep the screenshots (docs/viewer.md uses one).
"""

import os
import shutil
import tempfile
from pathlib import Path

import pytest

from toolkit.scenario import make_controller, run
from toolkit.visualization import COLORS, ArmViewer, show_runs

from viewer_utils import arm_pixels, frames_differ

CHROMIUM = "/usr/bin/chromium"
FLAGS = [
    "--no-sandbox",
    "--use-angle=swiftshader",
    "--enable-unsafe-swiftshader",
    "--disable-background-networking",
    "--disable-component-update",
    "--disable-sync",
    "--no-first-run",
    "--disable-quic",
    "--disable-dev-shm-usage",
]
READY = "() => window.viewer && viewer.scene_tree.children['ready'] !== undefined"
MIN_ARM_PIXELS = 200


@pytest.fixture(scope="module")
def page():
    required = os.environ.get("SMC_REQUIRE_BROWSER") == "1"
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        if required:
            pytest.fail("SMC_REQUIRE_BROWSER=1 but playwright is not installed")
        pytest.skip("playwright not installed")
    if not os.path.exists(CHROMIUM):
        if required:
            pytest.fail(f"SMC_REQUIRE_BROWSER=1 but {CHROMIUM} is missing")
        pytest.skip(f"{CHROMIUM} not installed")
    profile = tempfile.mkdtemp(prefix="smc-chromium-")
    with sync_playwright() as p:
        context = p.chromium.launch_persistent_context(
            profile,
            executable_path=CHROMIUM,
            args=FLAGS,
            headless=True,
            viewport={"width": 1024, "height": 768},
        )
        yield context.new_page()
        context.close()
    shutil.rmtree(profile, ignore_errors=True)


@pytest.fixture(scope="module")
def three_runs(model, scenario, reference):
    ref = reference.head(3001)
    return {
        name: (model, run(model, make_controller(name, model), scenario, ref).result)
        for name in ("smc", "ftsmc", "ppsmc")
    }


def frame_at(page, t: float) -> bytes:
    """Screenshot of the paused animation at time t [s]."""
    page.evaluate(f"() => {{ viewer.animator.pause(); viewer.animator.seek({t}); }}")
    page.wait_for_timeout(300)
    return page.screenshot()


def keep(name: str, png: bytes) -> None:
    folder = os.environ.get("SMC_SCREENSHOT_DIR")
    if folder:
        Path(folder).mkdir(parents=True, exist_ok=True)
        (Path(folder) / name).write_bytes(png)


def assert_arms_drawn(png: bytes, names) -> None:
    """Each arm's colour covers enough pixels, arms left to right in order."""
    columns = []
    for name in names:
        count, column = arm_pixels(png, COLORS[name])
        assert count >= MIN_ARM_PIXELS, f"{name} arm not drawn ({count} pixels)"
        columns.append(column)
    assert columns == sorted(columns), columns


class TestBrowser:
    def test_live_viewer(self, page, three_runs):
        """The live page draws the three arms and the animation moves them."""
        viewer = show_runs(three_runs)
        try:
            page.goto(viewer.url)
            page.wait_for_function(READY, polling=100, timeout=30000)
            start, later = frame_at(page, 0.0), frame_at(page, 2.0)
        finally:
            viewer.close()
        keep("viewer_all.png", start)
        assert_arms_drawn(start, ["smc", "ftsmc", "ppsmc"])
        assert_arms_drawn(later, ["smc", "ftsmc", "ppsmc"])
        assert frames_differ(start, later) > 500

    def test_html_replay_offline(self, page, three_runs, tmp_path):
        """The exported HTML plays from file:// with every network request
        refused."""
        viewer = show_runs({"ppsmc": three_runs["ppsmc"]})
        try:
            html = tmp_path / "replay.html"
            html.write_text(viewer.static_html())
        finally:
            viewer.close()
        requests = []

        def refuse(route):
            requests.append(route.request.url)
            route.abort()

        page.route("http*://**/*", refuse)
        try:
            page.goto(html.as_uri())
            page.wait_for_function(READY, polling=100, timeout=30000)
            start, later = frame_at(page, 0.0), frame_at(page, 2.0)
        finally:
            page.unroute("http*://**/*")
        keep("replay_ppsmc.png", start)
        assert requests == []
        assert_arms_drawn(start, ["ppsmc"])
        assert frames_differ(start, later) > 200

    def test_blank_scene_fails_the_check(self, page):
        """A loaded page with no arm drawn fails assert_arms_drawn."""
        with ArmViewer() as viewer:
            viewer.animate()  # only the ready marker: an empty scene
            page.goto(viewer.url)
            page.wait_for_function(READY, polling=100, timeout=30000)
            png = page.screenshot()
        with pytest.raises(AssertionError, match="arm not drawn"):
            assert_arms_drawn(png, ["ppsmc"])


def test_mesh_arm_is_drawn(page, tmp_path):
    """A UR5 run shows the robot's meshes (many non-background pixels) and its
    coloured end-effector marker."""
    import dataclasses
    import io

    import numpy as np
    from PIL import Image

    from toolkit.scenario import (
        desired_trajectory,
        initial_state,
        load_robot,
        robot_scenario,
    )

    from viewer_utils import colour_mask

    scenario = dataclasses.replace(robot_scenario("ur5"), duration=0.5)
    model = load_robot(scenario)
    ref = desired_trajectory(model, scenario)
    q0, v0 = initial_state(model, scenario, ref)
    result = run(
        model, make_controller("ppsmc", model), scenario, ref, q0=q0, v0=v0
    ).result
    viewer = show_runs({"ppsmc": (model, result)})
    try:
        page.goto(viewer.url)
        page.wait_for_function(READY, polling=100, timeout=60000)
        png = frame_at(page, 0.0)
    finally:
        viewer.close()
    keep("viewer_ur5.png", png)
    image = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), float)
    dark = (image.max(axis=2) < 120).sum()  # mesh shading; the background is light
    assert dark > 2000, f"only {dark} dark pixels: meshes not drawn"
    assert colour_mask(png, COLORS["ppsmc"]).sum() > 30

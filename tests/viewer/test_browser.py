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

from tests.support.viewer_utils import arm_pixels, arm_run, frames_differ, paper_runs
from toolkit.viewer import COLORS, LiveViewer, build_scene, open_live, write_html

pytestmark = pytest.mark.slow  # a real browser: seconds per test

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
    return paper_runs(("smc", "ftsmc", "ppsmc"), 3001)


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
        with open_live(three_runs) as viewer:
            page.goto(viewer.url)
            page.wait_for_function(READY, polling=100, timeout=30000)
            start, later = frame_at(page, 0.0), frame_at(page, 2.0)
        keep("viewer_all.png", start)
        assert_arms_drawn(start, ["smc", "ftsmc", "ppsmc"])
        assert_arms_drawn(later, ["smc", "ftsmc", "ppsmc"])
        assert frames_differ(start, later) > 500

    def test_scene_is_centred_and_inside(self, page, three_runs, tmp_path):
        """Arms, labels and legend lie inside the frame with a margin, and
        their box is centred (the scene's centre on meshcat's orbit target)."""
        import io

        import numpy as np
        from PIL import Image

        from tests.support.viewer_utils import colour_mask

        html = write_html(three_runs, tmp_path / "three.html")
        page.goto(html.as_uri())
        page.wait_for_function(READY, polling=100, timeout=30000)
        png = frame_at(page, 0.0)
        image = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), float) / 255
        mask = image.max(axis=2) < 0.4  # dark text, legend swatches
        for name in ("smc", "ftsmc", "ppsmc"):
            mask |= colour_mask(png, COLORS[name])
        mask[:30] = False  # the "Open Controls" bar
        rows, cols = np.nonzero(mask)
        height, width = mask.shape
        assert cols.min() > 0.02 * width and cols.max() < 0.98 * width
        assert rows.min() > 30 and rows.max() < 0.98 * height
        assert abs(0.5 * (cols.min() + cols.max()) / width - 0.5) < 0.05
        assert abs(0.5 * (rows.min() + rows.max()) / height - 0.5) < 0.1

    def test_html_replay_offline(self, page, three_runs, tmp_path):
        """The exported HTML plays from file:// with every network request
        refused."""
        html = write_html({"ppsmc": three_runs["ppsmc"]}, tmp_path / "replay.html")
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

    def test_blank_scene_fails_the_check(self, page, three_runs):
        """A loaded page with no arm drawn fails assert_arms_drawn."""
        scene = build_scene({"ppsmc": three_runs["ppsmc"]})
        scene.recorder.tree["meshcat"].clear()  # no arm: an empty scene
        with LiveViewer(scene) as viewer:
            page.goto(viewer.url)
            page.wait_for_function(READY, polling=100, timeout=30000)
            png = page.screenshot()
        with pytest.raises(AssertionError, match="arm not drawn"):
            assert_arms_drawn(png, ["ppsmc"])


@pytest.mark.parametrize("robot", ["ur5", "panda"])
def test_mesh_arm_is_one_piece(page, tmp_path, robot):
    """A mesh arm, tinted in its controller's colour, is drawn as one
    connected silhouette (no floating base or caps), the labels and
    markers aside."""

    import numpy as np
    from scipy import ndimage

    from tests.support.viewer_utils import colour_mask

    model, result = arm_run(robot, "ppsmc", 0.5)
    html = write_html({"ppsmc": (model, result)}, tmp_path / "arm.html")
    page.goto(html.as_uri())
    page.wait_for_function(READY, polling=100, timeout=60000)
    # Hide everything but the arm's meshes, then look at one frame.
    page.evaluate(
        """() => { const arm = viewer.scene_tree.children['meshcat'].children['ppsmc'];
        for (const [k, c] of Object.entries(arm.children))
            if (k !== 'visuals') c.object.visible = false;
        for (const k of ['legend', 'clock'])
            viewer.scene_tree.children['meshcat'].children[k].object.visible = false;
        }"""
    )
    png = frame_at(page, 0.0)
    keep(f"viewer_{robot}.png", png)
    mask = colour_mask(png, COLORS["ppsmc"], tolerance=0.35)
    mask[:30] = False  # the "Open Controls" bar
    labels, count = ndimage.label(ndimage.binary_closing(mask, iterations=1))
    sizes = np.bincount(labels.ravel())[1:]
    assert sizes.sum() > 2000, f"only {sizes.sum()} arm pixels"
    big = sizes[sizes > 20]
    assert len(big) == 1, f"{robot} drawn in {len(big)} pieces: {sorted(big)}"


def test_silhouette_check_sees_pieces():
    """The connectivity check counts two separated blobs as two pieces."""
    import numpy as np
    from scipy import ndimage

    mask = np.zeros((50, 50), bool)
    mask[5:15, 5:15] = mask[30:40, 30:40] = True
    _, count = ndimage.label(ndimage.binary_closing(mask, iterations=1))
    assert count == 2


def test_mesh_arm_is_drawn(page, tmp_path):
    """A UR5 run shows the robot's meshes (many non-background pixels) and its
    coloured end-effector marker."""
    import io

    import numpy as np
    from PIL import Image

    from tests.support.viewer_utils import colour_mask

    model, result = arm_run("ur5", "ppsmc", 0.5)
    with open_live({"ppsmc": (model, result)}) as viewer:
        page.goto(viewer.url)
        page.wait_for_function(READY, polling=100, timeout=60000)
        png = frame_at(page, 0.0)
    keep("viewer_ur5_live.png", png)
    image = np.asarray(Image.open(io.BytesIO(png)).convert("RGB"), float)
    assert colour_mask(png, COLORS["ppsmc"]).sum() > 2000, "meshes not drawn"
    assert len(np.unique(image.reshape(-1, 3), axis=0)) > 200  # shaded, not flat

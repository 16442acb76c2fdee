"""A produced .rrd in a real viewer: the native viewer, headless, on Mesa's lavapipe (software
Vulkan; installed from Debian's packages by the test where it is missing), opened at a frame.

The blueprint's views are all there and visible with nothing to report, and the camera view
shows the frame that was logged (its colours), not an empty canvas. The screenshots are kept
next to the recording (see the test's tmp directory) for a person to look at.
"""

from __future__ import annotations

import time

import cv2
import numpy as np
import pytest
import rerun.blueprint as rrb
from tracklens.blueprints import ball

from tests.cli_tools import run_tracklens
from tests.viewer_tools import headless_viewer

pytestmark = [pytest.mark.slow, pytest.mark.realtime]  # a headless viewer

FRAME = 40


@pytest.fixture(scope="module")
def viewer_on_frame(tmp_path_factory):
    out = tmp_path_factory.mktemp("screenshot")
    done = run_tracklens("run", "--frames", "60", "--save", "run.rrd", cwd=out, timeout=300)
    assert done.returncode == 0, done.stderr
    with headless_viewer(out / "viewer.log") as client:
        client.open(str(out / "run.rrd"))
        client.set_time("frame", sequence=FRAME, play_state="paused")
        state = client.get_state()
        views = {v.name: v for v in state.views}
        camera_id = views[ball_camera_name()].view_id
        deadline = time.monotonic() + 30.0
        while True:  # until the frame is decoded and drawn (the first paints say "loading")
            camera = decode(client.take_screenshot(camera_id))
            if green_fraction(camera) > 0.4 or time.monotonic() > deadline:
                break
            time.sleep(0.5)
        time.sleep(2.0)  # the start-up notifications fade
        whole = client.take_screenshot()
        (out / "viewer.png").write_bytes(whole)
        cv2.imwrite(str(out / "camera.png"), camera)
        state = client.get_state()
    views = {v.name: v for v in state.views}
    return {"state": state, "views": views, "camera": camera, "whole": decode(whole)}


def green_fraction(image: np.ndarray) -> float:
    """Share of pixels in the image's centre where green clearly dominates (the sim's pitch)."""
    h, w = image.shape[:2]
    centre = image[h // 4 : 3 * h // 4, w // 4 : 3 * w // 4].reshape(-1, 3).astype(float)
    b, g, r = centre[:, 0], centre[:, 1], centre[:, 2]
    return float(np.mean((g > r + 20) & (g > b + 20)))


def ball_camera_name() -> str:
    """The name of the Ball tab's 2-D view of the camera (wherever the layout puts it)."""

    def walk(node) -> list:
        if isinstance(node, rrb.Spatial2DView):
            return [node]
        return [v for child in getattr(node, "contents", None) or [] for v in walk(child)]

    return next(v.name for v in walk(ball.ball_view()) if v.origin == ball.paths.CAMERA)


def decode(png: bytes) -> np.ndarray:
    image = cv2.imdecode(np.frombuffer(png, np.uint8), cv2.IMREAD_COLOR)
    assert image is not None, "not a PNG"
    return image


def blueprint_view_names() -> set[str]:
    def walk(node) -> list[str]:
        if hasattr(node, "contents") and not hasattr(node, "origin"):
            return [n for child in node.contents for n in walk(child)]
        return [str(node.name)]

    return set(walk(ball.ball_view()))


def test_the_blueprints_views_are_all_there(viewer_on_frame):
    views = viewer_on_frame["views"]
    assert set(views) == blueprint_view_names()
    for view in views.values():
        assert view.visible, view.name
        assert not [r for r in view.reports if r.severity == "error"], (view.name, view.reports)


def test_the_viewer_is_on_the_asked_frame(viewer_on_frame):
    recording = viewer_on_frame["state"].recordings[0]
    assert recording.current_timeline == "frame"
    assert recording.current_time == FRAME


def test_the_camera_view_shows_the_logged_frame(viewer_on_frame):
    camera = viewer_on_frame["camera"]
    h, w = camera.shape[:2]
    assert h > 200 and w > 300
    spread = camera.reshape(-1, 3).astype(float).std(axis=0).mean()
    assert spread > 15.0, f"the camera view is flat (spread {spread:.1f}): nothing drawn"
    green = green_fraction(camera)  # the simulated pitch is green: most of the view
    assert green > 0.4, f"only {green:.0%} of the camera view is the pitch's green"


def test_the_whole_viewer_is_not_blank(viewer_on_frame):
    whole = viewer_on_frame["whole"]
    assert whole.shape[0] >= 900 and whole.shape[1] >= 1500
    assert whole.reshape(-1, 3).std(axis=0).mean() > 10.0

"""The web viewer `--serve` hands out, in a real browser: Debian's Chromium, headless and
software-rendered, opens the printed URL and shows the camera view of a live run."""

from __future__ import annotations

import time
from pathlib import Path

import cv2
import pytest

from bench.browser import (
    field_green,
    frames_received,
    missing,
    screenshot,
    served_run,
    viewer_page,
    viewer_state,
)

pytestmark = [pytest.mark.slow, pytest.mark.realtime]  # a browser against a live run: alone

WHY_NOT = missing()
CAMERA_BOX = (0.0, 0.25, 0.28, 0.55)  # the ball layout's camera view, top left, at 960x600


@pytest.mark.skipif(WHY_NOT is not None, reason=WHY_NOT or "")
def test_the_served_viewer_shows_the_camera_view_of_a_live_run(tmp_path: Path) -> None:
    with (
        served_run(tmp_path, "--realtime", "--frames", "3000", "--save", "w.rrd") as served,
        viewer_page(served.url) as page,
    ):
        deadline = time.monotonic() + 120.0
        state, received = None, None
        while time.monotonic() < deadline:
            state = viewer_state(page)
            received = None if state is None else frames_received(state)
            if received is not None and received >= 5:
                break
            time.sleep(2.0)
        assert state is not None, "the viewer app never started"
        assert received is not None and received >= 5, f"frames in the viewer: {received}"
        # the camera's pinhole reached the viewer, so its 3-D view has no error
        assert b"require a pinhole" not in state
        # the frames are decoded in the browser after they arrive: the image shows a moment later
        green, shown_by = 0.0, time.monotonic() + 60.0
        while green <= 0.25 and time.monotonic() < shown_by:
            image = screenshot(page)
            green = field_green(image, CAMERA_BOX)
            time.sleep(2.0)
        cv2.imwrite(str(tmp_path / "viewer.png"), image)
        assert green > 0.25, f"the camera view shows {green:.0%} pitch (see {tmp_path}/viewer.png)"

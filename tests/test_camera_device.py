"""CameraDevice: the missing-device errors, and its frame path on a video file; VideoFileSource
stamps at the file's frame rate."""

from __future__ import annotations

from itertools import count, pairwise
from pathlib import Path

import cv2
import numpy as np
import pytest
from tracklens.drivers.camera import CameraDevice, CameraOpenError, CameraReadError
from tracklens.drivers.video import VideoFileSource

FRAMES, W, H = 6, 64, 48


@pytest.fixture(scope="module")
def video(tmp_path_factory) -> Path:
    """A 25 fps MJPG file whose frame i is all grey level 40 * i."""
    path = tmp_path_factory.mktemp("video") / "grey.avi"
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 25.0, (W, H))
    assert writer.isOpened()
    for i in range(FRAMES):
        writer.write(np.full((H, W, 3), 40 * i, np.uint8))
    writer.release()
    return path


@pytest.mark.parametrize("spec", ["99", "/dev/video99"])
def test_a_missing_camera_is_named(spec: str) -> None:
    with pytest.raises(CameraOpenError, match=r"camera .*99: no such device \(/dev/video99\)"):
        CameraDevice(spec)


def test_a_path_that_is_not_a_camera(tmp_path: Path) -> None:
    with pytest.raises(CameraOpenError, match="no such device or file"):
        CameraDevice(str(tmp_path / "nothing.avi"))
    text = tmp_path / "notes.txt"
    text.write_text("not a video")
    with pytest.raises(CameraOpenError, match=r"notes\.txt: OpenCV cannot open it"):
        CameraDevice(str(text))


def test_frames_are_stamped_by_the_host_clock_at_capture(video: Path) -> None:
    ticks = count(1_000_000_000, 33_000_000)
    with CameraDevice(str(video), camera_id="ball", clock=lambda: next(ticks)) as camera:
        assert camera.size == (W, H)
        frames = [camera.read() for _ in range(FRAMES)]
        with pytest.raises(CameraReadError, match=r"grey\.avi: the video file ended"):
            camera.read()
    assert [f.stamp_ns for f in frames] == [1_000_000_000 + 33_000_000 * i for i in range(FRAMES)]
    assert all(f.camera_id == "ball" and f.image.shape == (H, W, 3) for f in frames)
    levels = [float(f.image.mean()) for f in frames]
    assert levels == pytest.approx([40 * i for i in range(FRAMES)], abs=3)  # in file order


def test_video_file_stamps_follow_its_frame_rate(video: Path) -> None:
    source = VideoFileSource(video)
    assert source.fps == pytest.approx(25.0)
    stamps = [frame.stamp_ns for frame in source.frames()]
    assert len(stamps) == FRAMES and stamps[0] == 0
    assert {b - a for a, b in pairwise(stamps)} == {40_000_000}

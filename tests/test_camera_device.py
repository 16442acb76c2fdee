"""CameraDevice: the missing-device errors, and its frame path on a video file; VideoFileSource
stamps at the file's frame rate."""

from __future__ import annotations

from itertools import count, pairwise
from pathlib import Path

import cv2
import numpy as np
import pytest
from tracklens.drivers.camera import CameraDevice, CameraOpenError, CameraReadError
from tracklens.drivers.messages import CameraFrame
from tracklens.drivers.video import SkippedFrame, VideoCutError, VideoFileSource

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


def mjpg(path: Path, frames: int = 30, fps: float = 25.0) -> Path:
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), fps, (W, H))
    for i in range(frames):
        writer.write(np.full((H, W, 3), (8 * i) % 255, np.uint8))
    writer.release()
    return path


def chunk_starts(data: bytes) -> list[int]:
    """Where each frame's AVI chunk ('00dc', its length, its JPEG) starts."""
    return [i for i in range(len(data) - 4) if data[i : i + 4] == b"00dc"]


def test_a_corrupt_frame_mid_file_is_skipped_and_the_rest_read(tmp_path: Path) -> None:
    """The run ended at the corrupt frame, and said nothing: as if the video had ended."""
    data = bytearray(mjpg(tmp_path / "ok.avi").read_bytes())
    at = chunk_starts(bytes(data))[10]
    length = int.from_bytes(data[at + 4 : at + 8], "little")
    data[at + 28 : at + 6 + length] = bytes(length - 22)  # its JPEG, past the header, zeroed
    (tmp_path / "corrupt.avi").write_bytes(bytes(data))
    items = list(VideoFileSource(tmp_path / "corrupt.avi").frames())
    skipped = [k for k, item in enumerate(items) if isinstance(item, SkippedFrame)]
    assert len(items) == 30 and len(skipped) == 1
    assert items[skipped[0]].stamp_ns == skipped[0] * 40_000_000  # the timeline kept
    assert "of 30 does not decode" in items[skipped[0]].problem


def test_a_video_cut_short_says_where(tmp_path: Path) -> None:
    data = mjpg(tmp_path / "ok.avi").read_bytes()
    (tmp_path / "cut.avi").write_bytes(data[: chunk_starts(data)[15] + 100])
    got = []
    with pytest.raises(VideoCutError, match=r"cut\.avi: no frame decodes from frame 1\d of its 30"):
        got.extend(VideoFileSource(tmp_path / "cut.avi").frames())
    assert 10 <= len(got) <= 16 and all(isinstance(g, CameraFrame) for g in got)


@pytest.mark.parametrize("fps", [0.01, 10_000.0])
def test_a_rate_no_camera_has_is_taken_as_30_fps_with_a_note(tmp_path: Path, fps: float):
    """At 0.01 fps a --realtime run waited 100 s a frame, and said nothing."""
    source = VideoFileSource(mjpg(tmp_path / "odd.avi", frames=3, fps=fps))
    assert source.fps == 30.0 and "fps is not a camera's; taken as 30 fps" in source.note


def test_a_replayed_video_counts_its_corrupt_frame_and_tells_its_cut(tmp_path: Path) -> None:
    from tracklens.app import health as h
    from tracklens.app.health import Health
    from tracklens.app.sources.video import video_frames

    data = mjpg(tmp_path / "ok.avi").read_bytes()
    at = chunk_starts(data)[10]
    length = int.from_bytes(data[at + 4 : at + 8], "little")
    spoilt = data[: at + 28] + bytes(length - 22) + data[at + 6 + length :]
    cut = tmp_path / "both.avi"
    cut.write_bytes(spoilt[: chunk_starts(spoilt)[20] + 100])
    health = Health()
    items = list(video_frames(VideoFileSource(cut), health))
    frames = [i for i in items if isinstance(i, CameraFrame)]
    events = [i for i in items if not isinstance(i, CameraFrame)]
    assert 15 <= len(frames) <= 20
    assert health.fault_count("frame/ball", h.CORRUPT_IMAGE) == 1
    assert health.fault_count(str(cut), h.RECORDING_CUT) == 1
    assert [e.level for e in events] == ["WARN", "ERROR"]
    assert events[-1].stamp_ns == frames[-1].stamp_ns

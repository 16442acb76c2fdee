"""Frames from a video file through OpenCV, stamped from the file's own timing.

A frame that does not decode between two that do is a SkippedFrame, and the reading goes on (a
corrupt frame ended the run, as if the video's end); frames that fail to the end of the file
(by its frame count), or `MAX_BAD` in a row, are a file cut short: VideoCutError says where. A
rate no camera has (outside `FPS_RANGE`) is taken as 30 fps, with a note."""

from __future__ import annotations

import os
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path

import cv2
from tracklens.drivers.messages import CameraFrame

# FFmpeg prints its own complaints to stderr; this module reports failures itself, once.
os.environ.setdefault("OPENCV_FFMPEG_LOGLEVEL", "-8")


DEFAULT_FPS = 30.0
FPS_RANGE = (1.0, 240.0)  # beyond, a file's rate is wrong (0.01 fps paced a run 100 s a frame)
MAX_BAD = 30  # frames in a row that do not decode: the file is cut short or damaged past here


class VideoOpenError(Exception):
    """The file is missing or OpenCV cannot decode it."""


class VideoCutError(Exception):
    """No frame decodes from some point of the file on, before its last; the message says where."""


@dataclass(frozen=True, slots=True)
class SkippedFrame:
    """A frame of the file that does not decode, stepped over; its stamp and what was wrong."""

    stamp_ns: int
    problem: str


def video_size(path: Path) -> tuple[int, int] | None:
    """(width, height) of the file's first decoded frame; None where OpenCV cannot decode one
    (the source, opened later, says why)."""
    capture = cv2.VideoCapture(str(path))
    try:
        ok, image = capture.read()
        return (image.shape[1], image.shape[0]) if ok else None
    finally:
        capture.release()


class VideoFileSource:
    """Reads every frame of a video file; stamps come from the frame index and the file's fps."""

    def __init__(self, path: Path, camera_id: str = "ball") -> None:
        self.path = path
        self.camera_id = camera_id
        if path.is_dir():
            raise VideoOpenError(f"{path}: is a folder, not a video file (video:FILE)")
        if not path.is_file():
            raise VideoOpenError(f"{path}: no such file")
        capture = cv2.VideoCapture(str(path))
        if not capture.isOpened():
            raise VideoOpenError(f"{path}: OpenCV cannot open it as a video")
        fps = capture.get(cv2.CAP_PROP_FPS)
        count = int(capture.get(cv2.CAP_PROP_FRAME_COUNT))
        ok, _ = capture.read()
        capture.release()
        if not ok:
            raise VideoOpenError(f"{path}: OpenCV opened it but could not decode a frame")
        self.frame_count = count if count > 0 else None  # None: the file does not say
        self.fps = fps if FPS_RANGE[0] <= fps <= FPS_RANGE[1] else DEFAULT_FPS
        self.note = (
            ""
            if self.fps == fps
            else f"{path}: its rate of {fps:g} fps is not a camera's; taken as {DEFAULT_FPS:g} fps"
        )

    def frames(self) -> Iterator[CameraFrame | SkippedFrame]:
        """Every frame, and a SkippedFrame for each that does not decode between two that do;
        VideoCutError where the frames stop decoding before the file's last."""
        capture = cv2.VideoCapture(str(self.path))
        count = self.frame_count
        try:
            index = 0
            bad: list[int] = []  # the stamps of the frames that failed since the last good one
            while True:
                ok, image = capture.read()
                stamp = round(index * 1e9 / self.fps)
                index += 1
                if ok:
                    for k, failed in enumerate(bad, start=index - 1 - len(bad)):
                        yield SkippedFrame(failed, f"frame {k} of {count} does not decode")
                    bad = []
                    yield CameraFrame(stamp, self.camera_id, image)
                    continue
                if count is None or (index > count and not bad):
                    return  # the end
                if index > count or len(bad) + 1 >= MAX_BAD:
                    raise VideoCutError(
                        f"{self.path}: no frame decodes from frame {index - 1 - len(bad)} of its"
                        f" {count} on: the file is cut short or damaged there"
                    )
                bad.append(stamp)
        finally:
            capture.release()

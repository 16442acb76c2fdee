"""Frames from a video file through OpenCV, stamped from the file's own timing."""

from __future__ import annotations

import os
from collections.abc import Iterator
from pathlib import Path

import cv2
from tracklens.drivers.messages import CameraFrame

# FFmpeg prints its own complaints to stderr; this module reports failures itself, once.
os.environ.setdefault("OPENCV_FFMPEG_LOGLEVEL", "-8")


class VideoOpenError(Exception):
    """The file is missing or OpenCV cannot decode it."""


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
        ok, _ = capture.read()
        capture.release()
        if not ok:
            raise VideoOpenError(f"{path}: OpenCV opened it but could not decode a frame")
        fps = cv2.VideoCapture(str(path)).get(cv2.CAP_PROP_FPS)
        self.fps = fps if fps and fps > 0 else 30.0

    def frames(self) -> Iterator[CameraFrame]:
        capture = cv2.VideoCapture(str(self.path))
        try:
            index = 0
            while True:
                ok, image = capture.read()
                if not ok:
                    return
                yield CameraFrame(round(index * 1e9 / self.fps), self.camera_id, image)
                index += 1
        finally:
            capture.release()

"""A local camera (a V4L2 device on Linux, by index or path) through OpenCV, frame by frame.

Frames are stamped from the host clock right after the capture returns: a USB camera gives no
timestamp of its own through OpenCV. A path that is not a device (a video file) opens too,
which is how the frame path is tested without a camera.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from pathlib import Path

import cv2
from tracklens.drivers.messages import CameraFrame


class CameraOpenError(Exception):
    """The camera is missing, busy, or OpenCV cannot open it."""


class CameraReadError(Exception):
    """A frame could not be grabbed (the camera was unplugged, or a frame was corrupt)."""


class CameraEndedError(CameraReadError):
    """A video file standing in for a camera has no more frames: its source ends."""


def _device_path(spec: str) -> Path | None:
    """The device file a spec names: /dev/videoN for an index on Linux, the path itself."""
    if spec.isdigit():
        return Path(f"/dev/video{int(spec)}") if sys.platform.startswith("linux") else None
    return Path(spec)


class CameraDevice:
    """One camera, read with ``read()`` (blocking until the next frame)."""

    def __init__(
        self,
        spec: str,
        *,
        camera_id: str = "ball",
        width: int | None = None,
        height: int | None = None,
        fps: float | None = None,
        clock: Callable[[], int] = time.monotonic_ns,
    ) -> None:
        self.spec = spec
        self.camera_id = camera_id
        self._clock = clock
        path = _device_path(spec)
        self.is_file = path is not None and path.is_file()
        if path is not None and not path.exists():
            kind = "no such device" if str(path).startswith("/dev/") else "no such device or file"
            raise CameraOpenError(f"camera {spec}: {kind} ({path})")
        self._capture = cv2.VideoCapture(int(spec) if spec.isdigit() else spec)
        if not self._capture.isOpened():
            raise CameraOpenError(
                f"camera {spec}: OpenCV cannot open it (not a capture device, or in use)"
            )
        wanted = {cv2.CAP_PROP_FRAME_WIDTH: width, cv2.CAP_PROP_FRAME_HEIGHT: height,
                  cv2.CAP_PROP_FPS: fps}  # fmt: skip
        for prop, value in wanted.items():
            if value is not None:
                self._capture.set(prop, value)

    @property
    def size(self) -> tuple[int, int]:
        """(width, height) the device delivers, which may differ from what was asked for."""
        return (int(self._capture.get(cv2.CAP_PROP_FRAME_WIDTH)),
                int(self._capture.get(cv2.CAP_PROP_FRAME_HEIGHT)))  # fmt: skip

    def __enter__(self) -> CameraDevice:
        return self

    def __exit__(self, *_exc: object) -> None:
        self.close()

    def read(self) -> CameraFrame:
        """The next frame (BGR), stamped when the grab returned."""
        if not self._capture.grab():
            if self.is_file:
                raise CameraEndedError(f"camera {self.spec}: the video file ended")
            raise CameraReadError(f"camera {self.spec}: no frame (unplugged?)")
        stamp_ns = self._clock()
        ok, image = self._capture.retrieve()
        if not ok or image is None:
            raise CameraReadError(f"camera {self.spec}: the grabbed frame could not be decoded")
        if image.ndim == 2:
            image = cv2.cvtColor(image, cv2.COLOR_GRAY2BGR)
        return CameraFrame(stamp_ns, self.camera_id, image)

    def close(self) -> None:
        """Release the device; closing twice is fine."""
        self._capture.release()

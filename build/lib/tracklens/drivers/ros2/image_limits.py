"""How large an image a run accepts, judged from its header before any pixel is decoded.

A 631-byte JPEG can claim 20000x20000 pixels: decoding it costs gigabytes. A compressed image's
dimensions are read from its header (Pillow reads only the header on open) and a raw Image's
from its fields; anything over the limits is refused before decoding. The limits are the
camera config's size times a margin where the camera is known, and a hard pixel limit always.
"""

from __future__ import annotations

import io
from dataclasses import dataclass

from PIL import Image

HARD_MAX_PIXELS = 4096 * 4096  # about 50 MB as BGR: the most any camera may claim
HARD_MAX_SIDE = 8192
MARGIN = 2.0  # a camera may send up to twice its configured width and height


class ImageHeaderError(ValueError):
    """An image whose header claims more than the limits allow, or cannot be read."""


@dataclass(frozen=True, slots=True)
class ImageLimits:
    """The largest image accepted: each side, and the pixel count."""

    max_width: int = HARD_MAX_SIDE
    max_height: int = HARD_MAX_SIDE
    max_pixels: int = HARD_MAX_PIXELS

    def __post_init__(self) -> None:
        for name in ("max_width", "max_height", "max_pixels"):
            if getattr(self, name) <= 0:
                raise ValueError(f"ImageLimits.{name} must be positive, got {getattr(self, name)}")

    @classmethod
    def for_camera(cls, width: int, height: int, margin: float = MARGIN) -> ImageLimits:
        """A configured camera's size with a margin, never over the hard limits."""
        max_width = min(int(width * margin), HARD_MAX_SIDE)
        max_height = min(int(height * margin), HARD_MAX_SIDE)
        return cls(max_width, max_height, min(max_width * max_height, HARD_MAX_PIXELS))

    def check(self, width: int, height: int, what: str) -> None:
        """ImageHeaderError naming the size and the limit when `width` x `height` is over it."""
        if width > self.max_width or height > self.max_height or width * height > self.max_pixels:
            raise ImageHeaderError(
                f"{what}: image too large: {width}x{height} claimed, the limit is"
                f" {self.max_width}x{self.max_height} ({self.max_pixels} pixels)"
            )


def compressed_size(data: bytes, what: str) -> tuple[int, int]:
    """(width, height) from a JPEG's or PNG's header, no pixel decoded."""
    try:
        with Image.open(io.BytesIO(data), formats=("JPEG", "PNG")) as image:
            return image.size
    except Image.DecompressionBombError as e:  # Pillow's own limit, far over ours
        raise ImageHeaderError(f"{what}: image too large: {e}") from None
    except Exception as e:  # Pillow raises UnidentifiedImageError, SyntaxError, OSError, ...
        raise ImageHeaderError(f"{what}: corrupt image header ({type(e).__name__}: {e})") from None

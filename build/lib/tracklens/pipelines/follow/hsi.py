"""BGR -> HSI, paper 2 section 2.2 ("The HSI color space has been chosen").

I = (R + G + B) / 3 in 0..255, exactly as the paper's HSI.

H: we use OpenCV's hue (`cv2.COLOR_BGR2HSV`, stored as degrees / 2 in 0..179, so one step is
2 degrees). Departure from the textbook HSI, and why: that is the HSV (hexagonal) hue, while
HSI's hue is the angle in the chromaticity plane, theta = acos(((R-G) + (R-B)) / 2 /
sqrt((R-G)^2 + (R-B)(G-B))). The two agree at the six primaries and secondaries and
differ in between by at most 1.2 degrees over the RGB cube (measured against
`bgr_to_hsi_exact`, see the tests); with the 2-degree storage step the fast hue is within 2.3
degrees of HSI's. Against the paper's +-20 degree merge window that is small, and OpenCV's hue
costs 0.07 ms at 320x240 where the arccos costs 9 ms. The circular wrap at 0/360 is the same.

S: for the same reason we keep OpenCV's HSV saturation (max - min) / max in 0..255. The
paper does not use S (it grows on the H-I plane); we use it only to drop achromatic pixels,
whose hue is undefined (OpenCV reports 0, i.e. red, for grey), see region_growing.py.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cv2
import numpy as np

HUE_STEP_DEG = 2.0  # one unit of `HsiImage.hue`
HUE_UNITS = 180  # hue units in a full circle
_MEAN_KERNEL = np.full((1, 3), 1.0 / 3.0, dtype=np.float32)


@dataclass(frozen=True)
class HsiImage:
    """One frame on the paper's HSI planes: `planes` is uint8 HxWx3 holding (H, S, I), so one
    `cv2.inRange` thresholds a box on all three at once."""

    planes: np.ndarray = field(repr=False)

    @property
    def hue(self) -> np.ndarray:
        """Degrees / 2, 0..179 (OpenCV's H), uint8 HxW (a view)."""
        return self.planes[..., 0]

    @property
    def saturation(self) -> np.ndarray:
        """HSV's (max - min) / max, 0..255, uint8 HxW (a view)."""
        return self.planes[..., 1]

    @property
    def intensity(self) -> np.ndarray:
        """(R + G + B) / 3 rounded, 0..255, uint8 HxW (a view)."""
        return self.planes[..., 2]

    @property
    def shape(self) -> tuple[int, int]:
        return self.planes.shape[:2]

    @property
    def hue_deg(self) -> np.ndarray:
        """Hue in degrees, 0..358 (float32; allocates)."""
        return self.hue.astype(np.float32) * HUE_STEP_DEG


def to_hsi(bgr: np.ndarray) -> HsiImage:
    """The fast conversion used by the pipeline (OpenCV's hue, the exact HSI intensity)."""
    if bgr.ndim != 3 or bgr.shape[2] != 3 or bgr.dtype != np.uint8:
        raise ValueError(f"expected a BGR uint8 HxWx3 image, got {bgr.dtype} {bgr.shape}")
    planes = cv2.cvtColor(bgr, cv2.COLOR_BGR2HSV)
    intensity = cv2.transform(bgr, _MEAN_KERNEL)  # rounds and saturates to uint8
    cv2.mixChannels([intensity], [planes], [0, 2])  # V -> I, in place
    return HsiImage(planes)


def bgr_to_hsi_exact(bgr: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Textbook HSI (Gonzalez & Woods) as float64: H in degrees [0, 360), S in 0..1, I in 0..255.

    For tests and reference, not for the frame loop. H is 0 where S is 0 (undefined).
    """
    x = np.asarray(bgr, dtype=np.float64)
    b, g, r = x[..., 0], x[..., 1], x[..., 2]
    intensity = (r + g + b) / 3.0
    low = np.minimum(np.minimum(r, g), b)
    with np.errstate(invalid="ignore", divide="ignore"):
        saturation = np.where(intensity > 0, 1.0 - low / intensity, 0.0)
        num = 0.5 * ((r - g) + (r - b))
        den = np.sqrt((r - g) ** 2 + (r - b) * (g - b))
        theta = np.degrees(np.arccos(np.clip(num / den, -1.0, 1.0)))
    hue = np.where(b > g, 360.0 - theta, theta)
    hue = np.where(den > 0, hue, 0.0) % 360.0
    return hue, saturation, intensity


def hue_distance_deg(a: np.ndarray | float, b: np.ndarray | float) -> np.ndarray | float:
    """Circular distance between hues in degrees, 0..180."""
    d = np.abs(np.asarray(a, dtype=np.float64) - np.asarray(b, dtype=np.float64)) % 360.0
    out = np.minimum(d, 360.0 - d)
    return float(out) if out.ndim == 0 else out

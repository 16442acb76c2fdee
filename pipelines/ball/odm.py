"""Spherical object detection (ODM), paper 1 section III-B.

(Result types fixed here; the detector itself is being written.)
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Detection:
    u: float  # centroid, px (the paper's x-bar = m10 / m00)
    v: float  # centroid, px (y-bar = m01 / m00)
    radius_px: float  # minimum enclosing circle radius of the detected blob
    area_px: float  # m00 of the detected blob
    contour: np.ndarray = field(repr=False)  # (N, 2) int32 outline of the detected blob


@dataclass(frozen=True)
class OdmResult:
    mask: np.ndarray = field(repr=False)  # uint8 0/1, the hue-thresholded, denoised image
    detection: Detection | None

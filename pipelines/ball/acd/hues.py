"""Hue intervals on OpenCV's 0..179 hue circle, and the sweep's windows of them."""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

HUE_MAX = 180  # OpenCV's 8-bit hue runs 0..179


@dataclass(frozen=True)
class HueInterval:
    """An inclusive OpenCV hue interval; lo > hi wraps through 180 (reds)."""

    lo: int
    hi: int

    def contains(self, hue: float) -> bool:
        h = hue % HUE_MAX
        return self.lo <= h <= self.hi if self.lo <= self.hi else (h >= self.lo or h <= self.hi)

    def contains_array(self, hues: np.ndarray) -> np.ndarray:
        """`contains` of each of `hues` (0..179), as a bool array."""
        if self.lo <= self.hi:
            return (hues >= self.lo) & (hues <= self.hi)
        return (hues >= self.lo) | (hues <= self.hi)

    @property
    def centre(self) -> float:
        width = (self.hi - self.lo) % HUE_MAX
        return (self.lo + width / 2.0) % HUE_MAX

    def __str__(self) -> str:
        return f"{self.lo}-{self.hi}"


def hue_distance(a: float, b: float) -> float:
    """Circular distance between two OpenCV hues."""
    d = abs(a - b) % HUE_MAX
    return min(d, HUE_MAX - d)


def hue_offsets(hues: np.ndarray, base: float) -> np.ndarray:
    """Each hue's signed offset from `base` round the circle, -90 to 89 (integers stay integers)."""
    return (hues - base + HUE_MAX // 2) % HUE_MAX - HUE_MAX // 2


def circular_mean_hue(hues: np.ndarray) -> float:
    """The circular mean of `hues`, 0 to 180."""
    angle = hues * (2.0 * math.pi / HUE_MAX)
    mean = math.atan2(float(np.sin(angle).mean()), float(np.cos(angle).mean()))
    return (mean * HUE_MAX / (2.0 * math.pi)) % HUE_MAX


def circular_median_hue(hues: np.ndarray) -> float:
    """The median of `hues` round their circular mean, 0 to 180: a minority of another colour
    (a finger by a ball) moves it less than the mean."""
    mean = circular_mean_hue(hues)
    return float((mean + np.median(hue_offsets(hues.astype(np.float64), mean))) % HUE_MAX)


def same_colour(a: HueInterval | None, b: HueInterval | None) -> bool:
    """Whether two intervals are one colour: the centre of each within the other (a search
    re-refining the ball's interval moves its bounds by a few hues, not its colour)."""
    if a is None or b is None:
        return a is b
    return a.contains(b.centre) and b.contains(a.centre)


def overlaps(a: HueInterval, b: HueInterval) -> bool:
    """Whether two intervals share a hue."""
    return a.contains(b.lo) or a.contains(b.hi) or b.contains(a.lo) or b.contains(a.hi)


def hue_windows(width: int, step: int) -> tuple[HueInterval, ...]:
    """Windows of `width` hues starting every `step`; the last ones wrap through 180."""
    return tuple(HueInterval(lo, (lo + width - 1) % HUE_MAX) for lo in range(0, HUE_MAX, step))

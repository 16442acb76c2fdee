"""Illumination: the overhead light direction, and a slow global gain / tint drift."""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np

# Overhead lights, slightly oblique: the direction towards the light, in the field frame.
LIGHT_DIR = np.array([0.35, -0.25, 0.9]) / math.sqrt(0.35**2 + 0.25**2 + 0.9**2)


@dataclass(frozen=True)
class LightDrift:
    """gain(t) = light * (1 + slow sines), per channel tint of a few percent; phases from a seed."""

    light: float = 1.0
    gain_amp: float = 0.10
    tint_amp: float = 0.03
    phases: tuple[float, ...] = (0.0,) * 5

    @classmethod
    def seeded(cls, light: float, rng: np.random.Generator) -> LightDrift:
        return cls(light, phases=tuple(float(p) for p in rng.uniform(0, 2 * math.pi, 5)))

    @classmethod
    def constant(cls, light: float) -> LightDrift:
        return cls(light, 0.0, 0.0)

    def gains_bgr(self, t: float) -> np.ndarray:
        p = self.phases
        g = (
            1.0
            + self.gain_amp * math.sin(2 * math.pi * t / 17.0 + p[0])
            + 0.3 * self.gain_amp * math.sin(2 * math.pi * t / 5.3 + p[1])
        )
        tint = np.array(
            [
                1.0 + self.tint_amp * math.sin(2 * math.pi * t / (11.0 + 2 * k) + p[2 + k])
                for k in range(3)
            ]
        )
        return self.light * g * tint


def apply_gains(img: np.ndarray, gains_bgr: np.ndarray) -> None:
    """In place: per-channel gain through a 256-entry LUT (saturating)."""
    ramp = np.arange(256, dtype=np.float32)[:, None] * gains_bgr[None, :].astype(np.float32)
    lut = np.clip(np.rint(ramp), 0, 255).astype(np.uint8).reshape(256, 1, 3)
    cv2.LUT(img, lut, dst=img)

"""Sensor noise: a few precomputed frames of spatially-correlated Gaussian noise, cycled."""

from __future__ import annotations

import cv2
import numpy as np

NOISE_SIGMA = 3.0  # DN per channel, after the slight spatial correlation


def noise_frames(
    rng: np.random.Generator, shape: tuple[int, int], count: int, sigma: float = NOISE_SIGMA
) -> list[tuple[np.ndarray, np.ndarray]]:
    """``count`` (positive part, negative part) uint8 pairs; image + pos - neg adds the noise
    with two saturating uint8 operations."""
    out = []
    for _ in range(count):
        n: np.ndarray = rng.standard_normal((*shape, 3), dtype=np.float32)
        # a touch of demosaicing-like correlation; 3x3 Gaussian (sigma 0.6) keeps ~0.53 of sigma
        n = cv2.GaussianBlur(n, (3, 3), 0.6)
        np.multiply(n, sigma / max(1e-6, float(n.std())), out=n)
        q = np.rint(n)
        out.append((np.clip(q, 0, 255).astype(np.uint8), np.clip(-q, 0, 255).astype(np.uint8)))
    return out


def add_noise(img: np.ndarray, frame: tuple[np.ndarray, np.ndarray]) -> None:
    """In place: img += noise, saturating."""
    cv2.add(img, frame[0], dst=img)
    cv2.subtract(img, frame[1], dst=img)

"""Indoor light: diffuse overhead light (faces shaded by their normal), pools of light under the
ceiling panels (``building.illumination``), and the ball simulator's slow global drift."""

from __future__ import annotations

import math

import numpy as np

from ..lighting import LightDrift
from .building import illumination

# Towards the dominant light, world frame: mostly overhead.
LIGHT_DIR = np.array([0.30, -0.20, 0.93]) / math.sqrt(0.30**2 + 0.20**2 + 0.93**2)
DRIFT_GAIN = 0.04  # slow global gain drift amplitude
DRIFT_TINT = 0.015  # per-channel tint drift amplitude
# The shading of a vertical face that faces across the light (n . L = 0) at a typical spot:
# what a garment looks like, used for the scenarios' known target colours.
NOMINAL_FACTOR = 0.82 * 0.95


def shade(normals: np.ndarray) -> np.ndarray:
    """(N,) diffuse factor of faces with unit normals (N, 3): tops ~1, vertical faces 0.76-0.89."""
    return np.clip(0.82 + 0.18 * (normals @ LIGHT_DIR), 0.6, 1.0)


def face_factor(normals: np.ndarray, centres: np.ndarray) -> np.ndarray:
    """Shading times the local light level at the faces' centres."""
    return shade(normals) * illumination(centres[:, :2])


def drift(rng: np.random.Generator) -> LightDrift:
    return LightDrift(
        1.0,
        DRIFT_GAIN,
        DRIFT_TINT,
        phases=tuple(float(p) for p in rng.uniform(0, 2 * math.pi, 5)),
    )

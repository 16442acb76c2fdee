"""Colours for hand-made images."""

from __future__ import annotations

import numpy as np


def hsi_to_bgr(h_deg: float, s: float, i: float) -> tuple[int, int, int]:
    """Textbook HSI -> RGB (Gonzalez & Woods), as BGR ints: to build images of a chosen H-I."""
    h = h_deg % 360.0
    sector = int(h // 120)
    hh = np.radians(h - 120 * sector)
    a = i * (1 - s)
    b = i * (1 + s * np.cos(hh) / np.cos(np.radians(60) - hh))
    c = 3 * i - (a + b)
    rgb = [(b, c, a), (a, b, c), (c, a, b)][sector]
    r, g, bl = (round(min(255.0, max(0.0, x))) for x in rgb)
    return bl, g, r

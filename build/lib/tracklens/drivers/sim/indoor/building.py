"""The building: a 16 x 10 m lab opening onto a 2.4 m wide corridor that runs 14 m east and
turns 90 degrees north for 15 m; cream walls with skirting boards and doors, ceiling lights.

Floor plan (world metres, counter-clockwise, the inside on the left of each wall):
lab x 0..16, y -5..5; corridor x 16..30, y -1.2..1.2; north leg x 27.6..30, y -1.2..14.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from . import colours as pal
from .solids import Decal, Wall

CEILING_HEIGHT = 2.5
CORRIDOR_WIDTH = 2.4
OUTLINE = (
    (0.0, -5.0),
    (16.0, -5.0),
    (16.0, -1.2),
    (30.0, -1.2),
    (30.0, 14.0),
    (27.6, 14.0),
    (27.6, 1.2),
    (16.0, 1.2),
    (16.0, 5.0),
    (0.0, 5.0),
)
# Doors: (wall index in OUTLINE order, metres along the wall to the door's start).
DOORS = ((0, 3.0), (0, 11.5), (2, 3.0), (2, 8.5), (3, 6.0), (3, 11.0), (5, 5.0), (6, 2.5),
         (6, 7.5), (8, 4.0), (8, 11.0))  # fmt: skip
WHITEBOARD = (8, 6.5, 8.9)  # wall index, from, to (metres along the wall)
LIGHTS = tuple(
    [(x, y) for x in (2.0, 5.0, 8.0, 11.0, 14.0) for y in (-2.5, 0.0, 2.5)]
    + [(x, 0.0) for x in (18.0, 21.0, 24.0, 27.0)]
    + [(28.8, y) for y in (0.0, 3.0, 6.0, 9.0, 12.0)]
)
LIGHT_SIZE = 0.6


@functools.lru_cache(maxsize=1)
def walls() -> tuple[Wall, ...]:
    doors: dict[int, list[float]] = {}
    for k, s in DOORS:
        doors.setdefault(k, []).append(s)
    out = []
    n = len(OUTLINE)
    for k in range(n):
        p0, p1 = OUTLINE[k], OUTLINE[(k + 1) % n]
        length = math.dist(p0, p1)
        decals = [Decal(0.0, length, 0.0, 0.09, pal.SKIRTING)]
        for s in doors.get(k, []):
            decals.append(Decal(s - 0.06, s + 0.96, 0.0, 2.12, pal.DOOR_FRAME))
            decals.append(Decal(s, s + 0.9, 0.0, 2.06, pal.DOOR))
        if WHITEBOARD[0] == k:
            decals.append(Decal(WHITEBOARD[1], WHITEBOARD[2], 0.9, 2.0, pal.DOOR_FRAME))
            decals.append(
                Decal(WHITEBOARD[1] + 0.03, WHITEBOARD[2] - 0.03, 0.93, 1.97, pal.WHITE_DESK)
            )
        out.append(Wall(p0, p1, CEILING_HEIGHT, pal.WALL, tuple(decals)))
    return tuple(out)


def illumination(xy: np.ndarray) -> np.ndarray:
    """Relative light level (about 0.86..1.02) at floor points (N, 2): pools under the lights."""
    xy = np.atleast_2d(np.asarray(xy, float))
    lights = np.array(LIGHTS)
    d2 = ((xy[:, None, :] - lights[None]) ** 2).sum(axis=2)
    return np.minimum(0.85 + 0.17 * np.exp(-d2 / (2 * 0.9**2)).sum(axis=1), 1.03)


def light_panels() -> list[np.ndarray]:
    """Ceiling light panels as (4, 3) quads just under the ceiling, facing down."""
    h = LIGHT_SIZE / 2
    z = CEILING_HEIGHT - 0.005
    return [
        np.array([[x - h, y - h, z], [x + h, y - h, z], [x + h, y + h, z], [x - h, y + h, z]])
        for x, y in LIGHTS
    ]


def inside(xy: tuple[float, float], margin: float = 0.0) -> bool:
    """Whether a floor point is inside the building, at least ``margin`` from every wall."""
    x, y = xy
    in_lab = 0 + margin <= x <= 16 - margin and -5 + margin <= y <= 5 - margin
    in_corr = 16 - margin <= x <= 30 - margin and -1.2 + margin <= y <= 1.2 - margin
    in_leg = 27.6 + margin <= x <= 30 - margin and -1.2 + margin <= y <= 14 - margin
    return in_lab or in_corr or in_leg

"""The target: a person walking a scripted path. Legs (trousers), shoes, torso (the shirt, the
tracked garment), bare arms, head and hair as prisms; the legs and arms swing with the gait.

The path is PCHIP through (t, x, y) keys (no overshoot; repeated keys hold still); the person
faces where they walk and keeps their heading when they stop.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ..scenarios import Track
from . import colours as pal
from .colours import BGR
from .solids import LABEL_SHIRT, Solid, cylinder

TORSO_Z = (0.90, 1.45)
TORSO_CENTRE_Z = 0.5 * (TORSO_Z[0] + TORSO_Z[1])
TORSO_HALF_WIDTH = 0.20  # lateral semi-axis, m
TORSO_HALF_DEPTH = 0.12
LEG_RADIUS = 0.075
LEG_OFFSET = 0.10  # lateral, each side
FOOTPRINT_RADIUS = 0.32  # for the paint order
STRIDE_M = 1.3  # one full gait cycle
_GRID_HZ = 100.0


@dataclass(frozen=True)
class PersonPart:
    solid: Solid
    leg: bool  # legs and shoes are painted before the torso (which overlaps their tops)


class Person:
    def __init__(
        self,
        keys: list[tuple[float, float, float]],
        shirt: BGR,
        trousers: BGR,
        duration_s: float,
    ) -> None:
        self.shirt = shirt
        self.trousers = trousers
        self.track = Track(keys)
        n = math.ceil((duration_s + 1.0) * _GRID_HZ) + 1
        t = np.arange(n) / _GRID_HZ
        xy = np.array([self.track(float(tt)) for tt in t])
        step = np.diff(xy, axis=0)
        dist = np.linalg.norm(step, axis=1)
        heading = np.empty(n)
        first = keys[1][1:] if len(keys) > 1 else (keys[0][1] + 1.0, keys[0][2])
        h = math.atan2(first[1] - keys[0][2], first[0] - keys[0][1])
        for i in range(n - 1):
            if dist[i] > 1e-4:
                h = math.atan2(step[i, 1], step[i, 0])
            heading[i] = h
        heading[-1] = h
        # smooth the heading over ~0.3 s so turns are not instantaneous (unwrap first)
        hu = np.unwrap(heading)
        k = int(0.3 * _GRID_HZ)
        pad = np.concatenate([np.full(k, hu[0]), hu, np.full(k, hu[-1])])
        self._heading = np.convolve(pad, np.ones(2 * k + 1) / (2 * k + 1), mode="valid")
        self._dist = np.concatenate([[0.0], np.cumsum(dist)])
        self._speed = np.concatenate([dist * _GRID_HZ, [0.0]])
        self._t = t

    def _at(self, arr: np.ndarray, t: float) -> float:
        f = min(max(t, 0.0), self._t[-1]) * _GRID_HZ
        i = min(int(f), len(arr) - 2)
        a = f - i
        return float(arr[i] * (1 - a) + arr[i + 1] * a)

    def position(self, t: float) -> tuple[float, float]:
        x, y = self.track(t)
        return float(x), float(y)

    def heading(self, t: float) -> float:
        return self._at(self._heading, t)

    def speed(self, t: float) -> float:
        return self._at(self._speed, t)

    def torso_centre(self, t: float) -> np.ndarray:
        x, y = self.position(t)
        return np.array([x, y, TORSO_CENTRE_Z])

    def parts(self, t: float) -> list[PersonPart]:
        x, y = self.position(t)
        h = self.heading(t)
        ch, sh = math.cos(h), math.sin(h)
        fwd, left = np.array([ch, sh]), np.array([-sh, ch])
        amp = 0.16 * min(1.0, self.speed(t) / 0.5)
        phase = 2 * math.pi * self._at(self._dist, t) / STRIDE_M
        swing = amp * math.sin(phase)
        c = np.array([x, y])
        out = []
        for side in (1.0, -1.0):
            p = c + left * side * LEG_OFFSET + fwd * side * swing
            out.append(
                PersonPart(cylinder(p[0], p[1], LEG_RADIUS, 0.96, self.trousers, sides=8), True)
            )
            shoe = p + fwd * 0.05
            out.append(
                PersonPart(
                    cylinder(
                        shoe[0], shoe[1], 0.13, 0.07, pal.SHOES, ry=0.06, yaw=h, sides=8, z0=0.0
                    ),
                    True,
                )
            )
        out.append(
            PersonPart(
                cylinder(
                    x,
                    y,
                    TORSO_HALF_DEPTH,
                    TORSO_Z[1] - TORSO_Z[0],
                    self.shirt,
                    ry=TORSO_HALF_WIDTH,
                    yaw=h,
                    z0=TORSO_Z[0],
                    sides=10,
                    label=LABEL_SHIRT,
                ),
                False,
            )
        )
        for side in (1.0, -1.0):
            p = c + left * side * (TORSO_HALF_WIDTH + 0.05) - fwd * side * 0.7 * swing
            out.append(
                PersonPart(cylinder(p[0], p[1], 0.042, 0.55, pal.SKIN, z0=0.86, sides=6), False)
            )
        out.append(PersonPart(cylinder(x, y, 0.05, 0.12, pal.SKIN, z0=1.44, sides=6), False))
        out.append(
            PersonPart(
                cylinder(x, y, 0.085, 0.2, pal.SKIN, ry=0.075, yaw=h, z0=1.53, sides=8), False
            )
        )
        back = c - fwd * 0.015
        out.append(
            PersonPart(
                cylinder(
                    back[0],
                    back[1],
                    0.09,
                    0.06,
                    pal.HAIR,
                    ry=0.08,
                    yaw=h,
                    z0=1.70,
                    sides=8,
                    top_scale=0.6,
                ),
                False,
            )
        )
        return out

    def leg_sections(self, t: float, z: float) -> list[np.ndarray]:
        """The legs' cross-sections at height z (what the laser sees)."""
        out = []
        for p in self.parts(t):
            if p.leg:
                s = p.solid.section(z)
                if s is not None:
                    out.append(s)
        return out

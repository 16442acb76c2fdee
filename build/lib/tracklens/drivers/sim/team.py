"""Team scenarios: several robots on one field watching the same ball, one of them occluded.

A team scenario is a list of per-robot `Scenario`s that share the ball and the obstacles; each
robot's `others` are the obstacles plus its team-mates, so the team-mates are black robots in
each other's views. Robot 1 (index 0) is the occluded one.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from .scenarios import Pose, Scenario, ScenarioInfo, Track


@dataclass(frozen=True)
class TeamScenarioInfo:
    name: str
    description: str
    duration_s: float
    max_robots: int
    occluded: tuple[float, float]  # seconds: the stretch in which robot 1 cannot see the ball


def _facing(xy: Track, ball: Callable[[float], tuple[float, float]]) -> Callable[[float], Pose]:
    """A robot at `xy(t)` turning in place to face the ball."""

    def pose(t: float) -> Pose:
        rx, ry = (float(a) for a in xy(t))
        bx, by = ball(t)
        return rx, ry, math.atan2(by - ry, bx - rx)

    return pose


def _occluded_team() -> tuple[TeamScenarioInfo, list[Callable[[float], Pose]], Callable, list]:
    ball_track = Track(
        [
            (0.0, 0.0, 0.0),
            (2.0, 0.0, 0.0),
            (4.0, 0.5, 0.6),
            (6.0, 1.2, 0.9),
            (8.0, 1.5, 0.3),
            (10.0, 1.1, -0.4),
            (11.0, 0.9, -0.5),
            (12.0, 0.9, -0.5),
        ]
    )

    def ball(t: float) -> tuple[float, float]:
        x, y = ball_track(t)
        return float(x), float(y)

    robots = [
        _facing(Track([(0.0, -3.0, -0.5), (12.0, -3.0, -0.5)]), ball),
        _facing(Track([(0.0, 0.5, -3.2), (12.0, 0.5, -3.2)]), ball),
        _facing(Track([(0.0, 3.0, 1.4), (3.0, 3.0, 1.4), (9.0, 4.0, 0.4), (12.0, 4.0, 0.4)]), ball),
        _facing(Track([(0.0, -1.5, 3.0), (12.0, -1.5, 3.0)]), ball),
    ]
    # A black robot drives into robot 1's line of sight 1.2 m ahead of it, follows the ball
    # across from 4 s to 8.5 s, and drives off to the side.
    r1 = robots[0](0.0)

    def blocking(t: float) -> tuple[float, float, float]:
        bx, by = ball(t)
        bearing = math.atan2(by - r1[1], bx - r1[0])
        return r1[0] + 1.2 * math.cos(bearing), r1[1] + 1.2 * math.sin(bearing), bearing

    def aside(t: float, side: float) -> tuple[float, float, float]:
        x, y, th = blocking(t)
        return x - 1.5 * side * math.sin(th), y + 1.5 * side * math.cos(th), th

    keys = [(0.0, *aside(0.0, 1.0)), (2.9, *aside(2.9, 1.0))]
    keys += [(t, *blocking(t)) for t in np.arange(4.0, 8.21, 0.3)]
    keys += [(9.8, *aside(9.8, -1.0)), (12.0, *aside(12.0, -1.0))]
    occluder = Track(keys)
    still = Track([(0.0, 2.0, -2.5, 0.3), (12.0, 2.0, -2.5, 0.3)])
    info = TeamScenarioInfo(
        "team",
        "A team of up to 4 robots around the ball, each turning to face it while it rolls ~2.5 m;"
        " a black robot drives into robot 1's line of sight and hides the ball from it from about"
        " 3.8 s to 8.6 s.",
        12.0,
        len(robots),
        (3.8, 8.6),
    )
    return info, robots, ball, [occluder, still]


_BUILDERS = {"team": _occluded_team}
TEAM_SCENARIOS: dict[str, TeamScenarioInfo] = {n: b()[0] for n, b in _BUILDERS.items()}
DEFAULT_TEAM_SCENARIO = "team"


def robot_names(n_robots: int) -> list[str]:
    return [f"robot{i + 1}" for i in range(n_robots)]


def build_team(name: str, n_robots: int) -> list[Scenario]:
    """One Scenario per robot (robot 1 first), sharing the ball and the obstacles."""
    if name not in _BUILDERS:
        known = ", ".join(sorted(_BUILDERS))
        raise ValueError(f"unknown team scenario {name!r} (known: {known})")
    info, robots, ball, obstacles = _BUILDERS[name]()
    if not 1 <= n_robots <= info.max_robots:
        raise ValueError(
            f"team scenario {name!r} has 1 to {info.max_robots} robots, not {n_robots}"
        )
    robots = robots[:n_robots]

    def others_of(i: int) -> Callable[[float], list[Pose]]:
        def others(t: float) -> list[Pose]:
            mates = [robot(t) for j, robot in enumerate(robots) if j != i]
            poses = [o(t) for o in obstacles]
            return [*((float(p[0]), float(p[1]), float(p[2])) for p in poses), *mates]

        return others

    return [
        Scenario(
            ScenarioInfo(f"{name}/{n}", info.description, info.duration_s),
            robot,
            ball,
            others_of(i),
        )
        for i, (n, robot) in enumerate(zip(robot_names(n_robots), robots, strict=True))
    ]

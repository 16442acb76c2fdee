"""Motion scripts for the paper's experiments: where the robot, the ball and the other robots are
at every instant (field frame), as smooth monotone (PCHIP) interpolations of key poses.

Every scenario starts with the ball still and in view (the ACD needs it), keeps a couple of
black robots and field lines in view, and holds still at its end.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
from scipy.interpolate import PchipInterpolator


@dataclass(frozen=True)
class ScenarioInfo:
    name: str
    description: str
    duration_s: float


class Track:
    """Key values (t, v1, v2, ...) interpolated with PCHIP (no overshoot, holds stay exact),
    clamped outside the keys."""

    def __init__(self, keys: Sequence[Sequence[float]]) -> None:
        k = np.asarray(keys, float)
        self.t0, self.t1 = float(k[0, 0]), float(k[-1, 0])
        self._f = PchipInterpolator(k[:, 0], k[:, 1:], axis=0)

    def __call__(self, t: float) -> np.ndarray:
        return self._f(min(max(t, self.t0), self.t1))


Pose = tuple[float, float, float]


@dataclass(frozen=True)
class Scenario:
    info: ScenarioInfo
    robot: Callable[[float], Pose]  # true robot pose (x, y, theta), field frame
    ball: Callable[[float], tuple[float, float]]  # ball centre (x, y), field frame
    others: Callable[[float], list[Pose]]  # the other (black) robots


def _static(pose: Pose) -> Callable[[float], Pose]:
    return lambda t: pose


def _rel_to_field(
    robot: Pose, track: Callable[[float], np.ndarray]
) -> Callable[[float], tuple[float, float]]:
    """A ball track given in the frame of a robot that stays at ``robot``."""
    x, y, th = robot
    c, s = math.cos(th), math.sin(th)

    def f(t: float) -> tuple[float, float]:
        bx, by = track(t)
        return x + c * bx - s * by, y + s * bx + c * by

    return f


def _poses(tracks: list[Track]) -> Callable[[float], list[Pose]]:
    return lambda t: [tuple(float(a) for a in tr(t)) for tr in tracks]  # type: ignore[misc]


def _field_pose(robot: Pose, rel: tuple[float, float, float]) -> tuple[float, float, float]:
    x, y, th = robot
    c, s = math.cos(th), math.sin(th)
    return x + c * rel[0] - s * rel[1], y + s * rel[0] + c * rel[1], th + rel[2]


def exp1() -> Scenario:
    robot: Pose = (-5.0, 0.5, 0.0)
    ball = Track(
        [
            (0.0, 2.0, 0.0),
            (2.0, 2.0, 0.0),
            (4.0, 3.2, 1.0),
            (6.0, 4.3, 0.9),
            (7.0, 4.5, 0.5),
            (8.0, 4.5, 0.05),
            (9.0, 4.5, -0.4),
            (11.0, 3.0, -1.4),
            (13.0, 1.5, -0.4),
            (14.5, 2.2, 0.5),
            (15.0, 2.2, 0.5),
        ]
    )
    # A black robot crossing between the camera and the ball (left to right as seen: +y), at
    # 2.4 m, passing the line of sight at about t = 8 s; fully hiding the ball for ~0.6 s.
    crossing = [
        (t, *_field_pose(robot, (2.4, 0.03 + 0.4 * (t - 8.0), math.pi / 2)))
        for t in (2.0, 4.0, 6.0, 8.0, 10.0, 12.0, 14.0)
    ]
    crossing = [(0.0, *crossing[0][1:]), *crossing, (15.0, *crossing[-1][1:])]
    still = _field_pose(robot, (6.0, 2.6, 0.5))
    drift0, drift1 = _field_pose(robot, (7.5, -2.2, -0.3)), _field_pose(robot, (7.0, -1.6, 0.2))
    others = [
        Track(crossing),
        Track([(0.0, *still), (15.0, *still)]),
        Track([(0.0, *drift0), (15.0, *drift1)]),
    ]
    info = ScenarioInfo(
        "exp1",
        "Experiment 1: the robot stands still; the ball is moved around 1.5-4.5 m in front of it "
        "(up to 1.1 m/s); at ~7.7 s a black robot crossing at 2.4 m hides it fully for ~0.6 s.",
        15.0,
    )
    return Scenario(info, _static(robot), _rel_to_field(robot, ball), _poses(others))


def exp2() -> Scenario:
    th0 = 0.3
    x0, y0 = -3.0, -1.5
    heading = Track([(0.0, th0), (2.0, th0), (13.0, th0 + 2 * math.pi), (16.0, th0 + 2 * math.pi)])
    ball_xy = _field_pose((x0, y0, th0), (2.2, 0.0, 0.0))[:2]
    others = [
        Track([(0.0, 0.5, 1.0, 0.3), (16.0, 1.5, 2.0, 0.8)]),
        Track([(0.0, -5.5, 1.5, 1.0), (16.0, -5.5, 1.5, 1.0)]),
        Track([(0.0, -4.0, -4.5, 0.2), (16.0, -4.0, -4.5, 0.2)]),
        Track([(0.0, -1.0, -4.0, 2.0), (16.0, -1.0, -4.0, 2.0)]),
    ]
    info = ScenarioInfo(
        "exp2",
        "Experiment 2: the ball lies still 2.2 m ahead; after 2 s the robot turns a full circle "
        "in place (peak ~0.9 rad/s), so the ball leaves the view and comes back.",
        16.0,
    )
    return Scenario(
        info,
        lambda t: (x0, y0, float(heading(t)[0])),
        lambda t: ball_xy,
        _poses(others),
    )


def exp3() -> Scenario:
    robot_xy = Track(
        [
            (0.0, -6.0, -2.0),
            (2.0, -6.0, -2.0),
            (6.0, -4.0, -1.0),
            (10.0, -2.5, 1.0),
            (14.0, -1.0, 0.5),
            (18.0, -0.5, -1.0),
        ]
    )
    ball = Track(
        [
            (0.0, -3.5, -1.5),
            (2.0, -3.5, -1.5),
            (5.0, -2.0, -0.5),
            (9.0, 0.5, 1.5),
            (12.0, 1.5, 2.0),
            (15.0, 1.5, 0.0),
            (18.0, 2.0, -1.0),
        ]
    )
    wobble = Track([(0.0, 0.0), (2.0, 0.0), (5.0, 0.25), (9.0, -0.25), (13.0, 0.2), (18.0, 0.0)])

    def robot(t: float) -> Pose:
        rx, ry = robot_xy(t)
        bx, by = ball(t)
        return float(rx), float(ry), math.atan2(by - ry, bx - rx) + float(wobble(t)[0])

    others = [
        Track([(0.0, 3.5, 0.8, 2.5), (18.0, 3.5, 0.8, 2.5)]),
        Track([(0.0, 0.5, -2.5, 0.4), (9.0, 1.5, -3.0, 0.0), (18.0, 3.0, -2.5, -0.4)]),
        Track([(0.0, -1.0, 3.2, -1.0), (18.0, -1.0, 3.2, -1.0)]),
    ]
    info = ScenarioInfo(
        "exp3",
        "Experiment 3: the robot drives ~8 m (forward and sideways, up to 0.8 m/s) turning to keep "
        "the ball in view (heading swings ~35 degrees) while the ball rolls ~9 m (up to 0.9 m/s) "
        "at 2.2-3.6 m from it.",
        18.0,
    )
    return Scenario(info, robot, lambda t: (float(ball(t)[0]), float(ball(t)[1])), _poses(others))


class KickedBall:
    """A ball on the ground that only kicks and stops move (exact, piecewise quadratic).

    ``events`` are (t, vx, vy): at t the ball's velocity becomes (vx, vy), instantly (a kick, or a
    stop with (0, 0)); in between it rolls straight, slowed by rolling friction at ``friction``
    m/s^2 until it comes to rest. Still at ``start`` before the first event.
    """

    def __init__(
        self,
        start: tuple[float, float],
        events: Sequence[tuple[float, float, float]],
        friction: float,
    ) -> None:
        self.friction = friction
        self._events: list[tuple[float, np.ndarray, np.ndarray]] = []  # (t, position, velocity)
        p, t_prev, v_prev = np.asarray(start, float), -math.inf, np.zeros(2)
        for t, vx, vy in events:
            if self._events:
                p = self._roll(p, v_prev, t - t_prev)
            v_prev, t_prev = np.array([vx, vy], float), t
            self._events.append((t, p, v_prev))
        self._start = np.asarray(start, float)

    def _roll(self, p: np.ndarray, v: np.ndarray, dt: float) -> np.ndarray:
        speed = float(np.hypot(*v))
        if speed == 0.0:
            return p
        moving = min(dt, speed / self.friction)
        return p + v / speed * (speed * moving - 0.5 * self.friction * moving**2)

    def __call__(self, t: float) -> np.ndarray:
        current = None
        for event in self._events:
            if event[0] > t:
                break
            current = event
        if current is None:
            return self._start
        t0, p, v = current
        return self._roll(p, v, t - t0)


def kicks() -> Scenario:
    robot: Pose = (-5.0, 0.5, 0.0)
    # Robot frame: forward x, left y. Kicks change speed and direction at once, stops are the
    # ball trapped dead; in view throughout, 2.5-4.3 m away, up to 2.3 m/s. The events fall
    # between camera frames, so each frame's truth velocity is one segment's.
    ball = KickedBall(
        (2.5, 0.0),
        [
            (2.02, 1.2, 1.0),  # kicked forward-left
            (3.52, -0.4, -2.2),  # deflected to the right
            (4.72, 0.0, 0.0),  # trapped
            (6.52, -1.0, 1.2),  # passed back to the left
            (7.72, 0.0, 0.0),  # trapped
            (9.22, 1.6, -0.6),  # a hard kick away
            (10.52, -1.8, -1.2),  # rebound
            (11.62, 0.6, 1.1),  # deflected; then rolls to rest
        ],
        friction=0.4,
    )
    still = [_field_pose(robot, (6.0, 2.6, 0.5)), _field_pose(robot, (7.0, -2.2, -0.3))]
    info = ScenarioInfo(
        "kicks",
        "Kicks and stops: the robot stands still; the ball, 2.5-4.3 m from it, is kicked 6 "
        "times (sudden changes of speed and direction, up to 2.3 m/s), trapped dead twice, and "
        "rolls with friction in between.",
        15.0,
    )
    return Scenario(info, _static(robot), _rel_to_field(robot, ball), lambda t: still)


def range_run() -> Scenario:
    robot: Pose = (-8.5, 0.0, 0.0)
    ball = Track(
        [
            (0.0, 0.5, 0.0),
            (1.5, 0.5, 0.0),
            (3.0, 1.0, 0.0),
            (17.5, 8.5, 0.0),
            (19.0, 9.0, 0.0),
            (20.0, 9.0, 0.0),
        ]
    )
    others = [
        Track([(0.0, -5.0, 2.2, 0.4), (20.0, -5.0, 2.2, 0.4)]),
        Track([(0.0, -3.0, -2.5, -0.2), (20.0, -3.0, -2.5, -0.2)]),
        Track([(0.0, -1.0, 1.6, 1.2), (20.0, -1.0, 1.6, 1.2)]),
    ]
    info = ScenarioInfo(
        "range",
        "Table I range run: the robot stands still; the ball rolls straight away from 0.5 m to "
        "9 m (~0.5 m/s, over the penalty-area, penalty-mark, centre-circle and halfway lines).",
        20.0,
    )
    return Scenario(info, _static(robot), _rel_to_field(robot, ball), _poses(others))


_BUILDERS: dict[str, Callable[[], Scenario]] = {
    "exp1": exp1,
    "exp2": exp2,
    "exp3": exp3,
    "range": range_run,
    "kicks": kicks,
}
SCENARIOS: dict[str, ScenarioInfo] = {name: b().info for name, b in _BUILDERS.items()}
DEFAULT_SCENARIO = "exp1"


def build(name: str) -> Scenario:
    try:
        return _BUILDERS[name]()
    except KeyError:
        known = ", ".join(sorted(_BUILDERS))
        raise ValueError(f"unknown scenario {name!r} (known: {known})") from None

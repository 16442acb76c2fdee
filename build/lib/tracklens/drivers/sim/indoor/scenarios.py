"""The follower's scenarios (paper 2, section 5): where the person walks, what they wear, and the
furniture and cones around them. The robot's start pose is scripted; its motion is not."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from . import colours as pal
from .colours import BGR, hsi
from .info import FollowScenarioInfo, TargetColour
from .lighting import NOMINAL_FACTOR
from .solids import Solid, box, cylinder

Pose = tuple[float, float, float]
LAB_START: Pose = (2.0, 0.0, 0.0)


@dataclass(frozen=True)
class FollowScenario:
    info: FollowScenarioInfo
    robot_start: Pose
    person_keys: tuple[tuple[float, float, float], ...]  # (t, x, y) world
    shirt: BGR
    trousers: BGR
    furniture: tuple[Solid, ...]  # everything solid but the walls (cones included)


def target_colour(bgr: BGR) -> TargetColour:
    h, i = hsi(tuple(c * NOMINAL_FACTOR for c in bgr))
    return TargetColour(round(float(h), 1), round(float(i), 1))


def cone(x: float, y: float) -> list[Solid]:
    """A 0.7 m traffic cone on a square base, with a white reflective band."""
    base = box(x, y, 0.36, 0.36, 0.03, pal.CONE_BASE)
    r0, r1, h = 0.16, 0.035, 0.67

    def seg(z0: float, z1: float, bgr: BGR) -> Solid:
        ra = r0 + (r1 - r0) * (z0 - 0.03) / h
        rb = r0 + (r1 - r0) * (z1 - 0.03) / h
        return cylinder(x, y, ra, z1 - z0, bgr, z0=z0, sides=12, top_scale=rb / ra)

    return [
        base,
        seg(0.03, 0.36, pal.CONE),
        seg(0.36, 0.46, pal.CONE_BAND),
        seg(0.46, 0.70, pal.CONE),
    ]


def lab_furniture() -> list[Solid]:
    """Along the lab's walls, clear of the scenarios' paths."""
    return [
        box(3.0, 4.45, 1.6, 0.8, 0.75, pal.WOOD),
        box(5.2, 4.45, 1.6, 0.8, 0.75, pal.WHITE_DESK),
        box(9.5, 4.7, 1.0, 0.5, 1.9, pal.GREY_METAL),
        box(12.2, 4.5, 1.2, 0.7, 1.1, pal.GREEN),
        box(15.65, 3.4, 0.6, 1.2, 1.5, pal.TEAL),
        box(15.65, -3.6, 0.6, 1.6, 1.0, pal.GREY_METAL),
        cylinder(13.2, -4.55, 0.22, 0.7, pal.YELLOW),
        box(10.8, -4.45, 0.8, 0.8, 0.8, pal.GREEN),
        box(6.5, -4.5, 2.0, 0.8, 0.8, pal.DARK),
        box(0.5, -4.4, 0.6, 0.6, 0.5, pal.CARDBOARD),
        box(0.5, -4.4, 0.5, 0.5, 0.4, pal.CARDBOARD, z0=0.5, yaw=0.3),
        box(0.4, 3.5, 0.5, 1.4, 1.8, pal.GREY_METAL),
    ]


def _scenario(
    name: str,
    description: str,
    duration: float,
    keys: list[tuple[float, float, float]],
    *,
    shirt: BGR = pal.RED_SHIRT,
    trousers: BGR = pal.BLUE_JEANS,
    furniture: list[Solid] | None = None,
    start: Pose = LAB_START,
    known: bool = True,
    failing: tuple[str, float] | None = None,
) -> FollowScenario:
    info = FollowScenarioInfo(
        name,
        description,
        duration,
        target_colour(shirt),
        known,
        failing[0] if failing else None,
        failing[1] if failing else None,
    )
    return FollowScenario(
        info,
        start,
        tuple(keys),
        shirt,
        trousers,
        tuple(lab_furniture() if furniture is None else furniture),
    )


LAB_WALK = [
    (0.0, 5.0, 0.0),
    (1.0, 5.0, 0.0),
    (6.0, 7.5, 0.6),
    (11.0, 10.5, 1.8),
    (16.0, 13.0, 0.6),
    (20.0, 13.5, -1.5),
    (25.0, 12.0, -3.0),
]


def known_colour() -> FollowScenario:
    return _scenario(
        "known_colour",
        "Open lab, furniture along the walls. A person in a red shirt and blue jeans stands "
        "2.5 m ahead for 1 s, then walks an S about 12 m (0.4-0.7 m/s), ends 10 m ahead and 3 m "
        "to the right, still from 25 s.",
        30.0,
        LAB_WALK,
    )


def unknown_colour() -> FollowScenario:
    return _scenario(
        "unknown_colour",
        "As known_colour, but the colour is not given: the person (red shirt, blue jeans) stands "
        "still 2.5 m ahead for 1.5 s, then walks ~9 m (0.5-0.7 m/s); the first mover is the "
        "target.",
        20.0,
        [(0.0, 5.0, 0.3), (1.5, 5.0, 0.3), (6.5, 7.5, -0.5), (11.0, 10.0, 1.2), (16.0, 12.5, 0.0)],
        known=False,
    )


def blue_blue() -> FollowScenario:
    return _scenario(
        "blue_blue",
        "Figure 8: blue shirt over blue jeans (same hue, the shirt ~40 brighter in I). The person "
        "walks a wide S across the lab, ~9 m at 0.4-0.8 m/s.",
        22.0,
        [(0.0, 5.0, 0.0), (1.0, 5.0, 0.0), (6.0, 6.5, -1.3), (12.0, 9.0, 1.3), (18.0, 11.5, 0.0)],
        shirt=pal.BLUE_SHIRT,
    )


RED_CONES = ((6.5, 1.9), (7.5, -2.0), (9.5, 2.3), (11.0, -1.7), (13.7, 1.6), (14.8, -1.2))


def red_cones() -> FollowScenario:
    furniture = lab_furniture()
    for x, y in RED_CONES:
        furniture += cone(x, y)
    return _scenario(
        "red_cones",
        "Figure 9: red shirt among six red-orange traffic cones (0.7 m) in view, 1.6-2.3 m either "
        "side of the person's path; the person walks ~8.5 m straight-ish ahead (0.5-0.7 m/s).",
        22.0,
        [(0.0, 5.0, 0.0), (1.0, 5.0, 0.0), (6.0, 7.5, 0.3), (11.0, 10.5, -0.2), (16.0, 12.8, 0.3)],
        furniture=furniture,
    )


def corridor_turn() -> FollowScenario:
    return _scenario(
        "corridor_turn",
        "Figure 10: the robot starts in the 2.4 m corridor; the person walks 8 m east "
        "(~0.7 m/s), turns left round the corner (x 28.8) and walks 10 m north; the corner's "
        "inner wall hides them from a robot that lags behind.",
        32.0,
        [
            (0.0, 20.5, 0.0),
            (1.0, 20.5, 0.0),
            (12.5, 27.8, 0.0),
            (14.5, 28.8, 1.0),
            (18.0, 28.8, 3.5),
            (24.0, 28.8, 7.5),
            (30.0, 28.8, 11.0),
        ],
        furniture=[
            cylinder(29.5, 13.4, 0.22, 0.7, pal.YELLOW),
            box(16.5, -0.95, 0.5, 0.4, 0.9, pal.GREY_METAL),
        ],
        start=(17.5, 0.0, 0.0),
    )


OBSTACLE_A = (8.6, 0.05, 2.0, 1.7)  # cx, cy, sx, sy: a desk block, the person goes round north
OBSTACLE_B = (12.6, -0.1, 0.9, 1.2)  # a stack of boxes, the person goes round south
OBSTACLE_N = (8.6, 3.55, 1.8, 0.6)  # a cabinet north of A: the gap A-N is 2.15 m


def obstacles() -> FollowScenario:
    furniture = [f for f in lab_furniture() if abs(f.centre[0] - 9.5) > 0.6 or f.centre[1] < 4]
    furniture += [
        box(*OBSTACLE_A, 0.75, pal.WHITE_DESK),
        box(*OBSTACLE_B, 1.0, pal.CARDBOARD),
        box(*OBSTACLE_N, 1.9, pal.GREY_METAL),
    ]
    return _scenario(
        "obstacles",
        "Figures 11-12: a 2.0 x 1.7 m desk block (x 7.6-9.6, y -0.8-0.9) and a box stack "
        "(x 12.2-13.1, y -0.7-0.5) stand between the robot's and the person's paths. The person "
        "(red shirt) walks round the desk's north side (y 1.35, 0.2 m from its edge; a 2.35 m "
        "gap to a cabinet) and the stack's south side (y -1.25), ~12 m at 0.5-0.7 m/s; "
        "steering straight at them cuts the corners into the furniture.",
        30.0,
        [
            (0.0, 5.0, 0.0),
            (1.5, 5.0, 0.0),
            (4.6, 6.4, 0.0),
            (7.2, 7.3, 1.35),
            (11.8, 9.9, 1.35),
            (14.0, 10.4, 0.0),
            (17.4, 11.4, -1.25),
            (21.4, 14.0, -1.25),
        ],
        furniture=furniture,
    )


def camera_failure() -> FollowScenario:
    return _scenario(
        "camera_failure",
        "As known_colour (red shirt, the same S walk); the right camera fails at 8 s: no more "
        "frames from it, and its PanTiltState reports ok = False.",
        25.0,
        LAB_WALK,
        failing=("right", 8.0),
    )


BUILDERS: dict[str, Callable[[], FollowScenario]] = {
    "known_colour": known_colour,
    "unknown_colour": unknown_colour,
    "blue_blue": blue_blue,
    "red_cones": red_cones,
    "corridor_turn": corridor_turn,
    "obstacles": obstacles,
    "camera_failure": camera_failure,
}
FOLLOW_SCENARIOS: dict[str, FollowScenarioInfo] = {n: b().info for n, b in BUILDERS.items()}
DEFAULT_FOLLOW_SCENARIO = "known_colour"


def build(name: str) -> FollowScenario:
    try:
        return BUILDERS[name]()
    except KeyError:
        known = ", ".join(BUILDERS)
        raise ValueError(f"unknown follow scenario {name!r} (known: {known})") from None

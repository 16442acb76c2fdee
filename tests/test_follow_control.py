"""Pan/tilt (14 regions, shared tilt, failover), laser rules, steering, triangulation."""

from __future__ import annotations

import math

import numpy as np
import pytest
from tracklens.pipelines.follow.laser import (
    STRAIGHT,
    TURN_LEFT,
    TURN_RIGHT,
    Avoider,
    LaserConfig,
    LaserReading,
    SectorSplitter,
)
from tracklens.pipelines.follow.pantilt import (
    Limits,
    PanTiltConfig,
    failover_pan,
    forced_pan_at_range,
    grid_region,
    pan_command,
    region_step,
    shared_tilt_command,
)
from tracklens.pipelines.follow.result import LaserSectors
from tracklens.pipelines.follow.steering import SteeringConfig, steer
from tracklens.pipelines.follow.triangulation import centroid_azimuth, triangulate

W, H = 320, 240
PT = PanTiltConfig()
LIM = Limits(math.radians(-100), math.radians(100), math.radians(-25), math.radians(25))
D = math.radians

# --- pan/tilt -------------------------------------------------------------------------------

# Centres of the cells: columns at 32, 96, 160, 224, 288; rows at 40, 120, 200.
CELLS = {
    0: (160, 120, 0.0, 0.0),
    1: (96, 40, 7.0, 5.4),
    2: (160, 40, 0.0, 5.4),
    3: (224, 40, -7.0, 5.4),
    4: (224, 120, -7.0, 0.0),
    5: (224, 200, -7.0, -5.4),
    6: (160, 200, 0.0, -5.4),
    7: (96, 200, 7.0, -5.4),
    8: (96, 120, 7.0, 0.0),
    9: (32, 40, 12.0, 5.4),
    10: (32, 120, 12.0, 0.0),
    11: (32, 200, 12.0, -5.4),
    12: (288, 40, -12.0, 5.4),
    13: (288, 120, -12.0, 0.0),
    14: (288, 200, -12.0, -5.4),
}


@pytest.mark.parametrize("region", sorted(CELLS))
def test_each_region_gives_its_step(region):
    u, v, pan_deg, tilt_deg = CELLS[region]
    assert grid_region(u, v, W, H) == region
    pan, tilt = region_step(region, PT)
    assert pan == pytest.approx(D(pan_deg))
    assert tilt == pytest.approx(D(tilt_deg))
    assert pan_command(D(10), D(10), region, LIM, PT) == pytest.approx(D(10 + pan_deg))


def test_region_boundaries():
    # outer columns 64 px, inner columns 64 px, rows 80 px; a boundary goes to the inner side
    assert grid_region(63.9, 120, W, H) == 10
    assert grid_region(64.0, 120, W, H) == 8
    assert grid_region(127.9, 120, W, H) == 8
    assert grid_region(128.0, 120, W, H) == 0
    assert grid_region(192.0, 120, W, H) == 0
    assert grid_region(192.1, 120, W, H) == 4
    assert grid_region(160, 79.9, W, H) == 2
    assert grid_region(160, 80.0, W, H) == 0
    assert grid_region(160, 160.1, W, H) == 6


def test_dead_zone_holds_and_limits_clip():
    assert pan_command(D(3), D(3.2), 0, LIM, PT) == pytest.approx(D(3.2))
    assert pan_command(D(95), D(95), 10, LIM, PT) == pytest.approx(D(100))
    assert pan_command(D(-95), D(-95), 13, LIM, PT) == pytest.approx(D(-100))


def test_no_new_step_while_slewing():
    # commanded 17, still at 12: keep 17, do not pile another 7 on top
    assert pan_command(D(12), D(17), 8, LIM, PT) == pytest.approx(D(17))


def test_shared_tilt():
    lims = [LIM, Limits(LIM.pan_min, LIM.pan_max, D(-20), D(20))]
    # both centroids in the top row: both cameras one step up from their common tilt
    assert shared_tilt_command([D(2), D(2)], D(2), [40, 50], H, lims, PT) == pytest.approx(D(7.4))
    # one camera sees the target low, the other does not see it: down
    assert shared_tilt_command([0.0, 0.0], 0.0, [200], H, lims, PT) == pytest.approx(D(-5.4))
    # the tighter camera's limit binds both
    assert shared_tilt_command([D(18), D(18)], D(18), [10], H, lims, PT) == pytest.approx(D(20))
    # middle row: hold
    assert shared_tilt_command([D(4), D(4)], D(4), [120], H, lims, PT) == pytest.approx(D(4))


def test_failover_mirror_when_ahead_same_when_to_a_side():
    pan, mode = failover_pan(D(8.3), LIM, PT)  # target ahead at 1.2 m, right camera sees it
    assert mode == "mirror" and pan == pytest.approx(D(-8.3))
    pan, mode = failover_pan(D(40), LIM, PT)  # off to the left
    assert mode == "same" and pan == pytest.approx(D(40))
    pan, mode = failover_pan(D(-40), LIM, PT)
    assert mode == "same" and pan == pytest.approx(D(-40))


def test_forced_pan_at_range_points_at_the_target():
    target = (1.2, 0.2)
    right, left = (0.0, -0.175), (0.0, 0.175)
    az_right = math.atan2(target[1] - right[1], target[0] - right[0])
    r = math.dist(right, target)
    pan = forced_pan_at_range(az_right, right, left, r, LIM)
    assert pan == pytest.approx(math.atan2(target[1] - left[1], target[0] - left[0]))


# --- laser ----------------------------------------------------------------------------------


def scan(points: dict[float, float], fill=np.inf) -> LaserReading:
    """A 181-beam, 1-degree scan from -90 to 90 degrees, clear except the given beams."""
    ranges = np.full(181, fill)
    for deg, r in points.items():
        ranges[round(deg) + 90] = r
    return LaserReading(0, D(-90), D(1), ranges, 30.0)


SPLIT = SectorSplitter(LaserConfig())


def sectors_of(points, fill=np.inf) -> LaserSectors:
    return SPLIT.sectors(scan(points, fill))


def body_gap(deg: float, r: float) -> float:
    """How far a return at (deg, r) lies from the robot's outline: the rectangle from the laser
    back 0.55 m, 0.20 m either side of the centre line."""
    x, y = r * math.cos(D(deg)), r * math.sin(D(deg))
    dx = max(x, -0.55 - x, 0.0)
    dy = max(abs(y) - 0.20, 0.0)
    return math.hypot(dx, dy)


def at(deg: float, gap: float) -> dict[float, float]:
    """The beam at deg with the range that puts its return `gap` metres from the outline."""
    lo, hi = 0.0, 30.0
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if body_gap(deg, mid) < gap else (lo, mid)
    return {deg: 0.5 * (lo + hi)}


def test_sector_minima_are_clearances_from_the_outline_and_ignore_invalid():
    s = sectors_of({0: 2.0, 10: np.nan, 20: 0.0, 45: 1.5, 60: -1.0, -60: 0.9, -45: 30.0})
    assert s.front_m == pytest.approx(2.0)  # straight ahead the outline starts at the laser
    assert s.left_m == pytest.approx(body_gap(45, 1.5))
    assert s.right_m == pytest.approx(body_gap(-60, 0.9))  # 30.0 is range_max: no echo
    assert s.right_m < 0.9 - 0.15  # a side return is nearer the robot's side than the laser
    assert s.left_lateral_m == pytest.approx(1.5 * math.sin(D(45)))
    assert s.right_lateral_m == pytest.approx(0.9 * math.sin(D(60)))
    empty = sectors_of({}, fill=np.nan)
    assert math.isinf(empty.front_m) and math.isinf(empty.left_lateral_m)


# Standing still the rules fire at the safety distance, 0.40 m from the body.


def test_rule_1_obstacle_right_turns_left_until_clear():
    av = Avoider(LaserConfig())
    a = av.step(sectors_of(at(-60, 0.3)))
    assert (a.rule, a.turn, a.fired) == (1, TURN_LEFT, True)
    a = av.step(sectors_of(at(-70, 0.38)))
    assert (a.rule, a.fired) == (1, False)
    assert av.step(sectors_of(at(-80, 0.45))).rule is None


def test_rule_2_obstacle_left_turns_right():
    av = Avoider(LaserConfig())
    a = av.step(sectors_of(at(50, 0.35)))
    assert (a.rule, a.turn) == (2, TURN_RIGHT)
    assert av.step(sectors_of(at(50, 0.45))).rule is None


def test_rule_3_gap_wide_enough_straight_else_right():
    av = Avoider(LaserConfig())
    # posts at 88 and -88 degrees, 0.3 m: 0.1 m from each side, projections 0.3 > 0.2: straight
    a = av.step(sectors_of({88: 0.3, -88: 0.3}))
    assert (a.rule, a.turn) == (3, STRAIGHT)
    av = Avoider(LaserConfig())
    # at 35 degrees, 0.3 m: projection 0.17 < 0.2: turn right until left is clear
    a = av.step(sectors_of({35: 0.3, -80: 0.3}))
    assert (a.rule, a.turn) == (3, TURN_RIGHT)
    assert av.step(sectors_of({**at(30, 0.38), -80: 0.3})).rule == 3  # left still too close
    # left now clear: rule 3 is done; the right obstacle alone is rule 1's
    a = av.step(sectors_of({-80: 0.3}))
    assert (a.rule, a.turn, a.fired) == (1, TURN_LEFT, True)
    assert av.step(sectors_of(at(-80, 0.45))).rule is None


def test_rules_fire_earlier_the_faster_the_robot_drives():
    """At 0.6 m/s a rule fires 0.3 m (0.5 s of travel) before the safety distance."""
    assert Avoider(LaserConfig()).step(sectors_of(at(-60, 0.6)), speed=0.0).rule is None
    assert Avoider(LaserConfig()).step(sectors_of(at(-60, 0.6)), speed=0.6).rule == 1
    assert Avoider(LaserConfig()).step(sectors_of(at(-60, 0.75)), speed=0.6).rule is None


def test_rule_4_front_obstacle_turns_right_until_front_and_left_clear():
    av = Avoider(LaserConfig())
    a = av.step(sectors_of({0: 0.3}))
    assert (a.rule, a.turn, a.fired) == (4, TURN_RIGHT, True)
    assert av.step(sectors_of(at(35, 0.35))).rule == 4  # moved into the left sector: keep turning
    assert av.step(sectors_of(at(70, 0.6))).rule is None


def test_front_has_priority():
    av = Avoider(LaserConfig())
    assert av.step(sectors_of({0: 0.3, 60: 0.3, -60: 0.3})).rule == 4


# --- steering and triangulation --------------------------------------------------------------

SC = SteeringConfig()


def test_steering_mapping():
    V = SC.max_linear
    assert steer(0.0, None, SC) == (pytest.approx(V), pytest.approx(0.0))
    v, w = steer(D(30), None, SC)
    assert v == pytest.approx(V * math.cos(D(30)))
    assert w == pytest.approx(v * math.tan(D(30)) / SC.look_ahead_m)  # |y| = |x| tan(phi), / L
    v, w = steer(D(-30), None, SC)
    assert w < 0
    v, w = steer(D(90), None, SC)
    assert v == pytest.approx(0.0, abs=1e-9)
    assert w == pytest.approx(min(V / SC.look_ahead_m, SC.max_angular))
    assert steer(D(80), None, SC)[1] <= SC.max_angular


def test_following_distance():
    assert steer(0.0, 2.0, SC)[0] == pytest.approx(SC.max_linear)
    assert steer(0.0, 1.0, SC)[0] == pytest.approx(SC.max_linear / 2)  # half way 1.2 -> 0.8 m
    assert steer(0.0, 0.8, SC)[0] == 0.0
    turn = SC.max_linear * math.sin(D(20)) / SC.look_ahead_m
    assert steer(D(20), 0.7, SC) == (0.0, pytest.approx(turn))


@pytest.mark.parametrize("target", [(1.2, 0.0), (2.0, 0.5), (0.9, -0.4), (4.0, 1.0)])
def test_triangulation_exact_and_from_pixels(target):
    left, right = (0.0, 0.175), (0.0, -0.175)
    az = [math.atan2(target[1] - c[1], target[0] - c[0]) for c in (left, right)]
    fix = triangulate(left, az[0], right, az[1])
    assert fix.x == pytest.approx(target[0]) and fix.y == pytest.approx(target[1])
    # via a camera panned 5 degrees off the target, the centroid at the pixel it lands on
    fx, cx, cy = 277.0, 160.0, 120.0
    azs = []
    for a in az:
        pan = a + D(5)
        u = cx - fx * math.tan(a - pan)
        u = round(u * 2) / 2  # half-pixel centroid
        azs.append(centroid_azimuth(pan, 0.0, u, cy, fx, fx, cx, cy))
    fix = triangulate(left, azs[0], right, azs[1])
    assert fix.distance_m == pytest.approx(math.hypot(*target), rel=0.02)


def test_centroid_azimuth_with_tilt():
    # a camera tilted up 20 degrees: a point at azimuth 10 degrees, elevation 20 degrees lands on
    # the image row cy; at elevation 30 degrees above row cy; both give the same azimuth.
    fx = fy = 300.0
    for elev in (20.0, 30.0, 5.0):
        d = np.array(
            [
                math.cos(D(elev)) * math.cos(D(10)),
                math.cos(D(elev)) * math.sin(D(10)),
                math.sin(D(elev)),
            ]
        )
        # into the camera: pan 0, tilt 20 (rotate about y of the robot by -tilt)
        t = D(20)
        fwd = d[0] * math.cos(t) + d[2] * math.sin(t)
        up = -d[0] * math.sin(t) + d[2] * math.cos(t)
        u = 160 - fx * d[1] / fwd
        v = 120 - fy * up / fwd
        assert centroid_azimuth(0.0, t, u, v, fx, fy, 160, 120) == pytest.approx(D(10))


def test_triangulation_rejects_diverging_rays():
    left, right = (0.0, 0.175), (0.0, -0.175)
    assert triangulate(left, D(10), right, D(-10)) is None  # rays diverge
    assert triangulate(left, 0.0, right, 0.0) is None  # parallel
    assert triangulate(left, D(170), right, D(-170)) is None  # behind


def test_the_targets_own_legs_are_not_an_obstacle():
    """Returns within 0.5 m of the triangulated target are the target, not rule 4's obstacle."""
    legs = {-2: 0.5, 2: 0.5}  # two returns 0.5 m ahead of the laser
    assert sectors_of(legs).front_m == pytest.approx(0.5, abs=0.01)
    target = (LaserConfig().x_m + 0.55, 0.0)  # robot frame: the laser is 0.2 m ahead
    masked = SPLIT.sectors(scan(legs), target_xy=target)
    assert math.isinf(masked.front_m)
    elsewhere = SPLIT.sectors(scan({**legs, 60: 0.6}), target_xy=target)
    assert elsewhere.left_m == pytest.approx(body_gap(60, 0.6))


def test_the_nearest_return_along_one_cameras_ray():
    """With one camera left the target is the nearest laser return along its ray."""
    cam = (0.0, -0.175)  # the right camera, robot frame
    legs_at = (2.0, -0.175)  # straight ahead of it, 2 m
    deg = math.degrees(math.atan2(legs_at[1], legs_at[0] - LaserConfig().x_m))
    r = math.hypot(legs_at[0] - LaserConfig().x_m, legs_at[1])
    reading = scan({round(deg): r, 40: 1.0})  # and a wall post off the ray
    x, y = SPLIT.nearest_on_ray(reading, cam, 0.0)
    assert math.hypot(x - legs_at[0], y - legs_at[1]) < 0.05
    assert SPLIT.nearest_on_ray(scan({40: 1.0}), cam, 0.0) is None

"""The indoor follower simulator (paper 2): determinism, message order and rates, the base's
kinematics and limits, the pan/tilt heads, the truth mask against an independent projection,
the laser, clearance and collisions, camera failure, the scenarios' set-up."""

from __future__ import annotations

import math

import numpy as np
import pytest
from tracklens.drivers.messages import (
    CameraFrame,
    LaserScan,
    Odometry,
    PanTiltCommand,
    PanTiltState,
    VelocityCommand,
)
from tracklens.drivers.sim.indoor import (
    DEFAULT_FOLLOW_SCENARIO,
    FOLLOW_SCENARIOS,
    FollowSimulator,
    FollowTruth,
)
from tracklens.drivers.sim.indoor.clearance import Obstacles, clearance
from tracklens.drivers.sim.indoor.laser import scan
from tracklens.drivers.sim.indoor.person import TORSO_CENTRE_Z
from tracklens.drivers.sim.indoor.solids import box


def _stamp(msg) -> int:
    return msg.stamp_ns


# -- API, determinism, order -------------------------------------------------------------


def test_scenarios_and_unknown_name() -> None:
    assert DEFAULT_FOLLOW_SCENARIO == "known_colour"
    expected = {"known_colour", "unknown_colour", "blue_blue", "red_cones", "corridor_turn",
                "obstacles", "camera_failure"}  # fmt: skip
    assert set(FOLLOW_SCENARIOS) == expected
    for name, info in FOLLOW_SCENARIOS.items():
        assert info.name == name and info.description
        assert 10.0 <= info.duration_s <= 40.0
        assert info.known_colour == (name != "unknown_colour")
    assert FOLLOW_SCENARIOS["camera_failure"].failing_camera == "right"
    with pytest.raises(ValueError, match=r"'nope'.*known_colour.*camera_failure"):
        FollowSimulator("nope")


@pytest.mark.slow
def test_deterministic_for_a_seed() -> None:
    def run(seed: int) -> list:
        return list(FollowSimulator("red_cones", seed=seed).stream(0.4))

    a, b, c = run(3), run(3), run(4)
    assert [type(m) for m in a] == [type(m) for m in b]
    for x, y in zip(a, b, strict=True):
        if isinstance(x, CameraFrame):
            assert np.array_equal(x.image, y.image)
        elif isinstance(x, LaserScan):
            assert np.array_equal(x.ranges, y.ranges)
        elif isinstance(x, Odometry):
            assert x == y
    frames_a = [m.image for m in a if isinstance(m, CameraFrame)]
    frames_c = [m.image for m in c if isinstance(m, CameraFrame)]
    assert any(not np.array_equal(p, q) for p, q in zip(frames_a, frames_c, strict=True))


@pytest.mark.slow
def test_message_order_and_rates() -> None:
    msgs = list(FollowSimulator(seed=1).stream(1.0))
    stamps = [_stamp(m) for m in msgs]
    assert stamps == sorted(stamps)
    count = {t: sum(isinstance(m, t) for m in msgs) for t in (Odometry, LaserScan, FollowTruth)}
    assert count == {Odometry: 50, LaserScan: 20, FollowTruth: 30}
    assert sum(isinstance(m, CameraFrame) for m in msgs) == 60
    # each frame group: state left, state right, frame left, frame right, truth (same stamp)
    kinds = [(type(m).__name__, getattr(m, "camera_id", "")) for m in msgs]
    for i, m in enumerate(msgs):
        if isinstance(m, FollowTruth):
            group = kinds[i - 4 : i + 1]
            assert group == [
                ("PanTiltState", "left"),
                ("PanTiltState", "right"),
                ("CameraFrame", "left"),
                ("CameraFrame", "right"),
                ("FollowTruth", ""),
            ]
            assert len({_stamp(x) for x in msgs[i - 4 : i + 1]}) == 1
    f = next(m for m in msgs if isinstance(m, CameraFrame))
    assert f.image.shape == (240, 320, 3) and f.image.dtype == np.uint8
    scan_ = next(m for m in msgs if isinstance(m, LaserScan))
    assert len(scan_.ranges) == 181 and scan_.angle_min == pytest.approx(-math.pi / 2)


# -- the base and the heads ----------------------------------------------------------------


def _drive(sim: FollowSimulator, seconds: float, v: float, w: float) -> list[FollowTruth]:
    out = []
    for m in sim.stream(seconds):
        if isinstance(m, FollowTruth):
            out.append(m)
            sim.command_velocity(VelocityCommand(m.stamp_ns, v, 0.0, w))
    return out


@pytest.mark.slow
def test_skid_steer_arc_and_limits() -> None:
    sim = FollowSimulator("known_colour", render=False)
    truths = _drive(sim, 4.0, 0.4, 0.5)  # an arc of radius 0.8 m (turning left)
    late = truths[60:]
    xy = np.array([(t.robot_x, t.robot_y) for t in late])
    th = np.array([t.robot_theta for t in late])
    centre = xy + 0.8 * np.column_stack([-np.sin(th), np.cos(th)])
    assert np.ptp(centre, axis=0).max() < 2e-3  # one centre: a circle of radius v / w
    # acceleration limits (1 m/s^2, 3 rad/s^2): after 0.1 s, at most 0.1 m/s
    d01 = math.hypot(truths[3].robot_x - 2.0, truths[3].robot_y)
    assert d01 <= 0.5 * 1.0 * 0.1**2 + 1e-6 and d01 > 0
    # speed limit
    sim = FollowSimulator("known_colour", render=False)
    truths = _drive(sim, 3.0, 5.0, 0.0)
    speed = (truths[-1].robot_x - truths[-31].robot_x) / 1.0
    assert speed == pytest.approx(1.0, abs=1e-6)
    # the robot does not move without commands
    sim = FollowSimulator("known_colour", render=False)
    still = [m for m in sim.stream(1.0) if isinstance(m, FollowTruth)]
    assert all((t.robot_x, t.robot_y, t.robot_theta) == (2.0, 0.0, 0.0) for t in still)


@pytest.mark.slow
def test_pan_tilt_slew_rates_and_limits() -> None:
    sim = FollowSimulator("known_colour", render=False)
    states: dict[float, dict[str, PanTiltState]] = {}
    sent = False
    for m in sim.stream(3.0):
        if isinstance(m, PanTiltState):
            states.setdefault(round(m.stamp_ns / 1e9 - 1.7e9, 4), {})[m.camera_id] = m
            if not sent:
                sim.command_pan_tilt(PanTiltCommand(m.stamp_ns, "left", 3.0, -1.0))
                sim.command_pan_tilt(PanTiltCommand(m.stamp_ns, "right", -0.5, 0.2))
                sent = True
    at = sorted(states)
    half = states[at[15]]  # t = 0.5 s
    assert half["left"].pan == pytest.approx(math.radians(40.0), abs=1e-9)
    assert half["left"].tilt == pytest.approx(-math.radians(25.0), abs=1e-9)  # reached limit
    assert half["right"].pan == pytest.approx(-0.5, abs=1e-9)
    assert half["right"].tilt == pytest.approx(0.2, abs=1e-9)
    end = states[at[-1]]["left"]
    assert end.pan == pytest.approx(math.radians(100.0))  # stopped at the pan limit
    assert all(s.ok for d in states.values() for s in d.values())


# -- truth ----------------------------------------------------------------------------------


def _project(spec, robot: tuple[float, float, float], pan: float, tilt: float, p: np.ndarray):
    """Independent pinhole: world point -> pixel for a pan/tilt camera (written afresh)."""
    x, y, th = robot
    cam_xy = np.array([x, y]) + np.array(
        [[math.cos(th), -math.sin(th)], [math.sin(th), math.cos(th)]]
    ) @ np.array([spec.x_m, spec.y_m])
    d = np.array([p[0] - cam_xy[0], p[1] - cam_xy[1], p[2] - spec.z_m])
    yaw = th + pan
    # into the camera's pan frame, then tilt
    fwd_h = d[0] * math.cos(yaw) + d[1] * math.sin(yaw)
    left = -d[0] * math.sin(yaw) + d[1] * math.cos(yaw)
    fwd = fwd_h * math.cos(tilt) + d[2] * math.sin(tilt)
    up = -fwd_h * math.sin(tilt) + d[2] * math.cos(tilt)
    return spec.cx - spec.fx * left / fwd, spec.cy - spec.fy * up / fwd


@pytest.mark.slow
@pytest.mark.parametrize(("pan", "tilt"), [(0.0, 0.0), (0.12, 0.15)])
def test_target_mask_is_where_the_torso_projects(pan: float, tilt: float) -> None:
    sim = FollowSimulator("known_colour")
    states: dict[str, PanTiltState] = {}
    truth = None
    for m in sim.stream(1.0):
        if isinstance(m, PanTiltState):
            states[m.camera_id] = m
            sim.command_pan_tilt(PanTiltCommand(m.stamp_ns, m.camera_id, pan, tilt))
        if isinstance(m, FollowTruth):
            truth = m
    assert truth is not None  # the person stands still 3 m ahead for the first second
    t = truth.stamp_ns / 1e9 - 1.7e9
    px, py = sim.person.position(t)
    for spec, cam in zip(sim.cameras, truth.cameras, strict=True):
        st = states[spec.camera_id]
        u, v = _project(spec, (2.0, 0.0, 0.0), st.pan, st.tilt, np.array([px, py, TORSO_CENTRE_Z]))
        ys, xs = np.nonzero(cam.target_mask)
        assert len(xs) > 2000
        assert abs(xs.mean() - u) < 3.0 and abs(ys.mean() - v) < 5.0
        assert 0.9 < cam.visible_fraction <= 1.0
    assert truth.target_distance_m == pytest.approx(3.0) and truth.target_bearing_rad == 0.0


@pytest.mark.slow
def test_laser_sees_the_corridor_walls() -> None:
    sim = FollowSimulator("corridor_turn", seed=2)  # robot at the corridor's centre line
    scans = [m for m in sim.stream(0.5) if isinstance(m, LaserScan)]
    r = np.array([s.ranges for s in scans])
    assert np.median(r[:, 0]) == pytest.approx(1.2, abs=0.01)  # right wall, y = -1.2
    assert np.median(r[:, 180]) == pytest.approx(1.2, abs=0.01)  # left wall, y = +1.2
    assert 0.003 < np.std(r[:, 0]) < 0.02  # ~1 cm range noise
    # the person's legs at 3 m ahead, 0.1 m either side: the beams at +-2 degrees hit them
    front = np.median(r[:, 88:93], axis=0)
    assert front.min() < 3.0 and front.min() > 2.6


def test_clearance_and_collision_by_hand() -> None:
    desk = box(1.5, 0.0, 1.0, 1.0, 0.75, (0, 0, 0)).footprint  # x 1..2, y -0.5..0.5
    wall = np.array([[-1.0, -2.0, 4.0, -2.0]])  # y = -2
    obs = Obstacles.of(wall, [desk])
    assert clearance(obs, (0.5, 0.0, 0.0)) == pytest.approx(1.0 - 0.775)
    assert clearance(obs, (0.5, 0.0, math.pi / 2)) == pytest.approx(1.0 - 0.7)
    assert clearance(obs, (-0.5, -1.5, 0.0)) == pytest.approx(0.5 - 0.2)  # the wall
    assert clearance(obs, (0.9, 0.0, 0.0)) == 0.0  # overlapping the desk
    assert clearance(obs, (1.5, 0.0, 0.3)) == 0.0  # inside it
    corner = 0.5 + math.hypot(0.275, 0.2)  # a 45-degree approach to the desk's corner
    c = clearance(obs, (2.0 + corner / math.sqrt(2) + 0.1, 0.5 + corner / math.sqrt(2), 0.0))
    assert c > 0.0


@pytest.mark.slow
def test_driving_into_a_wall_stops_and_reports_a_collision() -> None:
    sim = FollowSimulator("known_colour", render=False)
    truths = _drive(sim, 5.0, -0.6, 0.0)  # backwards into the lab's west wall (x = 0)
    assert any(t.collided for t in truths)
    last = truths[-1]
    assert last.robot_x == pytest.approx(0.275, abs=0.01) and last.clearance_m < 0.01
    assert min(t.clearance_m for t in truths) >= 0.0


@pytest.mark.slow
def test_failed_camera_yields_no_frames() -> None:
    sim = FollowSimulator("camera_failure")
    fail = sim.info.fail_at_s
    assert sim.info.failing_camera == "right" and fail is not None
    msgs = list(sim.stream(fail + 0.3))
    t = lambda m: m.stamp_ns / 1e9 - 1.7e9  # noqa: E731
    right = [m for m in msgs if isinstance(m, CameraFrame) and m.camera_id == "right"]
    left = [m for m in msgs if isinstance(m, CameraFrame) and m.camera_id == "left"]
    assert right and max(t(m) for m in right) < fail
    assert max(t(m) for m in left) > fail
    late = [m for m in msgs if isinstance(m, PanTiltState) and t(m) >= fail]
    assert late and all(m.ok == (m.camera_id == "left") for m in late)
    truths = [m for m in msgs if isinstance(m, FollowTruth) and t(m) >= fail]
    assert all(m.cameras[1].failed and not m.cameras[1].target_mask.any() for m in truths)


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(FOLLOW_SCENARIOS))
def test_every_scenario_runs_with_the_target_in_view(name: str) -> None:
    sim = FollowSimulator(name)
    truths = [m for m in sim.stream(1.5) if isinstance(m, FollowTruth)]
    first = truths[0]
    assert 2.0 <= first.target_distance_m <= 3.5
    assert all(c.visible_fraction > 0.9 for c in first.cameras)
    assert all(t.clearance_m > 0.3 and not t.collided for t in truths)
    speeds = [sim.person.speed(k / 10) for k in range(int(sim.info.duration_s * 10))]
    assert max(speeds) <= 1.0 and max(speeds) >= 0.3
    if name == "unknown_colour":  # still for 1.5 s: the first mover appears after it
        assert max(speeds[:14]) == 0.0


def _follow(name: str, avoid: bool) -> tuple[bool, float]:
    """A stand-in follower driving the base directly (no images): pursuit of the true bearing,
    optionally with the paper's laser rules. Returns (collided, final target distance)."""
    sim = FollowSimulator(name, render=False)
    rng = np.random.default_rng(0)
    deg = np.degrees(sim.laser.angles())
    t, dt, hit = 0.0, 0.05, False
    while t < sim.info.duration_s:
        g = sim.truth_geometry(t)
        v, w = (
            min(0.8, max(0.0, 0.8 * (g["target_distance_m"] - 1.3))),
            1.5 * g["target_bearing_rad"],
        )
        if avoid:
            r = scan(sim.laser, 0, sim.base.pose, sim.laser_edges(t), rng).ranges
            front, left, right = (r[np.abs(deg) <= 30].min(), r[deg > 30].min(),
                                  r[deg < -30].min())  # fmt: skip
            if front < 0.65:
                v, w = 0.15, -0.9  # rule 4
            elif left < 0.45 and right < 0.45:
                v, w = v / 2, 0.0  # rule 3
            elif right < 0.45:
                v, w = v / 2, 0.8  # rule 1
            elif left < 0.45:
                v, w = v / 2, -0.8  # rule 2
        sim.base.command(v, w)
        sim.base.advance(dt)
        hit = hit or sim.base.contact
        t += dt
    return hit, sim.truth_geometry(t)["target_distance_m"]


@pytest.mark.slow
def test_obstacles_need_avoiding() -> None:
    hit, _ = _follow("obstacles", avoid=False)
    assert hit
    hit, dist = _follow("obstacles", avoid=True)
    assert not hit and dist < 2.0
    hit, dist = _follow("known_colour", avoid=False)  # the open lab needs no avoidance
    assert not hit and dist < 2.0

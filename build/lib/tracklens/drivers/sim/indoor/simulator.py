"""FollowSimulator: the indoor world in closed loop. It steps the base and the pan/tilt heads
by the commands it receives and emits pan/tilt states, camera frames, laser scans, odometry
and ground truth in timestamp order."""

from __future__ import annotations

import functools
import math
from collections.abc import Iterator

import numpy as np
from tracklens.drivers.messages import (
    CameraFrame,
    LaserScan,
    Odometry,
    PanTiltCommand,
    PanTiltState,
    VelocityCommand,
)

from ..noise import noise_frames
from ..odometry import OdometryModel
from ..simulator import START_NS
from .base import PanTiltHead, SkidSteerBase
from .building import walls
from .camera import camera_pose, sim_camera
from .clearance import Obstacles, clearance
from .info import CameraTruth, FollowTruth
from .laser import scan, static_edges
from .lighting import drift
from .person import FOOTPRINT_RADIUS, Person
from .render import IndoorRenderer, StaticWorld, person_frame
from .scenarios import DEFAULT_FOLLOW_SCENARIO, FollowScenario, build
from .solids import polygon_edges, wall_edges
from .specs import (
    LASER,
    LEFT_CAMERA,
    MAX_SPEED,
    MAX_TURN_RATE,
    ODOM_RATE_HZ,
    RIGHT_CAMERA,
    ROBOT_LENGTH_M,
    ROBOT_WIDTH_M,
    PanTiltCameraSpec,
)

N_NOISE_FRAMES = 7
CORNER_RADIUS = 0.5 * math.hypot(ROBOT_LENGTH_M, ROBOT_WIDTH_M)
ODOM_PERIOD_NS = round(1e9 / ODOM_RATE_HZ)

Message = CameraFrame | PanTiltState | LaserScan | Odometry | FollowTruth


@functools.lru_cache(maxsize=8)
def _static_world(name: str) -> StaticWorld:
    return StaticWorld(walls(), build(name).furniture)


class FollowSimulator:
    """Paper 2's world: a lab and a corridor, a person to follow, a skid-steer robot with two
    pan/tilt cameras, a laser and odometry. All randomness comes from ``seed``.

    ``render=False`` skips the images (no CameraFrame messages); the truth, masks included,
    is still computed. The run starts when ``stream`` is called: the robot still at the
    scenario's start, both heads at pan 0, tilt 0."""

    def __init__(
        self, scenario: str = DEFAULT_FOLLOW_SCENARIO, *, seed: int = 0, render: bool = True
    ) -> None:
        self._sc: FollowScenario = build(scenario)
        self.info = self._sc.info
        self.cameras: tuple[PanTiltCameraSpec, PanTiltCameraSpec] = (LEFT_CAMERA, RIGHT_CAMERA)
        self.laser = LASER
        self.seed = seed
        self.render = render
        self.person = Person(
            list(self._sc.person_keys), self._sc.shirt, self._sc.trousers, self.info.duration_s
        )
        w = walls()
        self._wall_edges = wall_edges(w)
        self.obstacles = Obstacles.of(self._wall_edges, [s.footprint for s in self._sc.furniture])
        self._laser_edges = static_edges(self.laser, self._wall_edges, self._sc.furniture)
        self._sim_cams = {c.camera_id: sim_camera(c) for c in self.cameras}
        self._reset()

    # -- state ------------------------------------------------------------------------
    def _blocked(self, pose: tuple[float, float, float]) -> bool:
        return clearance(self.obstacles.near(pose[:2], 0.8), pose) <= 0.0

    def _reset(self) -> None:
        self.base = SkidSteerBase(self._sc.robot_start, self._blocked)
        self.heads = {c.camera_id: PanTiltHead(c) for c in self.cameras}
        self._t_ns = 0

    def _advance(self, offset_ns: int) -> None:
        dt = (offset_ns - self._t_ns) / 1e9
        if dt > 0:
            # the footprint moves at most (v_max + corner radius * w_max) * dt: no contact test
            # is needed while the clearance is larger than that
            reach = (MAX_SPEED + CORNER_RADIUS * MAX_TURN_RATE) * dt + 0.01
            moving = self.base.v or self.base.w or self.base.cmd_v or self.base.cmd_w
            check = bool(moving) and clearance(self.obstacles, self.base.pose) <= reach
            self.base.advance(dt, check)
            for h in self.heads.values():
                h.advance(dt)
            self._t_ns = offset_ns

    def failed(self, camera_id: str, t: float) -> bool:
        i = self.info
        return i.failing_camera == camera_id and i.fail_at_s is not None and t >= i.fail_at_s

    # -- commands ---------------------------------------------------------------------
    def command_velocity(self, cmd: VelocityCommand) -> None:
        """Takes effect from the next simulation step (linear_x, angular_z; limits apply)."""
        self.base.command(cmd.linear_x, cmd.angular_z)

    def command_pan_tilt(self, cmd: PanTiltCommand) -> None:
        """Target angles for one head; it slews there at its rates, within its limits."""
        try:
            head = self.heads[cmd.camera_id]
        except KeyError:
            raise ValueError(f"unknown camera {cmd.camera_id!r} (left, right)") from None
        head.command(cmd.pan, cmd.tilt)

    # -- pieces -----------------------------------------------------------------------
    def renderer(self) -> IndoorRenderer:
        if not hasattr(self, "_renderer"):
            self._renderer = IndoorRenderer(_static_world(self.info.name))
        return self._renderer

    def laser_edges(self, t: float) -> np.ndarray:
        legs = [polygon_edges(s) for s in self.person.leg_sections(t, self.laser.z_m)]
        return np.vstack([self._laser_edges, *legs])

    def truth_geometry(self, t: float) -> dict[str, float]:
        x, y, th = self.base.pose
        px, py, _ = self.person.torso_centre(t)
        c, s = math.cos(th), math.sin(th)
        tx, ty = c * (px - x) + s * (py - y), -s * (px - x) + c * (py - y)
        return {
            "target_x_m": tx,
            "target_y_m": ty,
            "target_distance_m": math.hypot(tx, ty),
            "target_bearing_rad": math.atan2(ty, tx),
        }

    # -- the stream ---------------------------------------------------------------------
    def stream(self, duration_s: float | None = None) -> Iterator[Message]:
        """All messages in timestamp order, deterministic for a seed: odometry at 50 Hz, laser
        at 20 Hz, frame pairs at 30 fps. At equal stamps: odometry, laser, then the frame
        group: a PanTiltState per camera (left, right), CameraFrame left, CameraFrame right,
        then the FollowTruth. A failed camera yields no CameraFrame and ok=False states."""
        self._reset()
        duration = self.info.duration_s if duration_s is None else float(duration_s)
        end = duration * 1e9
        ss = np.random.SeedSequence(self.seed)
        r_noise_l, r_noise_r, r_pick, r_light, r_odom, r_laser = (
            np.random.default_rng(s) for s in ss.spawn(6)
        )
        noise = {}
        if self.render:
            for cid, rng in (("left", r_noise_l), ("right", r_noise_r)):
                c = self._sim_cams[cid]
                noise[cid] = noise_frames(rng, (c.height, c.width), N_NOISE_FRAMES)
        light = drift(r_light)
        odom = OdometryModel(r_odom, self._sc.robot_start)
        renderer = self.renderer()
        laser_ns = round(1e9 / self.laser.rate_hz)
        fps = self.cameras[0].fps
        k_f = k_o = k_l = 0
        contact = False
        while True:
            t_o, t_l, t_f = k_o * ODOM_PERIOD_NS, k_l * laser_ns, round(k_f * 1e9 / fps)
            due = [(t_o, 0), (t_l, 1), (t_f, 2)]
            due = [d for d in due if d[0] < end]
            if not due:
                return
            off, kind = min(due)
            self._advance(off)
            contact = contact or self.base.contact
            self.base.contact = False
            stamp = START_NS + off
            t = off / 1e9
            if kind == 0:
                yield odom.step(stamp, self.base.pose, self.base.velocity)
                k_o += 1
            elif kind == 1:
                yield scan(self.laser, stamp, self.base.pose, self.laser_edges(t), r_laser)
                k_l += 1
            else:
                yield from self._frame_group(k_f, stamp, t, renderer, light, noise, r_pick, contact)
                contact = False
                k_f += 1

    def _frame_group(self, k, stamp, t, renderer, light, noise, r_pick, contact):
        pose = self.base.pose
        states = []
        for spec in self.cameras:
            h = self.heads[spec.camera_id]
            states.append(PanTiltState(stamp, spec.camera_id, h.pan, h.tilt,
                                       not self.failed(spec.camera_id, t)))  # fmt: skip
        yield from states
        parts = self.person.parts(t)
        pf = person_frame(parts, np.asarray(self.person.position(t)), FOOTPRINT_RADIUS)
        gains = light.gains_bgr(t)
        truths = []
        for spec, st in zip(self.cameras, states, strict=True):
            cid = spec.camera_id
            if not st.ok:
                c = self._sim_cams[cid]
                truths.append(CameraTruth(cid, np.zeros((c.height, c.width), bool), 0.0, True))
                continue
            cp = camera_pose(spec, self._sim_cams[cid], pose, st.pan, st.tilt)
            nz = noise[cid][int(r_pick.integers(N_NOISE_FRAMES))] if self.render else None
            out = renderer.render(cp, pf, gains, nz, image=self.render)
            if self.render:
                yield CameraFrame(stamp, cid, out.image)
            truths.append(CameraTruth(cid, out.target_mask, out.visible_fraction, False))
        cl = clearance(self.obstacles, pose)
        yield FollowTruth(
            stamp_ns=stamp,
            frame=k,
            **self.truth_geometry(t),
            robot_x=pose[0],
            robot_y=pose[1],
            robot_theta=pose[2],
            clearance_m=cl,
            collided=bool(contact or cl <= 0.0),
            cameras=(truths[0], truths[1]),
        )

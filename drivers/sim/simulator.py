"""BallSimulator: steps a scenario and emits camera frames, odometry and ground truth."""

from __future__ import annotations

import math
from collections.abc import Iterator

import numpy as np
from tracklens.drivers.messages import BALL_CAMERA, CameraFrame, Odometry, VelocityCommand

from .boxes import Box
from .camera import DEFAULT_CAMERA, SimCamera
from .field import hsv_to_bgr
from .lighting import LightDrift
from .noise import noise_frames
from .odometry import OdometryModel
from .render import Renderer, Scene
from .scenarios import DEFAULT_SCENARIO, Scenario, build
from .truth import BallTruth, make_truth

BALL_RADIUS_M = 0.11
ROBOT_SIZE = (0.5, 0.5, 0.78)  # black MSL robots (the camera, at 0.80 m, just sees over them)
ODOM_PERIOD_NS = 30_000_000
CAMERA_ID = BALL_CAMERA
MAX_LIGHT = 10.0  # the light level, 1 normal: ten times is all white already
START_NS = 1_700_000_000_000_000_000  # stamps are epoch-like nanoseconds, deterministic
N_NOISE_FRAMES = 7
_DIFF_H = 1e-3  # s, central differences for velocities


def ball_bgr(hue: int, saturation: int) -> np.ndarray:
    """The ball's albedo (BGR, 0..255 scale) for an OpenCV hue 0..179 and saturation 0..255."""
    if not 0 <= hue <= 179:
        raise ValueError(f"ball_hue must be an OpenCV hue 0..179, got {hue}")
    if not 0 <= saturation <= 255:
        raise ValueError(f"ball_saturation must be 0..255, got {saturation}")
    return hsv_to_bgr(hue, saturation, 255) * 0.92


def robot_box(pose: tuple[float, float, float]) -> Box:
    return Box(pose[0], pose[1], pose[2], *ROBOT_SIZE)


class BallSimulator:
    """The paper-1 world: an MSL field, black robots, a ball of any hue, one robot with a fixed
    pitched camera and noisy odometry. All randomness comes from ``seed``."""

    def __init__(
        self,
        scenario: str | Scenario = DEFAULT_SCENARIO,
        *,
        ball_hue: int = 0,
        ball_saturation: int = 230,
        light: float = 1.0,
        seed: int = 0,
    ) -> None:
        self._scenario = build(scenario) if isinstance(scenario, str) else scenario
        self.info = self._scenario.info
        self.camera: SimCamera = DEFAULT_CAMERA
        self.ball_radius_m = BALL_RADIUS_M
        self.ball_hue = ball_hue
        self.ball_saturation = ball_saturation
        if not 0.0 < light <= MAX_LIGHT:  # NaN too: it rendered nothing, and said nothing
            raise ValueError(f"light must be a level above 0 and up to {MAX_LIGHT:g}, got {light}")
        self.light = light
        self.seed = seed
        self._ball_bgr = ball_bgr(ball_hue, ball_saturation)
        self._renderer: Renderer | None = None
        self._turn = _CommandedTurn()

    # -- commands (closed loop, as a separate robot process: `tracklens sim-robot`) -----------
    def command_velocity(self, command: VelocityCommand) -> None:
        """Turn in place at `angular_z` on top of the scenario's own path, from the next message
        on. With no command the scenario is replayed exactly as scripted."""
        self._turn.rate = float(command.angular_z)

    # -- the world at time t -----------------------------------------------------------
    def _robot_pose(self, t: float) -> tuple[float, float, float]:
        x, y, th = self._scenario.robot(t)
        return x, y, th + self._turn.offset_at(t)

    def _scene(self, t: float, drift: LightDrift) -> Scene:
        sc = self._scenario
        return Scene(
            robot_pose=self._robot_pose(t),
            ball_xy=sc.ball(t),
            robots=[robot_box(p) for p in sc.others(t)],
            gains_bgr=drift.gains_bgr(t),
            ball_bgr=self._ball_bgr,
        )

    def _robot_velocity(self, t: float) -> tuple[float, float, float]:
        """True (vx, vy, omega) in the robot frame."""
        a, b = self._scenario.robot(t - _DIFF_H), self._scenario.robot(t + _DIFF_H)
        th = self._robot_pose(t)[2]
        vx, vy = (b[0] - a[0]) / (2 * _DIFF_H), (b[1] - a[1]) / (2 * _DIFF_H)
        dth = math.atan2(math.sin(b[2] - a[2]), math.cos(b[2] - a[2]))
        c, s = math.cos(th), math.sin(th)
        return c * vx + s * vy, -s * vx + c * vy, dth / (2 * _DIFF_H) + self._turn.rate

    def _ball_velocity(self, t: float) -> tuple[float, float]:
        a, b = self._scenario.ball(t - _DIFF_H), self._scenario.ball(t + _DIFF_H)
        return (b[0] - a[0]) / (2 * _DIFF_H), (b[1] - a[1]) / (2 * _DIFF_H)

    def renderer(self) -> Renderer:
        if self._renderer is None:
            self._renderer = Renderer(self.camera, self.ball_radius_m)
        return self._renderer

    def _frame_stamps(self, duration_s: float) -> Iterator[tuple[int, int]]:
        k = 0
        while True:
            offset = round(k * 1e9 / self.camera.fps)
            if offset >= duration_s * 1e9:
                return
            yield k, offset
            k += 1

    def _truth(self, k: int, offset: int, scene: Scene, view) -> BallTruth:
        t = offset / 1e9
        return make_truth(
            START_NS + offset, k, scene.robot_pose, scene.ball_xy, self._ball_velocity(t), view
        )

    # -- public ------------------------------------------------------------------------
    def stream(
        self, duration_s: float | None = None
    ) -> Iterator[CameraFrame | Odometry | BallTruth]:
        """All messages in timestamp order: odometry every 30 ms, frames at 30 fps, each frame
        followed by its BallTruth (same stamp). At equal stamps odometry comes first.
        Deterministic for a given seed. camera_id "ball"."""
        duration = self.info.duration_s if duration_s is None else float(duration_s)
        ss = np.random.SeedSequence(self.seed)
        r_noise, r_pick, r_light, r_odom = (np.random.default_rng(s) for s in ss.spawn(4))
        cam = self.camera
        noise = noise_frames(r_noise, (cam.height, cam.width), N_NOISE_FRAMES)
        drift = LightDrift.seeded(self.light, r_light)
        self._turn = _CommandedTurn()
        odom = OdometryModel(r_odom, self._scenario.robot(0.0))
        renderer = self.renderer()
        end = duration * 1e9
        frames = self._frame_stamps(duration)
        nxt = next(frames, None)
        j = 0
        while True:
            odom_off = j * ODOM_PERIOD_NS
            odom_due = odom_off < end
            if not odom_due and nxt is None:
                return
            if odom_due and (nxt is None or odom_off <= nxt[1]):
                t = odom_off / 1e9
                yield odom.step(START_NS + odom_off, self._robot_pose(t), self._robot_velocity(t))
                j += 1
                continue
            assert nxt is not None
            k, offset = nxt
            t = offset / 1e9
            scene = self._scene(t, drift)
            image, view = renderer.render(scene, noise[int(r_pick.integers(N_NOISE_FRAMES))])
            yield CameraFrame(START_NS + offset, CAMERA_ID, image)
            yield self._truth(k, offset, scene, view)
            nxt = next(frames, None)

    def odometry(self, duration_s: float | None = None) -> Iterator[Odometry]:
        """The Odometry messages of ``stream`` (identical values), without the camera."""
        duration = self.info.duration_s if duration_s is None else float(duration_s)
        r_odom = np.random.default_rng(np.random.SeedSequence(self.seed).spawn(4)[3])
        odom = OdometryModel(r_odom, self._scenario.robot(0.0))
        j = 0
        while j * ODOM_PERIOD_NS < duration * 1e9:
            t = j * ODOM_PERIOD_NS / 1e9
            yield odom.step(
                START_NS + j * ODOM_PERIOD_NS, self._scenario.robot(t), self._robot_velocity(t)
            )
            j += 1

    def truths(self, duration_s: float | None = None) -> Iterator[BallTruth]:
        """The BallTruth of every frame of ``stream`` (identical values), without rendering the
        images: cheap, for tests and offline evaluation."""
        duration = self.info.duration_s if duration_s is None else float(duration_s)
        drift = LightDrift.constant(self.light)
        renderer = self.renderer()
        self._turn = _CommandedTurn()
        for k, offset in self._frame_stamps(duration):
            scene = self._scene(offset / 1e9, drift)
            yield self._truth(k, offset, scene, renderer.ball_view(scene))


class _CommandedTurn:
    """The yaw a commanded turn rate has added to the scripted path, integrated as time goes."""

    def __init__(self) -> None:
        self.rate = 0.0
        self._offset = 0.0
        self._t = 0.0

    def offset_at(self, t: float) -> float:
        if t > self._t:
            self._offset += self.rate * (t - self._t)
            self._t = t
        return self._offset

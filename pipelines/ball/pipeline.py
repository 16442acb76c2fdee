"""The ball tracker of paper 1, end to end: ACD -> ODM -> ground plane -> Kalman filter.

ACD runs on the first frame, then every `acd_period_frames` (the paper: "repeated after a
pre-determined time interval") and whenever the ball is lost. The tracker coasts through
`max_missed_frames` frames without a measurement, then declares the ball lost and searches again.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np
from tracklens.pipelines.ball.acd import AcdConfig, AcdResult, HueInterval, detect_colour
from tracklens.pipelines.ball.acd.ballness import blob_confidence, default_scorer
from tracklens.pipelines.ball.ground_plane import PinholeCamera
from tracklens.pipelines.ball.imm import ImmTracker
from tracklens.pipelines.ball.odm import Detection, OdmConfig, OdmResult, detect_ball
from tracklens.pipelines.ball.result import BallFrameResult, Innovation, TrackState
from tracklens.pipelines.ball.tracker import BallTracker, TrackerConfig
from tracklens.pipelines.odometry import OdometryReading


@dataclass(frozen=True)
class BallPipelineConfig:
    ball_radius_m: float = 0.11
    background: tuple[str, ...] = ("green", "white")
    acd_period_frames: int = 150  # re-run ACD every 5 s at 30 fps, for lighting drift
    # A re-run changes colour only for a winner at least this good. ACD's score is 1 - roundness
    # evidence x colour contrast: a whole ball on the simulated field scores about 0.8, the best
    # blob of a view without a ball 0.99 and more.
    acd_switch_score: float = 0.9
    acd_keep_coverage: float = 0.7  # ... and only if the colour in use sees less of the ball
    max_range_m: float = 11.0  # farther, a ball is a few pixels: anything of its hue could be it
    max_missed_frames: int = 30  # coast this long (1 s at 30 fps) before the ball is lost
    restart_after_rejections: int = 5  # this many gated-out measurements in a row restart the track
    # Beyond the paper: with the learned ACD (mode "default"), every ODM detection is scored by
    # the same network; below its threshold (times this while a track runs, which a ball
    # partly hidden or blurred by motion may still continue) it is no detection.
    keep_track_confidence: float = 0.5
    acd: AcdConfig = field(default_factory=AcdConfig)
    odm: OdmConfig = field(default_factory=OdmConfig)
    tracker: TrackerConfig = field(default_factory=TrackerConfig)


def make_tracker(config: TrackerConfig) -> BallTracker | ImmTracker:
    """The tracker `config.model` names: "cv" (the paper's filter) or "imm" (model switching)."""
    return ImmTracker(config) if config.model == "imm" else BallTracker(config)


class BallPipeline:
    """Feed it odometry and camera frames in timestamp order; it returns one result per frame."""

    def __init__(self, config: BallPipelineConfig, camera: PinholeCamera) -> None:
        self.config = config
        self.camera = camera
        self.tracker = make_tracker(config.tracker)
        self.hue: HueInterval | None = None
        self.state = TrackState.SEARCHING
        self._frame = -1
        self._last_acd_frame: int | None = None
        self._missed = 0
        self._rejections = 0
        self._was_lost = False
        self._last_detection_area: float | None = None
        self.scorer = default_scorer() if config.acd.mode == "default" else None
        self._no_ball_told = False
        self._refused_told = False

    def on_odometry(self, reading: OdometryReading) -> None:
        self.tracker.on_odometry(reading)

    def on_frame(self, stamp_ns: int, image: np.ndarray) -> BallFrameResult:
        self._frame += 1
        if image.shape[:2] != (self.camera.height, self.camera.width):
            raise ValueError(
                f"frame {self._frame} is {image.shape[1]}x{image.shape[0]}, "
                f"the camera is {self.camera.width}x{self.camera.height}"
            )
        events: list[str] = []
        self.tracker.predict_to(stamp_ns)
        acd = self._colour_detection(image, events) if self._acd_due() else None
        if self.hue is None:
            return self._result(stamp_ns, acd, None, None, None, None, events)

        predicted = self._predicted_pixel()
        odm = detect_ball(
            image,
            self.hue,
            self.config.odm,
            background=self.config.background,
            predicted_px=predicted,
        )
        if self.scorer is not None:
            odm = self._confirmed(image, odm, events)
        self._last_detection_area = None if odm.detection is None else odm.detection.area_px
        measurement, cov = self._ground_measurement(odm)
        innovation = None
        if measurement is None or cov is None or odm.detection is None:
            self._miss(events)
        elif not self.tracker.active:
            if not self._whole_ball(odm.detection):
                self._miss(events)
                return self._result(stamp_ns, acd, odm, measurement, cov, None, events)
            self.tracker.start(stamp_ns, measurement, cov)
            self._hit(events, "ball reacquired" if self._was_lost else "ball acquired")
        else:
            innovation, used = self.tracker.update(measurement, cov)
            if used:
                self._rejections = 0
                self._hit(events, None)
            elif self._rejections + 1 >= self.config.restart_after_rejections:
                # So many rejections in a row: the track, not the measurements, is taken to be
                # wrong (started from a bad measurement, or the ball was kicked).
                self.tracker.start(stamp_ns, measurement, cov)
                self._rejections = 0
                self._hit(
                    events,
                    f"track restarted after {self.config.restart_after_rejections}"
                    " rejected measurements",
                )
            else:
                self._rejections += 1
                events.append(f"measurement rejected: NIS {innovation.nis:.1f}")
                self._miss(events)
        return self._result(stamp_ns, acd, odm, measurement, cov, innovation, events)

    def _acd_due(self) -> bool:
        if self.hue is None or self.state is TrackState.LOST or self._last_acd_frame is None:
            return True
        return self._frame - self._last_acd_frame >= self.config.acd_period_frames

    def _colour_detection(self, image: np.ndarray, events: list[str]) -> AcdResult:
        self._last_acd_frame = self._frame
        acd = detect_colour(
            image, self.config.acd, self.camera, self.config.ball_radius_m, self.scorer
        )
        self._tell_no_ball(acd, events)
        found = acd.interval
        if found is None or found == self.hue:
            return acd
        if self.hue is not None and not self._credible(acd):
            return acd
        events.append(
            f"colour found: hue {found}" if self.hue is None else f"colour now hue {found}"
        )
        self.hue = found
        return acd

    def _tell_no_ball(self, acd: AcdResult, events: list[str]) -> None:
        """Once per streak of sweeps that found no candidate confident enough: "no ball"."""
        if acd.chosen is not None or acd.threshold is None:
            self._no_ball_told = False
            return
        if self._no_ball_told:
            return
        self._no_ball_told = True
        best = max((c.confidence for c in acd.candidates), default=None)
        scored = (
            "no candidate"
            if best is None
            else f"best P(ball) {best:.2f} of {len(acd.candidates)} candidates"
        )
        events.append(f"no ball: {scored} (threshold {acd.threshold:.2f})")

    def _confirmed(self, image: np.ndarray, odm: OdmResult, events: list[str]) -> OdmResult:
        """The ODM's detection with its P(ball); None below the threshold (see the config)."""
        det = odm.detection
        if det is None or self.scorer is None:
            return odm
        p, _, _ = blob_confidence(self.scorer, image, det.contour)
        needed = self.scorer.meta.threshold
        if self.tracker.active:
            needed *= self.config.keep_track_confidence
        if p >= needed:
            self._refused_told = False
            return replace(odm, detection=replace(det, confidence=p))
        if not self._refused_told:
            self._refused_told = True
            events.append(
                f"detection refused: P(ball) {p:.2f} < {needed:.2f} at "
                f"({det.u:.0f}, {det.v:.0f}), r {det.radius_px:.0f}px"
            )
        return replace(odm, detection=None)

    def _credible(self, acd: AcdResult) -> bool:
        """Whether a re-run's winner may replace the colour in use (the first run always does).

        Beyond the paper: with the ball out of view the sweep still picks *something*, so a
        re-run must find a whole, round blob; while tracking it must be the tracked ball, and
        the colour in use must be failing it (its mask covers under `acd_keep_coverage` of the
        blob ACD found): a colour that still sees the whole ball is kept.
        """
        chosen = acd.chosen
        if chosen is None or chosen.score > self.config.acd_switch_score:
            return False
        if self._clipped(chosen.centre[0], chosen.centre[1], chosen.radius):
            return False
        if not self.tracker.active:
            return True
        predicted = self._predicted_pixel()
        if predicted is None:
            return False
        if float(np.hypot(*np.subtract(chosen.centre, predicted))) > 2.0 * chosen.radius + 5.0:
            return False
        seen = self._last_detection_area
        return seen is None or seen < self.config.acd_keep_coverage * chosen.pixel_area

    def _whole_ball(self, det: Detection) -> bool:
        """Beyond the paper: a new track starts only from a blob that is a whole ball of the size
        the ground plane expects there; a cut or undersized blob (noise, a far speck of the same
        hue) may continue a track but not begin one."""
        if self._clipped(det.u, det.v, det.radius_px):
            return False
        expected = self.camera.expected_radius_px(det.u, det.v, self.config.ball_radius_m)
        if expected is None:
            return False
        ratio = det.radius_px / expected
        return 0.5 <= ratio <= 2.0 and det.area_px >= 0.5 * math.pi * expected**2

    def _hidden_part_px(self, det: Detection) -> float:
        """Beyond the paper: a blob smaller than the whole ball the ground plane expects there is
        partly hidden (a robot passing in front): its centroid moves towards the part seen, by
        about the hidden share of the radius (6.5 px with 16 % seen in exp1), so that is its
        uncertainty. A whole ball gives ~0."""
        expected = self.camera.expected_radius_px(det.u, det.v, self.config.ball_radius_m)
        if expected is None:
            return 0.0
        seen = min(1.0, det.area_px / (math.pi * expected**2))
        return (1.0 - seen) * expected

    def _clipped(self, u: float, v: float, radius: float) -> bool:
        """Whether a blob's enclosing circle crosses the image border (part of it is unseen)."""
        w, h = self.camera.width, self.camera.height
        return u - radius < 0.5 or v - radius < 0.5 or u + radius > w - 1.5 or v + radius > h - 1.5

    def _predicted_pixel(self) -> tuple[float, float] | None:
        p = self.tracker.predicted_position()
        if p is None:
            return None
        uv = self.camera.ground_to_pixel(p[0], p[1], self.config.ball_radius_m)
        return None if uv is None else (float(uv[0]), float(uv[1]))

    def _ground_measurement(self, odm: OdmResult) -> tuple[np.ndarray | None, np.ndarray | None]:
        """The ball centre on the plane z = ball radius, and its covariance from pixel noise."""
        det = odm.detection
        if det is None:
            return None, None
        r = self.config.ball_radius_m
        sigma_px = self.config.tracker.pixel_sigma
        if self._clipped(det.u, det.v, det.radius_px):
            # Beyond the paper: a ball cut by the image border has its centroid pulled inwards
            # by up to its radius, so that is its uncertainty.
            sigma_px = max(sigma_px, det.radius_px)
        else:
            sigma_px = max(sigma_px, self._hidden_part_px(det))
        z = self.camera.pixel_to_ground(det.u, det.v, r)
        cov = self.camera.measurement_covariance(det.u, det.v, r, sigma_px)
        if z is None or cov is None or float(np.hypot(*z)) > self.config.max_range_m:
            return None, None
        return z, cov + np.eye(2) * self.config.tracker.measurement_floor_m**2

    def _hit(self, events: list[str], event: str | None) -> None:
        if event:
            events.append(event)
        self._missed = 0
        self._was_lost = False
        self.state = TrackState.TRACKING

    def _miss(self, events: list[str]) -> None:
        if not self.tracker.active:
            self.state = TrackState.LOST if self._was_lost else TrackState.SEARCHING
            return
        self._missed += 1
        if self._missed > self.config.max_missed_frames:
            self.tracker.drop()
            self._was_lost = True
            self.state = TrackState.LOST
            events.append(f"ball lost after {self._missed} frames unseen")
        else:
            self.state = TrackState.COASTING

    def _result(
        self,
        stamp_ns: int,
        acd: AcdResult | None,
        odm: OdmResult | None,
        measurement: np.ndarray | None,
        cov: np.ndarray | None,
        innovation: Innovation | None,
        events: list[str],
    ) -> BallFrameResult:
        return BallFrameResult(
            frame=self._frame,
            stamp_ns=stamp_ns,
            state=self.state,
            hue=self.hue,
            acd=acd,
            odm=odm,
            measurement=measurement,
            measurement_cov=cov,
            track=self.tracker.estimate(),
            innovation=innovation,
            mode_probabilities=(
                self.tracker.mode_probabilities() if isinstance(self.tracker, ImmTracker) else None
            ),
            events=tuple(events),
        )

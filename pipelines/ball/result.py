"""What the ball pipeline reports for one camera frame: everything a viewer or a CSV needs."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from tracklens.pipelines.ball.acd import AcdResult, HueInterval
from tracklens.pipelines.ball.odm import OdmResult
from tracklens.pipelines.ball.ranging import RangeSource
from tracklens.pipelines.compat import StrEnum

IMM_MODELS = ("cv", "manoeuvre")  # the keys of BallFrameResult.mode_probabilities


class TrackState(StrEnum):
    SEARCHING = "searching"  # no colour known yet, or no track started
    TRACKING = "tracking"  # the ball was measured this frame
    COASTING = "coasting"  # missed this frame, predicted through it
    LOST = "lost"  # missed too many frames: track dropped, colour searched again


class RefusalReason(StrEnum):
    """Why a detection did not start a track (StartRefused.reason)."""

    CLIPPED = "cut by the image border"  # part of the ball is unseen: centre and size unknown
    CONFIDENCE = "confidence below threshold"  # a scorer rated it unlikely to be a ball
    NO_RANGE = "no ground point and no usable radius"  # neither range exists
    TOO_FAR = "beyond the maximum range"  # a few pixels far: anything of its hue could be it
    SIZE = "size against the geometry"  # not the size a ball on the ground has there


@dataclass(frozen=True)
class StartRefused:
    """A detection refused as a track start, with the numbers that refused it."""

    reason: RefusalReason
    radius_px: float  # the detection's radius
    expected_px: float | None  # a ball's radius on the ground at that pixel (None: no ground)
    range_m: float | None  # its range in the robot frame, where it has one
    confidence: float | None  # the detection's confidence (None: not scored)
    threshold: float  # the confidence a start needs (applies only to a scored detection)
    # frames refused for this reason in a row (gaps of up to max_missed_frames frames without a
    # detection bridged), this one included: 1 starts a streak, and only then is it an event
    streak: int

    def text(self) -> str:
        """The event's text, e.g. "track start refused: size against the geometry (radius
        4.1 px, expected 12.0 px)"."""
        parts = [f"radius {self.radius_px:.1f} px"]
        if self.expected_px is not None:
            parts.append(f"expected {self.expected_px:.1f} px")
        if self.range_m is not None:
            parts.append(f"range {self.range_m:.2f} m")
        if self.confidence is not None:  # (another reason may refuse a confident detection)
            below = "<" if self.confidence < self.threshold else ">="
            parts.append(f"confidence {self.confidence:.2f} {below} {self.threshold:.2f}")
        return f"track start refused: {self.reason} ({', '.join(parts)})"


@dataclass(frozen=True)
class TrackEstimate:
    """The Kalman state x = [px, py, vx, vy] (robot frame, m and m/s) and its covariance P."""

    stamp_ns: int
    x: np.ndarray
    P: np.ndarray


@dataclass(frozen=True)
class Innovation:
    """The update's residual y = z - H x-bar, its covariance S, and NIS = y' S^-1 y."""

    y: np.ndarray
    S: np.ndarray
    nis: float


@dataclass(frozen=True)
class BallFrameResult:
    frame: int
    stamp_ns: int
    state: TrackState
    hue: HueInterval | None  # the interval the ODM used (None while searching)
    acd: AcdResult | None  # the sweep, on frames where ACD ran
    odm: OdmResult | None  # None on frames where no interval was known
    measurement: np.ndarray | None  # ball centre (x, y), robot frame, m (see range_source)
    measurement_cov: np.ndarray | None  # its 2x2 covariance, m^2
    track: TrackEstimate | None  # after this frame's update (or prediction when coasting)
    innovation: Innovation | None  # on frames with an update
    events: tuple[str, ...] = field(default=())  # e.g. "colour found: hue 20-29", "ball lost"
    # The IMM's P(model) by model name after this frame (None under the CV tracker, or no track).
    mode_probabilities: dict[str, float] | None = None
    range_source: RangeSource | None = None  # how `measurement` was ranged (None: no measurement)
    ball_height_m: float | None = None  # the measured ball centre's height, m (the radius at rest)
    refusal: StartRefused | None = None  # this frame's detection did not start a track: why
    # The detection's circle crosses the image border: part of the ball is unseen (a running
    # track still takes it, its centre as uncertain as its radius; a new track does not start)
    clipped: bool = False
    # The turn towards the tracked ball, rad/s, left positive (pipelines.ball.gaze); None with no
    # track to face. The run sends it, or a stop when its inputs are stale.
    turn_rate: float | None = None

"""What the ball pipeline reports for one camera frame: everything a viewer or a CSV needs."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from tracklens.pipelines.ball.acd import AcdResult, HueInterval
from tracklens.pipelines.ball.odm import OdmResult
from tracklens.pipelines.compat import StrEnum

IMM_MODELS = ("cv", "manoeuvre")  # the keys of BallFrameResult.mode_probabilities


class TrackState(StrEnum):
    SEARCHING = "searching"  # no colour known yet, or no track started
    TRACKING = "tracking"  # the ball was measured this frame
    COASTING = "coasting"  # missed this frame, predicted through it
    LOST = "lost"  # missed too many frames: track dropped, colour searched again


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
    measurement: np.ndarray | None  # ground-plane ball centre (x, y), robot frame, m
    measurement_cov: np.ndarray | None  # its 2x2 covariance, m^2
    track: TrackEstimate | None  # after this frame's update (or prediction when coasting)
    innovation: Innovation | None  # on frames with an update
    events: tuple[str, ...] = field(default=())  # e.g. "colour found: hue 20-29", "ball lost"
    # The IMM's P(model) by model name after this frame (None under the CV tracker, or no track).
    mode_probabilities: dict[str, float] | None = None

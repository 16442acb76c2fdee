"""ODM on the track's colour, its blob scored by the search's network (beyond the paper).

Paper 1's ODM thresholds every frame on the found hue interval and takes the ball's centroid.
With the default ACD mode, the blob ODM chose is also scored, P(ball), by the network that
chose the colour (`pipelines.ball.acd.ballness`), for the start rules and the viewer; and where
that blob is no ball while the track coasts or no track runs, the whole frame's best blobs are
scored instead (`ScoredOdm._whole_frame`). `BallPipeline` owns the track; this, what one
frame's ODM reports.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

import numpy as np
from tracklens.pipelines.ball.acd import Candidate, HueInterval
from tracklens.pipelines.ball.acd.ballness import BallnessScorer, blob_confidence
from tracklens.pipelines.ball.config import BallPipelineConfig
from tracklens.pipelines.ball.odm import (
    Detection,
    OdmConfig,
    OdmResult,
    ball_candidates,
    detect_ball,
)

# the rescue scores this many of the whole frame's blobs (`_whole_frame`)
_RESCUE_BLOBS = 4


@dataclass(frozen=True)
class Expected:
    """What the track expects of this frame's ball (all None without a track)."""

    centre_px: tuple[float, float] | None = None
    radius_px: float | None = None
    coasting: bool = False  # the track had no measurement on the last frame


class ScoredOdm:
    """One frame's ODM on a colour, its detection scored (with a scorer) and, where it is no
    ball while a track coasts or none runs, rescued from the whole frame."""

    def __init__(self, config: BallPipelineConfig, scorer: BallnessScorer | None) -> None:
        self.config = config
        self.scorer = scorer

    def detect(
        self,
        image: np.ndarray,
        hue: HueInterval,
        s_floor: int | None,
        expected: Expected,
        chosen: Candidate | None = None,
    ) -> OdmResult:
        """ODM on `hue` (S from `s_floor` where that is under ODM's own floor) near the expected
        ball, its detection scored; `chosen`: the blob a search chose on this very frame, whose
        confidence vouches for the same blob (`_vouched`)."""
        odm_config = self.config.odm
        if s_floor is not None and s_floor < odm_config.s_min:
            odm_config = replace(odm_config, s_min=s_floor)
        found = detect_ball(
            image,
            hue,
            odm_config,
            background=self.config.background,
            predicted_px=expected.centre_px,
            predicted_radius_px=expected.radius_px,
        )
        odm = _vouched(self._scored(image, found), chosen)
        if self._rescuable(odm, odm_config, expected):
            odm = _vouched(self._whole_frame(image, hue, odm_config, odm), chosen)
        return odm

    def _rescuable(self, odm: OdmResult, odm_config: OdmConfig, expected: Expected) -> bool:
        """Whether ODM's blob is to be weighed against the whole frame's (`_whole_frame`): a
        blob of the default mode scored under `restart_min_confidence`, where no track expects
        the ball or the track coasts."""
        det = odm.detection
        doubtful = det is not None and det.confidence is not None and not self._credible(det)
        unsure = expected.centre_px is None or expected.coasting
        default = odm_config.mode == "default"  # literal: every pixel, no blob to choose
        return self.config.whole_frame_rescue and default and unsure and doubtful

    def _credible(self, det: Detection) -> bool:
        """Whether a scored detection is ball enough to restart a track on."""
        return det.confidence is not None and det.confidence >= self.config.restart_min_confidence

    def _whole_frame(
        self, image: np.ndarray, hue: HueInterval, odm_config: OdmConfig, near: OdmResult
    ) -> OdmResult:
        """Beyond the paper: ODM's blob is no ball (a speck of the ball's hue) where a coasting
        track's window holds nothing better, which stands in the way of ODM's own fallback to
        the whole frame, or where with no track a crisp speck outscores a shaded, noisy ball by
        shape alone. So the whole frame's best few blobs by shape (without the track's place or
        size: the size may be what went wrong, ranged off the ground while the ball flew) are
        scored, and the most ball-like is taken if it is a ball (P(ball) at least
        `restart_min_confidence`, above ODM's blob's). On ball2 at 1280x720: a ball thrown back
        into view far from the coasting prediction; darkened and noisy, a lost ball the search
        had just found again on the same frame."""
        mask, found = ball_candidates(
            image, hue, odm_config, background=self.config.background, count=_RESCUE_BLOBS
        )
        kept = near.detection
        assert kept is not None and kept.confidence is not None  # `_rescuable` said so
        scored = [self._score(image, d) for d in found]
        best = max(scored, key=lambda d: d.confidence or 0.0, default=None)
        if best is None or not self._credible(best):
            return near
        assert best.confidence is not None  # `_credible` said so
        if best.confidence <= kept.confidence:
            return near
        return OdmResult(mask, best, passed_over=kept.confidence)

    def _scored(self, image: np.ndarray, odm: OdmResult) -> OdmResult:
        """The ODM's detection with its P(ball), for the start rules and the viewer.

        A running track is not held to it: the network rates a far, small rendered ball low
        (0.1-0.4 on exp1's far stretch), and refusing those lost 8 % of exp1's tracked frames;
        on ball2.mp4 refusing under half the threshold cost 11 points of hits for 10 points
        fewer false detections."""
        det = odm.detection
        return odm if det is None else replace(odm, detection=self._score(image, det))

    def _score(self, image: np.ndarray, det: Detection) -> Detection:
        """`det` with the network's P(ball) for its pixels (unchanged without a scorer)."""
        if self.scorer is None:
            return det
        p, _, _ = blob_confidence(self.scorer, image, det.contour)
        return replace(det, confidence=p)


def _vouched(odm: OdmResult, chosen: Candidate | None) -> OdmResult:
    """The detection's P(ball) raised to the search's where the search chose this very blob
    on this very frame (beyond the paper: the sweep's hue windows can frame the ball better
    than the one interval ODM thresholds on, and its confidence is for the same pixels)."""
    det = odm.detection
    if det is None or det.confidence is None or chosen is None or chosen.confidence is None:
        return odm
    if math.hypot(det.u - chosen.centre[0], det.v - chosen.centre[1]) > chosen.radius:
        return odm
    confidence = max(det.confidence, chosen.confidence)
    return replace(odm, detection=replace(det, confidence=confidence))

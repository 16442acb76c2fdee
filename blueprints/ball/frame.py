"""One frame's results as archetypes, with a Clear for whatever the frame does not have."""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import numpy as np
import rerun as rr
from tracklens.blueprints.archetypes import CLEAR, log_segmentation, scalar_or_clear
from tracklens.blueprints.ball.paths import (
    ACD_CHOSEN,
    ACD_SCORES,
    BEARING,
    CAMERA_TRUTH,
    CHOSEN,
    CONTOURS,
    DETECTION,
    DISTANCE,
    ENCLOSING,
    EVENTS,
    IMAGE,
    INNOVATION,
    MASK,
    MODEL_PROBABILITY,
    NIS,
    NIS_BOUNDS,
    TD_COVARIANCE,
    TD_MEASUREMENT,
    TD_TRACK,
    TD_TRUTH,
    TURN_COMMAND,
)
from tracklens.blueprints.ball.scene import log_scene_frame
from tracklens.blueprints.ball.style import (
    CLASS_BALL,
    CLASS_FOREGROUND,
    COASTING_RGB,
    N_SIGMA,
    TRACK_RGB,
    acd_bars,
)
from tracklens.blueprints.common import (
    CHI2_2_LOWER_95,
    CHI2_2_UPPER_95,
    closed,
    covariance_ellipse,
    hue_rgb,
    topdown,
)
from tracklens.blueprints.recorder import Recorder
from tracklens.blueprints.video import FrameLogger
from tracklens.pipelines.ball.acd import Candidate
from tracklens.pipelines.ball.result import IMM_MODELS, BallFrameResult, TrackState


@dataclass(frozen=True)
class BallTruthView:
    """The simulator's truth for the ball, as the app hands it over (no drivers types here).

    x_m, y_m: ball centre in the robot frame (m); u, v, radius_px: its image (px, NaN when it
    projects behind the camera); visible_fraction: 0..1 of the ball's disc not occluded/cropped.
    """

    x_m: float
    y_m: float
    u: float
    v: float
    radius_px: float
    visible_fraction: float


_NIS_BOUNDS = rr.Scalars([CHI2_2_LOWER_95, CHI2_2_UPPER_95])


def _bearing_deg(x: float, y: float) -> float:
    return math.degrees(math.atan2(y, x))


def mask_classes(result: BallFrameResult) -> np.ndarray | None:
    """The SegmentationImage for this frame: ACD foreground (1) under the ODM ball mask (2).

    Any non-zero mask pixel counts (0/1 and 0/255 masks both work).
    """
    fg = None if result.acd is None else result.acd.foreground
    ball = None if result.odm is None else result.odm.mask
    if fg is None and ball is None:
        return None
    if ball is not None:
        ball = cv2.threshold(np.asarray(ball, np.uint8), 0, CLASS_BALL, cv2.THRESH_BINARY)[1]
    if fg is None:
        return ball
    fg = cv2.threshold(np.asarray(fg, np.uint8), 0, CLASS_FOREGROUND, cv2.THRESH_BINARY)[1]
    return fg if ball is None else cv2.max(fg, ball)


def candidate_label(c: Candidate) -> str:
    """A candidate's label: its P(ball) where the learned scorer gave one, else its score."""
    if not math.isnan(c.confidence):
        return f"P(ball) {c.confidence:.2f}, hue {c.interval}, r {c.radius:.0f}px"
    return f"hue {c.interval}: err {c.relative_error:.3f}, score {c.score:.3f}, r {c.radius:.0f}px"


def _log_camera(
    rec: Recorder,
    result: BallFrameResult,
    image_bgr: np.ndarray,
    truth: BallTruthView | None,
    frames: FrameLogger,
) -> None:
    frames.log(rec, IMAGE, image_bgr)
    log_segmentation(rec, MASK, mask_classes(result))

    acd = result.acd
    if acd is None or not acd.candidates:
        rec.log(CONTOURS, CLEAR)
        rec.log(ENCLOSING, CLEAR)
    else:
        colors = np.array([hue_rgb(c.interval.centre) for c in acd.candidates], dtype=np.uint8)
        labels = [candidate_label(c) for c in acd.candidates]
        rec.log(
            CONTOURS,
            rr.LineStrips2D(
                [closed(c.contour) for c in acd.candidates], colors=colors, labels=labels
            ),
        )
        rec.log(
            ENCLOSING,
            rr.Ellipses2D(
                centers=np.array([c.centre for c in acd.candidates], dtype=np.float32),
                half_sizes=np.repeat(
                    np.array([[c.radius] for c in acd.candidates], dtype=np.float32), 2, axis=1
                ),
                colors=colors,
                labels=labels,
            ),
        )
    chosen = None if acd is None else acd.chosen
    if acd is None or chosen is None:
        rec.log(CHOSEN, CLEAR)
    else:
        rec.log(
            CHOSEN,
            rr.Ellipses2D(
                centers=[chosen.centre],
                half_sizes=[(chosen.radius, chosen.radius)],
                labels=f"ACD chosen: {candidate_label(chosen)} ({acd.mode})",
            ),
            rr.LineStrips2D([closed(chosen.contour)]),
        )

    det = None if result.odm is None else result.odm.detection
    if det is None:
        rec.log(DETECTION, CLEAR)
    else:
        hue = "" if result.hue is None else f"hue {result.hue}, "
        # A clipped ball refused as a track start is refused as clipped: the refusal says so.
        rec.log(
            DETECTION,
            rr.Points2D(
                [(det.u, det.v)],
                labels=f"ball {hue}({det.u:.0f}, {det.v:.0f}) r {det.radius_px:.0f}px"
                + (", cut by the border" if result.clipped and result.refusal is None else "")
                + range_label(result),
            ),
            rr.Ellipses2D(centers=[(det.u, det.v)], half_sizes=[(det.radius_px, det.radius_px)]),
            rr.LineStrips2D([closed(det.contour)]),
        )

    if truth is None or not (math.isfinite(truth.u) and math.isfinite(truth.v)):
        rec.log(CAMERA_TRUTH, CLEAR)
    else:
        r = truth.radius_px if math.isfinite(truth.radius_px) else 0.0
        rec.log(
            CAMERA_TRUTH,
            rr.Ellipses2D(
                centers=[(truth.u, truth.v)],
                half_sizes=[(r, r)],
                labels=f"truth (visible {truth.visible_fraction:.0%})",
            ),
        )


def range_label(result: BallFrameResult) -> str:
    """How the detection was ranged (and its height off the ground), or why it started no track."""
    if result.refusal is not None:
        return f", no track: {result.refusal.reason}"
    if result.range_source is None:
        return ""
    return f", range from {result.range_source}, z {result.ball_height_m:.2f} m"


def _log_acd(rec: Recorder, result: BallFrameResult) -> None:
    """The hue sweep, on frames where ACD ran. Between runs the last sweep stays on screen: its
    winner is the colour still in use (the camera overlays of its candidates do not stay)."""
    acd = result.acd
    if acd is None:
        return
    scores = np.asarray(acd.interval_scores, dtype=np.float64)
    if not np.isfinite(scores).any():
        rec.log(ACD_SCORES, CLEAR)
    else:
        keep = np.flatnonzero(np.isfinite(scores))
        ivs = [acd.intervals[i] for i in keep]
        centres, half_sizes = acd_bars(ivs, scores[keep].tolist())
        rec.log(
            ACD_SCORES,
            rr.Boxes2D(
                centers=centres,
                half_sizes=half_sizes,
                colors=np.array([hue_rgb(iv.centre) for iv in ivs], dtype=np.uint8),
                labels=[
                    f"hue {iv}: score {sc:.3f}" for iv, sc in zip(ivs, scores[keep], strict=True)
                ],
            ),
        )
    chosen = acd.chosen
    if chosen is None:
        rec.log(ACD_CHOSEN, CLEAR)
    else:
        centres, half_sizes = acd_bars([chosen.interval], [chosen.score])
        rec.log(
            ACD_CHOSEN,
            rr.Boxes2D(
                centers=centres,
                half_sizes=half_sizes,
                labels=f"frame {result.frame}: chosen hue {chosen.interval}, "
                f"score {chosen.score:.3f} ({acd.mode})",
            ),
        )


def _log_topdown_and_plots(
    rec: Recorder, result: BallFrameResult, truth: BallTruthView | None
) -> None:
    z = result.measurement
    if z is None:
        rec.log(TD_MEASUREMENT, CLEAR)
        scalar_or_clear(rec, f"{DISTANCE}/measurement", None)
        scalar_or_clear(rec, f"{BEARING}/measurement", None)
    else:
        zx, zy = float(z[0]), float(z[1])
        parts: list[rr.AsComponents] = [
            rr.Points2D(topdown(np.array([[zx, zy]])), labels=f"measurement ({zx:.2f}, {zy:.2f}) m")
        ]
        if result.measurement_cov is not None:
            parts.append(
                rr.LineStrips2D([topdown(covariance_ellipse(z, result.measurement_cov, N_SIGMA))])
            )
        rec.log(TD_MEASUREMENT, *parts)
        scalar_or_clear(rec, f"{DISTANCE}/measurement", math.hypot(zx, zy))
        scalar_or_clear(rec, f"{BEARING}/measurement", _bearing_deg(zx, zy))

    track = result.track
    if track is None:
        rec.log(TD_TRACK, CLEAR)
        rec.log(TD_COVARIANCE, CLEAR)
        scalar_or_clear(rec, f"{DISTANCE}/track", None)
        scalar_or_clear(rec, f"{BEARING}/track", None)
    else:
        px, py, vx, vy = (float(a) for a in np.asarray(track.x).reshape(-1)[:4])
        rgb = COASTING_RGB if result.state == TrackState.COASTING else TRACK_RGB
        p = topdown(np.array([[px, py]]))
        rec.log(
            TD_TRACK,
            rr.Points2D(
                p,
                colors=rgb,
                labels=f"track {result.state}: ({px:.2f}, {py:.2f}) m, "
                f"{math.hypot(vx, vy):.2f} m/s",
            ),
            # 1 s of motion; topdown is linear, so it maps vectors as well as points.
            rr.Arrows2D(origins=p, vectors=topdown(np.array([[vx, vy]])), colors=rgb),
        )
        rec.log(
            TD_COVARIANCE,
            rr.LineStrips2D(
                [
                    topdown(
                        covariance_ellipse(np.array([px, py]), np.asarray(track.P)[:2, :2], N_SIGMA)
                    )
                ],
                colors=rgb,
            ),
        )
        scalar_or_clear(rec, f"{DISTANCE}/track", math.hypot(px, py))
        scalar_or_clear(rec, f"{BEARING}/track", _bearing_deg(px, py))

    if truth is None:
        rec.log(TD_TRUTH, CLEAR)
        scalar_or_clear(rec, f"{DISTANCE}/truth", None)
        scalar_or_clear(rec, f"{BEARING}/truth", None)
    else:
        rec.log(TD_TRUTH, rr.Points2D(topdown(np.array([[truth.x_m, truth.y_m]]))))
        scalar_or_clear(rec, f"{DISTANCE}/truth", math.hypot(truth.x_m, truth.y_m))
        scalar_or_clear(rec, f"{BEARING}/truth", _bearing_deg(truth.x_m, truth.y_m))

    inn = result.innovation
    if inn is None:
        rec.log(INNOVATION, CLEAR)
        scalar_or_clear(rec, f"{NIS}/nis", None)
    else:
        y = np.asarray(inn.y, dtype=np.float64).reshape(-1)
        if np.isfinite(y[:2]).all():
            rec.log(INNOVATION, rr.Scalars(y[:2]))
        else:
            rec.log(INNOVATION, CLEAR)
        scalar_or_clear(rec, f"{NIS}/nis", float(inn.nis))
    rec.log(NIS_BOUNDS, _NIS_BOUNDS)
    probabilities = result.mode_probabilities or {}
    for model in IMM_MODELS:
        scalar_or_clear(rec, f"{MODEL_PROBABILITY}/{model}", probabilities.get(model))


def event_level(text: str) -> rr.TextLogLevel:
    """TextLog level of a pipeline event: losing the ball is a warning, the rest is info."""
    return rr.TextLogLevel.WARN if "lost" in text.lower() else rr.TextLogLevel.INFO


def log_frame(
    rec: Recorder,
    result: BallFrameResult,
    image_bgr: np.ndarray,
    truth: BallTruthView | None = None,
    *,
    jpeg_quality: int = 80,
    frames: FrameLogger | None = None,
) -> None:
    """Log everything of one frame. The caller has set the timelines on `rec` in this thread.

    Encodes the image here (`frames`: the video mode, JPEG at `jpeg_quality` when not given):
    call it from the logging thread (app.outputs.rerun_sink), not the control path. Styling comes
    from `log_static`, which must have been called once on `rec` (with the same video mode).
    """
    _log_camera(rec, result, image_bgr, truth, frames or FrameLogger(jpeg_quality=jpeg_quality))
    _log_acd(rec, result)
    _log_topdown_and_plots(rec, result, truth)
    log_scene_frame(rec, result, truth)
    scalar_or_clear(rec, TURN_COMMAND, result.turn_rate)
    for text in result.events:
        rec.log(EVENTS, rr.TextLog(text, level=event_level(text)))


@dataclass(frozen=True)
class BallFrame:
    """One ball frame, as the run hands it to the sink (blueprints.items.FrameItem)."""

    result: BallFrameResult
    image: np.ndarray  # BGR, not to be changed once handed over
    truth: BallTruthView | None = None  # the simulator's, when it has one

    def log_to(self, rec: Recorder, frames: FrameLogger) -> None:
        log_frame(rec, self.result, self.image, self.truth, frames=frames)

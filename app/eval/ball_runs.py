"""One ball-tracker run on a simulator scenario, straight through the pipeline (no Rerun, no
asyncio), kept frame by frame beside the simulator's truth."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from tracklens.app.sources.conversions import odometry_reading, pinhole_from_sim
from tracklens.drivers.messages import CameraFrame, Odometry
from tracklens.drivers.sim import BallSimulator, BallTruth
from tracklens.pipelines.ball.config import BallPipelineConfig
from tracklens.pipelines.ball.pipeline import BallPipeline
from tracklens.pipelines.ball.result import BallFrameResult, TrackState


@dataclass(frozen=True)
class BallRunRecord:
    """Per camera frame (N frames): arrays aligned on the frame index. nan where absent."""

    t_s: np.ndarray  # time since the first frame
    truth_xy: np.ndarray  # (N, 2) the ball in the true robot frame, m
    visible: np.ndarray  # visible fraction of the ball's silhouette, 0..1
    estimate_xy: np.ndarray  # (N, 2) the track's position after the frame
    tracking: np.ndarray  # bool: state TRACKING (a measurement was used)
    innovation_xy: np.ndarray  # (N, 2) z - H x-bar on frames with an update
    predicted_xy: np.ndarray  # (N, 2) H x-bar on those frames (= z - y)
    nis: np.ndarray  # on frames with an update that was used


def run_ball(
    scenario: str,
    *,
    hue: int = 0,
    saturation: int = 230,
    light: float = 1.0,
    seed: int = 0,
    duration_s: float | None = None,
    config: BallPipelineConfig | None = None,
) -> BallRunRecord:
    """Run the default pipeline over the scenario (to its end, or `duration_s`)."""
    sim = BallSimulator(scenario, ball_hue=hue, ball_saturation=saturation, light=light, seed=seed)
    pipeline = BallPipeline(config or BallPipelineConfig(), pinhole_from_sim(sim.camera))
    rows: list[tuple[BallTruth, BallFrameResult]] = []
    last: BallFrameResult | None = None
    for m in sim.stream(duration_s):
        if isinstance(m, Odometry):
            pipeline.on_odometry(odometry_reading(m))
        elif isinstance(m, CameraFrame):
            last = pipeline.on_frame(m.stamp_ns, m.image)
        elif isinstance(m, BallTruth) and last is not None and last.frame == m.frame:
            rows.append((m, last))
    return _record(rows)


def _record(rows: list[tuple[BallTruth, BallFrameResult]]) -> BallRunRecord:
    n = len(rows)
    nan2 = np.full((n, 2), np.nan)
    est, innov, pred = nan2.copy(), nan2.copy(), nan2.copy()
    nis = np.full(n, np.nan)
    tracking = np.zeros(n, bool)
    for k, (_, r) in enumerate(rows):
        if r.track is not None:
            est[k] = r.track.x[:2]
        tracking[k] = r.state is TrackState.TRACKING
        if r.innovation is not None and r.measurement is not None and tracking[k]:
            innov[k] = r.innovation.y
            pred[k] = r.measurement - r.innovation.y
            nis[k] = r.innovation.nis
    t0 = rows[0][0].stamp_ns if rows else 0
    return BallRunRecord(
        t_s=np.array([(t.stamp_ns - t0) * 1e-9 for t, _ in rows]),
        truth_xy=np.array([(t.x_m, t.y_m) for t, _ in rows]).reshape(n, 2),
        visible=np.array([t.visible_fraction for t, _ in rows]),
        estimate_xy=est,
        tracking=tracking,
        innovation_xy=innov,
        predicted_xy=pred,
        nis=nis,
    )

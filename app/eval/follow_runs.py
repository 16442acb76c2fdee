"""One closed-loop follower run on an indoor scenario (FollowRun driving FollowSimulator, no
Rerun), kept step by step beside the simulator's truth."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from tracklens.app.outputs.follow_csv import TruthRow
from tracklens.app.runs.follow import FollowRun
from tracklens.app.runs.follow_session import follow_defaults
from tracklens.app.sources.conversions import follow_cameras_from_sim
from tracklens.pipelines.follow.config import FollowConfig
from tracklens.pipelines.follow.pipeline import FollowPipeline
from tracklens.pipelines.follow.result import FollowState, FollowStepResult


@dataclass(frozen=True)
class FollowRunRecord:
    """Per control step with truth (N steps), aligned arrays."""

    t_s: np.ndarray
    distance_m: np.ndarray  # true target distance
    clearance_m: np.ndarray
    collided: np.ndarray  # bool
    visible: np.ndarray  # the larger of the two cameras' visible fractions of the target
    detected: np.ndarray  # bool: some camera detected the target
    following: np.ndarray  # bool: state following or avoiding
    follow_distance_m: float  # the steering's following distance (full speed beyond it)


class _Steps:
    """A tracks writer keeping what the metrics need, in memory."""

    def __init__(self) -> None:
        self.rows: list[tuple[FollowStepResult, TruthRow]] = []

    def write(self, result: FollowStepResult, stop_reason: str, truth: TruthRow | None) -> None:
        if truth is not None:
            self.rows.append((result, truth))


def run_follow(scenario: str, *, seed: int = 0, duration_s: float | None = None) -> FollowRunRecord:
    from tracklens.drivers.sim.indoor import FollowSimulator, FollowTruth

    sim = FollowSimulator(scenario, seed=seed)
    config = FollowConfig(**follow_defaults(sim.info))
    pipeline = FollowPipeline(config, follow_cameras_from_sim(sim.cameras))
    steps = _Steps()
    run = FollowRun(
        pipeline,
        sim,
        truth_type=FollowTruth,
        tracks=steps,  # type: ignore[arg-type]
        laser_x_m=sim.laser.x_m,
    )
    for message in sim.stream(duration_s):
        run.handle(message)
    run.finish()
    rows = steps.rows
    t0 = rows[0][0].stamp_ns if rows else 0
    following = (FollowState.FOLLOWING, FollowState.AVOIDING)
    return FollowRunRecord(
        t_s=np.array([(r.stamp_ns - t0) * 1e-9 for r, _ in rows]),
        distance_m=np.array([t.distance_m for _, t in rows]),
        clearance_m=np.array([t.clearance_m for _, t in rows]),
        collided=np.array([t.collided for _, t in rows], bool),
        visible=np.array([max(t.visible.values(), default=0.0) for _, t in rows]),
        detected=np.array([any(v.detected for v in r.cameras) for r, _ in rows], bool),
        following=np.array([r.state in following for r, _ in rows], bool),
        follow_distance_m=config.steering.follow_m,
    )

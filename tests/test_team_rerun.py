"""The team's Rerun view, written to a .rrd through the run's sink and read back."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from tracklens.app.outputs.rerun_sink import RerunSink, open_recording
from tracklens.blueprints import ball as ball_blueprint
from tracklens.blueprints import team as team_blueprint
from tracklens.blueprints.items import ItemLog
from tracklens.blueprints.video import FrameLogger

from tests.rrd import Recording

P = np.diag([0.01, 0.02, 0.1, 0.1])
P2 = P[:2, :2]


def view(truth: tuple[float, float] | None) -> team_blueprint.TeamView:
    return team_blueprint.TeamView(
        "robot1",
        {"robot1": (-3.0, -0.5, 0.2), "robot2": (0.5, -3.2, 1.5)},
        {"robot2": (np.array([0.1, 0.0, 0.0, 0.0]), P)},
        (np.array([0.05, 0.0, 0.0, 0.0]), P),
        "team",
        truth,
        None,
        0.05 if truth else None,
        2,
    )


def test_the_team_view_logs_robots_estimates_fused_truth_and_errors(tmp_path: Path) -> None:
    path = tmp_path / "team.rrd"
    rec = open_recording(
        "tracklens-test",
        save=path,
        connect=None,
        blueprint=team_blueprint.blueprint(),
        properties={},
        recording_name="team",
    )
    team_blueprint.log_static(rec)
    sink = RerunSink(rec, ItemLog(FrameLogger()))
    sink.submit(0, 1_000, view((0.0, 0.0)))
    sink.submit(1, 2_000, view(None))
    sink.close()
    assert sink.errors == 0
    entities = Recording(path).entities()
    for entity in (
        team_blueprint.FIELD,
        f"{team_blueprint.ROBOTS}/robot1",
        f"{team_blueprint.ROBOTS}/robot2",
        f"{team_blueprint.ESTIMATES}/robot2",
        f"{team_blueprint.ESTIMATES}/robot2/covariance",
        team_blueprint.FUSED,
        team_blueprint.TRUTH,
        f"{team_blueprint.ERROR}/team",
        team_blueprint.MEMBERS,
    ):
        assert "/" + entity in entities, (entity, sorted(entities))
    frames = Recording(path).frames_with(team_blueprint.TRUTH, "Points2D:positions")
    assert frames == [0]  # cleared at frame 1, where the truth is not known
    # the fused estimate in the ball's 3-D view, in robot1's frame: (0.05, 0) seen from
    # (-3, -0.5) heading 0.2 rad
    fused = Recording(path).value_at(ball_blueprint.SCENE_FUSED, "Ellipsoids3D:centers", 0)
    expected, _ = team_blueprint.in_robot_frame((-3.0, -0.5, 0.2), np.array([0.05, 0.0]), P2)
    np.testing.assert_allclose(fused[0][:2], expected, atol=1e-5)
    assert 3.0 < float(np.hypot(*fused[0][:2])) < 3.2


def test_a_field_estimate_in_the_robot_frame_keeps_its_shape() -> None:
    # a robot at (1, 2) facing +y (90 degrees) sees a ball 1 m ahead of it in the field's +y
    mean, cov = team_blueprint.in_robot_frame(
        (1.0, 2.0, np.pi / 2), np.array([1.0, 3.0]), np.diag([0.04, 0.01])
    )
    np.testing.assert_allclose(mean, [1.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(cov, np.diag([0.01, 0.04]), atol=1e-12)  # field y is its x

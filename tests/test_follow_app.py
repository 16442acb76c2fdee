"""The follower app: the closed-loop run loop's safety rules on a scripted world (fakes), and
`tracklens run --pipeline follow` end to end on the indoor simulator."""

from __future__ import annotations

import csv
import math
from pathlib import Path

import numpy as np
import pytest
from tracklens.app.health import STALE_NS
from tracklens.app.outputs.follow_csv import COLUMNS, FollowTracksWriter
from tracklens.app.runs.follow import FollowRun
from tracklens.drivers.messages import CameraFrame, LaserScan, PanTiltState
from tracklens.pipelines.follow.result import FollowState

from tests.cli_tools import run_tracklens
from tests.follow_fakes import PERIOD_NS, FakeFollower, FakeTruth, FakeWorld

# ---------------------------------------------------------------------------------------------
# The scripted world and follower (tests/follow_fakes.py), driven through the run loop


def drive(world: FakeWorld, tmp_path: Path | None = None, **kw) -> tuple[FollowRun, FakeFollower]:
    follower = FakeFollower()
    tracks = FollowTracksWriter(tmp_path / "f.csv") if tmp_path is not None else None
    run = FollowRun(follower, world, truth_type=FakeTruth, tracks=tracks, **kw)
    for message in world.stream():
        run.handle(message)
    run.finish()
    if tracks is not None:
        tracks.close()
    return run, follower


def rows(path: Path) -> list[dict[str, str]]:
    with path.open() as f:
        return list(csv.DictReader(f))


# ---------------------------------------------------------------------------------------------
# The run loop's rules


def test_one_step_and_one_csv_row_per_frame_instant(tmp_path):
    run, follower = drive(FakeWorld(), tmp_path)
    table = rows(tmp_path / "f.csv")
    assert tuple(table[0].keys()) == COLUMNS
    assert [int(r["frame"]) for r in table] == list(range(40))
    assert [int(r["stamp_ns"]) for r in table] == [k * PERIOD_NS for k in range(40)]
    assert all(c == {"left": True, "right": True} for c in follower.calls)
    assert table[10]["truth_distance_m"] == "2.0000" and table[10]["truth_left_visible"] == "1.000"
    assert run.summary.frames == 40
    # Every step publishes both pan/tilt commands and one velocity command.
    assert len(run.commands.pan_tilt) == 80
    assert len(run.commands.velocity) == 40


def test_the_robot_stays_still_until_the_target_is_seen_then_moves(tmp_path):
    world = FakeWorld()
    run, _ = drive(world, tmp_path)
    table = rows(tmp_path / "f.csv")
    before = table[:5]
    assert all(r["linear"] == "0.0000" and r["angular"] == "0.0000" for r in before)
    assert all(r["state"] == "waiting" for r in before)
    assert all(float(r["truth_robot_x"]) == 0.0 for r in table[:6])
    assert all(c.linear_x == 0.0 for c in world.velocity[:5])
    assert world.velocity[5].linear_x == 0.5
    assert float(table[7]["truth_robot_x"]) > 0.0
    assert run.summary.first_detection == 5 and run.summary.first_motion == 5
    assert any("stop: waiting for a target" in e for e in run.summary.events)
    assert any("target acquired" in e for e in run.summary.events)


def test_a_lost_target_is_a_zero_command_at_that_step_and_an_event(tmp_path):
    world = FakeWorld()
    run, _ = drive(world, tmp_path)
    table = rows(tmp_path / "f.csv")
    assert table[29]["state"] == "following" and table[30]["state"] == "lost"
    lost = world.velocity[30]
    assert (lost.linear_x, lost.angular_z) == (0.0, 0.0) and lost.reason == "target lost"
    assert table[30]["stop_reason"] == "target lost"
    assert any(e == "frame 30: stop: target lost" for e in run.summary.events)
    # One stop event per reason, not one per stopped step.
    assert sum("stop: target lost" in e for e in run.summary.events) == 1
    x = [float(r["truth_robot_x"]) for r in table]
    assert x[30] > x[29] and x[31] == x[30]  # the stop acts from the next period


def test_a_stale_laser_stops_the_robot_and_says_why(tmp_path):
    world = FakeWorld(laser_until=12)
    run, _ = drive(world, tmp_path)
    table = rows(tmp_path / "f.csv")
    # Last scan at frame 10 (+1 ns): frames 11..14 are within 200 ms of it, 15 is not.
    assert table[14]["state"] == "following" and float(table[14]["linear"]) == 0.5
    assert table[15]["state"] == "stopped" and float(table[15]["linear"]) == 0.0
    assert table[15]["stop_reason"].startswith("stale input: laser scan 250 ms old")
    assert world.velocity[15].reason.startswith("stale input: laser")
    assert run.summary.stale_stops >= 1
    assert any("stop: stale input: laser" in e for e in run.summary.events)


def test_no_frames_while_moving_is_a_stale_stop_between_steps():
    world = FakeWorld(frames_until=20)
    drive(world)
    stale = [c for c in world.velocity if c.reason.startswith("stale input: no camera frame")]
    assert len(stale) == 1
    assert stale[0].linear_x == 0.0 and stale[0].stamp_ns - 19 * PERIOD_NS > STALE_NS
    assert stale[0].stamp_ns - 19 * PERIOD_NS <= STALE_NS + PERIOD_NS


def test_a_ball_camera_on_the_same_robot_is_not_a_followers_camera():
    """A ball camera's frame, stamped between two frame pairs, stepped the held pair at once
    (and it would have been a third image of the step)."""
    world = FakeWorld()
    follower = FakeFollower()
    run = FollowRun(follower, world, truth_type=FakeTruth)
    for message in world.stream():
        run.handle(message)
        if isinstance(message, CameraFrame) and message.camera_id == "left":
            run.handle(CameraFrame(message.stamp_ns + 1, "ball", message.image))
    run.finish()
    assert run.summary.frames == 40
    assert all(c == {"left": True, "right": True} for c in follower.calls)


def test_a_failed_camera_steps_with_the_other_at_once():
    world = FakeWorld(failed="right", fail_at=10)
    run, follower = drive(world)
    assert follower.calls[9] == {"left": True, "right": True}
    assert all(c == {"left": True, "right": False} for c in follower.calls[10:])
    assert len(follower.calls) == 40
    assert any("camera right failed" in e for e in run.summary.events)
    assert world.velocity[15].linear_x == 0.5


def test_the_same_world_gives_the_same_csv(tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir()
    b.mkdir()
    drive(FakeWorld(), a)
    drive(FakeWorld(), b)
    assert (a / "f.csv").read_text() == (b / "f.csv").read_text()


# ---------------------------------------------------------------------------------------------
# `tracklens run --pipeline follow` on the indoor simulator (closed loop), read back


def _indoor():
    pytest.importorskip("tracklens.drivers.sim.indoor")
    pytest.importorskip("tracklens.pipelines.follow.pipeline")


# the sectors and the safety distance as a user configures them, not the defaults
LASER_CONFIG = """
[follow.laser]
safety_m = 0.55
front_deg = [-20.0, 20.0]
left_deg = [20.0, 100.0]
right_deg = [-100.0, -20.0]
"""


@pytest.fixture(scope="module")
def cli_run(tmp_path_factory) -> Path:
    _indoor()
    out = tmp_path_factory.mktemp("follow")
    (out / "follow.toml").write_text(LASER_CONFIG)
    result = run_tracklens(
        "run", "--pipeline", "follow",
        "--scenario", "known_colour", "--frames", "150", "--config", "follow.toml",
        "--tracks-out", "f.csv", "--save", "f.rrd",
        cwd=out, timeout=600,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert "rerun f.rrd" in result.stdout
    return out


@pytest.mark.slow
def test_cli_writes_one_row_per_frame_with_the_columns(cli_run):
    table = rows(cli_run / "f.csv")
    assert tuple(table[0].keys()) == COLUMNS
    assert [int(r["frame"]) for r in table] == list(range(150))
    assert all(r["state"] in {s.value for s in FollowState} for r in table)
    assert all(r["truth_distance_m"] and r["truth_clearance_m"] for r in table)


@pytest.mark.slow
def test_cli_robot_moves_after_the_target_is_seen_and_not_before(cli_run):
    table = rows(cli_run / "f.csv")
    seen = [r["left_detected"] == "1" or r["right_detected"] == "1" for r in table]
    moving = [float(r["linear"]) != 0.0 or float(r["angular"]) != 0.0 for r in table]
    first = seen.index(True)
    assert not any(moving[:first])
    assert sum(moving[first:]) > 100
    x0, y0 = float(table[0]["truth_robot_x"]), float(table[0]["truth_robot_y"])
    for r in table[: first + 1]:  # the first command acts from the next step
        assert (float(r["truth_robot_x"]), float(r["truth_robot_y"])) == (x0, y0)
    x, y = float(table[-1]["truth_robot_x"]), float(table[-1]["truth_robot_y"])
    assert math.hypot(x - x0, y - y0) > 1.0


@pytest.mark.slow
def test_cli_rrd_has_images_regions_grid_laser_and_command(cli_run):
    from tracklens.blueprints import follow

    from tests.rrd import Recording

    rec = Recording(cli_run / "f.rrd")
    frames = list(range(150))
    for cid in ("left", "right"):
        assert rec.frames_with(follow.image_entity(cid), "EncodedImage:blob") == frames
        assert len(rec.frames_with(follow.region_entity(cid), "SegmentationImage:buffer")) > 140
        assert rec.frames_with(follow.grid_entity(cid), "Boxes2D:centers") == frames
    assert rec.frames_with(follow.TD_LASER, "Points2D:positions") == frames
    assert rec.frames_with(follow.TD_COMMAND, "Arrows2D:vectors") == frames
    assert rec.frames_with(follow.TD_SECTORS, "LineStrips2D:strips") == frames
    # each frame's wedges span the configured sectors, and say the configured distance
    front = np.asarray(rec.value_at(follow.TD_SECTORS, "LineStrips2D:strips", 10)[0])
    half_angle = np.degrees(np.arctan2(np.abs(front[1:-1, 0]), np.abs(front[1:-1, 1]))).max()
    assert half_angle == pytest.approx(20.0, abs=0.5)
    labels = [rec.value_at(follow.TD_SECTORS, "LineStrips2D:labels", f) for f in frames]
    states = {label.split("(")[1] for each in labels if each for label in each}
    assert states <= {"clear)", "within 55 cm)"}, states
    assert len(rec.frames_with(follow.TD_TARGET, "Points2D:positions")) > 100
    assert rec.frames_with(follow.TD_TRUTH, "Points2D:positions") == frames
    texts = [t[0] for t in rec.values(follow.EVENTS, "TextLog:text") if t]
    assert "target acquired" in texts
    assert rec.values("__properties/tracklens", "pipeline", static=True) == [["follow"]]


@pytest.mark.slow
def test_scenarios_lists_the_follow_scenarios_with_their_pipeline(tmp_path):
    _indoor()
    result = run_tracklens("scenarios", cwd=tmp_path, timeout=120)
    assert result.returncode == 0
    lines = {line.split()[0]: line for line in result.stdout.splitlines()}
    assert "--pipeline ball" in lines["exp1"]
    assert "--pipeline follow" in lines["known_colour"]
    assert "--pipeline follow" in lines["camera_failure"]


@pytest.mark.slow
def test_an_unknown_follow_scenario_is_a_user_error(tmp_path):
    _indoor()
    result = run_tracklens(
        "run", "--pipeline", "follow", "--scenario", "nope", cwd=tmp_path, timeout=120
    )  # (a ball scenario's name says it is one: tests/test_hostile_cli.py)
    assert result.returncode == 2
    assert result.stderr.startswith("tracklens: error:") and "known_colour" in result.stderr


# ---------------------------------------------------------------------------------------------
# The acceptance tests: every scenario, closed loop, to its end


class _Rows:
    """A tracks writer that keeps the rows in memory."""

    def __init__(self) -> None:
        self.rows: list[dict[str, str]] = []
        self.last = None

    def write(self, result, stop_reason, truth) -> None:
        from tracklens.app.outputs.follow_csv import row

        self.rows.append(dict(zip(COLUMNS, row(result, stop_reason, truth), strict=True)))
        self.last = result


def _iou(region: np.ndarray | None, truth: np.ndarray) -> float:
    if region is None:
        return 0.0
    union = np.logical_or(region, truth).sum()
    return float(np.logical_and(region, truth).sum() / union) if union else 0.0


def closed_loop(scenario: str, *, blind_from: int | None = None) -> list[dict[str, str]]:
    """Run a scenario to its end in process (no Rerun); `blind_from`: from that frame on both
    cameras see a flat grey image (the target is gone for the follower, not for the truth)."""
    from tracklens.app.runs.follow import FollowRun
    from tracklens.app.runs.follow_session import follow_defaults
    from tracklens.app.sources.conversions import follow_cameras_from_sim
    from tracklens.pipelines.follow.config import FollowConfig
    from tracklens.pipelines.follow.pipeline import FollowPipeline

    indoor = pytest.importorskip("tracklens.drivers.sim.indoor")
    FollowTruth = indoor.FollowTruth
    sim = indoor.FollowSimulator(scenario, seed=0)
    config = FollowConfig(**follow_defaults(sim.info))
    pipeline = FollowPipeline(config, follow_cameras_from_sim(sim.cameras))
    tracks = _Rows()
    run = FollowRun(
        pipeline, sim, truth_type=FollowTruth, tracks=tracks, laser_x_m=sim.laser.x_m
    )  # fmt: skip
    frame = 0
    for message in sim.stream():
        if isinstance(message, FollowTruth):
            frame = message.frame + 1
        if blind_from is not None and isinstance(message, CameraFrame) and frame >= blind_from:
            message = CameraFrame(
                message.stamp_ns, message.camera_id, np.full_like(message.image, 128)
            )
        run.handle(message)
        if isinstance(message, FollowTruth) and tracks.last is not None:
            # The step this truth belongs to was written just now: score its grown regions.
            row = tracks.rows[-1]
            for view, cam in zip(tracks.last.cameras, message.cameras, strict=True):
                row[f"{cam.camera_id}_iou"] = _iou(view.region, cam.target_mask)
    run.finish()
    return tracks.rows


_RUNS: dict[tuple[str, int | None], list[dict[str, str]]] = {}


def scenario_rows(scenario: str, blind_from: int | None = None) -> list[dict[str, str]]:
    _indoor()
    key = (scenario, blind_from)
    if key not in _RUNS:
        _RUNS[key] = closed_loop(scenario, blind_from=blind_from)
    return _RUNS[key]


def _visible(r: dict[str, str]) -> float:
    return max(float(r["truth_left_visible"] or 0.0), float(r["truth_right_visible"] or 0.0))


def _scenarios() -> list[str]:
    try:
        from tracklens.drivers.sim.indoor import FOLLOW_SCENARIOS
    except ImportError:
        return ["known_colour"]
    return list(FOLLOW_SCENARIOS)


@pytest.mark.slow
@pytest.mark.parametrize("scenario", _scenarios())
def test_region_growing_matches_the_truth_mask(scenario):
    """IoU of the grown region against the simulator's mask of the target garment, on every
    frame where a camera sees most of it (the issue's figure: at least 0.9)."""
    table = scenario_rows(scenario)
    ious = [
        r[f"{cam}_iou"]
        for r in table
        for cam in ("left", "right")
        if f"{cam}_iou" in r and float(r[f"truth_{cam}_visible"] or 0.0) > 0.5
    ]
    assert len(ious) > 0.5 * len(table)
    assert np.median(ious) >= 0.9, f"{scenario}: median IoU {np.median(ious):.3f}"


@pytest.mark.slow
def test_unknown_colour_learns_the_movers_colour():
    _indoor()
    from tracklens.app.sources.conversions import (
        follow_cameras_from_sim,
        laser_reading,
        pan_tilt_reading,
    )
    from tracklens.drivers.sim.indoor import FOLLOW_SCENARIOS, FollowSimulator
    from tracklens.pipelines.follow.config import FollowConfig
    from tracklens.pipelines.follow.hsi import hue_distance_deg
    from tracklens.pipelines.follow.pipeline import FollowPipeline

    sim = FollowSimulator("unknown_colour", seed=0)
    pipeline = FollowPipeline(FollowConfig(), follow_cameras_from_sim(sim.cameras))
    frames: dict[str, np.ndarray] = {}
    for m in sim.stream(4.0):
        if isinstance(m, PanTiltState):
            pipeline.on_pan_tilt(pan_tilt_reading(m))
        elif isinstance(m, LaserScan):
            pipeline.on_laser(laser_reading(m))
        elif isinstance(m, CameraFrame):
            frames[m.camera_id] = m.image
            if len(frames) == 2:
                result = pipeline.on_frames(m.stamp_ns, frames)
                frames = {}
                if result.seed is not None:
                    break
    assert result.seed is not None, "no colour learned in 4 s"
    target = FOLLOW_SCENARIOS["unknown_colour"].target
    assert hue_distance_deg(result.seed.hue_deg, target.hue_deg) <= 10.0


@pytest.mark.slow
@pytest.mark.parametrize("scenario", _scenarios())
def test_the_target_stays_in_view_of_a_camera_in_95_percent_of_frames(scenario):
    table = scenario_rows(scenario)
    in_view = sum(_visible(r) > 0.0 for r in table) / len(table)
    assert in_view >= 0.95, f"{scenario}: target in view in {in_view:.1%} of {len(table)} frames"


@pytest.mark.slow
def test_obstacles_no_collision_and_clearance_of_40_cm():
    table = scenario_rows("obstacles")
    collisions = [int(r["frame"]) for r in table if r["truth_collided"] == "1"]
    assert collisions == []
    low = min(table, key=lambda r: float(r["truth_clearance_m"]))
    assert float(low["truth_clearance_m"]) >= 0.4, (
        f"min clearance {float(low['truth_clearance_m']):.3f} m at frame {low['frame']}: sectors "
        f"front {low['front_m']} left {low['left_m']} right {low['right_m']} (laser ranges), "
        f"rule {low['rule'] or 'none'}, state {low['state']}"
    )


@pytest.mark.slow
def test_the_robot_stops_within_one_control_period_of_losing_the_target():
    blind = 200
    table = scenario_rows("known_colour", blind_from=blind)
    assert float(table[blind - 1]["linear"]) > 0.0  # following before
    lost = next(
        k for k in range(blind, len(table))
        if table[k]["left_detected"] == "0" and table[k]["right_detected"] == "0"
    )  # fmt: skip
    assert lost == blind
    # The step that finds the target gone publishes the stop: 0 periods late.
    assert float(table[lost]["linear"]) == 0.0 and float(table[lost]["angular"]) == 0.0
    assert table[lost]["state"] == "lost" and table[lost]["stop_reason"] == "target lost"
    assert all(float(r["linear"]) == 0.0 and float(r["angular"]) == 0.0 for r in table[lost:])


@pytest.mark.slow
def test_camera_failure_keeps_following_with_one_camera():
    _indoor()
    from tracklens.drivers.sim.indoor import FOLLOW_SCENARIOS

    info = FOLLOW_SCENARIOS["camera_failure"]
    table = scenario_rows("camera_failure")
    fail = next(k for k, r in enumerate(table) if r[f"{info.failing_camera}_detected"] != "1")
    after = table[fail:]
    assert int(table[fail]["stamp_ns"]) - int(table[0]["stamp_ns"]) >= info.fail_at_s * 1e9 - 4e7
    other = "left" if info.failing_camera == "right" else "right"
    assert sum(r[f"{other}_detected"] == "1" for r in after) / len(after) >= 0.95
    assert sum(r["state"] in ("following", "avoiding") for r in after) / len(after) >= 0.95
    x0, y0 = float(after[0]["truth_robot_x"]), float(after[0]["truth_robot_y"])
    x1, y1 = float(after[-1]["truth_robot_x"]), float(after[-1]["truth_robot_y"])
    assert math.hypot(x1 - x0, y1 - y0) > 2.0


@pytest.mark.slow
def test_the_same_seed_gives_the_same_csv(tmp_path):
    _indoor()
    outs = []
    for name in ("a", "b"):
        result = run_tracklens(
            "run", "--pipeline", "follow",
            "--scenario", "known_colour", "--frames", "40", "--no-rerun",
            "--tracks-out", f"{name}.csv",
            cwd=tmp_path, timeout=600,
        )  # fmt: skip
        assert result.returncode == 0, result.stderr
        outs.append((tmp_path / f"{name}.csv").read_text())
    assert outs[0] == outs[1]

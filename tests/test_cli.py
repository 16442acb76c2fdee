"""The command line as a user meets it: a run's outputs, and a clear error for each mistake."""

from __future__ import annotations

import csv
import subprocess
from pathlib import Path

import cv2
import numpy as np
import pytest
from tracklens.app.outputs.tracks_csv import COLUMNS

from tests.cli_tools import run_tracklens


def assert_user_error(result: subprocess.CompletedProcess, *words: str) -> None:
    assert result.returncode == 2, result.stderr
    assert "Traceback" not in result.stderr
    assert result.stderr.startswith("tracklens: error:")
    assert len(result.stderr.strip().splitlines()) == 1, result.stderr
    for word in words:
        assert word in result.stderr


def write_video(path: Path, size: tuple[int, int], frames: int = 5) -> Path:
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 30.0, size)
    for _ in range(frames):
        writer.write(np.full((size[1], size[0], 3), 90, np.uint8))
    writer.release()
    return path


@pytest.mark.slow
def test_scenarios_lists_the_papers_experiments(tmp_path: Path) -> None:
    result = run_tracklens("scenarios", cwd=tmp_path)
    assert result.returncode == 0
    lines = {line.split()[0]: line for line in result.stdout.splitlines()}
    assert {"exp1", "exp2", "exp3", "range"} <= lines.keys()
    assert " sim-team " in lines["team"]  # the team's scenario is another command's


@pytest.mark.slow
def test_run_writes_tracks_csv_and_rrd(tmp_path: Path) -> None:
    result = run_tracklens(
        "run", "--frames", "40", "--tracks-out", "t.csv", "--save", "r.rrd", cwd=tmp_path
    )
    assert result.returncode == 0, result.stderr
    assert "rerun r.rrd" in result.stdout
    assert (tmp_path / "r.rrd").stat().st_size > 10_000
    with (tmp_path / "t.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert tuple(rows[0].keys()) == COLUMNS
    assert [int(r["frame"]) for r in rows] == list(range(40))
    assert all(r["state"] in {"searching", "tracking", "coasting", "lost"} for r in rows)
    tracked = [r for r in rows if r["state"] == "tracking"]
    assert len(tracked) > 30
    for r in tracked:
        assert r["detected"] == "1" and r["x_m"] and r["track_x"] and r["hue_lo"]
        error = np.hypot(
            float(r["track_x"]) - float(r["truth_x_m"]), float(r["track_y"]) - float(r["truth_y_m"])
        )
        assert error < 0.25


@pytest.mark.slow
def test_missing_video_file(tmp_path: Path) -> None:
    assert_user_error(run_tracklens("run", "--source", "video:nope.mp4", cwd=tmp_path), "nope.mp4")


@pytest.mark.slow
def test_unreadable_video_file(tmp_path: Path) -> None:
    (tmp_path / "junk.mp4").write_bytes(b"this is not a video" * 100)
    assert_user_error(run_tracklens("run", "--source", "video:junk.mp4", cwd=tmp_path), "junk.mp4")


@pytest.mark.slow
def test_a_video_of_another_size_runs_with_the_camera_resized(tmp_path: Path) -> None:
    """A video file not of the camera config's size: the config's camera is scaled to it, and
    the run says so (a live camera of the wrong size is refused: the test below)."""
    write_video(tmp_path / "small.avi", (320, 240), frames=6)
    result = run_tracklens(
        "run", "--source", "video:small.avi", "--tracks-out", "t.csv", "--no-rerun", cwd=tmp_path
    )
    assert result.returncode == 0, result.stderr
    assert "is 320x240" in result.stderr and "scaled x0.50" in result.stderr
    assert "cropped" not in result.stderr
    assert len((tmp_path / "t.csv").read_text().splitlines()) == 1 + 6


CAMERA_INFO_640 = """image_width: 640
image_height: 480
camera_name: ball_camera_optical
camera_matrix: {rows: 3, cols: 3, data: [320.0, 0.0, 320.0, 0.0, 320.0, 240.0, 0.0, 0.0, 1.0]}
distortion_model: plumb_bob
distortion_coefficients: {rows: 1, cols: 5, data: [0.0, 0.0, 0.0, 0.0, 0.0]}
"""


@pytest.mark.slow
def test_a_video_with_a_camera_info_of_another_size_runs_with_that_camera_resized(
    tmp_path: Path,
) -> None:
    """--camera-info replaces the camera before the video's size is matched (1280x720 against
    the YAML's 640x480: scaled x2, the middle 720 of 960 rows)."""
    (tmp_path / "cal.yaml").write_text(CAMERA_INFO_640)
    write_video(tmp_path / "wide.avi", (1280, 720), frames=3)
    result = run_tracklens(
        "run", "--source", "video:wide.avi", "--camera-info", "cal.yaml", "--no-rerun",
        cwd=tmp_path,
    )  # fmt: skip
    assert result.returncode == 0, result.stderr
    assert "cal.yaml says 640x480" in result.stderr, result.stderr
    assert "scaled x2.00, cropped from 1280x960 about the middle" in result.stderr


@pytest.mark.slow
def test_a_camera_of_the_wrong_size_is_refused(tmp_path: Path) -> None:
    """A camera (here OpenCV reading a file as one) whose frames are not the config's size:
    its ranges would steer a robot, so the run stops and names the keys to set."""
    write_video(tmp_path / "small.avi", (320, 240), frames=40)
    source = f"camera:{tmp_path / 'small.avi'}"
    result = run_tracklens("run", "--source", source, "--no-rerun", cwd=tmp_path)
    assert result.returncode == 2 and "Traceback" not in result.stderr, result.stderr
    error = result.stderr[result.stderr.index("tracklens: error:") :]
    assert "frame is 240x320x3" in error and "camera.width = 640" in error


@pytest.mark.slow
def test_video_runs_with_a_matching_camera_config(tmp_path: Path) -> None:
    write_video(tmp_path / "v.avi", (640, 480), frames=8)
    result = run_tracklens(
        "run", "--source", "video:v.avi", "--tracks-out", "t.csv", "--no-rerun", cwd=tmp_path
    )
    assert result.returncode == 0, result.stderr
    assert len((tmp_path / "t.csv").read_text().splitlines()) == 1 + 8


@pytest.mark.slow
def test_bad_camera_config_key(tmp_path: Path) -> None:
    (tmp_path / "cam.toml").write_text("[camera]\nwidth = 640\n")
    result = run_tracklens("run", "--camera-config", "cam.toml", "--no-rerun", cwd=tmp_path)
    assert_user_error(result, "cam.toml", "camera.height")


@pytest.mark.slow
def test_unknown_background_colour(tmp_path: Path) -> None:
    text = Path(__file__).resolve().parents[1].joinpath("app", "default_camera.toml").read_text()
    (tmp_path / "cam.toml").write_text(text.replace('"white"]', '"mauve"]'))
    result = run_tracklens("run", "--camera-config", "cam.toml", "--no-rerun", cwd=tmp_path)
    assert_user_error(result, "cam.toml", "background.colors", "mauve")


@pytest.mark.slow
def test_bad_pipeline_config(tmp_path: Path) -> None:
    (tmp_path / "p.toml").write_text("[ball.tracker]\naccel = 1.0\n")
    result = run_tracklens("run", "--config", "p.toml", "--no-rerun", cwd=tmp_path)
    assert_user_error(result, "p.toml", "ball.tracker.accel")


@pytest.mark.slow
@pytest.mark.parametrize(
    ("args", "words"),
    [
        (("--scenario", "nowhere"), ("nowhere", "exp1")),
        (("--source", "ftp:x"), ("ftp:x",)),
        (("--frames", "0"), ("--frames",)),
        (("--ball-hue", "200"), ("--ball-hue",)),
        (("--light", "nan"), ("--light", "nan")),  # rendered nothing, and said nothing
        (("--light", "-5"), ("--light",)),
    ],
)
def test_bad_arguments(tmp_path: Path, args, words) -> None:
    assert_user_error(run_tracklens("run", "--no-rerun", *args, cwd=tmp_path), *words)

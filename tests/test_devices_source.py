"""A run on local devices: a camera (a video file through the same OpenCV path), a SCIP 2.0
laser and a serial base, each a fake peer on a pty; the base receives the run's commands."""

from __future__ import annotations

from pathlib import Path

import cv2
import pytest
from tracklens.drivers.messages import CameraFrame
from tracklens.drivers.sim import BallSimulator

from tests.cli_tools import run_tracklens
from tests.serial_peers import FakeBase, FakeUrg, PtyPeer

pytestmark = pytest.mark.realtime  # against the wall clock: run alone (make test)


def ball_video(path: Path, seconds: float = 2.0) -> Path:
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 30.0, (640, 480))
    for message in BallSimulator("exp1").stream(duration_s=seconds):
        if isinstance(message, CameraFrame):
            writer.write(message.image)
    writer.release()
    return path


class GarbledBase(FakeBase):
    """A base whose line is noisy: every 20th line it sends is preceded by garbage."""

    lines = 0

    def tick(self, now_s: float) -> bytes:
        out = super().tick(now_s)
        if out:
            self.lines += 1
            if self.lines % 20 == 0:
                return b"ODO garbage*00\n" + out
        return out


@pytest.mark.slow
def test_camera_laser_and_base_drive_a_run_and_the_base_gets_its_commands(tmp_path: Path) -> None:
    video = ball_video(tmp_path / "ball.avi")
    base = GarbledBase(rate_hz=50.0)
    with PtyPeer(FakeUrg()) as laser, PtyPeer(base) as base_port:
        source = f"camera:{video}+laser:{laser.path}+base:{base_port.path}"
        run = run_tracklens(
            "run", "--source", source, "--no-rerun",  # the video file's end is the run's
            cwd=tmp_path, timeout=120,
        )  # fmt: skip
    assert run.returncode == 0, run.stderr
    frames = int(run.stdout.split(f" frames from {source}")[0].rsplit(" ", 1)[-1])
    assert frames >= 40, run.stdout  # of its 60 (a loaded machine drops some: the newest wins)
    assert "velocity commands sent" in run.stdout
    assert "LaserScan" in run.stdout and "Odometry" in run.stdout  # heard from both ports
    assert "garbled base line on base:" in run.stdout  # counted, and the run went on
    velocities = [c for c in base.commands if c.reason != "STOP"]
    assert len(velocities) >= 30
    assert base.commands[-1].reason == "STOP"  # the link stops the base when it closes


@pytest.mark.slow
def test_a_missing_device_is_a_clear_error(tmp_path: Path) -> None:
    run = run_tracklens(
        "run", "--source", "laser:/dev/ttyNOPE", "--no-rerun", cwd=tmp_path, timeout=60
    )
    assert run.returncode == 2
    assert "/dev/ttyNOPE" in run.stderr and "Traceback" not in run.stderr

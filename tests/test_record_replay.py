"""`tracklens record` to MCAP and `run --source mcap:` back: deterministic, bytes as received."""

from __future__ import annotations

import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
from mcap.reader import make_reader
from tracklens.drivers.recording import read_recording

from tests.net import free_endpoint

pytestmark = [pytest.mark.slow, pytest.mark.realtime]  # recording a live robot process


def tracklens(*args: str, cwd: Path, timeout: float = 120) -> subprocess.CompletedProcess:
    return subprocess.run(
        [sys.executable, "-m", "tracklens.app.cli", *args],
        cwd=cwd,
        capture_output=True,
        text=True,
        timeout=timeout,
    )


def test_a_recorded_scenario_replays_identically_twice(tmp_path: Path) -> None:
    rec = tracklens(
        "record", "--source", "sim:exp1", "--duration", "3", "--out", "r.mcap", cwd=tmp_path
    )
    assert rec.returncode == 0, rec.stderr
    assert "wrote r.mcap" in rec.stdout
    topics = {raw.topic for raw in read_recording(tmp_path / "r.mcap")}
    assert topics == {"/camera/image_raw/compressed", "/odom"}  # rosbag2's names
    with (tmp_path / "r.mcap").open("rb") as f:  # chunks compressed by default, as rosbag2 can
        chunks = make_reader(f).get_summary().chunk_indexes
    assert chunks and {c.compression for c in chunks} == {"zstd"}
    outs = []
    for name in ("a", "b"):
        run = tracklens(
            "run",
            "--source",
            "mcap:r.mcap",
            "--no-rerun",
            "--tracks-out",
            f"{name}.csv",
            cwd=tmp_path,
        )
        assert run.returncode == 0, run.stderr
        assert "90 frames from mcap:r.mcap" in run.stdout, run.stdout
        outs.append((tmp_path / f"{name}.csv").read_bytes())
    assert outs[0] == outs[1]
    assert outs[0].count(b"tracking") > 60


def test_a_missing_or_foreign_recording_is_a_clear_error(tmp_path: Path) -> None:
    missing = tracklens("run", "--source", "mcap:nope.mcap", "--no-rerun", cwd=tmp_path)
    assert missing.returncode == 2 and "nope.mcap" in missing.stderr
    (tmp_path / "junk.mcap").write_bytes(b"not an mcap file at all")
    junk = tracklens("run", "--source", "mcap:junk.mcap", "--no-rerun", cwd=tmp_path)
    assert junk.returncode == 2 and "junk.mcap" in junk.stderr, junk.stderr
    assert "Traceback" not in missing.stderr + junk.stderr


def test_recording_a_live_robot_until_sigterm_leaves_a_valid_file(tmp_path: Path) -> None:
    endpoint = free_endpoint()
    robot = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "tracklens.app.cli",
            "sim-robot",
            "--scenario",
            "exp1",
            "--listen",
            endpoint,
        ],
        cwd=tmp_path,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.DEVNULL,
    )
    try:
        command = [sys.executable, "-m", "tracklens.app.cli", "record", "--zenoh-connect", endpoint]
        recorder = subprocess.Popen(
            [*command, "--out", "live.mcap"],
            cwd=tmp_path,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        assert "listening" in recorder.stderr.readline()  # its signal handlers are in place
        time.sleep(3.0)
        recorder.send_signal(signal.SIGTERM)
        out, err = recorder.communicate(timeout=30)
    finally:
        robot.kill()
        robot.wait()
    assert recorder.returncode == 0, err
    assert "stopped by SIGTERM" in out
    messages = list(read_recording(tmp_path / "live.mcap"))
    frames = [m for m in messages if m.topic == "/camera/image_raw/compressed"]
    assert len(frames) >= 15 and any(m.topic == "/odom" for m in messages)  # 3 s, some late
    stamps = [m.stamp_ns for m in frames]
    assert stamps == sorted(stamps) and abs(time.time_ns() - stamps[-1]) < 60e9

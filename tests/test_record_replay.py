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
from tracklens.drivers.ros2.keys import KeyStyle
from tracklens.drivers.zenoh_link import ZenohLink, session_config

from tests.cli_tools import run_tracklens
from tests.net import free_endpoint, tracklens

pytestmark = [pytest.mark.slow, pytest.mark.realtime]  # recording a live robot process


def test_a_recorded_scenario_replays_identically_twice(tmp_path: Path) -> None:
    rec = run_tracklens(
        "record", "--source", "sim:exp1", "--duration", "3", "--out", "r.mcap",
        cwd=tmp_path, timeout=120,
    )  # fmt: skip
    assert rec.returncode == 0, rec.stderr
    assert "wrote r.mcap" in rec.stdout
    topics = {raw.topic for raw in read_recording(tmp_path / "r.mcap")}
    assert topics == {"/camera/image_raw/compressed", "/odom"}  # rosbag2's names
    with (tmp_path / "r.mcap").open("rb") as f:  # chunks compressed by default, as rosbag2 can
        chunks = make_reader(f).get_summary().chunk_indexes
    assert chunks and {c.compression for c in chunks} == {"zstd"}
    outs = []
    for name in ("a", "b"):
        run = run_tracklens(
            "run",
            "--source",
            "mcap:r.mcap",
            "--no-rerun",
            "--tracks-out",
            f"{name}.csv",
            cwd=tmp_path,
            timeout=120,
        )
        assert run.returncode == 0, run.stderr
        assert "90 frames from mcap:r.mcap" in run.stdout, run.stdout
        outs.append((tmp_path / f"{name}.csv").read_bytes())
    assert outs[0] == outs[1]
    assert outs[0].count(b"tracking") > 60


def test_a_missing_or_foreign_recording_is_a_clear_error(tmp_path: Path) -> None:
    missing = run_tracklens(
        "run", "--source", "mcap:nope.mcap", "--no-rerun", cwd=tmp_path, timeout=120
    )
    assert missing.returncode == 2 and "nope.mcap" in missing.stderr
    (tmp_path / "junk.mcap").write_bytes(b"not an mcap file at all")
    junk = run_tracklens(
        "run", "--source", "mcap:junk.mcap", "--no-rerun", cwd=tmp_path, timeout=120
    )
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
        recorder = tracklens(
            "record", "--zenoh-connect", endpoint, "--out", "live.mcap", cwd=tmp_path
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


def test_recording_a_robot_that_sends_nothing_says_so_and_fails(tmp_path: Path) -> None:
    endpoint = free_endpoint()
    args = ("record", "--zenoh-connect", endpoint, "--duration", "1", "--out", "none.mcap")
    alone = run_tracklens(*args, cwd=tmp_path, timeout=60)  # nothing listens there
    assert alone.returncode == 2, alone.stderr
    assert "waiting for a zenoh router at " + endpoint in alone.stderr
    assert f"no zenoh router at {endpoint} within 1 s" in alone.stderr
    router = ZenohLink.open(session_config(mode="router", listen=[endpoint]), KeyStyle(), "r")
    try:  # a router, and nobody publishing through it
        rec = run_tracklens(*args, cwd=tmp_path, timeout=60)
    finally:
        router.close()
    assert rec.returncode == 1, rec.stderr
    assert "wrote none.mcap: nothing" in rec.stdout
    assert "nothing was received: is the robot publishing" in rec.stderr

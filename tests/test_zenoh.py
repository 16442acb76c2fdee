"""Zenoh on 127.0.0.1 (multicast scouting off): a link's samples and liveliness, and the
simulator as a robot in one process closing the loop with a tracker in another."""

from __future__ import annotations

import csv
import time
from pathlib import Path

import pytest
from tracklens.drivers.messages import Odometry, VelocityCommand
from tracklens.drivers.ros2.keys import KeyStyle
from tracklens.drivers.ros2.topics import RawMessage, Ros2Codec
from tracklens.drivers.zenoh_link import ZenohLink, session_config

from tests.cli_tools import run_tracklens
from tests.net import free_endpoint, tracklens, wait_for

pytestmark = [
    pytest.mark.slow,
    pytest.mark.realtime,
]  # zenoh sessions and processes that meet over loopback


@pytest.mark.parametrize("style", [KeyStyle("bridge"), KeyStyle("rmw_zenoh", domain_id=3)])
def test_a_link_carries_cdr_samples_and_tells_who_is_alive(style: KeyStyle) -> None:
    endpoint = free_endpoint()
    codec = Ros2Codec()
    robot = ZenohLink.open(session_config(mode="router", listen=[endpoint]), style, "r1")
    tracker = ZenohLink.open(session_config(connect=[endpoint]), style, "t1")
    got: list[RawMessage] = []
    alive: list[tuple[str, bool]] = []
    try:
        tracker.subscribe(codec.subscriptions(), got.append)
        tracker.watch("robot", lambda name, up: alive.append((name, up)))
        robot.announce("robot")
        assert wait_for(lambda: ("r1", True) in alive)
        time.sleep(0.2)  # the subscription reaches the router
        odometry = Odometry(1_700_000_000_123_456_789, 1.0, 2.0, 0.5, 0.3, 0.0, 0.1)
        before = time.time_ns()
        for raw in codec.encode(odometry):
            robot.publish(raw)
        assert wait_for(lambda: len(got) == 1)
        (decoded,) = codec.decode(got[0])
        assert decoded == odometry
        if style.style == "rmw_zenoh":  # the attachment's timestamp: the publish time
            assert before <= got[0].stamp_ns <= time.time_ns()
        else:  # tracklens to tracklens: the message's own stamp
            assert got[0].stamp_ns == odometry.stamp_ns
        # a command is not something a tracker subscribes to
        for raw in codec.encode(VelocityCommand(1, 0.1, 0.0, 0.2)):
            robot.publish(raw)
        time.sleep(0.2)
        assert len(got) == 1
    finally:
        robot.close()
    assert wait_for(lambda: ("r1", False) in alive), alive
    tracker.close()


def test_sim_robot_and_tracker_close_the_loop_across_processes(tmp_path: Path) -> None:
    endpoint = free_endpoint()
    robot = tracklens(
        "sim-robot", "--scenario", "exp1", "--duration", "9", "--listen", endpoint, cwd=tmp_path
    )
    try:
        time.sleep(1.0)
        run = run_tracklens(
            "run", "--source", "zenoh",
            "--zenoh-connect", endpoint, "--frames", "100", "--no-rerun",
            "--tracks-out", "t.csv",
            cwd=tmp_path, timeout=60,
        )  # fmt: skip
        robot_out, robot_err = robot.communicate(timeout=30)
    finally:
        robot.kill()
    assert run.returncode == 0, run.stderr
    assert "100 frames from zenoh" in run.stdout, run.stdout
    with (tmp_path / "t.csv").open() as f:
        states = [row["state"] for row in csv.DictReader(f)]
    assert states.count("tracking") > 60, states
    assert robot.returncode == 0, robot_err
    # the robot heard the tracker's commands, turned by them, and saw it go away
    commands = next(line for line in robot_out.splitlines() if "commands received" in line)
    received = int(commands.split("cmd_vel ")[1].split(";")[0])
    moving = int(commands.split("; ")[1].split(" moving")[0])
    assert received >= 90 and moving > 10, commands
    assert "tracker tracker-" in robot_out and "is gone" in robot_out, robot_out


def test_the_follower_drives_the_sim_robot_and_its_cameras_across_processes(
    tmp_path: Path,
) -> None:
    endpoint = free_endpoint()
    robot = tracklens(
        "sim-robot", "--scenario", "known_colour", "--duration", "10", "--listen", endpoint,
        cwd=tmp_path,
    )  # fmt: skip
    try:
        time.sleep(1.0)
        run = run_tracklens(
            "run", "--pipeline", "follow",
            "--scenario", "known_colour", "--source", "zenoh", "--zenoh-connect", endpoint,
            "--frames", "60", "--no-rerun",
            cwd=tmp_path, timeout=60,
        )  # fmt: skip
        robot_out, _ = robot.communicate(timeout=30)
    finally:
        robot.kill()
    assert run.returncode == 0, run.stderr
    assert "60 frames from zenoh" in run.stdout and "following" in run.stdout, run.stdout
    commands = next(line for line in robot_out.splitlines() if "commands received" in line)
    pan_tilt = int(commands.split("pan_tilt ")[1].split(";")[0])
    moving = int(commands.split("; ")[1].split(" moving")[0])
    assert pan_tilt >= 60 and moving >= 30, commands

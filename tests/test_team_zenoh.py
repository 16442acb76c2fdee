"""A team across processes on 127.0.0.1 (multicast scouting off): `sim-team` with three robots,
robot 1 occluded for a stretch, a tracker per robot in team mode; robot 3's tracker is killed
after the stretch. This test's own zenoh client follows the simulator's clock (its ball truth)
and plays a rogue team-mate whose estimates are late or not positive definite."""

from __future__ import annotations

import csv
import selectors
import signal
import subprocess
import time
from pathlib import Path

import numpy as np
import pytest
from tracklens.drivers.sim.team import TEAM_SCENARIOS
from tracklens.drivers.team_link import TRUTH_KEY, estimate_key
from tracklens.drivers.team_message import TeamBallMessage, decode_truth, encode_estimate
from tracklens.drivers.zenoh_link import session_config

from tests.net import free_endpoint, tracklens, wait_for

pytestmark = [pytest.mark.slow, pytest.mark.realtime]  # a team of processes over zenoh

LEASE_S = 10.0  # zenoh's default transport lease: a silent peer is dropped within it
ERROR_BOUND_M = 0.25  # the occluded robot's fused error while its own track is lost
CONFIG = Path(__file__).resolve().parents[1] / "configs" / "tuning" / "team.toml"


def read_line_with(process: subprocess.Popen, text: str, timeout_s: float) -> str:
    selector = selectors.DefaultSelector()
    selector.register(process.stderr, selectors.EVENT_READ)
    end = time.monotonic() + timeout_s
    while time.monotonic() < end:
        if selector.select(timeout=0.5):
            line = process.stderr.readline()
            if text in line:
                return line
            if not line:
                break
    raise AssertionError(f"no line with {text!r} from sim-team")


def open_client(endpoint: str, timeout_s: float = 30.0):
    import zenoh

    end = time.monotonic() + timeout_s
    while True:
        try:
            return zenoh.open(session_config(mode="client", connect=[endpoint]))
        except zenoh.ZError:
            if time.monotonic() > end:
                raise
            time.sleep(0.2)


def rogue(stamp_ns: int, P: np.ndarray) -> bytes:
    return encode_estimate(
        TeamBallMessage(1, stamp_ns, "tracking", np.zeros(4), P, (0.0, 0.0, 0.0), np.eye(3) * 1e-4)
    )


def test_the_team_keeps_the_occluded_robot_on_the_ball_and_drops_a_robot_that_goes(
    tmp_path: Path,
) -> None:
    endpoint = free_endpoint()
    sim = tracklens(
        "sim-team", "--robots", "3", "--listen", endpoint, "--wait-trackers", "3", cwd=tmp_path
    )
    trackers: dict[str, subprocess.Popen] = {}
    observer = None
    try:
        observer = open_client(endpoint)  # once it connects, sim-team's router is up
        for robot in ("robot1", "robot2", "robot3"):
            trackers[robot] = tracklens(
                "run", "--source", "zenoh", "--zenoh-connect", endpoint, "--robot", robot,
                "--team", "--config", str(CONFIG), "--team-out", f"{robot}.csv", "--no-rerun",
                cwd=tmp_path,
            )  # fmt: skip
        sim_clock: list[int] = []
        observer.declare_subscriber(
            TRUTH_KEY, lambda s: sim_clock.append(decode_truth(s.payload.to_bytes()).stamp_ns)
        )
        read_line_with(sim, "streaming", 60)
        assert wait_for(lambda: len(sim_clock) > 5, 20)
        start = sim_clock[0]

        def sim_s() -> float:
            return (sim_clock[-1] - start) / 1e9

        assert wait_for(lambda: sim_s() > 2.5, 30)
        now = sim_clock[-1]
        rogue_key = estimate_key("rogue")
        observer.put(rogue_key, rogue(now, np.diag([0.01, -0.01, 0.1, 0.1])))  # not PD
        observer.put(rogue_key, rogue(now - 2_000_000_000, np.eye(4) * 0.01))  # 2 s late
        _, occlusion_end = TEAM_SCENARIOS["team"].occluded
        assert wait_for(lambda: sim_s() > occlusion_end + 0.8, 40)
        trackers["robot3"].kill()  # SIGKILL: no goodbye, its connection just drops
        killed_wall, killed_sim = time.time(), sim_clock[-1]
        assert sim.wait(timeout=60) == 0, sim.stderr.read()
        time.sleep(0.5)
        outputs = {}
        for robot in ("robot1", "robot2"):
            trackers[robot].send_signal(signal.SIGTERM)
            outputs[robot] = trackers[robot].communicate(timeout=30)
    finally:
        if observer is not None:
            observer.close()
        for process in (sim, *trackers.values()):
            process.kill()
    out, err = outputs["robot1"]
    assert trackers["robot1"].returncode == 0, err
    rows = list(csv.DictReader((tmp_path / "robot1.csv").open()))
    occlusion_start, occlusion_end = TEAM_SCENARIOS["team"].occluded

    def at(row: dict) -> float:
        return (int(row["stamp_ns"]) - start) / 1e9

    hidden = [r for r in rows if occlusion_start + 0.3 < at(r) < occlusion_end - 0.1]
    lost = [r for r in hidden if r["state"] == "lost"]
    assert len(lost) >= 15, [r["state"] for r in hidden]  # its own track is gone ...
    assert all(r["own_x"] == "" for r in lost)
    team = [r for r in hidden if r["used"] == "team" and r["team_error_m"]]
    assert len(team) >= 0.9 * len(hidden), [r["used"] for r in hidden]  # ... the team's is not
    errors = [float(r["team_error_m"]) for r in team]
    assert max(errors) < ERROR_BOUND_M, errors
    assert "robot2" in team[0]["members"] and "robot3" in team[0]["members"]
    # robot 3 left: heard within the lease, and no longer fused after that
    departure = next(line for line in out.splitlines() if "robot3 left at wall" in line)
    left_wall = float(departure.split("wall ")[1].split(" s")[0])
    assert 0.0 <= left_wall - killed_wall < LEASE_S, (left_wall, killed_wall)
    after = [r for r in rows if int(r["stamp_ns"]) > killed_sim + 1_500_000_000]
    assert after and all("robot3" not in r["members"] for r in after)
    # the rogue's non-PD estimate was rejected with an event, its late one counted
    assert "team estimate from rogue rejected: covariance is not positive definite" in out, out
    assert "1 late" in out and "1 rejected" in out, out
    # the team-mates that see the ball use their own tracks
    rows2 = list(csv.DictReader((tmp_path / "robot2.csv").open()))
    assert sum(r["used"] == "own" for r in rows2) > 0.8 * len(rows2)

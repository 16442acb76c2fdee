"""Hostile stamps: a message from the future, a stream whose clock jumps, a frozen stream.

Each attack is refused and counted; the run keeps its own idea of time (the admitted stamps
and the local clock), so a frozen stream still stops the robot within 200 ms."""

from __future__ import annotations

import re
import time
from pathlib import Path

import numpy as np
import pytest
from tracklens.app import health as h
from tracklens.app.health import TIME_REPEATED, Health
from tracklens.app.sources.checks import InputChecks, checked_sync
from tracklens.app.sources.live import LinkEvent, Tick
from tracklens.app.sources.registry import SOURCES
from tracklens.app.sources.spec import SourceKind
from tracklens.app.sources.time_sanity import Rebased, Refused, TimeSanity, for_source
from tracklens.drivers.messages import CameraFrame, LaserScan, Odometry

from tests.ball_runs import TimedPort, ball_run
from tests.messages import odometry
from tests.net import connect_attacker, free_endpoint, kill_and_reap, tracklens, wait_for_line

pytestmark = pytest.mark.realtime  # against the wall clock: run alone (make test)

YEAR_2037_NS = 2_145_000_000 * 1_000_000_000  # fits ROS's int32 seconds


class FakeClock:
    def __init__(self, start_ns: int) -> None:
        self.ns = start_ns

    def __call__(self) -> int:
        return self.ns


def test_a_live_stamp_from_the_future_is_refused_and_the_real_ones_go_on():
    wall = FakeClock(1_700_000_000 * 10**9)
    health = Health()
    checks = InputChecks(health, time=TimeSanity(live=True, wall_ns=wall))
    now = wall.ns
    messages = [odometry(now), odometry(YEAR_2037_NS), odometry(now + 10**7), odometry(now + 2e7)]
    messages[-1] = odometry(now + 20_000_000)
    out = list(checked_sync(messages, checks))
    assert [m.stamp_ns for m in out if isinstance(m, Odometry)] == [
        now,
        now + 10**7,
        now + 2 * 10**7,
    ]
    event = next(m for m in out if isinstance(m, LinkEvent))
    assert "years ahead of the local clock" in event.text
    assert health.fault_count("Odometry", h.TIME_FUTURE) == 1
    assert health.fault_count("Odometry", h.TIME_BACKWARDS) == 0  # the bad one set no bar
    # within the tolerance is fine (clocks a little apart), beyond it is not
    assert checks.time.judge("LaserScan", now + 400_000_000) is None
    assert isinstance(checks.time.judge("LaserScan", now + 600_000_000), Refused)


def scan(stamp_ns: int) -> LaserScan:
    return LaserScan(stamp_ns, -1.0, 0.01, np.full(201, 2.0), 6.0)


def test_a_scan_ahead_of_its_stream_within_the_tolerance_is_refused_and_blinds_nothing():
    """Admitted, a scan stamped 400 ms ahead was the bar every real scan failed for 400 ms
    (the laser blinded), and moved the run's clock 400 ms on (every stream aged by it)."""
    rng = np.random.default_rng(5)
    wall, mono = FakeClock(0), FakeClock(0)
    health = Health()
    checks = InputChecks(health, time=TimeSanity(live=True, wall_ns=wall, monotonic_ns=mono))
    start = 1_700_000_000 * 10**9
    stamps = [start + k * 40_000_000 for k in range(100)]  # 25 Hz for 4 s
    admitted, refused = [], 0
    for k, stamp in enumerate(stamps):
        latency = int(rng.integers(5, 60)) * 1_000_000
        if 50 <= k < 60:
            latency += 300_000_000  # the loop stalled: ten scans judged 300 ms late
        wall.ns = mono.ns = stamp + latency
        if k == 30:  # a rogue publisher, within the 500 ms tolerance
            rogue = checks.admit(scan(wall.ns + 400_000_000))
            assert isinstance(rogue, LinkEvent) and "leads the local clock by" in rogue.text
            assert checks.time.now_ns() < wall.ns  # the run's clock did not move on
        verdict = checks.admit(scan(stamp))
        if isinstance(verdict, LaserScan):
            admitted.append(verdict.stamp_ns)
        else:
            refused += 1
    assert admitted == stamps and refused == 0  # every real scan, stall and all
    assert health.fault_count("LaserScan", h.TIME_FUTURE) == 1
    assert health.fault_count("LaserScan", h.TIME_BACKWARDS) == 0


def test_a_live_stream_whose_clock_steps_forward_is_rebased_onto_its_new_lead():
    wall = FakeClock(0)
    sanity = TimeSanity(live=True, wall_ns=wall)
    start = 1_700_000_000 * 10**9
    verdicts = []
    for k in range(20):
        step = 300_000_000 if k >= 8 else 0  # the robot's clock stepped 300 ms forward
        wall.ns = start + k * 40_000_000 + 10_000_000
        verdicts.append(sanity.judge("LaserScan", start + k * 40_000_000 + step))
    assert verdicts[:8] == [None] * 8
    assert all(isinstance(v, Refused) for v in verdicts[8:12])
    rebased = verdicts[12]
    assert isinstance(rebased, Rebased) and "lead the local clock by 300 ms more" in rebased.detail
    assert verdicts[13:] == [None] * 7
    rogue = sanity.judge("LaserScan", wall.ns + 300_000_000 + 150_000_000)
    assert isinstance(rogue, Refused)  # the new lead is the bar now


def test_a_recorded_source_keeps_its_own_clock():
    sanity = for_source(SOURCES[SourceKind.MCAP].live)
    assert not sanity.live
    assert sanity.judge("Odometry", YEAR_2037_NS) is None  # a recording's stamps are its own
    assert for_source(SOURCES[SourceKind.ZENOH].live).live
    assert SOURCES[SourceKind.DEVICES].live and for_source(True, 100).future_tolerance_ns == 10**8


def test_a_stream_whose_clock_jumps_back_is_refused_then_rebased_with_an_event():
    health = Health()
    checks = InputChecks(health)
    before = [odometry(100_000_000_000 + i * 10**7) for i in range(5)]
    after = [odometry(1_000_000_000 + i * 10**7) for i in range(8)]  # the robot's clock reset
    out = list(checked_sync(before + after, checks))
    kept = [m.stamp_ns for m in out if isinstance(m, Odometry)]
    assert kept == [m.stamp_ns for m in before] + [m.stamp_ns for m in after[4:]]
    assert health.fault_count("Odometry", h.TIME_BACKWARDS) == 4  # refused while unproven
    assert health.fault_count("Odometry", h.TIME_REBASED) == 1
    assert any(
        "re-based: its stamps jumped -99.0 s" in m.text for m in out if isinstance(m, LinkEvent)
    )


def test_stamps_that_only_go_back_and_forth_are_never_rebased():
    sanity = TimeSanity()
    assert sanity.judge("s", 10_000) is None
    verdicts = [sanity.judge("s", 9_000 - (i % 2) * 500) for i in range(20)]  # not moving on
    assert all(isinstance(v, Refused) for v in verdicts)
    assert not any(isinstance(v, Rebased) for v in verdicts)


def test_rising_stamps_that_reach_the_last_one_are_not_a_new_timeline():
    """Found by the fuzz test: candidates rising from behind onto the last admitted stamp were
    re-based onto it, letting a repeated stamp through."""
    sanity = TimeSanity(rebase_after=3)
    assert sanity.judge("s", 10) is None
    assert all(isinstance(sanity.judge("s", t), Refused) for t in (7, 8))
    repeat = sanity.judge("s", 10)
    assert isinstance(repeat, Refused) and repeat.kind == TIME_REPEATED
    assert sanity.judge("s", 11) is None  # the old timeline goes on


def test_a_live_tick_carries_the_admitted_clock_not_a_refused_stamp():
    wall, mono = FakeClock(1_700_000_000 * 10**9), FakeClock(5 * 10**9)
    checks = InputChecks(Health(), time=TimeSanity(live=True, wall_ns=wall, monotonic_ns=mono))
    assert checks.admit(Tick(123)) == Tick(123)  # nothing admitted yet: the inbox's estimate
    frame = CameraFrame(wall.ns, "ball", np.zeros((2, 2, 3), np.uint8))
    assert checks.admit(frame) is frame
    assert isinstance(checks.admit(odometry(YEAR_2037_NS)), LinkEvent)
    mono.ns += 250_000_000  # a quarter of a second later, nothing else came
    assert checks.admit(Tick(YEAR_2037_NS)) == Tick(wall.ns + 250_000_000)


@pytest.mark.slow
def test_a_live_run_with_odometry_from_the_future_stops_when_odometry_freezes():
    """The 2038 odometry is refused; when real odometry then stops, frames see it stale."""
    port = TimedPort()
    run, sim = ball_run(port)
    messages = [m for m in sim.stream(duration_s=5.0) if type(m).__name__ != "BallTruth"]
    offset = time.time_ns() - messages[-1].stamp_ns  # as if the run ended now
    checks = InputChecks(run.health, time=TimeSanity(live=True))
    attack_at, frozen_at = messages[0].stamp_ns + 2.5e9, messages[0].stamp_ns + 3.5e9
    attacked = False
    for message in messages:
        if isinstance(message, Odometry) and message.stamp_ns >= frozen_at:
            continue  # odometry freezes
        stamped = type(message)(**{**_fields(message), "stamp_ns": message.stamp_ns + offset})
        if not attacked and message.stamp_ns >= attack_at:
            attacked = True
            for m in checked_sync([odometry(YEAR_2037_NS)], checks):
                run.handle(m)
        for m in checked_sync([stamped], checks):
            run.handle(m)
    reasons = [c.reason for _, c in port.sent if c.angular_z == 0.0]
    assert any(r.startswith("stale input: odometry") for r in reasons), reasons
    stale = [c for _, c in port.sent if c.reason.startswith("stale input: odometry")]
    first_stop = stale[0].stamp_ns - offset
    assert 0 < first_stop - frozen_at <= 200_000_000 + 40_000_000  # the next frame after 200 ms
    assert run.health.fault_count("Odometry", h.TIME_FUTURE) == 1
    assert run.health.longest_stop_ns < 200_000_000


@pytest.mark.slow
def test_a_live_camera_resending_its_last_stamp_stops_the_robot_within_200_ms():
    """Each repeat is refused and, after the first, not told: it still holds the inbox's own tick
    back, so it must move the run's clock, or the watchdog waits for the 10th (100th, ...)."""
    clock = FakeClock(0)
    port = TimedPort(clock=clock)
    run, sim = ball_run(port)
    checks = InputChecks(run.health, time=TimeSanity(live=True, wall_ns=clock, monotonic_ns=clock))
    messages = [m for m in sim.stream(duration_s=3.0) if type(m).__name__ != "BallTruth"]
    for message in messages:
        clock.ns = message.stamp_ns  # arrives when it is stamped
        for m in checked_sync([message], checks):
            run.handle(m)
    assert port.sent[-1][1].angular_z != 0.0, "the ball should be off-centre and tracked here"
    last = [m for m in messages if isinstance(m, CameraFrame)][-1]
    for k in range(1, 30):  # the camera sends its last frame again at 30 fps; odometry is gone
        clock.ns = last.stamp_ns + k * 33_333_333
        for m in checked_sync([last], checks):
            run.handle(m)
    stops = [(t, c) for t, c in port.sent if c.reason.startswith("stale input: no camera")]
    assert stops, [c.reason for _, c in port.sent[-5:]]
    assert stops[0][0] - (last.stamp_ns + 200_000_000) <= 34_000_000  # the next repeat after 200 ms
    assert run.health.fault_count("frame/ball", TIME_REPEATED) == 29
    assert run.health.longest_stop_ns <= 34_000_000


@pytest.mark.slow
def test_a_robot_back_with_its_clock_behind_and_no_odometry_is_not_steered_by_the_old_one():
    """Its frames are re-based onto its new clock; the odometry the run holds is the old robot's,
    stamped an hour after them: no fresher for that, so the robot is stopped, not steered."""
    clock = FakeClock(0)
    port = TimedPort(clock=clock)
    run, sim = ball_run(port)
    checks = InputChecks(run.health, time=TimeSanity(live=True, wall_ns=clock, monotonic_ns=clock))

    def feed(message: object, at_ns: int) -> None:
        clock.ns = at_ns
        for m in checked_sync([message], checks):
            run.handle(m)

    messages = [m for m in sim.stream(duration_s=3.0) if type(m).__name__ != "BallTruth"]
    for message in messages:
        feed(message, message.stamp_ns)
    assert port.sent[-1][1].angular_z != 0.0, "the ball should be off-centre and tracked here"
    gone_ns = messages[-1].stamp_ns
    for k in range(1, 21):  # the robot is gone for 1 s: the inbox ticks
        feed(Tick(0), gone_ns + k * 50_000_000)
    back = len(port.sent)
    behind_ns = 3600 * 10**9 - 1_000_000_000  # its clock: an hour behind, less the second gone
    frames = [m for m in messages if isinstance(m, CameraFrame) and m.stamp_ns > gone_ns - 1e9]
    for frame in frames:  # its camera is back, its odometry is not
        behind = CameraFrame(frame.stamp_ns - behind_ns, frame.camera_id, frame.image)
        feed(behind, frame.stamp_ns + 2 * 10**9)
    assert run.health.fault_count("frame/ball", h.TIME_REBASED) == 1
    sent = [c for _, c in port.sent[back:]]
    assert sent and all(c.angular_z == 0.0 for c in sent), [c.reason for c in sent]
    assert any(c.reason.startswith("stale input: odometry") for c in sent)


def _fields(message):
    return {name: getattr(message, name) for name in message.__dataclass_fields__}


FRAMES_FROM_2037 = 3


@pytest.mark.slow
def test_over_loopback_stamps_from_2037_are_refused_and_the_run_reaches_its_frames(tmp_path: Path):
    from tracklens.drivers.ros2.topics import Ros2Codec

    endpoint = free_endpoint()
    robot = tracklens("sim-robot", "--scenario", "exp1", "--listen", endpoint, cwd=tmp_path)
    tracker = tracklens(
        "run", "--source", "zenoh", "--zenoh-connect", endpoint, "--no-rerun", "--frames", "120",
        cwd=tmp_path,
    )  # fmt: skip
    attacker = None
    try:
        attacker = connect_attacker(endpoint)
        wait_for_line(tracker, "running zenoh", stream="stdout")
        time.sleep(1.0)  # it subscribes as its loop starts
        codec = Ros2Codec()
        image = np.zeros((480, 640, 3), np.uint8)
        for raw in codec.encode(odometry(YEAR_2037_NS)):
            attacker.publish(raw)
        # A camera frame can be replaced unread by the robot's next (newest frame wins, before
        # decoding), so three are sent, 100 ms apart: at least one is checked and refused.
        for _ in range(FRAMES_FROM_2037):
            for raw in codec.encode(CameraFrame(YEAR_2037_NS, "ball", image)):
                attacker.publish(raw)
            time.sleep(0.1)
        out, err = tracker.communicate(timeout=90)
    finally:
        if attacker is not None:
            attacker.close()
        kill_and_reap(robot, tracker)
    assert tracker.returncode == 0, err
    assert "120 frames from zenoh" in out, out
    assert "1 x stamp ahead of the local clock on Odometry" in out, out
    refused = re.search(r"(\d+) x stamp ahead of the local clock on frame/ball", out)
    assert refused and 1 <= int(refused.group(1)) <= FRAMES_FROM_2037, out
    assert "time went backwards" not in out, out

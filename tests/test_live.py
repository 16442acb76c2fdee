"""The live runtime: the newest frame wins, bounded queues, ticks, and the ball run's commands."""

from __future__ import annotations

import asyncio
import threading
import time
from dataclasses import dataclass

import numpy as np
import pytest
from tracklens.app.sources.live import LinkEvent, LiveInbox, Tick
from tracklens.drivers.messages import CameraFrame, Odometry

from tests.ball_runs import Port, ball_run
from tests.messages import frame, odometry

pytestmark = pytest.mark.realtime  # against the wall clock: run alone (make test)


async def collect(inbox: LiveInbox, n: int) -> list:
    out = []
    async for message in inbox:
        out.append(message)
        if len(out) == n:
            return out
    return out


def test_the_newest_frame_wins_and_the_rest_come_in_stamp_order() -> None:
    async def main() -> tuple[list, LiveInbox]:
        inbox = LiveInbox(asyncio.get_running_loop())
        for m in (frame(10), odometry(5), frame(20), odometry(15), frame(30, "left")):
            inbox.push(m)
        return await collect(inbox, 4), inbox

    got, inbox = asyncio.run(main())
    assert [(type(m).__name__, m.stamp_ns) for m in got] == [
        ("Odometry", 5),
        ("Odometry", 15),
        ("CameraFrame", 20),
        ("CameraFrame", 30),
    ]
    assert inbox.dropped == {"frame/ball": 1}
    assert inbox.received["Odometry"] == 2


def test_queues_are_bounded_and_drops_counted() -> None:
    async def main() -> tuple[list, LiveInbox]:
        inbox = LiveInbox(asyncio.get_running_loop(), queue_length=4)
        for i in range(10):
            inbox.push(odometry(i))
        return await collect(inbox, 4), inbox

    got, inbox = asyncio.run(main())
    assert [m.stamp_ns for m in got] == [6, 7, 8, 9]
    assert inbox.dropped["Odometry"] == 6


def test_pushes_from_other_threads_arrive_and_ticks_carry_the_sensor_clock() -> None:
    async def main() -> list:
        inbox = LiveInbox(asyncio.get_running_loop(), tick_s=0.02)
        t = threading.Thread(target=lambda: [inbox.push(odometry(1_000_000_000))])
        t.start()
        t.join()
        return await collect(inbox, 4)

    got = asyncio.run(main())
    assert isinstance(got[0], Odometry)
    ticks = [m for m in got[1:] if isinstance(m, Tick)]
    assert len(ticks) == 3
    # the sensor clock advances with the wall clock from the last stamp heard
    assert 1_000_000_000 < ticks[0].stamp_ns < ticks[1].stamp_ns < ticks[2].stamp_ns
    assert ticks[2].stamp_ns - 1_000_000_000 < 1_000_000_000


@dataclass(frozen=True)
class Chatter:
    """A message that is not a sensor's (as a team-mate's estimate), on another clock."""

    stamp_ns: int


def test_messages_that_are_no_sensor_s_neither_hold_the_ticks_off_nor_set_the_clock() -> None:
    """A robot whose camera and odometry went silent while its team-mates talk on: the ticks
    come anyway, on its own sensors' clock, so its watchdog can stop it."""

    async def main() -> list:
        loop = asyncio.get_running_loop()
        inbox = LiveInbox(loop, tick_s=0.02)
        inbox.push(odometry(1_000_000_000))

        def talk() -> None:
            for k in range(40):  # every 5 ms for 0.2 s, stamped an hour ahead
                inbox.push(Chatter(3600 * 10**9 + k))
                time.sleep(0.005)

        t = threading.Thread(target=talk)
        t.start()
        got = await collect(inbox, 30)
        t.join()
        return got

    got = asyncio.run(main())
    ticks = [m for m in got if isinstance(m, Tick)]
    assert len(ticks) >= 2, [type(m).__name__ for m in got]
    assert all(1_000_000_000 < t.stamp_ns < 2_000_000_000 for t in ticks)  # not the chatter's


def test_events_and_close() -> None:
    async def main() -> list:
        inbox = LiveInbox(asyncio.get_running_loop())
        inbox.event("robot gone", "WARN")
        inbox.close()
        return [m async for m in inbox]

    got = asyncio.run(main())
    assert len(got) == 1 and isinstance(got[0], LinkEvent) and got[0].level == "WARN"


@pytest.mark.slow
def test_the_ball_run_turns_towards_a_tracked_ball_and_stops_without_one() -> None:
    port = Port()
    run, sim = ball_run(port)
    messages = list(sim.stream(duration_s=3.0))
    blank = CameraFrame(messages[0].stamp_ns, "ball", np.zeros((480, 640, 3), np.uint8))
    for message in [blank, *messages[1:]]:
        run.handle(message)
    run.finish()
    assert run.summary.commands == run.summary.frames + 1  # one a frame, and a stop at the end
    assert port.sent[0].angular_z == 0.0 and "no ball track" in port.sent[0].reason
    turning = [c for c in port.sent if c.angular_z != 0.0]
    assert turning and all(c.linear_x == 0.0 and abs(c.angular_z) <= 1.0 for c in turning)
    assert port.sent[-1].angular_z == 0.0 and port.sent[-1].reason == "the run ended"


@pytest.mark.slow
def test_stale_odometry_or_camera_stops_the_robot_and_says_why() -> None:
    port = Port()
    run, sim = ball_run(port)
    messages = list(sim.stream(duration_s=3.0))
    for message in messages:
        run.handle(message)
    assert port.sent[-1].angular_z != 0.0, "the ball should be off-centre and tracked here"
    last = messages[-1].stamp_ns
    run.handle(Tick(last + 150_000_000))
    assert port.sent[-1].angular_z != 0.0  # not stale yet
    run.handle(Tick(last + 250_000_000))
    assert port.sent[-1].angular_z == 0.0
    assert "stale input: no camera frame" in port.sent[-1].reason
    assert any("stop: stale input" in e for e in run.summary.events)

    # frames keep coming but odometry stopped
    port2 = Port()
    run2, _ = ball_run(port2)
    last_odometry = None
    for message in messages:
        if isinstance(message, Odometry):
            if message.stamp_ns > messages[-1].stamp_ns - 1_000_000_000:
                continue
            last_odometry = message.stamp_ns
        run2.handle(message)
    assert last_odometry is not None
    assert "stale input: odometry" in port2.sent[-1].reason


class Items:
    def __init__(self) -> None:
        self.items: list = []

    def submit(self, frame: int, stamp_ns: int, item) -> None:
        self.items.append(item)

    def event(self, *args, **kwargs) -> None:
        pass


@pytest.mark.slow
def test_each_frame_commands_the_turn_its_result_logs() -> None:
    port, sink = Port(), Items()
    run, sim = ball_run(port)
    run.sink = sink
    for message in sim.stream(duration_s=3.0):
        run.handle(message)
    run.finish()
    logged = [item.result.turn_rate for item in sink.items]
    # no track yet (None) is a stop; in order and on time, the rest is sent as the result says
    assert [rate or 0.0 for rate in logged] == [c.angular_z for c in port.sent[: len(logged)]]
    assert any(rate for rate in logged)

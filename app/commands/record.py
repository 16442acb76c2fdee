"""`tracklens record`: the raw streams into an MCAP file, bytes as received, until told to stop.

From zenoh it records every topic a run would hear or say (sensors and commands); from the
simulator it encodes the scenario's sensor streams as a robot would publish them, as fast as it
can. Ctrl-C or SIGTERM closes a valid file (its summary and footer written). A disk error
(a full disk) is told at once and the recording goes on counting what it could not keep; the
file keeps what was written before the error.
"""

from __future__ import annotations

import asyncio
import contextlib
from collections.abc import Iterable
from typing import Any

from tracklens.app.outputs.progress import Progress
from tracklens.app.signals import stop_on_signals
from tracklens.drivers.messages import SENSOR_MESSAGES
from tracklens.drivers.recording import McapRecorder
from tracklens.drivers.ros2.topics import RawMessage, Ros2Codec
from tracklens.drivers.zenoh_link import ZenohLink


def write(recorder: McapRecorder, raw: RawMessage, progress: Progress) -> None:
    """One message into the file; the first disk error is told on the progress stream."""
    if recorder.write(raw):
        progress.count(raw.topic)
    elif recorder.error is not None and recorder.lost == 1:
        progress.out.write(
            f"{progress.label}: disk error: {recorder.error}; recording stopped, what was"
            " written stays readable\n"
        )
        progress.out.flush()


async def record_zenoh(
    link: ZenohLink,
    codec: Ros2Codec,
    recorder: McapRecorder,
    progress: Progress,
    duration_s: float | None = None,
) -> str | None:
    """Record until a signal (returned by name) or `duration_s`; samples are written in the
    loop's thread, in arrival order."""
    loop = asyncio.get_running_loop()

    def on_raw(raw: RawMessage) -> None:  # on zenoh's thread: written in the loop's
        loop.call_soon_threadsafe(write, recorder, raw, progress)

    with stop_on_signals() as stop:
        link.subscribe([*codec.subscriptions(), *codec.publications()], on_raw)
        link.announce("recorder")
        progress.out.write(f"{progress.label}: listening; Ctrl-C to stop\n")
        progress.out.flush()
        with contextlib.suppress(TimeoutError):
            await asyncio.wait_for(stop.event.wait(), duration_s)
    return stop.name


async def record_stream(
    messages: Iterable[Any], codec: Ros2Codec, recorder: McapRecorder, progress: Progress
) -> str | None:
    """Encode a finite stream (the simulator's) as a robot would publish it; sensors only."""
    with stop_on_signals() as stop:
        for i, message in enumerate(messages):
            if stop.is_set():
                break
            if not isinstance(message, SENSOR_MESSAGES):
                continue
            for raw in codec.encode(message):
                write(recorder, raw, progress)
            if i % 8 == 0:
                await asyncio.sleep(0)  # let a signal through
    return stop.name

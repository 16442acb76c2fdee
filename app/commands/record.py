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
import math
import sys
from collections.abc import Iterable

from tracklens.app.commands.sim_robot import robot_topics, simulator_for
from tracklens.app.errors import UserError
from tracklens.app.options import RecordOptions
from tracklens.app.outputs.progress import Progress
from tracklens.app.signals import stop_on_signals
from tracklens.app.sources.registry import parse_source
from tracklens.app.sources.spec import SourceKind
from tracklens.app.sources.zenoh import link_name, open_link
from tracklens.drivers.messages import SENSOR_MESSAGES
from tracklens.drivers.recording import McapRecorder
from tracklens.drivers.recording.recorder import absolute_topic
from tracklens.drivers.ros2.topics import RawMessage, Ros2Codec
from tracklens.drivers.zenoh_link import ZenohLink


def write(recorder: McapRecorder, raw: RawMessage, progress: Progress) -> None:
    """One message into the file; the first disk error, and the first message refused on each
    topic (a stamp MCAP cannot store, another type on a topic), are told on the progress
    stream."""
    try:
        written = recorder.write(raw)
    except ValueError as e:  # a publisher's: refused and counted, the recording goes on
        if recorder.refused[absolute_topic(raw.topic)] == 1:
            progress.out.write(f"{progress.label}: refused: {e}\n")
            progress.out.flush()
        return
    if written:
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
    messages: Iterable[object], codec: Ros2Codec, recorder: McapRecorder, progress: Progress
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


def record_command(options: RecordOptions) -> int:
    """`tracklens record`: a robot's or the simulator's streams into an MCAP file."""
    try:
        spec = parse_source(options.source, "")
    except ValueError as e:
        raise UserError(str(e)) from None
    if spec.kind not in (SourceKind.ZENOH, SourceKind.SIM) or (
        spec.kind == SourceKind.SIM and not spec.target
    ):
        raise UserError(f"record --source takes zenoh or sim:SCENARIO, not {options.source}")
    live = spec.kind == SourceKind.ZENOH  # a robot's run cannot be made again, a scenario's can
    if live and options.out.exists() and not options.overwrite:
        raise UserError(f"{options.out}: exists; pass --overwrite to replace it, or another --out")
    ros, codec = robot_topics(options.config)
    sim = link = None
    try:
        if spec.kind == SourceKind.SIM:
            sim = simulator_for(spec.target, options.seed)
        else:
            wait = math.inf if options.duration_s is None else options.duration_s
            link = open_link(options.zenoh, ros, link_name("recorder"), wait_s=wait)
    except ValueError as e:
        raise UserError(str(e)) from None
    try:
        recorder = McapRecorder(options.out, compression=options.compression)
    except OSError as e:
        raise UserError(f"{options.out}: cannot write: {e.strerror}") from None
    progress = Progress(f"recording {spec} to {options.out}")
    try:
        if sim is not None:
            work = record_stream(sim.stream(options.duration_s), codec, recorder, progress)
        else:
            assert link is not None  # not the simulator: the link was opened above
            work = record_zenoh(link, codec, recorder, progress, options.duration_s)
        interrupted = asyncio.run(work)
    finally:
        try:
            recorder.close()
        finally:
            if link is not None:
                link.close()
    progress.done()
    counts = ", ".join(f"{t} {n}" for t, n in sorted(recorder.counts().items())) or "nothing"
    print(f"tracklens: wrote {options.out}: {counts}")
    refused = ", ".join(f"{t} {n}" for t, n in sorted(recorder.refused.items()))
    if refused:
        print(f"tracklens: refused (not recorded): {refused}")
    if recorder.error is not None:
        print(
            f"tracklens: disk error on {options.out}: {recorder.error}; {recorder.lost} messages"
            " not recorded; the file holds what came before (a truncated MCAP, replayable)"
        )
    if interrupted:
        closed = "closed cleanly" if recorder.error is None else "closed"
        print(f"tracklens: stopped by {interrupted}; {options.out} {closed}")
    if interrupted == "SIGINT":
        return 130
    if live and not recorder.counts():
        print(
            "tracklens: nothing was received: is the robot publishing, and are --connect and"
            " [ros] (key style, domain) the robot's?",
            file=sys.stderr,
        )
        return 1
    return 0

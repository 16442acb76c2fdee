"""The `sim-robot` and `record` commands: argument checks, then the work in
app.commands.sim_robot and app.commands.record. A user's mistake is a UserError (one line,
exit 2)."""

from __future__ import annotations

import argparse
import asyncio
import sys

from tracklens.app.config import ConfigError, load_ros_config
from tracklens.app.errors import UserError
from tracklens.app.outputs.progress import Progress
from tracklens.app.sources.spec import SourceKind, SourceSpec
from tracklens.drivers.zenoh_link import DEFAULT_ENDPOINT


def _ros(args: argparse.Namespace):
    from tracklens.drivers.ros2.topics import Ros2Codec

    try:
        ros = load_ros_config(args.config)
    except ConfigError as e:
        raise UserError(str(e)) from None
    return ros, Ros2Codec(ros.topics)


def sim_robot_command(args: argparse.Namespace) -> int:
    from tracklens.app.commands.sim_robot import serve, simulator_for
    from tracklens.app.sources.zenoh import link_name, open_link
    from tracklens.drivers.sim import DEFAULT_SCENARIO

    scenario = args.scenario or DEFAULT_SCENARIO
    try:
        sim = simulator_for(
            scenario,
            args.seed,
            ball_hue=args.ball_hue,
            ball_saturation=args.ball_saturation,
            light=args.light,
        )
    except ValueError as e:
        raise UserError(str(e)) from None
    ros, codec = _ros(args)
    listen = [] if args.zenoh_config else [args.listen or DEFAULT_ENDPOINT]
    link = open_link(args, ros, link_name("sim-robot"), mode="router", listen=listen)
    where = ", ".join(listen) or f"the endpoints of {args.zenoh_config}"
    print(f"tracklens sim-robot: {scenario} on {where} ({ros.key_style} keys)", file=sys.stderr)
    progress = Progress("sim-robot")
    try:
        summary = asyncio.run(serve(sim, link, codec, duration_s=args.duration, progress=progress))
    finally:
        link.close()
    progress.done()
    received = ", ".join(f"{k} {n}" for k, n in sorted(summary.received.items())) or "none"
    print(
        f"tracklens sim-robot: commands received: {received}; {summary.turning} moving,"
        f" {summary.bad_commands} bad, {summary.base_timeouts} base timeouts;"
        f" real time slipped {summary.slips} times, by {summary.slipped_s:.1f} s in all"
    )
    for event in summary.events:
        print(f"tracklens sim-robot: {event}")
    return 130 if summary.interrupted == "SIGINT" else 0


def record_command(args: argparse.Namespace) -> int:
    from tracklens.app.commands.record import record_stream, record_zenoh
    from tracklens.app.commands.sim_robot import simulator_for
    from tracklens.app.sources.zenoh import link_name, open_link
    from tracklens.drivers.recording import McapRecorder

    try:
        spec = SourceSpec.parse(args.source, "")
    except ValueError as e:
        raise UserError(str(e)) from None
    if spec.kind not in (SourceKind.ZENOH, SourceKind.SIM) or (
        spec.kind == SourceKind.SIM and not spec.target
    ):
        raise UserError(f"record --source takes zenoh or sim:SCENARIO, not {args.source}")
    ros, codec = _ros(args)
    sim = link = None
    try:
        if spec.kind == SourceKind.SIM:
            sim = simulator_for(spec.target, args.seed)
        else:
            link = open_link(args, ros, link_name("recorder"))
    except ValueError as e:
        raise UserError(str(e)) from None
    try:
        recorder = McapRecorder(args.out, compression=args.compression)
    except OSError as e:
        raise UserError(f"{args.out}: cannot write: {e.strerror}") from None
    progress = Progress(f"recording {spec} to {args.out}")
    try:
        if sim is not None:
            work = record_stream(sim.stream(args.duration), codec, recorder, progress)
        else:
            assert link is not None  # not the simulator: the link was opened above
            work = record_zenoh(link, codec, recorder, progress, args.duration)
        interrupted = asyncio.run(work)
    finally:
        recorder.close()
        if link is not None:
            link.close()
    progress.done()
    counts = ", ".join(f"{t} {n}" for t, n in sorted(recorder.counts().items())) or "nothing"
    print(f"tracklens: wrote {args.out}: {counts}")
    if recorder.error is not None:
        print(
            f"tracklens: disk error on {args.out}: {recorder.error}; {recorder.lost} messages"
            " not recorded; the file holds what came before (a truncated MCAP, replayable)"
        )
    if interrupted:
        print(f"tracklens: stopped by {interrupted}; {args.out} closed cleanly")
    return 130 if interrupted == "SIGINT" else 0

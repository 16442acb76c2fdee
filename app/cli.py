"""`tracklens`: the command line. A user's mistake is one line on stderr and exit status 2.

The arguments are parsed here into the typed options of app.options; nothing below this module
sees an `argparse.Namespace`.
"""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import dataclasses
import math
import os
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from tracklens.app import __version__
from tracklens.app.errors import UserError
from tracklens.app.options import (
    DEFAULT_RRD,
    DEFAULT_VIEWER_URL,
    LIVE_PART_S,
    STDOUT,
    OutputOptions,
    RecordOptions,
    RunOptions,
    SimOptions,
    SimRobotOptions,
    SimTeamOptions,
    TeamOptions,
    ZenohOptions,
    check_options,
)
from tracklens.app.outputs.paths import check_output_file, check_output_folder
from tracklens.app.runs.registry import PIPELINES, prepare_run
from tracklens.app.sources.spec import SOURCE_USAGE

if TYPE_CHECKING:
    from tracklens.app.runs.loop import S, Session, SummaryLike


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="tracklens",
        description="Run the papers' vision trackers on a simulator, video or robot; log to Rerun.",
    )
    parser.add_argument("--version", action="version", version=f"tracklens {__version__}")
    commands = parser.add_subparsers(dest="command", required=True)

    run = commands.add_parser("run", help="run a pipeline on a source and log it to Rerun")
    run.add_argument(
        "--pipeline",
        choices=list(PIPELINES),
        default="ball",
        help="which paper's tracker: "
        + ", ".join(f"{name} ({entry.help})" for name, entry in PIPELINES.items()),
    )
    run.add_argument("--scenario", default=None, help="simulator scenario (see `scenarios`)")
    run.add_argument("--source", default="sim", help="; ".join(SOURCE_USAGE.values()))
    run.add_argument(
        "--camera-config", type=Path, help="TOML: [camera], [ball], [background] of a real source"
    )
    run.add_argument(
        "--camera-info",
        type=Path,
        metavar="FILE.yaml",
        help="a ROS camera_calibration YAML (K, D, distortion model) for the ball camera; else"
        " a robot's or a recording's camera_info is used when there is one",
    )
    run.add_argument("--config", type=Path, help="TOML: pipeline tuning ([ball], [ball.acd], ...)")
    run.add_argument(
        "--save",
        type=Path,
        default=DEFAULT_RRD,
        help=f"write a .rrd (default {DEFAULT_RRD}); `-` is standard output, as --stdout",
    )
    run.add_argument(
        "--part-s",
        type=float,
        metavar="SECONDS",
        default=LIVE_PART_S,
        help="a live run's .rrd goes on in a new part file every SECONDS (default"
        f" {LIVE_PART_S:g}), so that its memory stays flat; 0: one file",
    )
    run.add_argument(
        "--stdout",
        action="store_true",
        help="write the recording to standard output instead of a file: tracklens run --stdout |"
        " rerun -  (the report goes to standard error)",
    )
    run.add_argument(
        "--connect",
        metavar="URL",
        action="append",
        nargs="?",
        const=DEFAULT_VIEWER_URL,
        help="also stream to a Rerun viewer or server at URL (rerun+http://HOST:PORT/proxy;"
        f" no URL: the local viewer's default, {DEFAULT_VIEWER_URL})",
    )
    run.add_argument(
        "--headless",
        action="store_true",
        help="never open a viewer window (an error with --spawn); --serve still serves",
    )
    run.add_argument(
        "--serve",
        action="store_true",
        help="start a rerun server and web viewer (child process, 127.0.0.1) and print the URL",
    )
    run.add_argument(
        "--spawn", action="store_true", help="start a native Rerun viewer (needs a display)"
    )
    run.add_argument(
        "--bind",
        metavar="ADDR",
        help="address --serve/--spawn listen on (default 127.0.0.1; anything else is exposed)",
    )
    run.add_argument(
        "--video",
        choices=["jpeg", "h264", "raw"],
        default="jpeg",
        help="camera frames as JPEG images (default), an H.264 VideoStream, or raw images",
    )
    run.add_argument("--no-rerun", action="store_true", help="log nothing (for timing)")
    run.add_argument("--frames", type=int, help="stop after N camera frames")
    run.add_argument("--tracks-out", type=Path, help="write one CSV row per frame")
    run.add_argument("--seed", type=int, default=0, help="simulator seed (default 0)")
    run.add_argument(
        "--ball-hue", type=int, default=0, help="simulated ball hue, OpenCV 0-179 (default 0, red)"
    )
    run.add_argument("--ball-saturation", type=int, default=230, help="simulated ball saturation")
    run.add_argument("--light", type=float, default=1.0, help="simulated light level (1 normal)")
    run.add_argument("--realtime", action="store_true", help="pace replay by the stamps")
    run.add_argument(
        "--clock-tolerance-ms",
        type=float,
        metavar="MS",
        help="a live message stamped further ahead of the local clock is refused (default 500)",
    )
    run.add_argument("--robot", metavar="ID", help="the robot's name: its topics' namespace")
    run.add_argument(
        "--team", action="store_true", help="team tracking on zenoh (with --robot; docs/team.md)"
    )
    run.add_argument("--team-out", type=Path, help="with --team: one CSV row per frame")
    run.add_argument(
        "--team-members",
        metavar="A,B,C",
        help="with --team: the team's robot names; estimates from any other are refused",
    )
    run.add_argument(
        "--team-key",
        metavar="FILE",
        help="with --team: a shared secret; estimates are signed, and unsigned or replayed ones"
        " refused (docs/security.md)",
    )
    _zenoh_arguments(run, connect=True)

    team = commands.add_parser(
        "sim-team", help="several simulated robots on one field, one zenoh participant each"
    )
    team.add_argument("--robots", type=int, default=3, help="how many robots (default 3)")
    team.add_argument("--scenario", default="team", help="a team scenario (default team)")
    team.add_argument("--fps", type=float, default=10.0, help="camera rate (default 10)")
    team.add_argument("--seed", type=int, default=0, help="robot N's seed is SEED + N - 1")
    team.add_argument("--duration", type=float, help="seconds (default: the scenario's)")
    team.add_argument("--listen", help="zenoh endpoint to listen on (default tcp/127.0.0.1:7447)")
    team.add_argument("--config", type=Path, help="TOML: [ros] key style and topic names")
    team.add_argument("--wait-trackers", type=int, default=0, help="start once N trackers are up")

    robot = commands.add_parser(
        "sim-robot", help="the simulator as a robot on zenoh: publishes its sensors, obeys commands"
    )
    robot.add_argument("--scenario", default=None, help="a ball or follow scenario (default exp1)")
    robot.add_argument("--seed", type=int, default=0, help="simulator seed (default 0)")
    robot.add_argument("--ball-hue", type=int, default=0, help="simulated ball hue, OpenCV 0-179")
    robot.add_argument("--ball-saturation", type=int, default=230, help="ball saturation")
    robot.add_argument("--light", type=float, default=1.0, help="light level (1 normal)")
    robot.add_argument("--duration", type=float, help="seconds (default: the scenario's)")
    robot.add_argument(
        "--listen", default=None, help="zenoh endpoint to listen on (default tcp/127.0.0.1:7447)"
    )
    robot.add_argument("--config", type=Path, help="TOML: [ros] key style and topic names")
    _zenoh_arguments(robot, connect=False)

    record = commands.add_parser("record", help="record raw streams to MCAP until Ctrl-C")
    record.add_argument("--source", default="zenoh", help="zenoh (default) or sim:SCENARIO")
    record.add_argument("--out", type=Path, required=True, help="the .mcap file to write")
    record.add_argument("--duration", type=float, help="stop after this many seconds")
    record.add_argument("--seed", type=int, default=0, help="simulator seed (default 0)")
    record.add_argument(
        "--compression",
        choices=["zstd", "lz4", "none"],
        default="zstd",
        help="MCAP chunk compression (default zstd, as rosbag2 offers)",
    )
    record.add_argument("--config", type=Path, help="TOML: [ros] key style and topic names")
    _zenoh_arguments(record, connect=True)

    commands.add_parser("scenarios", help="list the simulator's scenarios")

    keys = commands.add_parser(
        "keys", help="make a TLS CA and a certificate per robot or tracker (docs/zenoh.md)"
    )
    keys.add_argument("dir", type=Path, help="the folder for ca.pem and NAME.pem / NAME-key.pem")
    keys.add_argument("names", nargs="+", help="host names: one certificate each")
    keys.add_argument(
        "--also", action="append", metavar="NAME", help="another name or IP in every certificate"
    )

    ev = commands.add_parser(
        "eval", help="score the trackers on simulator scenarios (docs/RESULTS.md)"
    )
    ev.add_argument("--suite", default="quick", help="tiny, quick (default) or full")
    ev.add_argument("--out", type=Path, default=Path("out/eval"), help="output folder")
    images = commands.add_parser(
        "eval-images", help="score ACD on a folder of YOLO-labelled images"
    )
    images.add_argument("dir", type=Path, help="a folder of NAME.jpg + NAME.txt (sessions allowed)")
    images.add_argument(
        "--out", type=Path, default=Path("out/eval-images"), help="where images.json goes"
    )
    video = commands.add_parser(
        "eval-video", help="score the ball run on a video against per-frame labels"
    )
    video.add_argument("video", type=Path, help="a video file OpenCV reads")
    video.add_argument(
        "--labels", type=Path, required=True, help="CSV: frame,u,v,radius_px,visible"
    )
    video.add_argument("--camera-config", type=Path, help="the camera's TOML (as for run)")
    video.add_argument("--config", type=Path, help="pipeline tuning TOML (as for run)")
    video.add_argument(
        "--out", type=Path, default=Path("out/eval-video"), help="where video.json goes"
    )
    train = commands.add_parser(
        "train", help="train the learned ball scorer on ../shared/data (needs the train extra)"
    )
    train.add_argument(
        "--data", type=Path, default=Path("../shared/data"), help="robocup_ml and ball_videos"
    )
    train.add_argument("--out", type=Path, help="the .onnx to write (default: the shipped one)")
    train.add_argument("--folds", type=int, default=3, help="cross-day folds (default 3)")
    train.add_argument("--epochs", type=int, default=16, help="epochs a network (default 16)")
    bench = commands.add_parser("bench", help="ms per frame per stage, against baselines")
    bench.add_argument("--frames", type=int, default=300, help="frames to time (default 300)")
    bench.add_argument("--scenario", default="exp3", help="ball scenario the frames come from")
    bench.add_argument("--out", type=Path, help="also write DIR/bench.json")
    return parser


def _zenoh_arguments(parser: argparse.ArgumentParser, *, connect: bool) -> None:
    parser.add_argument(
        "--zenoh-config",
        type=Path,
        metavar="FILE.json5",
        help="a zenoh config file, used as it is (endpoints, TLS, access control)",
    )
    if connect:
        parser.add_argument(
            "--zenoh-connect",
            metavar="ENDPOINT",
            help="connect to this zenoh endpoint (default tcp/127.0.0.1:7447, where sim-robot is)",
        )


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        code = _command(args)
    except UserError as e:
        print(f"tracklens: error: {e}", file=sys.stderr)
        return 2
    _exit_if_stuck(code)
    return code


def _command(args: argparse.Namespace) -> int:
    """Each subcommand's options from its arguments, then the command."""
    command = args.command
    if command == "run":
        return run_command(run_options(args))
    if command == "scenarios":
        return list_scenarios()
    if command == "keys":
        from tracklens.app.commands.keys import keys_command

        return keys_command(args.dir, args.names, args.also or [])
    if command == "sim-robot":
        from tracklens.app.commands.sim_robot import sim_robot_command

        sim = SimOptions(args.scenario, args.seed, args.ball_hue, args.ball_saturation, args.light)
        zenoh = ZenohOptions(args.zenoh_config)
        return sim_robot_command(
            SimRobotOptions(sim, args.duration, args.listen, args.config, zenoh)
        )
    if command == "sim-team":
        from tracklens.app.commands.sim_team import sim_team_command

        return sim_team_command(
            SimTeamOptions(
                args.robots,
                args.scenario,
                args.fps,
                args.seed,
                args.duration,
                args.listen,
                args.config,
                args.wait_trackers,
            )
        )
    if command == "record":
        from tracklens.app.commands.record import record_command

        check_output_file(args.out, "--out")
        zenoh = ZenohOptions(args.zenoh_config, args.zenoh_connect)
        return record_command(
            RecordOptions(
                args.source,
                args.out,
                args.duration,
                args.seed,
                args.compression,
                args.config,
                zenoh,
            )
        )
    return _eval_command(args)


def _eval_command(args: argparse.Namespace) -> int:
    from tracklens.app.eval import commands

    if args.command in ("eval", "eval-images", "bench") and args.out is not None:
        check_output_folder(args.out, "--out")
    try:
        if args.command == "eval":
            return commands.eval_command(args.suite, args.out)
        if args.command == "eval-images":
            return commands.eval_images_command(args.dir, args.out)
        if args.command == "eval-video":
            return commands.eval_video_command(
                args.video, args.labels, args.camera_config, args.config, args.out
            )
        if args.command == "train":
            return commands.train_command(args.data, args.out, args.folds, args.epochs)
        return commands.bench_command(args.frames, args.scenario, args.out)
    except ValueError as e:
        raise UserError(str(e)) from None


def run_options(args: argparse.Namespace) -> RunOptions:
    """`run`'s arguments as RunOptions (as given: `run_command` checks them)."""
    team = None
    if args.team:
        members = tuple(m for m in (args.team_members or "").split(",") if m)
        team = TeamOptions(
            args.robot,
            args.team_out,
            members,
            None if args.team_key is None else Path(args.team_key),
        )
    return RunOptions(
        pipeline=args.pipeline,
        source=args.source,
        camera_config=args.camera_config,
        camera_info=args.camera_info,
        config=args.config,
        frames=args.frames,
        realtime=args.realtime,
        clock_tolerance_ms=args.clock_tolerance_ms,
        robot=args.robot,
        team=team,
        team_out=args.team_out,
        sim=SimOptions(args.scenario, args.seed, args.ball_hue, args.ball_saturation, args.light),
        outputs=OutputOptions(
            save=args.save,
            part_s=args.part_s,
            stdout=args.stdout,
            connect=tuple(args.connect or ()),
            serve=args.serve,
            spawn=args.spawn,
            bind=args.bind,
            headless=args.headless,
            video=args.video,
            rerun=not args.no_rerun,
            tracks_out=args.tracks_out,
        ),
        zenoh=ZenohOptions(args.zenoh_config, args.zenoh_connect),
    )


def _exit_if_stuck(code: int) -> None:
    """`os._exit` when a viewer that stopped reading holds a rerun thread: rerun's exit handler
    would wait on it without end. The outputs (the .rrd's footer) are closed by then."""
    from tracklens.app.outputs.viewer_link import any_stuck

    if any_stuck():
        sys.stdout.flush()
        sys.stderr.flush()
        os._exit(code)


def list_scenarios() -> int:
    from tracklens.drivers.sim import DEFAULT_SCENARIO, SCENARIOS

    rows = [
        (name, "ball", info.duration_s, info.description, name == DEFAULT_SCENARIO)
        for name, info in SCENARIOS.items()
    ]
    try:
        from tracklens.drivers.sim.indoor import DEFAULT_FOLLOW_SCENARIO, FOLLOW_SCENARIOS
    except ImportError:  # the indoor simulator is not installed in this tree
        FOLLOW_SCENARIOS, DEFAULT_FOLLOW_SCENARIO = {}, ""
    rows += [
        (name, "follow", info.duration_s, info.description, name == DEFAULT_FOLLOW_SCENARIO)
        for name, info in FOLLOW_SCENARIOS.items()
    ]
    width = max(len(r[0]) for r in rows)
    for name, pipeline, duration, description, default in rows:
        tag = " (default)" if default else ""
        print(f"{name:<{width}}  --pipeline {pipeline:<6}  {duration:5.1f} s  {description}{tag}")
    return 0


def check_viewing(out: OutputOptions) -> None:
    """--serve, --spawn, --connect and --bind: a UserError where they cannot work together."""
    import ipaddress

    if not out.rerun:
        asked = [
            f"--{k}"
            for k, on in (("serve", out.serve), ("spawn", out.spawn), ("connect", out.connect))
            if on
        ]
        if asked:
            raise UserError(f"{' and '.join(asked)} show the Rerun log, which --no-rerun turns off")
    if out.bind is not None:
        try:
            ipaddress.ip_address(out.bind)
        except ValueError:
            raise UserError(
                f"--bind {out.bind!r} is not an IP address (127.0.0.1, ::1, or this host's own)"
            ) from None


def check_run_outputs(options: RunOptions) -> None:
    """The files the run writes can be written (before anything starts)."""
    out = options.outputs
    if out.rerun and out.save is not None and out.save != STDOUT:
        check_output_file(out.save, "--save")
    for option, path in (("--tracks-out", out.tracks_out), ("--team-out", options.team_out)):
        if path is not None:
            check_output_file(path, option)


def run_command(options: RunOptions) -> int:
    """`tracklens run`: the options checked, the run prepared, executed and reported."""
    if options.frames is not None and options.frames <= 0:
        raise UserError(f"--frames must be positive, got {options.frames}")
    check_viewing(options.outputs)
    tolerance = options.clock_tolerance_ms
    if tolerance is not None and not (math.isfinite(tolerance) and tolerance >= 0):
        raise UserError(f"--clock-tolerance-ms must be a finite number >= 0, got {tolerance}")
    if not 0 <= options.sim.ball_hue <= 179:
        raise UserError(f"--ball-hue must be an OpenCV hue 0-179, got {options.sim.ball_hue}")
    warnings = check_options(options)
    out = options.outputs
    if out.stdout or out.save == STDOUT:
        if sys.stdout.isatty():
            raise UserError(
                "--stdout writes a binary recording: pipe it, as in"
                " `tracklens run --stdout | rerun -`, or use --save FILE.rrd"
            )
        options = dataclasses.replace(
            options, outputs=dataclasses.replace(out, stdout=True, save=None)
        )
    check_run_outputs(options)
    if options.outputs.stdout:
        with contextlib.redirect_stdout(sys.stderr):  # rerun owns file descriptor 1
            return _run(options, warnings)
    return _run(options, warnings)


def _run(options: RunOptions, warnings: list[str]) -> int:
    from tracklens.app.outputs import viewers
    from tracklens.app.outputs.viewing import linger

    summary: SummaryLike
    try:
        summary = _execute(prepare_run(options), warnings)
        if not summary.interrupted:
            linger(options.outputs.viewers)
    finally:
        viewers.stop_all()
    return 130 if summary.interrupted == "SIGINT" else 0


def _execute(session: Session[S], warnings: list[str]) -> S:
    """Run a prepared session to its end and print its report."""
    for text in warnings:
        print(f"tracklens: warning: {text}", file=sys.stderr)
    print(f"tracklens: running {session.spec} (Ctrl-C stops it)", flush=True)
    summary = asyncio.run(session.execute())
    session.report(summary)
    return summary


if __name__ == "__main__":
    sys.exit(main())

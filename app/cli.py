"""`tracklens`: the command line. A user's mistake is one line on stderr and exit status 2."""

from __future__ import annotations

import argparse
import asyncio
import contextlib
import math
import os
import sys
from pathlib import Path
from typing import TYPE_CHECKING

from tracklens.app import __version__
from tracklens.app.errors import UserError
from tracklens.app.outputs.paths import check_outputs

if TYPE_CHECKING:
    from tracklens.app.runs.ball import S, Session, SummaryLike

DEFAULT_RRD = Path("tracklens.rrd")
DEFAULT_VIEWER_URL = "rerun+http://127.0.0.1:9876/proxy"  # where `rerun` listens by default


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
        choices=["ball", "follow", "both"],
        default="ball",
        help="which paper's tracker: ball (paper 1), follow (paper 2, closed loop in the sim), or"
        " both at once (one recording, a tab each)",
    )
    run.add_argument("--scenario", default=None, help="simulator scenario (see `scenarios`)")
    run.add_argument(
        "--source",
        default="sim",
        help="sim (default), sim:SCENARIO, video:PATH (a video file), zenoh (a robot or"
        " `tracklens sim-robot`), mcap:PATH (an MCAP file or a ROS 2 bag folder)",
    )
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
        check_outputs(args)
        if args.command == "scenarios":
            return list_scenarios()
        if args.command == "keys":
            from tracklens.app.commands.keys import keys_command

            return keys_command(args)
        if args.command == "sim-robot":
            from tracklens.app.commands.robot import sim_robot_command

            return sim_robot_command(args)
        if args.command == "sim-team":
            from tracklens.app.commands.sim_team import sim_team_command

            return sim_team_command(args)
        if args.command == "record":
            from tracklens.app.commands.robot import record_command

            return record_command(args)
        if args.command in ("eval", "eval-images", "eval-video", "bench", "train"):
            from tracklens.app.eval.commands import run_command as run_eval_command

            return run_eval_command(args)
        code = run_command(args)
    except UserError as e:
        print(f"tracklens: error: {e}", file=sys.stderr)
        return 2
    _exit_if_stuck(code)
    return code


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


def check_viewing(args: argparse.Namespace) -> None:
    """--serve, --spawn, --connect and --bind: a UserError where they cannot work together."""
    import ipaddress

    if args.no_rerun:
        asked = [f"--{k}" for k in ("serve", "spawn", "connect") if getattr(args, k)]
        if asked:
            raise UserError(f"{' and '.join(asked)} show the Rerun log, which --no-rerun turns off")
    if args.bind is not None:
        try:
            ipaddress.ip_address(args.bind)
        except ValueError:
            raise UserError(
                f"--bind {args.bind!r} is not an IP address (127.0.0.1, ::1, or this host's own)"
            ) from None


def run_command(args: argparse.Namespace) -> int:
    if args.frames is not None and args.frames <= 0:
        raise UserError(f"--frames must be positive, got {args.frames}")
    check_viewing(args)
    tolerance = args.clock_tolerance_ms
    if tolerance is not None and not (math.isfinite(tolerance) and tolerance >= 0):
        raise UserError(f"--clock-tolerance-ms must be a finite number >= 0, got {tolerance}")
    if not 0 <= args.ball_hue <= 179:
        raise UserError(f"--ball-hue must be an OpenCV hue 0-179, got {args.ball_hue}")
    from tracklens.app.options import STDOUT, check_options

    warnings = check_options(args)
    if args.save == STDOUT:
        args.stdout = True
    if args.stdout:
        if sys.stdout.isatty():
            raise UserError(
                "--stdout writes a binary recording: pipe it, as in"
                " `tracklens run --stdout | rerun -`, or use --save FILE.rrd"
            )
        args.save = None
        with contextlib.redirect_stdout(sys.stderr):  # rerun owns file descriptor 1
            return _run(args, warnings)
    return _run(args, warnings)


def _run(args: argparse.Namespace, warnings: list[str]) -> int:
    from tracklens.app.outputs import viewers
    from tracklens.app.outputs.viewing import linger
    from tracklens.app.runs.ball_session import prepare_ball_run
    from tracklens.app.runs.follow_session import prepare_follow_run

    summary: SummaryLike
    try:
        if args.team:
            from tracklens.app.runs.team_session import prepare_team_run

            summary = _execute(prepare_team_run(args), warnings)
        elif args.pipeline == "follow":
            summary = _execute(prepare_follow_run(args), warnings)
        elif args.pipeline == "both":
            from tracklens.app.runs.both import prepare_both_run

            summary = _execute(prepare_both_run(args), warnings)
        else:
            summary = _execute(prepare_ball_run(args), warnings)
        if not summary.interrupted:
            linger(args.serve or args.spawn)
    finally:
        viewers.stop_all()
    return 130 if summary.interrupted == "SIGINT" else 0


def _execute(session: Session[S], warnings: list[str]) -> S:
    """Run a prepared session to its end and print its report."""
    from tracklens.app.options import print_warnings

    print_warnings(warnings)
    print(f"tracklens: running {session.spec} (Ctrl-C stops it)", flush=True)
    summary = asyncio.run(session.execute())
    session.report(summary)
    return summary


if __name__ == "__main__":
    sys.exit(main())

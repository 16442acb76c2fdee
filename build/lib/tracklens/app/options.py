"""`run`'s options that do not fit together: an error, or a one-line warning for one that is
ignored, so no option is dropped without a word."""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from tracklens.app.cli import DEFAULT_RRD
from tracklens.app.errors import UserError

SIM_BALL_OPTIONS = {  # option -> its default: what only the ball simulator reads
    "ball_hue": 0,
    "ball_saturation": 230,
    "light": 1.0,
}
STDOUT = Path("-")  # `--save -`
LIVE_KINDS = ("zenoh", "camera", "laser", "base")


def _flag(name: str) -> str:
    return "--" + name.replace("_", "-")


def check_options(args: argparse.Namespace) -> list[str]:
    """UserError for options that contradict each other; the warning for each option this run
    ignores (the caller prints them once the run is ready, after any error of its own)."""
    kind = str(args.source).partition(":")[0]
    stdout = args.stdout or args.save == STDOUT
    if args.headless and args.spawn:
        raise UserError("--headless and --spawn: --spawn opens a viewer window; drop one")
    if stdout and args.no_rerun:
        raise UserError("--stdout and --no-rerun: --stdout writes the recording; drop one")
    if args.stdout and args.save not in (DEFAULT_RRD, STDOUT):
        raise UserError(f"--stdout and --save {args.save}: one recording output; pick one")
    warnings = []
    sim_ball = kind == "sim" and args.pipeline in ("ball", "both")
    for name, default in SIM_BALL_OPTIONS.items():
        if getattr(args, name) != default and not sim_ball:
            why = "--pipeline follow" if args.pipeline == "follow" else f"--source {args.source}"
            warnings.append(f"{_flag(name)} is for the ball simulator; ignored with {why}")
    if args.seed != 0 and kind != "sim":
        warnings.append(f"--seed is for the simulator; ignored with --source {args.source}")
    if args.camera_config is not None and kind == "sim" and args.pipeline != "follow":
        warnings.append(
            f"--camera-config {args.camera_config}: the simulator renders with its own camera;"
            " the file sets only the pipeline's geometry, which may not match the images"
        )
    if args.bind and not (args.serve or args.spawn):
        warnings.append(f"--bind {args.bind} is for --serve or --spawn; ignored without them")
    if args.video != "jpeg" and args.no_rerun:
        warnings.append(f"--video {args.video} with --no-rerun: nothing is logged; ignored")
    if args.team_out is not None and not args.team:
        warnings.append(f"--team-out {args.team_out} is for --team; ignored without it")
    if args.realtime and kind in LIVE_KINDS:
        warnings.append(f"--realtime paces a replay; --source {args.source} is live already")
    return warnings


def print_warnings(warnings: list[str]) -> None:
    for text in warnings:
        print(f"tracklens: warning: {text}", file=sys.stderr)

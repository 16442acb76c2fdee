"""Headless screenshots of each blueprint (ball, follow, both, team, and the 3-D views) into
docs/images/.

    .venv/bin/python -m bench.screenshots [--out docs/images] [--only ball,follow]

Each is a short `tracklens run` saved to a temporary .rrd, opened in the native viewer running
headless on Mesa's lavapipe (software Vulkan, as tests/test_viewer_screenshot.py does), paused
at one frame; the whole window is saved as PNG. The team's is robot1's run of three, with
`tracklens sim-team` on a loopback port. The 3-D shots are the ball's and the follower's runs
with their 3-D view maximised (the viewer's own blueprint edited through its client).
Analytics are disabled first; the viewer listens on 127.0.0.1 only.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from tests.net import free_endpoint, tracklens, wait_for_line
from tests.viewer_tools import headless_viewer

TEAM_CONFIG = Path(__file__).resolve().parents[1] / "configs" / "tuning" / "team.toml"
TEAM_FRAME = 60

# name -> (the run's arguments, the frame shown)
SHOTS: dict[str, tuple[list[str], int]] = {
    "ball": (["--pipeline", "ball", "--frames", "60"], 40),
    "follow": (["--pipeline", "follow", "--frames", "120"], 100),
    "both": (["--pipeline", "both", "--frames", "120"], 100),
    "team": ([], TEAM_FRAME),  # three processes: see record_team
    "ball-3d": (["--pipeline", "ball", "--frames", "60"], 40),  # `maximise_3d`
    "follow-3d": (["--pipeline", "follow", "--frames", "120"], 100),
}


def maximise_3d(client) -> None:
    """Maximise the active recording's first 3-D view in the viewer."""
    current = client.get_blueprint()
    views = [
        key.removeprefix("/view/")
        for key, value in current.blueprint.items()
        if value.get("ViewBlueprint", {}).get("class_identifier") == "3D"
    ]
    if not views:
        raise SystemExit("screenshots: the recording's blueprint has no 3-D view")
    layout = dict(current.blueprint)
    viewport = dict(layout["/viewport"]["ViewportBlueprint"])
    viewport["maximized"] = views[0]
    layout["/viewport"] = {"ViewportBlueprint": viewport}
    client.set_blueprint(layout, store_id=current.store_id)


def record(name: str, run_args: list[str], rrd: Path) -> None:
    done = subprocess.run(
        [sys.executable, "-m", "tracklens.app.cli", "run", *run_args, "--save", str(rrd)],
        capture_output=True,
        text=True,
        timeout=600,
    )
    if done.returncode != 0:
        raise SystemExit(f"{name}: the run failed: {done.stderr[-800:]}")


def record_team(rrd: Path, work: Path) -> None:
    """robot1's recording of a three-robot team on `tracklens sim-team` (its default scenario,
    the occlusion of robot3 included), the other two trackers logging nothing."""
    endpoint = free_endpoint()
    sim = tracklens(
        "sim-team", "--robots", "3", "--listen", endpoint, "--wait-trackers", "3", cwd=work
    )
    trackers = []
    try:
        for robot in ("robot1", "robot2", "robot3"):
            outputs = ["--save", str(rrd)] if robot == "robot1" else ["--no-rerun"]
            argv = ["run", "--source", "zenoh", "--zenoh-connect", endpoint, "--robot", robot]
            argv += ["--team", "--config", str(TEAM_CONFIG), *outputs]
            trackers.append(tracklens(*argv, cwd=work))
        wait_for_line(sim, "streaming", 60)
        if sim.wait(timeout=120) != 0:
            raise SystemExit(f"team: sim-team failed: {sim.stderr.read()[-800:]}")
        for tracker in trackers:
            tracker.send_signal(2)  # SIGINT: each closes its outputs
            tracker.communicate(timeout=60)
    finally:
        for process in (sim, *trackers):
            process.kill()


def shoot(name: str, run_args: list[str], frame: int, out: Path, work: Path) -> Path:
    rrd = work / f"{name}.rrd"
    if name == "team":
        record_team(rrd, work)
    else:
        record(name, run_args, rrd)
    png = out / f"{name}.png"
    with headless_viewer(work / f"{name}-viewer.log") as client:
        client.open(str(rrd))
        time.sleep(3.0)
        client.set_time("frame", sequence=frame, play_state="paused")
        if name.endswith("-3d"):
            maximise_3d(client)
        time.sleep(6.0)  # decoded, drawn, the start-up notifications faded
        png.write_bytes(client.take_screenshot())
    return png


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--out", type=Path, default=Path("docs/images"))
    parser.add_argument("--only", help="comma-separated names (default: all)")
    args = parser.parse_args()
    names = args.only.split(",") if args.only else list(SHOTS)
    unknown = [n for n in names if n not in SHOTS]
    if unknown:
        raise SystemExit(f"unknown screenshot {unknown[0]} (known: {', '.join(SHOTS)})")
    args.out.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(prefix="tracklens-shots-") as tmp:
        for name in names:
            run_args, frame = SHOTS[name]
            print(f"{name}: {shoot(name, run_args, frame, args.out, Path(tmp))}", flush=True)


if __name__ == "__main__":
    main()

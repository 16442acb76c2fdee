"""Team tracking figures: the occluded robot's position error with and without its team, and the
bandwidth a robot's estimates use. In one process, deterministic: the `team` scenario's three
robots at sim-team's 10 fps, each through its own TeamBallRun, the estimates passed as the bytes
zenoh would carry (encoded and decoded), the truth from the simulator.

    python -m bench.team
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
from tracklens.app.commands.sim_team import _merged, field_truth, team_simulators
from tracklens.app.config import WorldConfig, load_pipeline_config
from tracklens.app.runs.team import TeamBallRun, TeamHeard
from tracklens.app.sources.conversions import pinhole_from_sim
from tracklens.drivers.sim import BallTruth
from tracklens.drivers.sim.team import TEAM_SCENARIOS
from tracklens.drivers.team_message import TeamBallMessage, decode_estimate, encode_estimate
from tracklens.pipelines.ball.pipeline import BallPipeline

FPS = 10.0
CONFIG = Path(__file__).resolve().parents[1] / "configs" / "tuning" / "team.toml"


class Rows:
    def __init__(self) -> None:
        self.rows: list[dict] = []

    def write(self, row: dict) -> None:
        self.rows.append(row)


class LoopbackLink:
    """Hands each published estimate, as bytes, to the other robots' runs."""

    def __init__(self, robot: str, runs: dict[str, TeamBallRun]) -> None:
        self.robot, self.runs = robot, runs
        self.sizes: list[int] = []

    def publish(self, message: TeamBallMessage) -> int:
        payload = encode_estimate(message)
        self.sizes.append(len(payload))
        decoded = decode_estimate(payload)
        for name, run in self.runs.items():
            if name != self.robot:
                run.handle(TeamHeard(decoded.stamp_ns, self.robot, decoded))
        return len(payload)


def json_size(message: TeamBallMessage) -> int:
    """The same estimate as JSON (floats at the precision float32 keeps), for comparison."""
    body = {
        "sequence": message.sequence,
        "stamp_ns": message.stamp_ns,
        "state": message.track_state,
        "x": [float(f"{v:.7g}") for v in message.x],
        "P": [float(f"{v:.7g}") for v in np.asarray(message.P)[np.triu_indices(4)]],
        "pose": [float(f"{v:.7g}") for v in message.pose],
        "pose_cov": [float(f"{v:.7g}") for v in np.asarray(message.pose_cov)[np.triu_indices(3)]],
    }
    return len(json.dumps(body, separators=(",", ":")).encode())


def stats(values: list[float]) -> str:
    if not values:
        return "none"
    return f"mean {np.mean(values):.3f} m, max {max(values):.3f} m ({len(values)} frames)"


def main() -> None:
    sims = team_simulators("team", 3, seed=0, fps=FPS)
    runs: dict[str, TeamBallRun] = {}
    links: dict[str, LoopbackLink] = {}
    rows: dict[str, Rows] = {}
    for name, sim in sims.items():
        world = WorldConfig(pinhole_from_sim(sim.camera), sim.ball_radius_m)
        pipeline = BallPipeline(load_pipeline_config(CONFIG, world), world.camera)
        links[name], rows[name] = LoopbackLink(name, runs), Rows()
        runs[name] = TeamBallRun(
            pipeline, f"sim:{name}", robot=name, link=links[name], team_tracks=rows[name]
        )
    first = None
    for name, message in _merged(sims, None):
        first = message.stamp_ns if first is None else first
        if isinstance(message, BallTruth):
            truth = field_truth(message)
            for run in runs.values():
                run.handle(truth)
            runs[name].handle(message)
        else:
            runs[name].handle(message)
    for run in runs.values():
        run.finish()
    assert first is not None

    start, end = TEAM_SCENARIOS["team"].occluded
    hidden = [r for r in rows["robot1"].rows if start <= (r["stamp_ns"] - first) / 1e9 <= end]
    own = [r["own_error_m"] for r in hidden if r["own_error_m"] is not None]
    team = [r["team_error_m"] for r in hidden if r["team_error_m"] is not None]
    print(f"team scenario, 3 robots at {FPS:g} fps; robot1 occluded {start:g}-{end:g} s"
          f" ({len(hidden)} frames)")  # fmt: skip
    print(
        f"  robot1 own track:       an estimate on {len(own)} of {len(hidden)} frames; {stats(own)}"
    )
    print(f"  robot1 with the team:   an estimate on {len(team)} of {len(hidden)} frames;"
          f" {stats(team)}")  # fmt: skip
    for name, run in runs.items():
        print(f"  {name} all frames: own {stats(run.team.own_errors)}; with the team"
              f" {stats(run.team.team_errors)}")  # fmt: skip
    sample = TeamBallMessage(1, 0, "tracking", np.full(4, 1.234567), np.eye(4) * 0.0123456,
                             (1.234567, -2.345678, 0.345678), np.eye(3) * 1.23456e-4)  # fmt: skip
    size = links["robot2"].sizes[0]
    for name, link in links.items():
        duration = (rows[name].rows[-1]["stamp_ns"] - first) / 1e9
        print(f"  {name}: {len(link.sizes)} estimates x {size} B over {duration:.1f} s ="
              f" {sum(link.sizes) / duration:.0f} B/s payload"
              f" (at 30 fps: {30 * size} B/s)")  # fmt: skip
    print(f"  one estimate: {size} B as the struct, {json_size(sample)} B as JSON")


if __name__ == "__main__":
    main()

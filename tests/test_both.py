"""`run --pipeline both`: the two trackers at once, one recording, a tab each."""

from __future__ import annotations

import asyncio
from pathlib import Path
from typing import cast

import pytest
import rerun as rr
from tracklens.app.runs.both import BothRuns, Ended, Routed, merged
from tracklens.blueprints import ball, follow
from tracklens.blueprints.archetypes import RUN_EVENTS, events_view

from tests.blueprint_tree import TABS, containers
from tests.cli_tools import run_tracklens
from tests.rrd import Recording

EVENTS = (ball.EVENTS, follow.EVENTS, RUN_EVENTS)


@pytest.mark.slow
def test_both_pipelines_run_into_one_recording_with_a_tab_each(tmp_path: Path) -> None:
    run = run_tracklens(
        "run", "--pipeline", "both", "--frames", "30",
        "--scenario", "obstacles", "--save", "both.rrd", "--tracks-out", "t.csv",
        cwd=tmp_path, timeout=300,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr
    assert "30 frames from sim:exp1" in run.stdout  # the ball's default scenario
    assert "30 frames from sim:obstacles" in run.stdout  # --scenario named the follower's
    for name in ("t-ball.csv", "t-follow.csv"):  # --tracks-out: one CSV per pipeline
        assert f"wrote {name}" in run.stdout, run.stdout
        assert len((tmp_path / name).read_text().splitlines()) == 1 + 30, name
    path = tmp_path / "both.rrd"
    found = containers(path)
    root = found["root"]
    assert root["container_kind"] == [TABS]
    assert [found[c]["display_name"][0] for c in root["contents"]] == ["Ball", "Follow"]
    recording = Recording(path)
    frames = list(range(30))
    assert recording.frames_with("ball/camera/image", "EncodedImage:blob") == frames
    assert recording.frames_with("follow/left/image", "EncodedImage:blob") == frames
    # each pipeline's events on its own entity: the follower's never in the ball's tab
    texts = {e: [t[0] for t in recording.values(e, "TextLog:text") if t] for e in EVENTS}
    assert "target acquired" in texts[follow.EVENTS]
    assert any(t.startswith("colour found") for t in texts[ball.EVENTS])
    assert not any("target" in t for t in texts[ball.EVENTS] + texts[RUN_EVENTS])
    assert any(t.startswith("rerun sink closed") for t in texts[RUN_EVENTS])
    # each run's health summary in its own tab (the shared recording had neither)
    for events in (ball.EVENTS, follow.EVENTS):
        assert sum(t.startswith("health: ") for t in texts[events]) == 1, texts[events]
    bp = Recording(path, blueprint=True)
    logs = [
        e for e in bp.entities() if bp.values(e, "ViewBlueprint:class_identifier") == [["TextLog"]]
    ]
    origins = {bp.values(e, "ViewBlueprint:space_origin")[0][0] for e in logs}
    assert origins == {ball.EVENTS, follow.EVENTS}


def test_each_tabs_events_view_shows_its_pipeline_and_the_run_not_the_other() -> None:
    for own, other in ((ball.EVENTS, follow.EVENTS), (follow.EVENTS, ball.EVENTS)):
        rules = events_view(own).contents
        assert rules == [f"+ {own}", f"+ {RUN_EVENTS}"]  # not recursive: not the other's
        assert other.startswith(RUN_EVENTS + "/")


@pytest.mark.slow
def test_an_unknown_scenario_for_both_is_a_clear_error(tmp_path: Path) -> None:
    run = run_tracklens("run", "--pipeline", "both", "--scenario", "nope", cwd=tmp_path, timeout=60)
    assert run.returncode == 2 and "unknown scenario 'nope'" in run.stderr


@pytest.mark.slow
def test_a_source_that_does_not_open_leaves_no_recording(tmp_path: Path) -> None:
    (tmp_path / "bad.mcap").write_text("junk")
    run = run_tracklens(
        "run", "--pipeline", "both", "--source", "mcap:bad.mcap", "--save", "both.rrd",
        cwd=tmp_path, timeout=60,
    )  # fmt: skip
    assert run.returncode == 2 and "bad.mcap: not a recording" in run.stderr
    assert not (tmp_path / "both.rrd").exists()


@pytest.mark.slow
def test_a_camera_config_with_both_is_the_ball_s_camera(tmp_path: Path) -> None:
    config = Path(__file__).resolve().parents[1] / "configs" / "ball2.toml"
    run = run_tracklens(
        "run", "--pipeline", "both", "--frames", "5", "--no-rerun",
        "--camera-config", str(config), cwd=tmp_path, timeout=120,
    )  # fmt: skip
    assert run.returncode == 0, run.stderr
    assert "5 frames from sim:exp1" in run.stdout and "5 frames from sim:known_colour" in run.stdout


class _Done:
    done = False


def test_a_stream_that_ends_before_the_other_is_told_and_its_tree_cleared() -> None:
    async def stream(n: int):
        for k in range(n):
            yield k
            await asyncio.sleep(0)

    async def collect() -> tuple[list[Routed], list[str]]:
        ended: list[str] = []
        runs = cast(BothRuns, _Done())
        got = [
            r async for r in merged({"ball": stream(2), "follow": stream(6)}, runs, ended.append)
        ]
        return got, ended

    got, ended = asyncio.run(collect())
    assert ended == ["ball"]  # the follower's, the last to end, clears nothing
    assert [r.message for r in got if r.to == "follow"] == list(range(6))

    logged: list[tuple[str, object]] = []

    class Rec:
        def log(self, path: str, item: object) -> None:
            logged.append((path, item))

    Ended("ball").log_to(Rec(), None)
    [(path, clear)] = logged
    assert path == "ball" and isinstance(clear, rr.Clear)

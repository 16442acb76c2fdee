"""A file replay to `--save` keeps every frame of every entity: its sink waits, it never drops.

A video file, an MCAP recording and the unpaced simulator have no deadline, so their sink puts
back-pressure on the source instead of dropping (before, a 600-frame video kept 332-563 frames,
a different count each run). Two replays of one input give the same entities at the same frames.
"""

from __future__ import annotations

from collections import Counter
from pathlib import Path

import cv2
import pytest
from tracklens.app.options import RunOptions
from tracklens.app.sources.registry import is_live, parse_source
from tracklens.blueprints import ball
from tracklens.blueprints.archetypes import RUN_EVENTS
from tracklens.drivers.sim import BallSimulator
from tracklens.drivers.sim.simulator import CameraFrame

from tests.cli_tools import run_tracklens
from tests.rrd import Recording

VIDEO_FRAMES = 600
MCAP_FRAMES = 300


def rows_per_entity(rec: Recording) -> dict[str, Counter]:
    """Each entity's logged rows on the `frame` timeline, as a count per frame."""
    out: dict[str, Counter] = {}
    for chunk in rec.chunks:
        if "frame" not in chunk.timeline_names:
            continue
        frames = chunk.to_record_batch().column("frame").to_pylist()
        out.setdefault(chunk.entity_path, Counter()).update(frames)
    return out


def sim_video(path: Path, frames: int) -> Path:
    """The `range` scenario's camera (640x480, the default camera config's size) as MJPG."""
    writer = cv2.VideoWriter(str(path), cv2.VideoWriter_fourcc(*"MJPG"), 30.0, (640, 480))
    written = 0
    for message in BallSimulator("range", seed=0).stream():
        if isinstance(message, CameraFrame):
            writer.write(message.image)
            written += 1
            if written == frames:
                break
    writer.release()
    assert written == frames
    return path


@pytest.fixture(scope="module")
def video_replays(tmp_path_factory) -> tuple[Recording, Recording, str]:
    out = tmp_path_factory.mktemp("video")
    sim_video(out / "v.avi", VIDEO_FRAMES)
    recs = []
    stdout = ""
    for name in ("a", "b"):
        run = run_tracklens("run", "--source", "video:v.avi", "--save", f"{name}.rrd", cwd=out)
        assert run.returncode == 0, run.stderr
        stdout += run.stdout
        recs.append(Recording(out / f"{name}.rrd"))
    return recs[0], recs[1], stdout


@pytest.mark.slow
def test_a_video_replay_keeps_every_frame(video_replays) -> None:
    a, b, stdout = video_replays
    for rec in (a, b):
        assert rec.frames_with(ball.IMAGE, "EncodedImage:blob") == list(range(VIDEO_FRAMES))
        assert rec.frames_drawn_or_cleared(ball.MASK, "SegmentationImage:buffer") == list(
            range(VIDEO_FRAMES)
        )
    assert "dropped" not in stdout, stdout
    texts = [t[0] for t in a.values(RUN_EVENTS, "TextLog:text") if t]
    assert any(t.startswith("rerun sink closed: ") and " 0 dropped" in t for t in texts)


@pytest.mark.slow
def test_two_replays_of_one_video_have_the_same_entities_and_frames(video_replays) -> None:
    a, b, _ = video_replays
    rows_a, rows_b = rows_per_entity(a), rows_per_entity(b)
    assert len(rows_a) > 10
    assert rows_a.keys() == rows_b.keys()
    for entity, frames in rows_a.items():
        assert frames == rows_b[entity], entity


@pytest.mark.slow
def test_an_mcap_replay_keeps_every_frame(tmp_path: Path) -> None:
    rec = run_tracklens(
        "record", "--source", "sim:exp1", "--duration", "10", "--out", "r.mcap", cwd=tmp_path
    )
    assert rec.returncode == 0, rec.stderr
    run = run_tracklens("run", "--source", "mcap:r.mcap", "--save", "r.rrd", cwd=tmp_path)
    assert run.returncode == 0, run.stderr
    frames = int(run.stdout.split(" frames from mcap:")[0].split()[-1])
    assert frames >= MCAP_FRAMES - 1, run.stdout
    replay = Recording(tmp_path / "r.rrd")
    assert replay.frames_with(ball.IMAGE, "EncodedImage:blob") == list(range(frames))
    assert replay.frames_drawn_or_cleared(ball.MASK, "SegmentationImage:buffer") == list(
        range(frames)
    )


@pytest.mark.parametrize(
    ("source", "realtime", "live"),
    [
        ("sim", False, False),
        ("video:v.avi", False, False),
        ("mcap:r.mcap", False, False),
        ("sim", True, True),
        ("mcap:r.mcap", True, True),
        ("zenoh", False, True),
        ("camera:0+laser:/dev/ttyACM0", False, True),
    ],
)
def test_only_live_sources_drop(source: str, realtime: bool, live: bool) -> None:
    spec = parse_source(source, "exp1")
    assert is_live(RunOptions(realtime=realtime), spec) is live

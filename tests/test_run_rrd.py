"""`tracklens run --frames 60`: the .rrd a user opens holds every frame's views."""

from __future__ import annotations

import pytest
from tracklens.blueprints import ball
from tracklens.blueprints.archetypes import RUN_EVENTS

from tests.cli_tools import run_tracklens
from tests.rrd import Recording

pytestmark = pytest.mark.slow  # `tracklens run` as a child process, read back from its .rrd

FRAMES = 60


@pytest.fixture(scope="module")
def recording(tmp_path_factory) -> Recording:
    out = tmp_path_factory.mktemp("run")
    result = run_tracklens(
        "run", "--frames", str(FRAMES), "--save", "run.rrd", cwd=out, timeout=300
    )
    assert result.returncode == 0, result.stderr
    return Recording(out / "run.rrd")


def test_sixty_frames_of_image_and_mask(recording: Recording) -> None:
    assert recording.frames_with(ball.IMAGE, "EncodedImage:blob") == list(range(FRAMES))
    assert recording.frames_drawn_or_cleared(ball.MASK, "SegmentationImage:buffer") == list(
        range(FRAMES)
    )


def test_acd_contours_and_enclosing_circles_on_its_frame(recording: Recording) -> None:
    assert 0 in recording.frames_with(ball.CONTOURS, "LineStrips2D:strips")
    assert 0 in recording.frames_with(ball.ENCLOSING, "Ellipses2D:centers")
    assert 0 in recording.frames_with(ball.ACD_SCORES, "Boxes2D:centers")


def test_detection_track_covariance_and_innovation_most_frames(recording: Recording) -> None:
    for entity, component in [
        (ball.DETECTION, "Points2D:positions"),
        (ball.TD_COVARIANCE, "LineStrips2D:strips"),
        (ball.TD_TRUTH, "Points2D:positions"),
        (ball.INNOVATION, "Scalars:scalars"),
        (f"{ball.NIS}/nis", "Scalars:scalars"),
    ]:
        assert len(recording.frames_with(entity, component)) >= FRAMES - 2, entity


def test_events_say_the_colour_was_found(recording: Recording) -> None:
    texts = [t[0] for t in recording.values(ball.EVENTS, "TextLog:text") if t]
    assert any(t.startswith("colour found") for t in texts)
    run_lines = [t[0] for t in recording.values(RUN_EVENTS, "TextLog:text") if t]
    assert any("rerun sink closed" in t for t in run_lines)


def test_properties_name_the_source(recording: Recording) -> None:
    assert recording.values("__properties/tracklens", "source", static=True) == [["sim:exp1"]]

"""Frame stepping: on the `frame` timeline every processed frame has its image, mask and overlays
at that frame, and whatever is gone is cleared there (so nothing of frame N shows at N + 1).

Read back from the .rrd of a real run of each pipeline: the ball's exp1 through the occlusion
(~7.7 s: the detection goes), the follower's camera_failure past the right camera's failure
(8 s: its image, region and mass centre go).
"""

from __future__ import annotations

import subprocess
import sys

import pytest
from tracklens.blueprints import ball, follow

from tests.rrd import Recording

pytestmark = pytest.mark.slow  # every test reads runs recorded by a module fixture

CLEAR = "Clear:is_recursive"
BALL_FRAMES = 260
FOLLOW_FRAMES = 260  # as in `recordings`


@pytest.fixture(scope="module")
def recordings(tmp_path_factory) -> dict[str, Recording]:
    """Both pipelines' runs, side by side (two processes: the machine has two cores)."""
    runs = {
        "ball": ["--frames", str(BALL_FRAMES)],
        "follow": ["--pipeline", "follow", "--scenario", "camera_failure", "--frames", "260"],
    }
    procs = {}
    for name, args in runs.items():
        tmp = tmp_path_factory.mktemp(name)
        cmd = [sys.executable, "-m", "tracklens.app.cli", "run", "--save", "run.rrd", *args]
        procs[name] = (tmp, subprocess.Popen(cmd, cwd=tmp, stderr=subprocess.PIPE, text=True))
    out = {}
    for name, (tmp, proc) in procs.items():
        _, stderr = proc.communicate(timeout=300)
        assert proc.returncode == 0, stderr
        out[name] = Recording(tmp / "run.rrd")
    return out


@pytest.fixture(scope="module")
def ball_rec(recordings) -> Recording:
    return recordings["ball"]


@pytest.fixture(scope="module")
def follow_rec(recordings) -> Recording:
    return recordings["follow"]


def data_and_clears(rec: Recording, entity: str, component: str) -> tuple[list[int], list[int]]:
    return rec.frames_with(entity, component), rec.frames_with(entity, CLEAR)


def assert_dense(rec: Recording, entity: str, component: str, n: int) -> tuple[list, list]:
    """Each frame has exactly one of: the component, or a Clear."""
    data, clears = data_and_clears(rec, entity, component)
    assert sorted(data + clears) == list(range(n)), (
        f"{entity}: frames without {component} or a Clear: "
        f"{sorted(set(range(n)) - set(data) - set(clears))[:10]}, twice: "
        f"{sorted(set(data) & set(clears))[:10]}"
    )
    return data, clears


BALL_DENSE = [
    (ball.IMAGE, "EncodedImage:blob"),
    (ball.MASK, "SegmentationImage:buffer"),
    (ball.CONTOURS, "LineStrips2D:strips"),
    (ball.ENCLOSING, "Ellipses2D:centers"),
    (ball.CHOSEN, "Ellipses2D:centers"),
    (ball.DETECTION, "Points2D:positions"),
    (ball.CAMERA_TRUTH, "Ellipses2D:centers"),
    (ball.TD_MEASUREMENT, "Points2D:positions"),
    (ball.TD_TRACK, "Points2D:positions"),
    (ball.TD_COVARIANCE, "LineStrips2D:strips"),
    (ball.TD_TRUTH, "Points2D:positions"),
    (ball.INNOVATION, "Scalars:scalars"),
    (f"{ball.NIS}/nis", "Scalars:scalars"),
    (f"{ball.DISTANCE}/measurement", "Scalars:scalars"),
    (f"{ball.DISTANCE}/track", "Scalars:scalars"),
    (f"{ball.BEARING}/measurement", "Scalars:scalars"),
]


@pytest.mark.parametrize(("entity", "component"), BALL_DENSE)
def test_ball_every_frame_has_its_data_or_a_clear(ball_rec, entity, component):
    assert_dense(ball_rec, entity, component, BALL_FRAMES)


def test_ball_the_image_is_never_cleared(ball_rec):
    assert ball_rec.frames_with(ball.IMAGE, "EncodedImage:blob") == list(range(BALL_FRAMES))


def test_ball_the_detection_is_cleared_while_the_ball_is_hidden(ball_rec):
    data, clears = assert_dense(ball_rec, ball.DETECTION, "Points2D:positions", BALL_FRAMES)
    assert clears, "exp1's occlusion (~7.7 s) should clear the detection"
    assert any(f > clears[-1] for f in data), "the ball comes back after the occlusion"
    # ACD's candidates of frame 0 are gone from frame 1 on (ACD runs on the first frame).
    contours, cleared = data_and_clears(ball_rec, ball.CONTOURS, "LineStrips2D:strips")
    assert 0 in contours and 1 in cleared


FOLLOW_DENSE = [(follow.image_entity(c), "EncodedImage:blob") for c in follow.CAMERA_IDS] + [
    (follow.region_entity("left"), "SegmentationImage:buffer"),
    (follow.region_entity("right"), "SegmentationImage:buffer"),
    (follow.grid_entity("left"), "Boxes2D:half_sizes"),
    (follow.centroid_entity("left"), "Points2D:positions"),
    (follow.centroid_entity("right"), "Points2D:positions"),
    (follow.TD_LASER, "Points2D:positions"),
    (follow.TD_SECTORS, "LineStrips2D:strips"),
    (follow.TD_CAMERAS, "LineStrips2D:strips"),
    (follow.TD_COMMAND, "Arrows2D:vectors"),
    (follow.TD_TARGET, "Points2D:positions"),
    (follow.TD_TRUTH, "Points2D:positions"),
    (follow.STEERING, "Scalars:scalars"),
    (f"{follow.DISTANCE}/estimate", "Scalars:scalars"),
]


@pytest.mark.parametrize(("entity", "component"), FOLLOW_DENSE)
def test_follow_every_step_has_its_data_or_a_clear(follow_rec, entity, component):
    assert_dense(follow_rec, entity, component, FOLLOW_FRAMES)


def test_follow_a_failed_camera_is_cleared_from_its_failure_on(follow_rec):
    for entity, component in [
        (follow.image_entity("right"), "EncodedImage:blob"),
        (follow.region_entity("right"), "SegmentationImage:buffer"),
        (follow.centroid_entity("right"), "Points2D:positions"),
    ]:
        data, clears = assert_dense(follow_rec, entity, component, FOLLOW_FRAMES)
        assert clears, entity
        assert max(data) < min(clears), f"{entity}: data after the failure"
    left = follow_rec.frames_with(follow.image_entity("left"), "EncodedImage:blob")
    assert left == list(range(FOLLOW_FRAMES))

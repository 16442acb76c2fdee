"""The follower's Rerun views: hand-made control steps logged through the sink and read back."""

from __future__ import annotations

import math
from pathlib import Path

import cv2
import numpy as np
import pytest
import rerun.blueprint as rrb
from tracklens.app.outputs.rerun_sink import RerunSink, open_recording
from tracklens.blueprints import follow
from tracklens.blueprints.common import topdown
from tracklens.blueprints.scene import Intrinsics, pan_tilt_rotation
from tracklens.pipelines.follow.result import (
    CameraView,
    FollowState,
    FollowStepResult,
    LaserSectors,
    Seed,
)

from tests.blueprint_tree import shown, view_queries
from tests.rrd import Recording

W, H = 320, 240
K = Intrinsics(W, H, 360.0, 360.0, 159.5, 119.5)
LAYOUT = (
    follow.CameraLayout("left", W, H, 0.1, 0.175, 0.6, K),
    follow.CameraLayout("right", W, H, 0.1, -0.175, 0.6, K),
)
SCAN = follow.SectorLayout(height_m=0.3)


def stamp(frame: int) -> int:
    return 1_700_000_000_000_000_000 + frame * 50_000_000


def region_mask(u: int, v: int) -> np.ndarray:
    m = np.zeros((H, W), bool)
    m[v - 10 : v + 10, u - 8 : u + 8] = True
    return m


def view(cid: str, detected: bool, u: int = 200, v: int = 120, forced: bool = False) -> CameraView:
    region = follow.grid_region_of(u, v, W, H) if detected else 0
    return CameraView(
        camera_id=cid,
        detected=detected,
        region=region_mask(u, v) if detected else None,
        centroid=(float(u), float(v)) if detected else None,
        pixels=320 if detected else 0,
        grid_region=region,
        pan=math.radians(10.0),
        tilt=math.radians(-5.0),
        pan_command=math.radians(10.0 + (7.0 if detected else 0.0)),
        tilt_command=math.radians(-5.0),
        forced=forced,
    )


SECTORS_CLEAR = LaserSectors(3.0, 2.0, 1.5, 1.0, 1.0)
SECTORS_NEAR = LaserSectors(3.0, 2.0, 0.3, 1.0, 0.2)


def result(
    frame: int,
    state: FollowState,
    left: bool,
    right: bool,
    *,
    linear: float = 0.0,
    angular: float = 0.0,
    sectors: LaserSectors | None = SECTORS_CLEAR,
    rule: int | None = None,
    motion: bool = False,
    events: tuple[str, ...] = (),
) -> FollowStepResult:
    both = left and right
    return FollowStepResult(
        frame=frame,
        stamp_ns=stamp(frame),
        state=state,
        seed=Seed(325.0, 135.0) if (left or right) else None,
        cameras=(view("left", left), view("right", right, forced=left and not right)),
        motion_mask=region_mask(100, 100) if motion else None,
        steering_angle=math.radians(10.0) if (left or right) else None,
        distance_m=2.5 if both else None,
        sectors=sectors,
        rule=rule,
        linear=linear,
        angular=angular,
        events=events,
        target_xy=(2.2, 0.5) if frame == 2 else None,
    )


# waiting (motion seen), acquired and following, avoiding (rule 1), one camera, lost, no laser.
FRAMES = [
    result(0, FollowState.WAITING, False, False, motion=True),
    result(1, FollowState.FOLLOWING, True, True, linear=0.5, angular=0.1,
           events=("target acquired", "colour learned: hue 325, intensity 135")),
    result(2, FollowState.AVOIDING, True, True, linear=0.25, angular=0.4,
           sectors=SECTORS_NEAR, rule=1, events=("rule 1 fired",)),
    result(3, FollowState.FOLLOWING, True, False, linear=0.5),
    result(4, FollowState.LOST, False, False, events=("target lost",)),
    result(5, FollowState.STOPPED, False, False, sectors=None),
]  # fmt: skip
ALL = [r.frame for r in FRAMES]


def image(frame: int) -> np.ndarray:
    img = np.full((H, W, 3), 90, np.uint8)
    cv2.rectangle(img, (192, 110), (208, 130), (180, 40, 200), -1)
    return img


def laser(frame: int) -> follow.LaserView | None:
    if frame == 5:
        return None
    a = np.radians(np.linspace(-90, 90, 19))
    return follow.LaserView(np.column_stack([2.0 * np.cos(a), 2.0 * np.sin(a)]))


def truth(frame: int) -> follow.FollowTruthView | None:
    if frame == 5:
        return None
    return follow.FollowTruthView(2.4, math.radians(12.0), 0.8, False, {"left": 1.0, "right": 1.0})


def log_item(rec, item) -> None:
    res, images, scan, tru, extra = item
    follow.log_frame(rec, res, images, scan, tru, cameras=LAYOUT, extra_events=extra)


@pytest.fixture(scope="module")
def rrd(tmp_path_factory) -> Path:
    path = tmp_path_factory.mktemp("rrd") / "follow.rrd"
    rec = open_recording(
        "tracklens_test_follow",
        save=path,
        connect=None,
        blueprint=follow.blueprint(),
        properties={"source": "test"},
        recording_name="follow test",
    )
    follow.log_static(rec, SCAN, cameras=LAYOUT)
    sink = RerunSink(rec, log_item)
    for r in FRAMES:
        images = {"left": image(r.frame), "right": None if r.frame == 3 else image(r.frame)}
        extra = ("stop: target lost",) if r.frame == 4 else ()
        sink.submit(r.frame, r.stamp_ns, (r, images, laser(r.frame), truth(r.frame), extra))
    sink.close()
    assert sink.dropped == 0 and sink.errors == 0
    return path


@pytest.fixture(scope="module")
def recording(rrd) -> Recording:
    return Recording(rrd)


def test_grid_cells_cover_the_image_once():
    cells = follow.grid_cells(W, H)
    assert sorted(cells) == list(range(15))
    area = sum((u1 - u0) * (v1 - v0) for u0, v0, u1, v1 in cells.values())
    assert area == pytest.approx(W * H)
    assert follow.grid_region_of(W / 2, H / 2, W, H) == 0
    assert (
        follow.grid_region_of(5, 5, W, H) == 9 and follow.grid_region_of(W - 5, H - 5, W, H) == 14
    )


def test_command_vector_points_where_the_robot_turns():
    np.testing.assert_allclose(follow.command_vector(0.5, 0.0), [0.5, 0.0])
    v = follow.command_vector(0.5, 0.4)
    assert v[1] > 0 and math.hypot(*v) == pytest.approx(0.5)


def test_every_step_has_both_images_where_the_camera_gave_one(recording):
    assert recording.frames_with(follow.image_entity("left"), "EncodedImage:blob") == ALL
    right = recording.frames_with(follow.image_entity("right"), "EncodedImage:blob")
    assert right == [0, 1, 2, 4, 5]
    assert recording.frames_with(follow.image_entity("right"), "Clear:is_recursive") == [3]


def test_regions_are_segmentation_images_with_their_classes(recording):
    ctx = recording.values(follow.ROOT, "AnnotationContext:context", static=True)
    ids = {e["class_id"] for e in ctx[0][0]}
    assert ids == {follow.CLASS_BACKGROUND, follow.CLASS_REGION, follow.CLASS_MOTION}
    left = follow.region_entity("left")
    assert recording.frames_with(left, "SegmentationImage:buffer") == [0, 1, 2, 3]
    assert recording.frames_with(left, "Clear:is_recursive") == [4, 5]
    # the patch around the region (rows 110-129, columns 192-207), placed by its translation
    buf = recording.value_at(left, "SegmentationImage:buffer", 1)[0]
    values = np.frombuffer(bytes(buf), np.uint8).reshape(20, 16)
    assert recording.value_at(left, "Transform3D:translation", 1) == [[192.0, 110.0, 0.0]]
    assert (values == follow.CLASS_REGION).all()
    motion = np.frombuffer(bytes(recording.value_at(left, "SegmentationImage:buffer", 0)[0]), "u1")
    assert set(np.unique(motion).tolist()) == {follow.CLASS_MOTION}
    right = follow.region_entity("right")
    assert recording.frames_with(right, "Clear:is_recursive") == [0, 3, 4, 5]


def test_grid_lights_the_active_cell_and_shows_the_centroid(recording):
    grid = follow.grid_entity("left")
    assert recording.frames_with(grid, "Boxes2D:centers") == ALL
    labels = recording.value_at(grid, "Boxes2D:labels", 1)
    colors = recording.value_at(grid, "Boxes2D:colors", 1)
    active = follow.grid_region_of(200, 120, W, H)
    assert active == 4
    assert labels[active].startswith(f"region {active}: pan +7.0")
    lit = [i for i, c in enumerate(colors) if c == _rgba(follow.ACTIVE_RGB)]
    assert lit == [active]
    # Nothing lit once the target is gone.
    assert _rgba(follow.ACTIVE_RGB) not in recording.value_at(grid, "Boxes2D:colors", 4)
    centroid = follow.centroid_entity("left")
    assert recording.frames_with(centroid, "Points2D:positions") == [1, 2, 3]
    assert recording.frames_with(centroid, "Clear:is_recursive") == [0, 4, 5]
    forced = recording.value_at(follow.grid_entity("right"), "Boxes2D:labels", 3)
    assert not any("forced" in s for s in forced)  # the right camera saw nothing: no lit cell


def _rgba(rgb: tuple[int, int, int]) -> int:
    r, g, b = rgb
    return (r << 24) | (g << 16) | (b << 8) | 0xFF


def test_topdown_laser_sectors_command_target_truth(recording):
    assert recording.frames_with(follow.TD_LASER, "Points2D:positions") == [0, 1, 2, 3, 4]
    assert recording.frames_with(follow.TD_LASER, "Clear:is_recursive") == [5]
    assert recording.frames_with(follow.TD_SECTORS, "LineStrips2D:strips") == [0, 1, 2, 3, 4]
    colors = recording.value_at(follow.TD_SECTORS, "LineStrips2D:colors", 2)
    assert colors == [_rgba(follow.CLEAR_RGB), _rgba(follow.CLEAR_RGB), _rgba(follow.NEAR_RGB)]
    labels = recording.value_at(follow.TD_SECTORS, "LineStrips2D:labels", 2)
    assert labels[2] == "right 0.30 m (within 40 cm)"
    assert recording.frames_with(follow.TD_COMMAND, "Arrows2D:vectors") == ALL
    vec = recording.value_at(follow.TD_COMMAND, "Arrows2D:vectors", 1)[0]
    np.testing.assert_allclose(vec, topdown(follow.command_vector(0.5, 0.1)), atol=1e-6)
    assert recording.value_at(follow.TD_COMMAND, "Arrows2D:colors", 4) == [_rgba(follow.STOP_RGB)]
    assert "rule 1" in recording.value_at(follow.TD_COMMAND, "Arrows2D:labels", 2)[0]
    assert recording.frames_with(follow.TD_TARGET, "Points2D:positions") == [1, 2]
    target = recording.value_at(follow.TD_TARGET, "Points2D:positions", 1)[0]
    phi = math.radians(10.0)
    np.testing.assert_allclose(
        target, topdown(np.array([2.5 * math.cos(phi), 2.5 * math.sin(phi)])), atol=1e-5
    )
    triangulated = recording.value_at(follow.TD_TARGET, "Points2D:positions", 2)[0]
    np.testing.assert_allclose(triangulated, topdown(np.array([2.2, 0.5])), atol=1e-5)
    assert recording.frames_with(follow.TD_TRUTH, "Clear:is_recursive") == [5]
    assert recording.frames_with(follow.TD_CAMERAS, "LineStrips2D:strips") == ALL
    assert {"/" + follow.TD_ROBOT, "/" + follow.TD_GRID} <= recording.entities()


def test_plots(recording):
    pan = recording.value_at(f"{follow.PAN}/left", "Scalars:scalars", 1)[0]
    assert pan == pytest.approx(10.0)
    tilt = recording.value_at(f"{follow.TILT}/right", "Scalars:scalars", 1)[0]
    assert tilt == pytest.approx(-5.0)
    for plot in (follow.PAN, follow.TILT):  # the command beside the head's reading
        for cid in ("left", "right"):
            assert recording.frames_with(f"{plot}/{cid}/command", "Scalars:scalars"), (plot, cid)
    assert recording.frames_with(follow.STEERING, "Scalars:scalars") == [1, 2, 3]
    assert recording.frames_with(follow.STEERING, "Clear:is_recursive") == [0, 4, 5]
    assert recording.value_at(f"{follow.SPEED}/linear", "Scalars:scalars", 2) == [0.25]
    assert recording.value_at(f"{follow.SECTORS}/right", "Scalars:scalars", 2) == [
        pytest.approx(0.3)
    ]
    assert recording.frames_with(f"{follow.SECTORS}/front", "Clear:is_recursive") == [5]
    assert recording.frames_with(f"{follow.DISTANCE}/estimate", "Scalars:scalars") == [1, 2]
    assert recording.frames_with(f"{follow.DISTANCE}/truth", "Scalars:scalars") == [0, 1, 2, 3, 4]
    names = recording.values(f"{follow.DISTANCE}/truth", "SeriesLines:names", static=True)
    assert names == [["truth"]]


def test_events_with_levels(recording):
    texts = recording.values(follow.EVENTS, "TextLog:text", static=False)
    levels = recording.values(follow.EVENTS, "TextLog:level", static=False)
    flat = [(t[0], lv[0]) for t, lv in zip(texts, levels, strict=True)]
    assert ("target acquired", "INFO") in flat
    assert ("rule 1 fired", "INFO") in flat
    assert ("target lost", "WARN") in flat
    assert ("stop: target lost", "WARN") in flat
    assert recording.frames_with(follow.EVENTS, "TextLog:text").count(1) == 2


def test_the_default_blueprint_opens_on_frame(rrd):
    bp = Recording(rrd, blueprint=True)
    assert bp.values("time_panel", "TimePanelBlueprint:timeline") == [["frame"]]
    origins = {v[0] for e in bp.entities() for v in bp.values(e, "ViewBlueprint:space_origin")}
    assert origins == {
        follow.ROOT, "follow/left", "follow/right", follow.TOPDOWN, follow.EVENTS, follow.PAN,
        follow.TILT, follow.STEERING, follow.SPEED, follow.SECTORS, follow.DISTANCE,
    }  # fmt: skip
    names = {v[0] for e in bp.entities() for v in bp.values(e, "ContainerBlueprint:display_name")}
    assert "Follow" in names


def test_every_entity_logged_per_step_is_in_a_view(rrd, recording):
    queries = view_queries(Recording(rrd, blueprint=True))
    temporal = {
        e
        for e in recording.entities()
        if any("frame" in b.schema.names for b in recording.batches(e))
    }
    assert follow.CLEARANCE in {e.strip("/") for e in temporal}
    assert [e for e in sorted(temporal) if not shown(e, queries)] == []


def test_the_3d_scene_turns_each_camera_by_its_pan_and_tilt(recording):
    for camera in LAYOUT:
        root = follow.camera_root(camera.camera_id)
        [k] = recording.values(root, "Pinhole:image_from_camera", static=True)
        assert k[0][0] == pytest.approx(K.fx)
        # a pose per step, at the camera's mount, turned by the step's pan and tilt
        assert recording.frames_with(root, "Transform3D:mat3x3") == ALL
        pose = recording.value_at(root, "Transform3D:translation", 1)[0]
        np.testing.assert_allclose(pose, [camera.x_m, camera.y_m, camera.z_m], atol=1e-6)
        mat = np.asarray(recording.value_at(root, "Transform3D:mat3x3", 1)[0]).reshape(3, 3)
        expected = pan_tilt_rotation(math.radians(10.0), math.radians(-5.0))
        np.testing.assert_allclose(mat.T, expected, atol=1e-6)  # rerun stores column-major
    assert recording.values(follow.ROOT, "ViewCoordinates:xyz", static=True)
    # the scan in its plane, at the laser's height; cleared without a scan
    [lift] = recording.values(follow.SCAN_PLANE, "Transform3D:translation", static=True)
    assert lift[0][2] == pytest.approx(SCAN.height_m)
    assert recording.frames_with(follow.SCENE_LASER, "Points3D:positions") == [0, 1, 2, 3, 4]
    assert recording.frames_with(follow.SCENE_LASER, "Clear:is_recursive") == [5]
    points = np.asarray(recording.value_at(follow.SCENE_LASER, "Points3D:positions", 0))
    assert points.shape == (19, 3) and np.all(points[:, 2] == 0.0)
    assert recording.frames_with(follow.SCENE_SECTORS, "LineStrips3D:strips") == [0, 1, 2, 3, 4]
    assert recording.frames_with(follow.SCENE_TARGET, "Points3D:positions") == [1, 2]
    assert "/" + follow.SCENE_ROBOT in recording.entities()


def test_the_scene_rotation_is_the_simulators_camera():
    from tracklens.drivers.sim.indoor.camera import optical_from_robot

    for pan, tilt in [(0.0, 0.0), (0.7, -0.3), (-1.2, 0.4)]:
        np.testing.assert_allclose(pan_tilt_rotation(pan, tilt), optical_from_robot(pan, tilt).T)


def test_follow_view_is_a_container_that_composes_into_tabs():
    from tracklens.blueprints import ball

    view = follow.follow_view()
    assert isinstance(view, rrb.Container)
    rrb.Blueprint(rrb.Tabs(ball.ball_view(), view))

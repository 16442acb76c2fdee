"""A camera mounted turned (`[camera] turn_deg`): its frames are turned back upright before the
pipeline, whose scorer learned the world upright (`app/sources/upright.py`)."""

from __future__ import annotations

import csv
import json
from dataclasses import replace
from pathlib import Path

import cv2
import numpy as np
import pytest
from scipy.spatial.transform import Rotation
from tracklens.app.cli import main
from tracklens.app.config import ConfigError, load_world
from tracklens.app.eval.ballness_data import read_video_labels
from tracklens.app.health import Health
from tracklens.app.sources.robot_camera import (
    Geometry,
    camera_from,
    robot_mount,
    with_robot_camera,
)
from tracklens.app.sources.upright import turned_size, upright_image, upright_point
from tracklens.drivers.ros2.camera_info import (
    CAMERA_INFO,
    TF_MESSAGE,
    CameraCalibration,
    Transform,
    camera_mount,
    encode_camera_info,
    encode_tf,
)
from tracklens.drivers.ros2.topics import RawMessage, TopicNames
from tracklens.pipelines.ball.ground_plane import PinholeCamera

from bench.reframed_video import TURNS, turned_ball

REPO = Path(__file__).resolve().parents[1]
# a plain pinhole's calibration of a 640x480 camera on its side, as `camera_calibration` writes
# it (flow style): the frames as sent are 480x640
SENT_CAMERA_INFO_YAML = """image_width: 480
image_height: 640
camera_matrix: {rows: 3, cols: 3, data: [377.0, 0.0, 240.0, 0.0, 377.0, 320.0, 0.0, 0.0, 1.0]}
distortion_model: plumb_bob
distortion_coefficients: {rows: 1, cols: 5, data: [0.0, 0.0, 0.0, 0.0, 0.0]}
"""


def _camera_config(tmp_path: Path, turn: object) -> Path:
    text = (REPO / "configs" / "ball2.toml").read_text()
    path = tmp_path / "turned.toml"
    path.write_text(text.replace("[camera]\n", f"[camera]\nturn_deg = {turn}\n"))
    return path


@pytest.mark.parametrize("turn", sorted(TURNS))
def test_a_turned_frame_and_its_pixels_come_back_upright(turn: int) -> None:
    image = np.zeros((48, 64, 3), np.uint8)
    image[5, 40] = (255, 255, 255)  # (u, v) = (40, 5)
    sent = cv2.rotate(image, TURNS[turn])  # what a camera mounted turned `turn` sends
    assert np.array_equal(upright_image(sent, turn), image)
    ys, xs = np.nonzero(sent[..., 0])
    height, width = sent.shape[:2]
    assert upright_point(float(xs[0]), float(ys[0]), width, height, turn) == (40.0, 5.0)
    assert turned_size(width, height, turn) == (64, 48)


def test_turn_deg_in_the_camera_config(tmp_path: Path) -> None:
    assert load_world(_camera_config(tmp_path, 180)).turn_deg == 180
    assert load_world(REPO / "configs" / "ball2.toml").turn_deg == 0
    with pytest.raises(ConfigError, match=r"camera\.turn_deg must be one of 0, 90, 180, 270"):
        load_world(_camera_config(tmp_path, 45))
    with pytest.raises(ConfigError, match=r"camera\.turn_deg"):
        load_world(_camera_config(tmp_path, '"upside down"'))


@pytest.mark.parametrize("turn", [90, '"auto"'])
def test_the_simulator_is_not_turned(tmp_path: Path, capsys, turn: object) -> None:
    config = _camera_config(tmp_path, turn)
    assert main(["run", "--camera-config", str(config), "--no-rerun", "--frames", "1"]) == 2
    assert "the simulator's frames are upright" in capsys.readouterr().err


def _turned_copy(shared_data, tmp_path: Path, turn: int) -> tuple[Path, Path]:
    """Frames 40-139 of ball2, turned clockwise by `turn`, and their labels turned alike."""
    video = shared_data("ball_videos/ball2.mp4")
    labels = read_video_labels(shared_data("ball_videos/ball2.labels.csv"))
    cap = cv2.VideoCapture(str(video))
    out, out_labels = tmp_path / "turned.mp4", tmp_path / "turned.labels.csv"
    writer = None
    rows = ["frame,u,v,radius_px,visible"]
    for index in range(140):
        ok, image = cap.read()
        assert ok, f"{video}: ended at frame {index}"
        if index < 40:
            continue
        sent = cv2.rotate(image, TURNS[turn])
        if writer is None:
            size = (sent.shape[1], sent.shape[0])
            writer = cv2.VideoWriter(str(out), cv2.VideoWriter_fourcc(*"mp4v"), 24.0, size)
        writer.write(sent)
        ball = labels.get(index)
        if ball is None:
            rows.append(f"{index - 40},,,,0")
        else:
            b = turned_ball(ball, image.shape[1], image.shape[0], turn)
            rows.append(f"{index - 40},{b.u},{b.v},{b.r},1")
    assert writer is not None
    writer.release()
    out_labels.write_text("\n".join(rows) + "\n")
    return out, out_labels


@pytest.mark.slow
def test_a_camera_turned_upside_down_is_tracked_once_the_config_says_so(
    shared_data, tmp_path: Path
) -> None:
    """ball2 turned 180 degrees: the scorer, trained upright, refuses the ball on these frames;
    with turn_deg = 180 the run turns them back and tracks it, scored against labels of the
    frames as the video holds them."""
    video, labels = _turned_copy(shared_data, tmp_path, 180)

    def hits(camera_config: Path) -> int:
        out = tmp_path / camera_config.stem
        args = ["eval-video", str(video), "--labels", str(labels), "--out", str(out)]
        assert main([*args, "--camera-config", str(camera_config)]) == 0
        return int(json.loads((out / "video.json").read_text())["hits"])

    upright = REPO / "configs" / "ball2.toml"
    told = hits(_camera_config(tmp_path, 180))
    untold = hits(upright)
    print(f"\nball2 frames 40-139 turned 180: {told} hits told, {untold} not")
    assert told >= 85
    assert told >= untold + 30


def test_eval_video_names_a_bad_camera_config(tmp_path: Path, capsys) -> None:
    """The camera config is read before the run (for its turn): its mistakes are the user's."""
    video, labels = tmp_path / "v.mp4", tmp_path / "l.csv"
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"mp4v"), 24.0, (64, 48))
    writer.write(np.zeros((48, 64, 3), np.uint8))
    writer.release()
    labels.write_text("frame,u,v,radius_px,visible\n0,,,,0\n")
    config = _camera_config(tmp_path, 45)
    args = ["eval-video", str(video), "--labels", str(labels), "--camera-config", str(config)]
    assert main([*args, "--out", str(tmp_path / "out")]) == 2
    assert "camera.turn_deg must be one of" in capsys.readouterr().err


def test_a_camera_the_robot_describes_is_turned_too(tmp_path: Path, capsys) -> None:
    """--camera-info describes the frames as sent (480x640, a 640x480 camera on its side): the
    run turns that camera upright with its frames (not left at 480x640 and then scaled to fit
    the upright frames, with a note that says so)."""
    video = tmp_path / "v.mp4"
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"mp4v"), 24.0, (480, 640))
    writer.write(np.zeros((640, 480, 3), np.uint8))
    writer.release()
    (tmp_path / "ball.yaml").write_text(SENT_CAMERA_INFO_YAML)
    args = ["run", "--source", f"video:{video}", "--no-rerun", "--frames", "1"]
    args += ["--camera-config", str(_camera_config(tmp_path, 90))]
    assert main([*args, "--camera-info", str(tmp_path / "ball.yaml")]) == 0
    assert "its camera scaled" not in capsys.readouterr().err


def test_the_robot_s_calibration_of_the_sent_frames_is_turned_upright(tmp_path: Path) -> None:
    """An off-centre principal point and tangential distortion, of frames sent a quarter turn
    clockwise, land where the upright image has them (worked by hand: the upright pixel of a
    sent (u, v) is (v, 479 - u), so fx and fy swap, cx = 322, cy = 479 - 236, and (p1, p2) =
    (-p2, p1) as sent)."""
    (tmp_path / "ball.yaml").write_text(
        SENT_CAMERA_INFO_YAML.replace(
            "377.0, 0.0, 240.0, 0.0, 377.0, 320.0", "377.0, 0.0, 236.0, 0.0, 380.0, 322.0"
        ).replace("[0.0, 0.0, 0.0, 0.0, 0.0]", "[-0.1, 0.02, 0.003, -0.004, 0.0]")
    )
    world = load_world(_camera_config(tmp_path, 90))
    kw = {"recording": None, "live": None, "topics": TopicNames(), "health": Health()}
    upright = with_robot_camera(world, "turned.toml", yaml_path=tmp_path / "ball.yaml", **kw)
    c = upright.camera
    assert (c.width, c.height, c.fx, c.fy, c.cx, c.cy) == (640, 480, 380.0, 377.0, 322.0, 243.0)
    assert c.distortion_model == "plumb_bob"
    assert c.distortion == pytest.approx((-0.1, 0.02, 0.004, 0.003, 0.0))
    assert (c.mount_height_m, c.pitch_deg) == (world.camera.mount_height_m, world.camera.pitch_deg)
    # told nothing, the config's upright camera comes back as it was (turned to the sent frames
    # for the robot's values, and back)
    assert with_robot_camera(world, "turned.toml", yaml_path=None, **kw).camera == world.camera


@pytest.mark.parametrize(
    ("model", "d"),
    [
        ("none", ()),
        ("plumb_bob", (-0.2, 0.05, 0.01, -0.02, 0.01)),
        ("rational_polynomial", (-0.2, 0.05, 0.01, -0.02, 0.01, 0.0, 0.01, 0.0)),
        ("equidistant", (-0.02, 0.01, 0.0, 0.0)),
    ],
)
@pytest.mark.parametrize("turn", [90, 180, 270])
def test_a_turned_camera_sees_the_ray_through_the_turned_pixel(
    model: str, d: tuple[float, ...], turn: int
) -> None:
    """`PinholeCamera.turned`: the pixel of a ray, turned with the image, is the turned
    camera's pixel of the turned ray; a turned camera whose tangential coefficients were left
    as they were misses it."""
    camera = PinholeCamera(640, 480, 400.0, 380.0, 310.0, 250.0, 0.8, 20.0, model, d)
    turned = camera.turned(turn)
    naive = replace(turned, distortion=d)
    worst = worst_naive = 0.0
    for x, y in ((0.3, -0.2), (-0.5, 0.4), (0.1, 0.6)):
        u, v = camera.distort(x, y)
        width, height = camera.width, camera.height
        for _ in range(turn // 90):  # the pixel, and the ray, a quarter turn on each time
            u, v, width, height = height - 1 - v, u, height, width
            x, y = -y, x
        got, got_naive = turned.undistort(u, v), naive.undistort(u, v)
        worst = max(worst, abs(got[0] - x), abs(got[1] - y))
        worst_naive = max(worst_naive, abs(got_naive[0] - x), abs(got_naive[1] - y))
    assert worst < 1e-9
    assert (turned.width, turned.height) == turned_size(640, 480, turn)
    assert (turned.mount_height_m, turned.pitch_deg) == (0.8, 20.0)
    if model in ("plumb_bob", "rational_polynomial"):
        assert worst_naive > 1e-4
    assert camera.turned(turn).turned(-turn % 360) == camera


def _rolled_mount(turn: int, pitch_deg: float = 20.0) -> list[Transform]:
    """/tf_static of a camera 0.8 m up, pitched down, whose frames come turned by `turn`."""
    p = np.radians(pitch_deg)
    z = np.array([np.cos(p), 0.0, -np.sin(p)])  # the optical axis, forward and down
    x = np.array([0.0, -1.0, 0.0])  # the image's right, upright: the robot's right
    y = np.cross(z, x)  # the image's down
    phi = np.radians(-turn)  # the image's axes turned about the optical axis
    x, y = np.cos(phi) * x + np.sin(phi) * y, -np.sin(phi) * x + np.cos(phi) * y
    rotation = Rotation.from_matrix(np.column_stack([x, y, z])).as_quat()
    return [Transform("base_link", "cam_optical", (0.0, 0.0, 0.8), tuple(rotation))]


@pytest.mark.parametrize("turn", [0, 90, 180, 270])
def test_the_mount_s_roll_says_how_the_frames_are_turned(turn: int) -> None:
    """The mount's roll is the turn, negated; a roll near a quarter turn that the config does not
    say is named with the turn_deg that turns it back, and once said is no longer noted."""
    mount = camera_mount(_rolled_mount(turn), "cam_optical")
    assert abs((mount.roll_deg + turn + 180.0) % 360.0 - 180.0) < 1e-6
    assert abs(mount.pitch_deg - 20.0) < 1e-6 and abs(mount.height_m - 0.8) < 1e-9
    calibration = CameraCalibration(
        640, 480, (377.0, 0.0, 320.0, 0.0, 377.0, 240.0, 0.0, 0.0, 1.0), (), "", "cam_optical"
    )
    geometry = Geometry(calibration, "test", _rolled_mount(turn), "test")
    base = load_world(REPO / "configs" / "ball2.toml").camera
    mount = robot_mount(geometry)
    _, unsaid = camera_from(base, geometry, "ball2.toml", mount, 0)
    _, said = camera_from(base, geometry, "ball2.toml", mount, turn)
    assert ("roll" in unsaid) is (turn != 0)
    assert (f'turn_deg = {turn} (or "auto") in' in unsaid) is (turn != 0)
    assert "roll" not in said and "turn_deg" not in said


def _mount_recording(roll_turn: int) -> list[RawMessage]:
    """camera_info of a 640x480 camera's frames as sent, mounted turned by `roll_turn`, and its
    /tf_static: what a robot's recording holds."""
    width, height = turned_size(640, 480, roll_turn % 360)
    k = (377.0, 0.0, (width - 1) / 2, 0.0, 377.0, (height - 1) / 2, 0.0, 0.0, 1.0)
    calibration = CameraCalibration(width, height, k, (), "", "cam_optical")
    return [
        RawMessage("/tf_static", TF_MESSAGE, 1, encode_tf(_rolled_mount(roll_turn), 1)),
        RawMessage("camera/camera_info", CAMERA_INFO, 2, encode_camera_info(calibration, 2)),
    ]


@pytest.mark.parametrize("turn", [0, 90, 180, 270])
def test_turn_deg_auto_is_the_turn_of_the_robot_s_mount(tmp_path: Path, turn: int) -> None:
    """turn_deg = "auto": the turn is read off /tf_static's roll, and the camera comes out as
    if the config had said it (the note says where the turn came from, and suggests nothing)."""
    auto = load_world(_camera_config(tmp_path, '"auto"'))
    assert (auto.turn_deg, auto.turn_from_mount) == (0, True)
    said = load_world(_camera_config(tmp_path, turn))
    kw = {"yaml_path": None, "live": None, "topics": TopicNames()}
    health = Health()
    sent = _mount_recording(turn)
    got = with_robot_camera(auto, "a.toml", recording=sent, health=health, **kw)
    want = with_robot_camera(said, "a.toml", recording=sent, health=Health(), **kw)
    assert got.turn_deg == turn
    assert got.camera == want.camera
    assert (got.camera.width, got.camera.height) == (640, 480)
    assert f"turn_deg {turn} from the mount's roll" in health.notes["camera"]
    assert "in --camera-config" not in health.notes["camera"]


def test_turn_deg_auto_leaves_a_roll_that_is_no_quarter_turn_upright(tmp_path: Path) -> None:
    auto = load_world(_camera_config(tmp_path, '"auto"'))
    kw = {"yaml_path": None, "live": None, "topics": TopicNames()}
    health = Health()
    got = with_robot_camera(auto, "a.toml", recording=_mount_recording(45), health=health, **kw)
    assert got.turn_deg == 0
    assert "is no quarter turn, so the frames are upright" in health.notes["camera"]
    health = Health()
    no_tf = _mount_recording(180)[1:]  # camera_info, and no /tf_static
    got = with_robot_camera(auto, "a.toml", recording=no_tf, health=health, **kw)
    assert got.turn_deg == 0
    assert "no /tf_static mount of the camera" in health.notes["camera"]


def test_turn_deg_auto_without_a_robot_says_the_frames_are_upright(tmp_path: Path, capsys) -> None:
    video = tmp_path / "v.mp4"
    writer = cv2.VideoWriter(str(video), cv2.VideoWriter_fourcc(*"mp4v"), 24.0, (640, 480))
    writer.write(np.zeros((480, 640, 3), np.uint8))
    writer.release()
    config = _camera_config(tmp_path, '"auto"')
    args = ["run", "--source", f"video:{video}", "--no-rerun", "--frames", "1"]
    assert main([*args, "--camera-config", str(config)]) == 0
    assert 'camera.turn_deg = "auto"' in capsys.readouterr().err
    with pytest.raises(ConfigError, match=r'camera\.turn_deg must be one of .* or "auto"'):
        load_world(_camera_config(tmp_path, '"sideways"'))


def _sim_recording(path: Path, turn: int) -> None:
    """0.5 s of the simulator's exp1 as a robot whose camera is mounted turned by `turn` would
    record it: the frames turned, camera_info of the frames as sent, /tf_static with the roll."""
    from dataclasses import replace as replaced

    from tracklens.drivers.messages import CameraFrame, Odometry
    from tracklens.drivers.recording import McapRecorder
    from tracklens.drivers.ros2.topics import Ros2Codec
    from tracklens.drivers.sim import BallSimulator
    from tracklens.drivers.sim.camera import DEFAULT_CAMERA as SIM

    upright = PinholeCamera(SIM.width, SIM.height, SIM.fx, SIM.fy, SIM.cx, SIM.cy, 0.8, 40.0)
    sent = upright.turned(turn)
    k = (sent.fx, 0.0, sent.cx, 0.0, sent.fy, sent.cy, 0.0, 0.0, 1.0)
    info = CameraCalibration(sent.width, sent.height, k, (), "", "cam_optical")
    codec = Ros2Codec()
    with McapRecorder(path) as recorder:
        tf = encode_tf(_rolled_mount(turn, pitch_deg=SIM.pitch_deg), 1)
        recorder.write(RawMessage("/tf_static", TF_MESSAGE, 1, tf))
        recorder.write(
            RawMessage("camera/camera_info", CAMERA_INFO, 2, encode_camera_info(info, 2))
        )
        for message in BallSimulator("exp1").stream(0.5):
            if not isinstance(message, (CameraFrame, Odometry)):
                continue  # the ground truth has no topic
            if isinstance(message, CameraFrame) and turn:
                turned = np.ascontiguousarray(cv2.rotate(message.image, TURNS[turn]))
                message = replaced(message, image=turned)
            for raw in codec.encode(message):
                recorder.write(raw)


def test_a_robot_s_recording_of_a_camera_upside_down_replays_as_upright(tmp_path: Path) -> None:
    """turn_deg = "auto" on a recording whose /tf_static says the camera is upside down: the
    run turns the frames back and finds the same ball, at the same pixel and range, as on the
    same scene recorded upright."""
    from tracklens.drivers.sim.camera import DEFAULT_CAMERA as SIM

    config = tmp_path / "robot.toml"
    config.write_text(
        f'[camera]\nturn_deg = "auto"\nwidth = {SIM.width}\nheight = {SIM.height}\n'
        f"fx = {SIM.fx}\nfy = {SIM.fy}\ncx = {SIM.cx}\ncy = {SIM.cy}\n"
        "mount_height_m = 0.8\npitch_deg = 40.0\n"
    )
    tracks = {}
    for turn in (0, 180):
        _sim_recording(tmp_path / f"r{turn}.mcap", turn)
        out = tmp_path / f"t{turn}.csv"
        args = ["run", "--source", f"mcap:{tmp_path / f'r{turn}.mcap'}", "--no-rerun"]
        assert main([*args, "--camera-config", str(config), "--tracks-out", str(out)]) == 0
        with out.open() as f:
            rows = list(csv.DictReader(f))
        tracks[turn] = [
            [float(r[k]) for k in ("u", "v", "radius_px", "x_m", "y_m")] for r in rows if r["u"]
        ]
    assert len(tracks[0]) >= 10 and len(tracks[180]) == len(tracks[0])
    # the same pixels but for the frames' compression, which a turn changes a little
    got, want = np.array(tracks[180]), np.array(tracks[0])
    assert np.abs(got[:, :2] - want[:, :2]).max() < 0.5
    assert np.abs(got[:, 2] / want[:, 2] - 1.0).max() < 0.02
    assert np.hypot(*(got[:, 3:] - want[:, 3:]).T).max() < 0.01  # m: the same ground point

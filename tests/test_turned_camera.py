"""A camera mounted turned (`[camera] turn_deg`): its frames are turned back upright before the
pipeline, whose scorer learned the world upright (`app/sources/upright.py`)."""

from __future__ import annotations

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
from tracklens.app.sources.robot_camera import Geometry, camera_from, with_robot_camera
from tracklens.app.sources.upright import turned_size, upright_image, upright_point
from tracklens.drivers.ros2.camera_info import CameraCalibration, Transform, camera_mount
from tracklens.drivers.ros2.topics import TopicNames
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


def test_the_simulator_is_not_turned(tmp_path: Path, capsys) -> None:
    config = _camera_config(tmp_path, 90)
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
    assert main(args) == 2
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
    _, unsaid = camera_from(base, geometry, "ball2.toml", 0)
    _, said = camera_from(base, geometry, "ball2.toml", turn)
    assert ("roll" in unsaid) is (turn != 0)
    assert (f"turn_deg = {turn} in --camera-config" in unsaid) is (turn != 0)
    assert "roll" not in said and "turn_deg" not in said

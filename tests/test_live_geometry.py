"""A live run's wait for the camera's geometry: said on stderr when it lasts, silent when the
robot answers at once, and a problem (not a hang) when nothing comes."""

from __future__ import annotations

import threading
import time

from tracklens.app.sources.robot_camera import live_geometry
from tracklens.drivers.ros2.topics import TopicNames


class SilentLink:
    """A zenoh link stand-in on which nothing is ever published."""

    def __init__(self) -> None:
        self.subscribed: list[str] = []

    def subscribe(self, pairs, on_raw, transient_local: bool = False) -> None:
        self.subscribed += [topic for topic, _ in pairs]


class SilentLive:
    def __init__(self) -> None:
        self.link = SilentLink()
        self.started = threading.Event()

    def start(self) -> None:
        self.started.set()


def test_a_silent_robot_is_waited_for_said_and_noted(capsys):
    live = SilentLive()
    t0 = time.monotonic()
    geometry = live_geometry(live, TopicNames(), timeout_s=0.6)
    waited = time.monotonic() - t0
    assert 0.55 <= waited < 3.0
    err = capsys.readouterr().err
    assert "waiting up to 0.6 s for the camera's geometry" in err
    assert "/camera/camera_info" in err and "/tf_static" in err
    assert geometry.calibration is None
    assert geometry.problems == ["no camera_info on /camera/camera_info within 0.6 s"]
    assert live.started.is_set() and set(live.link.subscribed) == {
        "camera/camera_info",
        "tf_static",
    }


def test_a_short_wait_is_not_said(capsys):
    live_geometry(SilentLive(), TopicNames(), timeout_s=0.1)
    assert capsys.readouterr().err == ""

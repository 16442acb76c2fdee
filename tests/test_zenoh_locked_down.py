"""The documented locked-down zenoh configs, for real, over 127.0.0.1: a CA and certificates
made on the fly (`tracklens keys`, openssl), mutual TLS and user/password, and the router's
access control: only the tracker may say cmd_vel; a team-mate with valid credentials may not."""

from __future__ import annotations

import json
import shutil
import time
from pathlib import Path

import pytest
import zenoh
from tracklens.app.commands.keys import make_ca, make_certificate

from tests.net import free_port

CONFIGS = Path(__file__).resolve().parents[1] / "configs"
pytestmark = [
    pytest.mark.skipif(shutil.which("openssl") is None, reason="no openssl command"),
    pytest.mark.realtime,
]


@pytest.fixture(scope="module")
def tls(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("tls")
    make_ca(folder)
    make_certificate(folder, "robot.local", ["localhost", "127.0.0.1"])
    for name in ("tracklens", "robot1"):
        make_certificate(folder, name, [])
    (folder / "users.txt").write_text("tracker:s3cret\nrobot1:team-pass\n")
    return folder


def config(name: str, tls: Path, port: int, **replace: str) -> zenoh.Config:
    text = (CONFIGS / name).read_text()
    text = text.replace("/etc/tracklens/tls", str(tls))
    text = text.replace("/etc/tracklens/zenoh-users.txt", str(tls / "users.txt"))
    text = text.replace("robot.local:7447", f"localhost:{port}")
    for old, new in replace.items():
        text = text.replace(old, new)
    return zenoh.Config.from_json5(text)


def client(tls: Path, port: int, user: str, password: str, cert: str = "tracklens") -> zenoh.Config:
    return config(
        "zenoh-locked-down.json5",
        tls,
        port,
        **{
            'user: "tracker", password: "change-me"': (
                f"user: {json.dumps(user)}, password: {json.dumps(password)}"
            ),
            "tracklens-key.pem": f"{cert}-key.pem",
            "tracklens.pem": f"{cert}.pem",
        },
    )


def heard_on(session: zenoh.Session, key: str) -> list[bytes]:
    got: list[bytes] = []
    session.declare_subscriber(key, lambda s: got.append(s.payload.to_bytes()))
    return got


def wait_for(condition, timeout_s: float = 5.0) -> bool:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end and not condition():
        time.sleep(0.05)
    return condition()


@pytest.mark.slow
def test_mutual_tls_and_user_password_carry_the_robot_link(tls: Path):
    port = free_port()
    with zenoh.open(config("zenoh-router-locked-down.json5", tls, port)) as router:
        cmd_vel = heard_on(router, "cmd_vel")
        with zenoh.open(client(tls, port, "tracker", "s3cret")) as tracker:
            odom = heard_on(tracker, "odom")
            time.sleep(0.5)  # the subscriptions reach each other
            router.put("odom", b"from the robot")
            tracker.put("cmd_vel", b"turn")
            assert wait_for(lambda: cmd_vel == [b"turn"] and odom == [b"from the robot"]), (
                cmd_vel,
                odom,
            )


@pytest.mark.slow
def test_no_certificate_or_a_wrong_password_does_not_connect(tls: Path):
    port = free_port()
    with zenoh.open(config("zenoh-router-locked-down.json5", tls, port)):
        with pytest.raises(zenoh.ZError):
            zenoh.open(client(tls, port, "tracker", "wrong"))
        other = tls / "other"
        other.mkdir(exist_ok=True)
        make_ca(other)  # a CA the router does not trust
        make_certificate(other, "tracklens", [])
        outsider = client(other, port, "tracker", "s3cret")
        with pytest.raises(zenoh.ZError):
            zenoh.open(outsider)


@pytest.mark.slow
@pytest.mark.parametrize("acl", [True, False])
def test_a_team_mate_with_valid_credentials_may_not_say_cmd_vel(tls: Path, acl: bool):
    """With the router's access control off (the control case) the rogue's command arrives."""
    port = free_port()
    off = (
        {}
        if acl
        else {"access_control: {\n    enabled: true": "access_control: {\n    enabled: false"}
    )
    with zenoh.open(config("zenoh-router-locked-down.json5", tls, port, **off)) as router:
        cmd_vel = heard_on(router, "cmd_vel")
        with (
            zenoh.open(client(tls, port, "robot1", "team-pass", cert="robot1")) as rogue,
            zenoh.open(client(tls, port, "tracker", "s3cret")) as tracker,
        ):
            time.sleep(0.5)
            rogue.put("cmd_vel", b"rogue turn")
            time.sleep(0.3)
            tracker.put("cmd_vel", b"tracker turn")
            assert wait_for(lambda: b"tracker turn" in cmd_vel)
            time.sleep(0.3)
    expected = [b"tracker turn"] if acl else [b"rogue turn", b"tracker turn"]
    assert cmd_vel == expected

"""The zenoh session configs tracklens makes or passes through."""

from __future__ import annotations

import json
from pathlib import Path

import pytest
from tracklens.drivers.zenoh_link import ZenohLinkError, session_config

EXAMPLE = Path(__file__).resolve().parents[1] / "configs" / "zenoh-locked-down.json5"


def test_defaults_stay_on_loopback_with_multicast_off() -> None:
    config = session_config(connect=["tcp/127.0.0.1:7447"])
    assert json.loads(config.get_json("scouting/multicast/enabled")) is False
    assert json.loads(config.get_json("listen/endpoints")) == []
    assert json.loads(config.get_json("connect/endpoints")) == ["tcp/127.0.0.1:7447"]


def test_the_locked_down_example_is_a_valid_zenoh_config() -> None:
    config = session_config(config_file=EXAMPLE)
    assert json.loads(config.get_json("access_control/default_permission")) == "deny"
    assert json.loads(config.get_json("transport/link/tls/enable_mtls")) is True
    assert json.loads(config.get_json("scouting/multicast/enabled")) is False


def test_a_bad_config_file_is_a_clear_error(tmp_path: Path) -> None:
    with pytest.raises(ZenohLinkError, match="no such zenoh config file"):
        session_config(config_file=tmp_path / "absent.json5")
    bad = tmp_path / "bad.json5"
    bad.write_text('{ mode: "peer", not_a_zenoh_key: 1 }')
    with pytest.raises(ZenohLinkError, match=r"bad\.json5"):
        session_config(config_file=bad)

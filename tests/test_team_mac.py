"""Team estimates signed with a shared key: a publisher without it, another robot's name, a
changed byte or a replay is refused and counted; the team's own estimates pass."""

from __future__ import annotations

import dataclasses
import time
from pathlib import Path

import numpy as np
import pytest
import zenoh
from tracklens.drivers.team_link import TeamLink, estimate_key
from tracklens.drivers.team_message import (
    ESTIMATE_SIZE,
    TAG_SIZE,
    TeamBallMessage,
    TeamMessageError,
    encode_estimate,
    read_team_key,
    sign_estimate,
    verify_estimate,
)
from tracklens.drivers.zenoh_link import session_config

from tests.net import free_endpoint, wait_for

KEY = b"0123456789abcdef0123456789abcdef"


def message(sequence: int) -> TeamBallMessage:
    return TeamBallMessage(
        sequence,
        time.time_ns(),
        "tracking",
        np.array([2.0, 0.5, 0.0, 0.0]),
        np.eye(4) * 0.01,
        (0.0, 0.0, 0.0),
        np.eye(3) * 1e-4,
    )


def test_a_signed_estimate_verifies_and_any_change_is_refused() -> None:
    payload = encode_estimate(message(1))
    signed = sign_estimate(payload, KEY, "robot1")
    assert len(signed) == ESTIMATE_SIZE + TAG_SIZE
    assert verify_estimate(signed, KEY, "robot1") == payload
    with pytest.raises(TeamMessageError, match="bad MAC"):
        verify_estimate(signed, KEY, "robot2")  # robot1's estimate passed off as robot2's
    with pytest.raises(TeamMessageError, match="bad MAC"):
        verify_estimate(signed, b"another key, as long as the team's", "robot1")
    changed = bytearray(signed)
    changed[20] ^= 1
    with pytest.raises(TeamMessageError, match="bad MAC"):
        verify_estimate(bytes(changed), KEY, "robot1")
    with pytest.raises(TeamMessageError, match="unsigned"):
        verify_estimate(payload, KEY, "robot1")


def test_a_team_key_file_too_short_or_missing_is_an_error_naming_it(tmp_path: Path) -> None:
    short = tmp_path / "short.key"
    short.write_text("secret\n")
    with pytest.raises(ValueError, match=r"short\.key: 6 bytes, at least 16"):
        read_team_key(str(short))
    with pytest.raises(ValueError, match=r"absent\.key"):
        read_team_key(str(tmp_path / "absent.key"))
    good = tmp_path / "team.key"
    good.write_text(KEY.decode() + "\n")
    assert read_team_key(str(good)) == KEY


@pytest.mark.slow
@pytest.mark.realtime
def test_over_loopback_only_the_teams_signed_new_estimates_are_heard() -> None:
    endpoint = free_endpoint()
    router = zenoh.open(session_config(mode="router", listen=[endpoint]))
    sessions = [zenoh.open(session_config(mode="client", connect=[endpoint])) for _ in range(3)]
    try:
        robot1 = TeamLink(sessions[0], "robot1", KEY)
        robot2 = TeamLink(sessions[1], "robot2", KEY)
        heard: list[tuple[str, TeamBallMessage | TeamMessageError]] = []
        robot2.join(lambda robot, m: heard.append((robot, m)), lambda robot, alive: None)
        robot1.join(lambda robot, m: None, lambda robot, alive: None)
        time.sleep(0.5)  # the subscriptions reach the router
        robot1.publish(message(1))
        assert wait_for(lambda: len(heard) == 1, 5.0)
        authentic = sign_estimate(encode_estimate(message(1)), KEY, "robot1")
        rogue = sessions[2]
        rogue.put(estimate_key("robot1"), encode_estimate(message(7)))  # no key
        rogue.put(
            estimate_key("robot1"), sign_estimate(encode_estimate(message(8)), b"x" * 32, "robot1")
        )
        rogue.put(estimate_key("robot3"), authentic)  # robot1's, under another name
        rogue.put(estimate_key("robot1"), authentic)  # a replay: sequence 1 again
        robot1.publish(dataclasses.replace(message(2)))
        assert wait_for(lambda: len(heard) == 6, 5.0), heard
    finally:
        for session in sessions:
            session.close()
        router.close()
    good = [m for _, m in heard if isinstance(m, TeamBallMessage)]
    refused = [str(m) for _, m in heard if isinstance(m, TeamMessageError)]
    assert [m.sequence for m in good] == [1, 2]
    assert len(refused) == 4, refused
    assert sum("unsigned" in r for r in refused) == 1
    assert sum("bad MAC" in r for r in refused) == 2
    assert sum("replayed" in r for r in refused) == 1

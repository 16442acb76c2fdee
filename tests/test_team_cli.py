"""`run --team` and `sim-team`: a user's mistake is one clear line and exit status 2."""

from __future__ import annotations

import pytest
from tracklens.app.cli import main


@pytest.mark.parametrize(
    ("argv", "message"),
    [
        (["run", "--team", "--robot", "robot1"], "--team needs --source zenoh"),
        (["run", "--team", "--source", "zenoh"], "--team needs --robot ID"),
        (["run", "--team", "--source", "zenoh", "--robot", "robot/1"], "robot name"),
        (["sim-team", "--robots", "9"], "1 to 4 robots"),
        (["sim-team", "--scenario", "exp1"], "unknown team scenario"),
        (["sim-team", "--fps", "60"], "--fps must be in"),
        (
            ["run", "--team", "--source", "zenoh", "--robot", "r1", "--team-key", "absent.key"],
            "--team-key: team key absent.key",
        ),
    ],
)
def test_team_mistakes_are_named(argv: list[str], message: str, capsys) -> None:
    assert main(argv) == 2
    assert message in capsys.readouterr().err

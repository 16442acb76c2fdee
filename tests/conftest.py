"""Fixtures every test module may use: the team's shared real data, skipped where absent; the
simulator's still renderer, skipped without the simulator."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import pytest

SHARED_DATA = Path(__file__).resolve().parents[2] / "shared" / "data"


@pytest.fixture(scope="session")
def shared_data() -> Callable[[str], Path]:
    """``shared_data("ball_videos/ball2.mp4")``: that path under ../shared/data, or the test is
    skipped with the reason (the data lies beside the repository, not in it)."""

    def need(relative: str) -> Path:
        path = SHARED_DATA / relative
        if not path.exists():
            pytest.skip(
                f"real data not available: {path} is absent (../shared/data beside the repo)"
            )
        return path

    return need


@pytest.fixture(scope="module")
def render():
    """The simulator's ``render_still`` (drivers.sim), or the test is skipped without it."""
    sim = pytest.importorskip(
        "tracklens.drivers.sim", reason="the simulator (drivers.sim) is not there"
    )
    return sim.render_still

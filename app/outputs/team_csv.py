"""`--team-out`: one CSV row per frame of team tracking (field frame, metres)."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from tracklens.app.outputs.disk_guard import GuardedCsv

COLUMNS = [
    "frame",
    "stamp_ns",
    "state",
    "used",
    "members",
    "pose_x",
    "pose_y",
    "pose_theta",
    "own_x",
    "own_y",
    "used_x",
    "used_y",
    "used_sigma_m",
    "truth_x",
    "truth_y",
    "own_error_m",
    "team_error_m",
]


def _cell(value: object) -> str:
    if value is None:
        return ""
    if isinstance(value, float):
        return f"{value:.4f}"
    return str(value)


class TeamTracksWriter(GuardedCsv):
    """One row per frame of team tracking (`--team-out`)."""

    def __init__(self, path: Path, on_error: Callable[[OSError], None] | None = None) -> None:
        super().__init__(path, COLUMNS, on_error)

    def write(self, row: dict[str, object]) -> None:
        self.writerow([_cell(row.get(k)) for k in COLUMNS])

"""`--team-out`: one CSV row per frame of team tracking (field frame, metres)."""

from __future__ import annotations

import csv
from pathlib import Path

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


class TeamTracksWriter:
    def __init__(self, path: Path) -> None:
        self.path = path
        self._file = path.open("w", newline="")
        self._writer = csv.DictWriter(self._file, COLUMNS)
        self._writer.writeheader()

    def write(self, row: dict[str, object]) -> None:
        self._writer.writerow({k: _cell(row.get(k)) for k in COLUMNS})

    def close(self) -> None:
        self._file.close()

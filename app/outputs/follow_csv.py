"""`--tracks-out` for the follower: one CSV row per control step, empty cells where a value does
not exist. Angles in degrees (pan left, tilt up positive), distances in metres, the command as
published (after the app's safety stops), and the simulator's truth when there is one."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

from tracklens.app.outputs.disk_guard import GuardedCsv
from tracklens.pipelines.follow.result import CameraView, FollowStepResult

CAMERA_IDS = ("left", "right")
CAMERA_COLUMNS = ("detected", "u", "v", "pixels", "pan_deg", "tilt_deg", "grid")

COLUMNS = (
    "frame",
    "stamp_ns",
    *(f"{cid}_{name}" for cid in CAMERA_IDS for name in CAMERA_COLUMNS),
    "distance_m",
    "linear",
    "angular",
    "front_m",
    "left_m",
    "right_m",
    "rule",
    "state",
    "stop_reason",
    "truth_distance_m",
    "truth_clearance_m",
    "truth_collided",
    *(f"truth_{cid}_visible" for cid in CAMERA_IDS),
    "truth_robot_x",
    "truth_robot_y",
    "truth_robot_theta",
)


@dataclass(frozen=True)
class TruthRow:
    """The simulator's truth for one step, as plain numbers."""

    distance_m: float
    clearance_m: float
    collided: bool
    visible: dict[str, float]
    robot_x: float
    robot_y: float
    robot_theta: float


def _num(value: float | None, digits: int = 4) -> str:
    if value is None or not math.isfinite(value):
        return ""
    return f"{value:.{digits}f}"


def _camera_cells(view: CameraView | None) -> list[str]:
    if view is None:
        return [""] * len(CAMERA_COLUMNS)
    c = view.centroid
    return [
        "1" if view.detected else "0",
        _num(None if c is None else c[0], 2),
        _num(None if c is None else c[1], 2),
        str(view.pixels),
        _num(math.degrees(view.pan), 3),
        _num(math.degrees(view.tilt), 3),
        str(view.grid_region),
    ]


def row(
    result: FollowStepResult, stop_reason: str = "", truth: TruthRow | None = None
) -> list[str]:
    views = {v.camera_id: v for v in result.cameras}
    s = result.sectors
    cells = [str(result.frame), str(result.stamp_ns)]
    for cid in CAMERA_IDS:
        cells += _camera_cells(views.get(cid))
    cells += [
        _num(result.distance_m),
        _num(result.linear),
        _num(result.angular),
        _num(None if s is None else s.front_m),
        _num(None if s is None else s.left_m),
        _num(None if s is None else s.right_m),
        "" if result.rule is None else str(result.rule),
        result.state.value,
        stop_reason,
    ]
    if truth is None:
        cells += [""] * (6 + len(CAMERA_IDS))
    else:
        cells += [
            _num(truth.distance_m),
            _num(truth.clearance_m),
            "1" if truth.collided else "0",
            *(_num(truth.visible.get(cid), 3) for cid in CAMERA_IDS),
            _num(truth.robot_x),
            _num(truth.robot_y),
            _num(truth.robot_theta),
        ]
    return cells


class FollowTracksWriter(GuardedCsv):
    """One row per follower step (`--tracks-out`)."""

    def __init__(self, path: Path, on_error: Callable[[OSError], None] | None = None) -> None:
        super().__init__(path, COLUMNS, on_error)

    def write(self, result: FollowStepResult, stop_reason: str, truth: TruthRow | None) -> None:
        self.writerow(row(result, stop_reason, truth))

"""`--tracks-out`: one CSV row per camera frame, empty cells where a value does not exist."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from tracklens.app.outputs.disk_guard import GuardedCsv
from tracklens.pipelines.ball.odm import Detection
from tracklens.pipelines.ball.result import BallFrameResult

COLUMNS = (
    "frame", "stamp_ns", "detected", "u", "v", "radius_px", "x_m", "y_m",
    "track_x", "track_y", "track_vx", "track_vy", "cov_xx", "cov_xy", "cov_yy",
    "innov_x", "innov_y", "hue_lo", "hue_hi", "state",
    "truth_x_m", "truth_y_m", "truth_visible", "range_source", "ball_z_m", "start_refused",
    "clipped", "confidence", "passed_over",
)  # fmt: skip


def _num(value: float | None, digits: int = 4) -> str:
    return "" if value is None else f"{value:.{digits}f}"


def row(result: BallFrameResult, truth: tuple[float, float, float] | None = None) -> list[str]:
    """The CSV cells of one frame; truth is the simulator's (x_m, y_m, visible_fraction)."""
    det = result.odm.detection if result.odm is not None else None
    track, innov, z = result.track, result.innovation, result.measurement
    return [
        str(result.frame),
        str(result.stamp_ns),
        "1" if det is not None else "0",
        _num(None if det is None else det.u, 2),
        _num(None if det is None else det.v, 2),
        _num(None if det is None else det.radius_px, 2),
        _num(None if z is None else float(z[0])),
        _num(None if z is None else float(z[1])),
        *(_num(None if track is None else float(track.x[i])) for i in range(4)),
        *(
            _num(None if track is None else float(track.P[i, j]), 6)
            for i, j in ((0, 0), (0, 1), (1, 1))
        ),
        _num(None if innov is None else float(innov.y[0])),
        _num(None if innov is None else float(innov.y[1])),
        "" if result.hue is None else str(result.hue.lo),
        "" if result.hue is None else str(result.hue.hi),
        result.state.value,
        *(("", "", "") if truth is None else (_num(truth[0]), _num(truth[1]), _num(truth[2], 3))),
        "" if result.range_source is None else result.range_source.value,
        _num(result.ball_height_m),
        "" if result.refusal is None else result.refusal.reason.value,
        "" if det is None else ("1" if result.clipped else "0"),
        _num(_confidence(det, result), 3),
        _num(None if result.odm is None else result.odm.passed_over, 3),
    ]


def _confidence(det: Detection | None, result: BallFrameResult) -> float | None:
    """The detection's P(ball); where none was kept, that of the one refused for it."""
    if det is not None:
        return det.confidence
    return None if result.refusal is None else result.refusal.confidence


class TracksWriter(GuardedCsv):
    """One row per ball frame (`--tracks-out`)."""

    def __init__(self, path: Path, on_error: Callable[[OSError], None] | None = None) -> None:
        super().__init__(path, COLUMNS, on_error)

    def write(self, result: BallFrameResult, truth: tuple[float, float, float] | None) -> None:
        self.writerow(row(result, truth))

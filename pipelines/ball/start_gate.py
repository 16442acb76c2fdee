"""Whether a detection may begin a track, and if not, why (beyond the paper).

A new track starts only from a whole ball (not cut by the border), of a scored confidence at
least the start threshold, with a range within `max_range_m`, and, when ranged from the ground
alone, of the size the ground plane expects there: a cut or undersized blob (noise, a far speck
of the same hue) may continue a track but not begin one. A ball ranged by its radius (lifted, or
no ground point) has no expected size.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from tracklens.pipelines.ball.ground_plane import PinholeCamera
from tracklens.pipelines.ball.odm import Detection
from tracklens.pipelines.ball.ranging import BallPosition, RangeSource
from tracklens.pipelines.ball.result import RefusalReason, StartRefused


def cut_by_border(camera: PinholeCamera, u: float, v: float, radius: float) -> bool:
    """Whether a blob's enclosing circle crosses the image border (part of it is unseen)."""
    w, h = camera.width, camera.height
    return u - radius < 0.5 or v - radius < 0.5 or u + radius > w - 1.5 or v + radius > h - 1.5


def too_far(position: BallPosition, max_range_m: float) -> bool:
    return float(np.hypot(*position.xy)) > max_range_m


def ground_sized(det: Detection, expected: float | None) -> bool:
    """A whole ball of the size the ground plane expects at its pixel."""
    if expected is None:
        return False
    ratio = det.radius_px / expected
    return 0.5 <= ratio <= 2.0 and det.area_px >= 0.5 * math.pi * expected**2


def refusal_reason(
    camera: PinholeCamera,
    det: Detection,
    position: BallPosition | None,
    expected: float | None,
    threshold: float,
    max_range_m: float,
) -> RefusalReason | None:
    """The first rule `det` fails as a track start (None: it may start one); `expected` is the
    radius the ground plane expects at its pixel, `threshold` the confidence a start needs."""
    if cut_by_border(camera, det.u, det.v, det.radius_px):
        return RefusalReason.CLIPPED
    if det.confidence is not None and det.confidence < threshold:
        return RefusalReason.CONFIDENCE
    if position is None:
        return RefusalReason.NO_RANGE
    if too_far(position, max_range_m):
        return RefusalReason.TOO_FAR
    if position.source is RangeSource.GROUND and not ground_sized(det, expected):
        return RefusalReason.SIZE
    return None


@dataclass
class RefusalStreaks:
    """Refused starts counted in streaks of one reason: a streak goes on while its reason recurs
    within `gap` frames (the event is told once a streak, the summary counts streaks)."""

    gap: int
    _last: tuple[RefusalReason, int, int] | None = None  # (reason, frame, streak so far)

    def counted(self, reason: RefusalReason, frame: int) -> int:
        """The length of `reason`'s streak with `frame`'s refusal counted."""
        streak = 1
        if self._last is not None:
            last_reason, last_frame, last_streak = self._last
            if last_reason is reason and frame - last_frame <= self.gap:
                streak = last_streak + 1
        self._last = (reason, frame, streak)
        return streak

    def end(self) -> None:
        """A track started: the next refusal begins a streak."""
        self._last = None


@dataclass
class StartGate:
    """The start rules for one camera and ball (`refusal_reason`), and the streaks of refusals."""

    camera: PinholeCamera
    ball_radius_m: float
    max_range_m: float
    streaks: RefusalStreaks

    def reason(
        self, det: Detection, position: BallPosition | None, threshold: float
    ) -> RefusalReason | None:
        """The first rule `det` fails at `threshold`, None if none (nothing counted)."""
        return self._reason(det, position, threshold, self._expected(det))

    def refusal(
        self, det: Detection, position: BallPosition | None, threshold: float, frame: int
    ) -> StartRefused | None:
        """Why `det` may not begin a track at `threshold` (None: it may), counted in its
        streak."""
        expected = self._expected(det)
        reason = self._reason(det, position, threshold, expected)
        if reason is None:
            return None
        return StartRefused(
            reason=reason,
            radius_px=det.radius_px,
            expected_px=expected,
            range_m=None if position is None else float(np.hypot(*position.xy)),
            confidence=det.confidence,
            threshold=threshold,
            streak=self.streaks.counted(reason, frame),
        )

    def _expected(self, det: Detection) -> float | None:
        return self.camera.expected_radius_px(det.u, det.v, self.ball_radius_m)

    def _reason(
        self,
        det: Detection,
        position: BallPosition | None,
        threshold: float,
        expected: float | None,
    ) -> RefusalReason | None:
        return refusal_reason(self.camera, det, position, expected, threshold, self.max_range_m)

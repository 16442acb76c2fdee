"""Agreement over several frames: the pipeline (or a test) runs ACD on a few frames and keeps
the interval most of them agree on."""

from __future__ import annotations

from collections.abc import Sequence

from tracklens.pipelines.ball.acd.hues import HueInterval, hue_distance
from tracklens.pipelines.ball.acd.result import AcdResult


def consensus(
    results: Sequence[AcdResult], *, min_votes: int = 2, tolerance: float = 10.0
) -> HueInterval | None:
    """Agreement over several frames: the interval whose centre most others lie within
    `tolerance` hues of (ties: the earliest), or None with fewer than `min_votes` in agreement."""
    found = [r.interval for r in results if r.interval is not None]
    best, best_votes = None, 0
    for a in found:
        votes = sum(hue_distance(a.centre, b.centre) <= tolerance for b in found)
        if votes > best_votes:
            best, best_votes = a, votes
    return best if best_votes >= min_votes else None

"""Team tracking, the bookkeeping: which team-mates' estimates are current, and the fused one.

Each team-mate's newest usable estimate is kept, in the field frame. An estimate is ignored and
counted when it is late (older than `max_age_ns` against this robot's clock when it arrives), a
duplicate (not newer than the one kept from that robot), or rejected (its state, pose or
covariance is unusable: the reason is returned for an event). A team-mate that goes away
(`leave`) is forgotten at once; one whose newest estimate has grown older than `max_age_ns`
takes no part in a fusion.

Hostile team-mates: with `members` set, an estimate from any other robot name is refused (a
liveliness token alone makes no one a member); without, a robot beyond `max_team` current
team-mates is. An estimate stamped more than `max_lead_ns` ahead of this robot's clock is
rejected (kept, it would make every real one after it a duplicate), and so is one whose state,
pose or covariance is beyond what a ball or a robot can be (`team.estimate_fault`). An
estimate that contradicts what this robot already believes (its own track, set as `reference`
each frame, and the other team-mates' current estimates, fused) by more than the Mahalanobis
gate on position is rejected, and the robot's kept estimate dropped, so an outlier takes no
part in the fusion until it agrees again.
"""

from __future__ import annotations

import math
from collections import Counter
from dataclasses import dataclass, field

import numpy as np
from tracklens.pipelines.ball.team import (
    Criterion,
    Estimate,
    Fused,
    covariance_intersection,
    estimate_fault,
    pose_fault,
    predict,
    to_field,
)
from tracklens.pipelines.compat import StrEnum


class Verdict(StrEnum):
    ACCEPTED = "accepted"
    LATE = "late"
    DUPLICATE = "duplicate"
    REJECTED = "rejected"
    REFUSED = "refused"  # not one of the team's members


@dataclass(frozen=True)
class TeamFusionConfig:
    max_age_ns: int = 500_000_000  # an estimate older than this is late (0.5 s)
    max_lead_ns: int = 500_000_000  # one stamped further ahead of this robot's clock is rejected
    max_team: int = 16  # team-mates at most, without `members` (an MSL team fields 5)
    accel_sigma: float = 1.0  # m/s^2, to bring team-mates' estimates to this robot's time
    criterion: Criterion = "trace"
    members: tuple[str, ...] = ()  # the team's robot names; empty: anyone who says so
    gate_d2: float = 13.8  # Mahalanobis d^2 on position, chi2(2) at 99.9 %: beyond, an outlier

    def __post_init__(self) -> None:
        if not (math.isfinite(self.gate_d2) and self.gate_d2 > 0):
            raise ValueError(f"gate_d2 must be a positive number, got {self.gate_d2}")


@dataclass(frozen=True)
class TeamFusionResult:
    """The fusion at one instant: the members (robot names, this robot first when its own
    estimate took part), the estimates fused (at the instant), and the result."""

    members: tuple[str, ...]
    inputs: tuple[Estimate, ...]
    fused: Fused


@dataclass
class TeamFusion:
    """One robot's view of its team: `receive` team-mates' estimates, `fuse` at each frame."""

    config: TeamFusionConfig = field(default_factory=TeamFusionConfig)
    latest: dict[str, Estimate] = field(default_factory=dict)  # field frame, by robot
    poses: dict[str, tuple[float, float, float]] = field(default_factory=dict)
    counts: Counter = field(default_factory=Counter)  # by verdict
    reference: Estimate | None = None  # this robot's own estimate now (field frame), if any

    def receive(
        self,
        robot: str,
        track: Estimate,
        pose: tuple[float, float, float],
        pose_cov: np.ndarray,
        now_ns: int,
    ) -> tuple[Verdict, str]:
        """Take a team-mate's track (its robot frame) with its field pose and the pose's
        covariance; the verdict, with the reason when it is not accepted."""
        try:
            verdict, reason = self._judge(robot, track, pose, pose_cov, now_ns)
        except (ArithmeticError, ValueError, np.linalg.LinAlgError) as e:  # never the run's end
            verdict, reason = Verdict.REJECTED, f"its numbers break the fusion ({e})"
        self.counts[verdict] += 1
        if verdict is Verdict.ACCEPTED:
            self.latest[robot] = to_field(track.stamp_ns, track.x, track.P, pose, pose_cov)
            self.poses[robot] = pose
            self._forget_gone(now_ns)
        return verdict, reason

    def _judge(
        self,
        robot: str,
        track: Estimate,
        pose: tuple[float, float, float],
        pose_cov: np.ndarray,
        now_ns: int,
    ) -> tuple[Verdict, str]:
        if self.config.members and robot not in self.config.members:
            return (
                Verdict.REFUSED,
                f"{robot!r} is not one of the team ({', '.join(self.config.members)})",
            )
        if (
            not self.config.members
            and robot not in self.latest
            and len(self.current(now_ns)) >= self.config.max_team
        ):
            return Verdict.REFUSED, f"the team is full ({self.config.max_team} team-mates)"
        age = now_ns - track.stamp_ns
        if -age > self.config.max_lead_ns:
            limit = self.config.max_lead_ns / 1e6
            return Verdict.REJECTED, f"stamped {-age / 1e6:.0f} ms ahead (limit {limit:.0f} ms)"
        kept = self.latest.get(robot)
        if kept is not None and track.stamp_ns <= kept.stamp_ns:
            return Verdict.DUPLICATE, f"not newer than the estimate kept ({kept.stamp_ns})"
        if age > self.config.max_age_ns:
            limit = self.config.max_age_ns / 1e6
            return Verdict.LATE, f"{age / 1e6:.0f} ms old (limit {limit:.0f} ms)"
        fault = estimate_fault(track) or pose_fault(pose, pose_cov)
        if fault is not None:
            return Verdict.REJECTED, fault
        field_estimate = to_field(track.stamp_ns, track.x, track.P, pose, pose_cov)
        fault = estimate_fault(field_estimate)
        if fault is not None:
            return Verdict.REJECTED, f"in the field frame: {fault}"
        return self._plausible(robot, field_estimate)

    def _plausible(self, robot: str, estimate: Estimate) -> tuple[Verdict, str]:
        """Rejected when it contradicts the consensus of this robot and the other team-mates."""
        others = [e for r, e in self.current(estimate.stamp_ns).items() if r != robot]
        if self.reference is not None:
            others.append(self.reference)
        if not others:
            return Verdict.ACCEPTED, ""
        at = [predict(e, estimate.stamp_ns, self.config.accel_sigma) for e in others]
        consensus = covariance_intersection(at, self.config.criterion)
        d = estimate.x[:2] - consensus.x[:2]
        S = estimate.P[:2, :2] + consensus.P[:2, :2]
        d2 = float(d @ np.linalg.solve(S, d))
        if not d2 <= self.config.gate_d2:  # NaN too
            self.latest.pop(robot, None)
            self.poses.pop(robot, None)
            return Verdict.REJECTED, (
                f"contradicts the team: {float(np.hypot(*d)):.2f} m from the consensus of"
                f" {len(others)}, Mahalanobis d^2 {d2:.1f} > {self.config.gate_d2:g}"
            )
        return Verdict.ACCEPTED, ""

    def _forget_gone(self, now_ns: int) -> None:
        """Without `members`, a team-mate silent for ten times `max_age_ns` is forgotten, so
        names heard once (a spoofer's) do not stay in the team."""
        if self.config.members:
            return
        limit = 10 * self.config.max_age_ns
        for robot in [r for r, e in self.latest.items() if now_ns - e.stamp_ns > limit]:
            self.leave(robot)

    def leave(self, robot: str) -> bool:
        """Forget a team-mate that went away; whether it was part of the team."""
        self.poses.pop(robot, None)
        return self.latest.pop(robot, None) is not None

    def current(self, now_ns: int) -> dict[str, Estimate]:
        """The team-mates' estimates young enough to fuse at `now_ns`."""
        limit = self.config.max_age_ns
        return {r: e for r, e in self.latest.items() if abs(now_ns - e.stamp_ns) <= limit}

    def fuse(
        self, now_ns: int, own: Estimate | None = None, own_name: str = "self"
    ) -> TeamFusionResult | None:
        """The covariance intersection at `now_ns` of this robot's own estimate (if any) and
        the current team-mates' ones, each predicted to `now_ns`; None with nothing to fuse."""
        named = [(own_name, own)] if own is not None else []
        named += sorted(self.current(now_ns).items())
        if not named:
            return None
        inputs = tuple(predict(e, now_ns, self.config.accel_sigma) for _, e in named)
        fused = covariance_intersection(inputs, self.config.criterion)
        return TeamFusionResult(tuple(n for n, _ in named), inputs, fused)

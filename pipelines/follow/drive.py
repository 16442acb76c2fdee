"""The follower's base command and its decisions: when the robot may move, and why it stops
(paper 2 section 4, and DESIGN.md's runtime safety rules).

    not seen yet ───────────────────────────> WAITING    stop: it stays still until it is seen
    seen (or seen before), and then:
      no laser scan, or one older than the limit,
      or no camera frame within the limit ──> STOPPED    stop: stale input (told once per kind)
      not seen now ─────────────────────────> LOST       stop: target lost
      seen ──> (v, omega) = steer(phi, d);  a laser rule in force:
               v x avoid_speed_factor, omega = the rule's turn ──> AVOIDING, else FOLLOWING

Never moving before the target is seen takes precedence over STOPPED. Each decision is a typed
`FollowEvent` in the step's result, with its text in the step's events; the run publishes the
command (a stop when `stop` is set) and logs them, deciding nothing itself.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from tracklens.pipelines.follow.laser import STRAIGHT, Avoider, LaserConfig
from tracklens.pipelines.follow.result import (
    FollowEvent,
    FollowState,
    LaserSectors,
    Stop,
    StopKind,
)
from tracklens.pipelines.follow.steering import SteeringConfig, steer

RULE_TEXT = {
    1: "obstacle on the right: turning left",
    2: "obstacle on the left: turning right",
    3: "obstacles on both sides",
    4: "obstacle in front: turning right",
}


@dataclass(frozen=True)
class DriveLimits:
    """How fresh the inputs the robot steers by must be (FollowConfig's)."""

    require_laser: bool
    laser_timeout_s: float
    camera_timeout_s: float
    pan_tilt_timeout_s: float
    avoid_speed_factor: float


@dataclass(frozen=True)
class DriveInputs:
    """One step's view of the target and of how old the inputs are."""

    seen: bool  # a camera sees the target at this step
    phi: float | None  # the steering angle
    distance_m: float | None  # the target's range, when there is one
    sectors: LaserSectors | None
    laser_age_s: float | None  # the newest scan's age (None: no scan yet)
    camera_age_s: float  # the newest frame's age, either camera (inf: none yet)
    pan_tilt_age_s: float | None = None  # the oldest working head's reading (inf: none yet)


@dataclass(frozen=True)
class Drive:
    state: FollowState
    linear: float  # m/s
    angular: float  # rad/s, left positive
    rule: int | None  # the avoidance rule in force
    stop: Stop | None  # set when the command is a stop
    decisions: tuple[FollowEvent, ...]
    events: tuple[str, ...]


class Driver:
    """The state machine above, with the memory it needs (acquired yet, the stop told, the
    rule in force)."""

    def __init__(self, limits: DriveLimits, steering: SteeringConfig, laser: LaserConfig) -> None:
        self.limits = limits
        self.steering = steering
        self.laser = laser
        self.avoider = Avoider(laser)
        self.state = FollowState.WAITING
        self._acquired = False
        self._stop_told: StopKind | None = None  # the stop kind last told
        self._rule: int | None = None

    def step(self, i: DriveInputs) -> Drive:
        decisions: list[FollowEvent] = []
        events: list[str] = []
        if not self._acquired and not i.seen:
            return self._stopped(FollowState.WAITING, self._waiting(), decisions, events)
        if i.seen and self.state in (FollowState.WAITING, FollowState.LOST):
            event = FollowEvent.REACQUIRED if self._acquired else FollowEvent.ACQUIRED
            decisions.append(event)
            events.append(event.value)
        self._acquired = True
        stale = self._stale(i)
        if stale is not None:
            return self._stopped(FollowState.STOPPED, stale, decisions, events)
        if not i.seen:
            if self.state is not FollowState.LOST:
                decisions.append(FollowEvent.LOST)
                events.append(FollowEvent.LOST.value)
            return self._stopped(
                FollowState.LOST, Stop(StopKind.LOST, "target lost"), decisions, events
            )
        self._stop_told = None
        linear, angular = steer(i.phi if i.phi is not None else 0.0, i.distance_m, self.steering)
        rule = None
        if i.sectors is not None and linear > 0.0:
            avoid = self.avoider.step(i.sectors, linear)
            rule = avoid.rule
            if rule is not None:
                linear *= self.limits.avoid_speed_factor
                angular = 0.0 if avoid.turn == STRAIGHT else avoid.turn * self.laser.turn_rate
        else:
            self.avoider.reset()
        self._rule_events(rule, decisions, events)
        self.state = FollowState.AVOIDING if rule is not None else FollowState.FOLLOWING
        return Drive(self.state, linear, angular, rule, None, tuple(decisions), tuple(events))

    def _waiting(self) -> Stop:
        return Stop(
            StopKind.WAITING, "waiting for a target (the robot stays still until one is seen)"
        )

    def _stale(self, i: DriveInputs) -> Stop | None:
        """A stale input's stop: no laser scan (or an old one), no camera frame for too long.
        A robot without a laser (`require_laser = false`) is not stopped for its scans."""
        lim = self.limits
        if lim.require_laser:
            if i.laser_age_s is None:
                return Stop(StopKind.NO_LASER, "stale input: no laser scan yet")
            if i.laser_age_s > lim.laser_timeout_s:
                return Stop(
                    StopKind.STALE_LASER,
                    f"stale input: laser scan {_ms(i.laser_age_s)} old"
                    f" (limit {_ms(lim.laser_timeout_s)})",
                    i.laser_age_s - lim.laser_timeout_s,
                )
        if i.camera_age_s > lim.camera_timeout_s:
            if math.isinf(i.camera_age_s):
                return Stop(StopKind.STALE_CAMERAS, "stale input: no camera frame yet")
            return Stop(
                StopKind.STALE_CAMERAS,
                f"stale input: newest camera frame {_ms(i.camera_age_s)} old"
                f" (limit {_ms(lim.camera_timeout_s)})",
                i.camera_age_s - lim.camera_timeout_s,
            )
        if i.pan_tilt_age_s is not None and i.pan_tilt_age_s > lim.pan_tilt_timeout_s:
            # the steering angle is the heads' pan: a frozen reading steers a turned robot
            if math.isinf(i.pan_tilt_age_s):
                return Stop(StopKind.STALE_PAN_TILT, "stale input: no pan/tilt reading yet")
            return Stop(
                StopKind.STALE_PAN_TILT,
                f"stale input: pan/tilt reading {_ms(i.pan_tilt_age_s)} old"
                f" (limit {_ms(lim.pan_tilt_timeout_s)})",
                i.pan_tilt_age_s - lim.pan_tilt_timeout_s,
            )
        return None

    def _stopped(
        self,
        state: FollowState,
        stop: Stop,
        decisions: list[FollowEvent],
        events: list[str],
    ) -> Drive:
        """A stop: told (event and decision) when its kind is new, not every step it lasts."""
        if stop.kind != self._stop_told:
            decisions.append(FollowEvent.STOPPED)
            events.append(f"stop: {stop.reason}")
            self._stop_told = stop.kind
        self.avoider.reset()
        self._rule = None  # a stop ends a rule without a word: the stop said why
        self.state = state
        return Drive(state, 0.0, 0.0, None, stop, tuple(decisions), tuple(events))

    def _rule_events(
        self, rule: int | None, decisions: list[FollowEvent], events: list[str]
    ) -> None:
        if rule is not None and rule != self._rule:
            decisions.append(FollowEvent.RULE_FIRED)
            events.append(f"rule {rule} fired: {RULE_TEXT[rule]}")
        elif rule is None and self._rule is not None:
            decisions.append(FollowEvent.RULE_ENDED)
            events.append(f"rule {self._rule} ended: back on the target's route")
        self._rule = rule


def _ms(seconds: float) -> str:
    return f"{seconds * 1e3:.0f} ms"

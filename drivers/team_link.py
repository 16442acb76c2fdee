"""The team on zenoh: each robot's ball estimate under `team/<robot>/ball`, who is in the team
(liveliness tokens `tracklens/alive/team/<robot>`), and the simulator's truth (`sim/ball/truth`).

It rides on a session the app already has open (the one its sensor streams come by), so a
robot is one zenoh participant. Callbacks run on zenoh's threads and must be thread-safe.

With a team key every estimate is signed and checked (drivers.team_message.sign_estimate), and
a robot's sequence numbers must rise: an estimate heard before, replayed, is refused. A robot
that leaves and joins again (its liveliness token) starts its sequence afresh.
"""

from __future__ import annotations

import contextlib
import re
import threading
from collections.abc import Callable

import zenoh
from tracklens.drivers.team_message import (
    SimBallTruth,
    TeamBallMessage,
    TeamMessageError,
    decode_estimate,
    decode_truth,
    encode_estimate,
    encode_truth,
    sign_estimate,
    verify_estimate,
)
from tracklens.drivers.zenoh_link import ALIVE_PREFIX

TEAM_PREFIX = "team"
TRUTH_KEY = "sim/ball/truth"
_ROBOT_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


def check_robot_name(name: str) -> str:
    """A robot's name as it goes in keys and namespaces; ValueError naming the rule if not."""
    if not _ROBOT_NAME.fullmatch(name):
        raise ValueError(
            f"robot name {name!r}: letters, digits and _ only, not starting with a digit"
            " (it is a zenoh key chunk and a ROS namespace)"
        )
    return name


def estimate_key(robot: str) -> str:
    return f"{TEAM_PREFIX}/{robot}/ball"


class TeamLink:
    """This robot's side of the team: publish its estimate, hear the others', see who is in."""

    def __init__(self, session: zenoh.Session, robot: str, key: bytes | None = None) -> None:
        self.session = session
        self.robot = check_robot_name(robot)
        self.key = key
        self._last_sequence: dict[str, int] = {}  # robot -> the last signed estimate's
        self._lock = threading.Lock()
        self._publisher = session.declare_publisher(
            estimate_key(robot),
            congestion_control=zenoh.CongestionControl.DROP,  # a late estimate is worthless
            priority=zenoh.Priority.REAL_TIME,
            express=True,
        )
        self._handles: list = []
        self.bytes_sent = 0
        self.sent = 0

    def publish(self, message: TeamBallMessage) -> int:
        """Send this robot's estimate; the payload's size in bytes."""
        payload = encode_estimate(message)
        if self.key is not None:
            payload = sign_estimate(payload, self.key, self.robot)
        self._publisher.put(payload)
        self.bytes_sent += len(payload)
        self.sent += 1
        return len(payload)

    def join(
        self,
        on_estimate: Callable[[str, TeamBallMessage | TeamMessageError], None],
        on_member: Callable[[str, bool], None],
    ) -> None:
        """Say this robot is in the team; hear the others' estimates (a payload that does not
        decode is handed on as its error) and their arrivals and departures."""

        def estimate(sample: zenoh.Sample) -> None:
            robot = str(sample.key_expr).split("/")[1]
            if robot == self.robot:
                return
            try:
                on_estimate(robot, self._decoded(robot, sample.payload.to_bytes()))
            except TeamMessageError as e:
                on_estimate(robot, e)

        def member(sample: zenoh.Sample) -> None:
            robot = str(sample.key_expr).rsplit("/", 1)[-1]
            if robot != self.robot:
                with self._lock:
                    self._last_sequence.pop(robot, None)  # a robot back afresh counts from 0
                on_member(robot, sample.kind == zenoh.SampleKind.PUT)

        liveliness = self.session.liveliness()
        self._handles += [
            liveliness.declare_token(f"{ALIVE_PREFIX}/team/{self.robot}"),
            liveliness.declare_subscriber(f"{ALIVE_PREFIX}/team/*", member, history=True),
            self.session.declare_subscriber(f"{TEAM_PREFIX}/*/ball", estimate),
        ]

    def _decoded(self, robot: str, payload: bytes) -> TeamBallMessage:
        """The estimate in `payload`; with a team key, only a signed one newer than the last."""
        if self.key is None:
            return decode_estimate(payload)
        message = decode_estimate(verify_estimate(payload, self.key, robot))
        with self._lock:
            last = self._last_sequence.get(robot)
            if last is not None and message.sequence <= last:
                raise TeamMessageError(
                    f"replayed: sequence {message.sequence}, already heard {last} from {robot}"
                )
            self._last_sequence[robot] = message.sequence
        return message

    def watch_truth(self, on_truth: Callable[[SimBallTruth], None]) -> None:
        """The simulator's ball truth, when a `sim-team` publishes it."""

        def truth(sample: zenoh.Sample) -> None:
            with contextlib.suppress(TeamMessageError):  # the truth is only for evaluation
                on_truth(decode_truth(sample.payload.to_bytes()))

        self._handles.append(self.session.declare_subscriber(TRUTH_KEY, truth))

    def close(self) -> None:
        """Undeclare what this link declared (nothing to do once the session is closed)."""
        if not self.session.is_closed():
            for handle in self._handles:
                handle.undeclare()
            self._publisher.undeclare()
        self._handles.clear()


class TruthPublisher:
    """The simulator's side: the ball truth of every frame instant."""

    def __init__(self, session: zenoh.Session) -> None:
        self._publisher = session.declare_publisher(TRUTH_KEY, express=True)

    def publish(self, truth: SimBallTruth) -> None:
        self._publisher.put(encode_truth(truth))

    def close(self) -> None:
        self._publisher.undeclare()

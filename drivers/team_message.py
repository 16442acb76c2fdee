"""The team's wire format: one robot's ball estimate, and the simulator's ball truth.

A fixed little-endian struct rather than JSON or CDR: every field is a number and the layout
never varies, so 106 bytes say what JSON needs about 250 for (bench/team.py prints both), and
decoding is one `struct.unpack`. float32 is enough for metres and their variances (7 digits;
the covariance is checked for positive definiteness after decoding). A version byte leads, so
a later layout can be told apart. The robot's name is not in the payload: it is the key's
(`team/<robot>/ball`).

    u8 version | u8 track state | u32 sequence | i64 stamp_ns |
    f32 x[4] (robot frame: px, py, vx, vy) | f32 P upper triangle (10, row by row) |
    f32 pose (x, y, theta; field frame) | f32 pose covariance upper triangle (6)

With a team key (`--team-key`), each estimate is followed by a 16-byte HMAC-SHA256 tag over the
sender's name and the payload (`sign_estimate`), so a publisher without the key cannot speak for
a robot, nor replay one robot's estimate as another's; a replay of a robot's own estimate is
refused by its sequence number (drivers.team_link).
"""

from __future__ import annotations

import hashlib
import hmac
import os
import struct
from dataclasses import dataclass

import numpy as np

VERSION = 1
TRACK_STATES = ("tracking", "coasting")
_HEADER = "<BBIq"
_ESTIMATE = struct.Struct(_HEADER + "4f10f3f6f")
_TRUTH = struct.Struct("<Bq4f")
ESTIMATE_SIZE = _ESTIMATE.size
TRUTH_SIZE = _TRUTH.size
TAG_SIZE = 16  # HMAC-SHA256, truncated (RFC 2104 allows it; 128 bits)
MIN_KEY_SIZE = 16
_UPPER4 = np.triu_indices(4)
_UPPER3 = np.triu_indices(3)


class TeamMessageError(ValueError):
    """A payload that is not a team message this version understands."""


@dataclass(frozen=True)
class TeamBallMessage:
    """One robot's ball track (robot frame) at `stamp_ns`, with the robot's field pose."""

    sequence: int
    stamp_ns: int
    track_state: str  # "tracking" or "coasting"
    x: np.ndarray  # (4,) px, py, vx, vy in the robot frame
    P: np.ndarray  # (4, 4)
    pose: tuple[float, float, float]  # the robot's field pose (x, y, theta)
    pose_cov: np.ndarray  # (3, 3)


@dataclass(frozen=True)
class SimBallTruth:
    """The simulator's ball in the field frame (published by `sim-team` for evaluation)."""

    stamp_ns: int
    x: float
    y: float
    vx: float
    vy: float


def _symmetric(
    upper: tuple[float, ...], n: int, index: tuple[np.ndarray, np.ndarray]
) -> np.ndarray:
    m = np.zeros((n, n))
    m[index] = upper
    return m + np.triu(m, 1).T


def encode_estimate(message: TeamBallMessage) -> bytes:
    if message.track_state not in TRACK_STATES:
        raise ValueError(f"track state must be one of {', '.join(TRACK_STATES)}")
    P, S = np.asarray(message.P, float), np.asarray(message.pose_cov, float)
    return _ESTIMATE.pack(
        VERSION,
        TRACK_STATES.index(message.track_state),
        message.sequence & 0xFFFFFFFF,
        message.stamp_ns,
        *np.asarray(message.x, float).reshape(4),
        *P[_UPPER4],
        *message.pose,
        *S[_UPPER3],
    )


def decode_estimate(payload: bytes) -> TeamBallMessage:
    if len(payload) != ESTIMATE_SIZE:
        raise TeamMessageError(f"{len(payload)} bytes, a team estimate has {ESTIMATE_SIZE}")
    version, state, sequence, stamp, *values = _ESTIMATE.unpack(payload)
    if version != VERSION:
        raise TeamMessageError(f"version {version}, this tracklens reads version {VERSION}")
    if state >= len(TRACK_STATES):
        raise TeamMessageError(f"track state {state} is not one of 0..{len(TRACK_STATES) - 1}")
    return TeamBallMessage(
        sequence,
        stamp,
        TRACK_STATES[state],
        np.array(values[:4]),
        _symmetric(tuple(values[4:14]), 4, _UPPER4),
        (values[14], values[15], values[16]),
        _symmetric(tuple(values[17:23]), 3, _UPPER3),
    )


def _tag(key: bytes, robot: str, payload: bytes) -> bytes:
    return hmac.new(key, robot.encode() + b"\0" + payload, hashlib.sha256).digest()[:TAG_SIZE]


def sign_estimate(payload: bytes, key: bytes, robot: str) -> bytes:
    """The estimate `robot` sends, followed by its tag under the team key."""
    return payload + _tag(key, robot, payload)


def verify_estimate(signed: bytes, key: bytes, robot: str) -> bytes:
    """The payload of an estimate signed by `robot` with the team key; TeamMessageError if it
    carries no tag or a wrong one (another key, another robot's name, a changed byte)."""
    if len(signed) != ESTIMATE_SIZE + TAG_SIZE:
        raise TeamMessageError(
            f"{len(signed)} bytes, a signed team estimate has {ESTIMATE_SIZE + TAG_SIZE}"
            " (unsigned, or not from this team)"
        )
    payload, tag = signed[:ESTIMATE_SIZE], signed[ESTIMATE_SIZE:]
    if not hmac.compare_digest(tag, _tag(key, robot, payload)):
        raise TeamMessageError("bad MAC: not signed with the team key for this robot")
    return payload


def read_team_key(path: str | os.PathLike[str]) -> bytes:
    """The team key in file `path` (its bytes, surrounding whitespace stripped); ValueError
    naming the file when it is missing or too short to be a key."""
    try:
        with open(path, "rb") as f:
            key = f.read().strip()
    except OSError as e:
        raise ValueError(f"team key {path}: {e.strerror}") from None
    if len(key) < MIN_KEY_SIZE:
        raise ValueError(
            f"team key {path}: {len(key)} bytes, at least {MIN_KEY_SIZE} are needed"
            " (e.g. `python -c 'import secrets; print(secrets.token_hex(32))' > team.key`)"
        )
    return key


def encode_truth(truth: SimBallTruth) -> bytes:
    return _TRUTH.pack(VERSION, truth.stamp_ns, truth.x, truth.y, truth.vx, truth.vy)


def decode_truth(payload: bytes) -> SimBallTruth:
    if len(payload) != TRUTH_SIZE:
        raise TeamMessageError(f"{len(payload)} bytes, a ball truth has {TRUTH_SIZE}")
    version, stamp, x, y, vx, vy = _TRUTH.unpack(payload)
    if version != VERSION:
        raise TeamMessageError(f"version {version}, this tracklens reads version {VERSION}")
    return SimBallTruth(stamp, x, y, vx, vy)

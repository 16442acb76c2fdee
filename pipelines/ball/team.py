"""Team tracking, the maths: a robot's track in the shared field frame, and the fusion of several
robots' estimates whose correlations are unknown (covariance intersection).

Field frame: the frame the robots' poses are given in (x, y, heading theta). A robot at pose
(t, theta) with its track x_r = [p, v] (robot frame) and covariance P_r puts the ball at

    x_f = [t + R(theta) p,  R(theta) v]

and, to first order in the pose error (independent of the track's error),

    P_f = B P_r B' + J S J',  B = diag(R, R),  J = d x_f / d(tx, ty, theta) = [[I, R'p], [0, R'v]]

where S is the pose covariance and R' = dR/dtheta = R(theta) [[0, -1], [1, 0]].

Covariance intersection (Julier and Uhlmann, 1997) fuses estimates (x_i, P_i) with any
cross-correlation into a consistent one:

    P^-1 = sum_i w_i P_i^-1,    x = P sum_i w_i P_i^-1 x_i,    w_i >= 0,  sum_i w_i = 1,

with the weights w chosen to minimise trace(P) (or det(P)). Whatever the correlations, P is no
smaller than the true error covariance when each P_i is no smaller than its own; and P is never
smaller than the independent (Kalman) fusion, P >= (sum_i P_i^-1)^-1.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from typing import Literal

import numpy as np
from scipy.optimize import minimize, minimize_scalar
from tracklens.pipelines.ball.tracker import rotation

Criterion = Literal["trace", "det"]
_DR = np.array([[0.0, -1.0], [1.0, 0.0]])  # dR(theta)/dtheta = R(theta) @ _DR
SYMMETRY_TOLERANCE = 1e-6  # relative to the largest entry
# What a usable estimate can claim (a team-mate's is untrusted input): each variance (an
# eigenvalue of P) within 0.1 mm^2 .. 1 km^2 (P = diag(3e38, 1e-45) went singular once turned into
# the field frame), the ball within 1 km of the field's origin and slower than 100 m/s.
VARIANCE_RANGE = (1e-8, 1e6)
MAX_POSITION_M = 1e3
MAX_SPEED_M_S = 100.0


@dataclass(frozen=True)
class Estimate:
    """A ball estimate [px, py, vx, vy] (m, m/s) and its 4x4 covariance at `stamp_ns`."""

    stamp_ns: int
    x: np.ndarray
    P: np.ndarray


@dataclass(frozen=True)
class Fused:
    """The covariance intersection of some estimates, with the weight given to each."""

    x: np.ndarray
    P: np.ndarray
    weights: np.ndarray


def covariance_fault(P: np.ndarray, dim: int = 4) -> str | None:
    """Why `P` is not a usable covariance (None when it is): shape, non-finite entries,
    asymmetry, not positive definite, or a variance outside VARIANCE_RANGE."""
    P = np.asarray(P, dtype=float)
    if P.shape != (dim, dim):
        return f"covariance has shape {P.shape}, not ({dim}, {dim})"
    if not np.all(np.isfinite(P)):
        return "covariance has non-finite entries"
    scale = max(float(np.max(np.abs(P))), 1e-300)
    asymmetry = float(np.max(np.abs(P - P.T)))
    if asymmetry > SYMMETRY_TOLERANCE * scale:
        return f"covariance is not symmetric (largest |P - P'| {asymmetry:.3g})"
    eigenvalues = np.linalg.eigvalsh(0.5 * (P + P.T))
    smallest, largest = float(eigenvalues[0]), float(eigenvalues[-1])
    if smallest <= 0.0:
        return f"covariance is not positive definite (smallest eigenvalue {smallest:.3g})"
    low, high = VARIANCE_RANGE
    if smallest < low or largest > high:
        return (
            f"covariance's variances {smallest:.3g} .. {largest:.3g} are not within"
            f" {low:g} .. {high:g}"
        )
    return None


def estimate_fault(estimate: Estimate) -> str | None:
    """Why an estimate cannot be fused (None when it can)."""
    x = np.asarray(estimate.x, dtype=float)
    if x.shape != (4,):
        return f"state has shape {x.shape}, not (4,)"
    if not np.all(np.isfinite(x)):
        return "state has non-finite entries"
    if np.hypot(x[0], x[1]) > MAX_POSITION_M or np.hypot(x[2], x[3]) > MAX_SPEED_M_S:
        return (
            f"state {x.round(2).tolist()} is beyond {MAX_POSITION_M:g} m or {MAX_SPEED_M_S:g} m/s"
        )
    return covariance_fault(estimate.P)


def pose_fault(pose: tuple[float, float, float], pose_cov: np.ndarray) -> str | None:
    """Why a robot's field pose (x, y, theta) and its covariance cannot be used (None when
    they can)."""
    if not all(math.isfinite(v) for v in pose):
        return "pose has non-finite entries"
    if math.hypot(pose[0], pose[1]) > MAX_POSITION_M:
        return f"pose ({pose[0]:.3g}, {pose[1]:.3g}) is beyond {MAX_POSITION_M:g} m"
    fault = covariance_fault(pose_cov, 3)
    return None if fault is None else f"pose {fault}"


def to_field(
    stamp_ns: int,
    x_robot: np.ndarray,
    P_robot: np.ndarray,
    pose: tuple[float, float, float],
    pose_cov: np.ndarray | None = None,
) -> Estimate:
    """A robot-frame track seen from the field frame, given the robot's pose (x, y, theta) and,
    if modelled, the pose's 3x3 covariance."""
    x_r = np.asarray(x_robot, dtype=float).reshape(4)
    tx, ty, theta = pose
    R = rotation(theta)
    B = np.zeros((4, 4))
    B[:2, :2] = B[2:, 2:] = R
    x = B @ x_r
    x[:2] += (tx, ty)
    P = B @ np.asarray(P_robot, dtype=float) @ B.T
    if pose_cov is not None:
        dR = R @ _DR
        J = np.zeros((4, 3))
        J[:2, :2] = np.eye(2)
        J[:2, 2] = dR @ x_r[:2]
        J[2:, 2] = dR @ x_r[2:]
        P += J @ np.asarray(pose_cov, dtype=float) @ J.T
    return Estimate(stamp_ns, x, 0.5 * (P + P.T))


def to_robot(estimate: Estimate, pose: tuple[float, float, float]) -> np.ndarray:
    """The field-frame position of an estimate in the frame of a robot at `pose`."""
    tx, ty, theta = pose
    return rotation(-theta) @ (np.asarray(estimate.x[:2]) - (tx, ty))


def predict(estimate: Estimate, stamp_ns: int, accel_sigma: float) -> Estimate:
    """The estimate moved to `stamp_ns` by the near-constant-velocity model (white-noise
    acceleration `accel_sigma`, m/s^2); backwards too, with the same noise for |dt|."""
    dt = (stamp_ns - estimate.stamp_ns) * 1e-9
    if dt == 0.0:
        return estimate
    F = np.eye(4)
    F[0, 2] = F[1, 3] = dt
    a, b, c = dt**4 / 4, dt**3 / 2, dt**2  # G G' with G = [dt^2/2, dt]
    Q = np.array([[a, 0, b, 0], [0, a, 0, b], [b, 0, c, 0], [0, b, 0, c]]) * accel_sigma**2
    P = F @ estimate.P @ F.T + Q
    return Estimate(stamp_ns, F @ estimate.x, 0.5 * (P + P.T))


def covariance_intersection(estimates: Sequence[Estimate], criterion: Criterion = "trace") -> Fused:
    """The covariance intersection of `estimates` (all at one time, all checked with
    `estimate_fault`), weights minimising trace(P) or det(P)."""
    if not estimates:
        raise ValueError("covariance intersection of no estimates")
    if criterion not in ("trace", "det"):
        raise ValueError(f"criterion must be 'trace' or 'det', not {criterion!r}")
    infos = [np.linalg.inv(e.P) for e in estimates]
    n = len(estimates)
    if n == 1:
        return Fused(estimates[0].x.copy(), estimates[0].P.copy(), np.ones(1))

    def fused_info(w: np.ndarray) -> np.ndarray:
        return sum(wi * Ii for wi, Ii in zip(w, infos, strict=True))

    def cost(w: np.ndarray) -> float:
        info = fused_info(w)
        if criterion == "det":
            sign, logdet = np.linalg.slogdet(info)
            return -logdet if sign > 0 else math.inf  # det(P) = 1 / det(P^-1), as a log
        return float(np.trace(np.linalg.inv(info)))

    if n == 2:
        best = minimize_scalar(
            lambda w0: cost(np.array([w0, 1.0 - w0])), bounds=(0.0, 1.0), method="bounded"
        )
        w = np.array([best.x, 1.0 - best.x])
    else:
        best = minimize(
            cost,
            np.full(n, 1.0 / n),
            method="SLSQP",
            bounds=[(0.0, 1.0)] * n,
            constraints=({"type": "eq", "fun": lambda w: float(np.sum(w)) - 1.0},),
        )
        w = np.clip(best.x, 0.0, None)
        w /= w.sum()
    # The ends of the simplex (one estimate alone) are candidates too: the bounded searches
    # stop a little inside.
    candidates = [w, *np.eye(n)]
    w = min(candidates, key=cost)
    P = np.linalg.inv(fused_info(w))
    P = 0.5 * (P + P.T)
    x = P @ sum(wi * Ii @ e.x for wi, Ii, e in zip(w, infos, estimates, strict=True))
    return Fused(x, P, w)

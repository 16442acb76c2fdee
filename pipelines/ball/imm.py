"""Motion-model switching for the ball tracker: an IMM over two models (paper 1's future work).

Both models are the CV tracker's filter (pipelines.ball.tracker): state x = [px, py, vx, vy], the
ball in the robot frame, predicted from the odometry increment (d, dtheta) as in DESIGN.md,

    p' = R(-dtheta) (p + v dt - d),    v' = R(-dtheta) v,

i.e. F = Phi(dtheta, dt), B = Gamma(dtheta), u = d, and Q = the ball's white-noise acceleration
plus the odometry's own error. They differ only in that acceleration:

- "cv": near-constant velocity, sigma_a = `accel_sigma` (the paper's Q): a ball rolling on;
- "manoeuvre": the same model with a high sigma_a = `imm.manoeuvre_accel_sigma`: a kick or a
  stop.

Why high process noise and not constant acceleration: a kick or a stop changes the velocity by
metres per second within a frame or two, an impulse, which no constant acceleration describes
(a CA model follows a smooth speed-up, and a ball's only sustained acceleration, rolling
friction, is ~0.3 m/s^2, well inside the CV model's noise); it would also need a 6-state vector
in both models, since filterpy mixes states of one dimension.

Mode switching is a continuous-time Markov chain, rate 1/`cv_mean_stay_s` out of "cv" and
1/`manoeuvre_mean_stay_s` out of "manoeuvre", so the switching probability follows each
prediction's dt (odometry every 30 ms and camera frames in between: the steps are irregular):

    M(dt) = [[1 - a, a], [b, 1 - b]],  a = l_c / l (1 - exp(-l dt)),  b = l_m / l (1 - exp(-l dt))

with l_c, l_m the two rates and l = l_c + l_m. M[i, j] = P(model j after the step | model i
before): rows sum to 1, as filterpy's code reads it (cbar = mu @ M; its docstring has i and j
the other way round).

Each prediction is one IMM cycle (Bar-Shalom, Li, Kirubarajan 2001, section 11.6.6), done by
filterpy's IMMEstimator.predict:

    cbar_j = sum_i mu_i M_ij                        predicted mode probability
    w_ij   = M_ij mu_i / cbar_j                     mixing: P(was model i | is model j)
    x0_j   = sum_i w_ij x_i                         each model restarts from the mixture
    P0_j   = sum_i w_ij (P_i + (x_i - x0_j)(x_i - x0_j)')
    model j predicts from (x0_j, P0_j)

and each measurement, by IMMEstimator.update:

    mu_j ∝ cbar_j N(y_j; 0, S_j)                    each model's likelihood of the measurement
    x = sum_j mu_j x_j,  P = sum_j mu_j (P_j + (x_j - x)(x_j - x)')

A prediction with no measurement after it ends with mu = cbar; filterpy's predict leaves mu at
the last posterior and reuses that posterior's mixing weights, so `_OdometryImm` brings both up
to date: several predictions between two measurements are each a full cycle.

The innovation and NIS reported are the IMM's: y = z - H x-bar, S = H P-bar H' + R over the
mixture prior. The gate rejects a measurement only when every model rejects it (its own NIS over
`gate_nis`): a kick fails the quiet model's gate, and the manoeuvre model is there to take it.
"""

from __future__ import annotations

import math

import numpy as np
from filterpy.kalman import IMMEstimator, KalmanFilter
from tracklens.pipelines.ball.result import IMM_MODELS, Innovation, TrackEstimate
from tracklens.pipelines.ball.tracker import (
    H,
    TrackerConfig,
    extrapolate,
    inverse_2x2,
    odometry_input,
    odometry_noise,
    pose_delta,
    transition,
    white_noise_acceleration,
)
from tracklens.pipelines.odometry import OdometryReading


def markov_matrix(dt: float, cv_mean_stay_s: float, manoeuvre_mean_stay_s: float) -> np.ndarray:
    """M(dt) of the two-model chain: M[i, j] = P(model j at t + dt | model i at t)."""
    leave_cv, leave_manoeuvre = 1.0 / cv_mean_stay_s, 1.0 / manoeuvre_mean_stay_s
    rate = leave_cv + leave_manoeuvre
    switched = 1.0 - math.exp(-rate * dt)
    a, b = leave_cv / rate * switched, leave_manoeuvre / rate * switched
    return np.array([[1.0 - a, a], [b, 1.0 - b]])


def stationary_probabilities(cv_mean_stay_s: float, manoeuvre_mean_stay_s: float) -> np.ndarray:
    """The chain's long-run share of time in each model: where a new track starts."""
    total = cv_mean_stay_s + manoeuvre_mean_stay_s
    return np.array([cv_mean_stay_s / total, manoeuvre_mean_stay_s / total])


class _PlanarKalmanFilter(KalmanFilter):
    """filterpy's KalmanFilter with the measurement's log-likelihood written out for a 2-D
    measurement (the IMM's mode weights): scipy's general multivariate normal costs 10x more."""

    _log_likelihood: float | None  # filterpy's cache, None until asked for after an update

    @property
    def log_likelihood(self) -> float:
        if self._log_likelihood is None:
            y = self.y[:, 0]
            S = self.S
            det = S[0, 0] * S[1, 1] - S[0, 1] * S[1, 0]
            self._log_likelihood = float(
                -0.5 * (y @ self.SI @ y) - math.log(math.tau * math.sqrt(det))
            )
        return self._log_likelihood


class _OdometryImm(IMMEstimator):
    """filterpy's IMMEstimator with a Markov matrix per prediction (its dt), and the predicted
    mode probabilities (cbar) kept after a prediction, as a cycle without a measurement ends."""

    def predict_step(self, M: np.ndarray, u: np.ndarray) -> None:
        """One IMM cycle up to the prior; each filter's F, B, Q are set for this step."""
        self.M = M
        self._compute_mixing_probabilities()  # cbar and w from the current mu and this step's M
        self.predict(u)  # mix, then each model predicts
        self.mu = self.cbar.copy()  # no measurement (yet): mu is the predicted probability
        self._compute_state_estimate()  # the prior mixture, weighted by it
        self.x_prior, self.P_prior = self.x.copy(), self.P.copy()


class ImmTracker:
    """One ball track with motion-model switching; the same interface as BallTracker, plus
    `mode_probabilities`. The "cv" model is BallTracker's filter (`config.accel_sigma`), the
    manoeuvre model and the switching come from `config.imm`."""

    def __init__(self, config: TrackerConfig) -> None:
        self.config = config
        self._accel_sigmas = (config.accel_sigma, config.imm.manoeuvre_accel_sigma)
        self._imm: _OdometryImm | None = None
        self._last_odometry: OdometryReading | None = None
        self.pose: OdometryReading | None = None
        self.stamp_ns: int | None = None

    @property
    def active(self) -> bool:
        return self._imm is not None

    def estimate(self) -> TrackEstimate | None:
        if self._imm is None or self.stamp_ns is None:
            return None
        return TrackEstimate(self.stamp_ns, self._imm.x[:, 0].copy(), self._imm.P.copy())

    def mode_probabilities(self) -> dict[str, float] | None:
        """P(model) after the last prediction or update, by model name (IMM_MODELS)."""
        if self._imm is None:
            return None
        return {name: float(p) for name, p in zip(IMM_MODELS, self._imm.mu, strict=True)}

    def start(self, stamp_ns: int, z: np.ndarray, R: np.ndarray) -> None:
        """A new track at z, velocity unknown (zero, wide), models at their long-run shares."""
        filters = []
        for _ in IMM_MODELS:
            kf = _PlanarKalmanFilter(dim_x=4, dim_z=2, dim_u=2)
            kf.x = np.array([[z[0]], [z[1]], [0.0], [0.0]])
            kf.P = np.zeros((4, 4))
            kf.P[:2, :2] = R
            kf.P[2:, 2:] = np.eye(2) * self.config.initial_velocity_sigma**2
            kf.H = H
            kf.R = np.asarray(R, dtype=float)
            kf.inv = inverse_2x2  # S is 2x2
            filters.append(kf)
        imm = self.config.imm
        mu = stationary_probabilities(imm.cv_mean_stay_s, imm.manoeuvre_mean_stay_s)
        self._imm = _OdometryImm(filters, mu, markov_matrix(0.0, *self._stays()))
        self.stamp_ns = stamp_ns
        self.pose = self._pose_at(stamp_ns)

    def drop(self) -> None:
        self._imm = None

    def on_odometry(self, reading: OdometryReading) -> None:
        """Prediction, whenever new odometry arrives."""
        self._last_odometry = reading
        if self._imm is not None and self.stamp_ns is not None and reading.stamp_ns > self.stamp_ns:
            self._predict(reading)

    def predict_to(self, stamp_ns: int) -> None:
        """Bring the filter to a camera frame's stamp, the robot moving on at its last twist.

        A frame older than the filter (it arrived late) is applied at the filter's time.
        """
        if self._imm is not None and self.stamp_ns is not None and stamp_ns > self.stamp_ns:
            self._predict(self._pose_at(stamp_ns))

    def update(self, z: np.ndarray, R: np.ndarray) -> tuple[Innovation, bool]:
        """The IMM update, unless every model's NIS gate rejects z. Returns (innovation, used)."""
        imm = self._imm
        assert imm is not None, "update() needs a started track"
        z = np.asarray(z, dtype=float).reshape(2)
        y = z - (H @ imm.x)[:, 0]
        S = H @ imm.P @ H.T + R
        innovation = Innovation(y, S, float(y @ inverse_2x2(S) @ y))
        if not min(self._model_nis(kf, z, R) for kf in imm.filters) <= self.config.gate_nis:
            return innovation, False
        for kf in imm.filters:
            kf.R = R
        imm.update(z.reshape(2, 1))
        return innovation, True

    def predicted_position(self) -> np.ndarray | None:
        return None if self._imm is None else self._imm.x[:2, 0].copy()

    @staticmethod
    def _model_nis(kf: KalmanFilter, z: np.ndarray, R: np.ndarray) -> float:
        y = z - (H @ kf.x)[:, 0]
        return float(y @ inverse_2x2(H @ kf.P @ H.T + R) @ y)

    def _stays(self) -> tuple[float, float]:
        return self.config.imm.cv_mean_stay_s, self.config.imm.manoeuvre_mean_stay_s

    def _pose_at(self, stamp_ns: int) -> OdometryReading:
        if self._last_odometry is None:
            # No odometry (a plain video): the camera is taken to stand still.
            return OdometryReading(stamp_ns, 0.0, 0.0, 0.0)
        return extrapolate(self._last_odometry, stamp_ns)

    def _predict(self, new_pose: OdometryReading) -> None:
        imm, old_pose = self._imm, self.pose
        assert imm is not None and old_pose is not None and self.stamp_ns is not None
        dt = (new_pose.stamp_ns - self.stamp_ns) * 1e-9
        d, dtheta = pose_delta(old_pose, new_pose)
        phi, gamma = transition(dtheta, dt), odometry_input(dtheta)
        # Q = sigma_a^2 W + O (tracker.process_noise), the odometry's O linearised at the IMM's
        # estimate, not at each model's mixed state: they differ little.
        unit = white_noise_acceleration(dt)
        odometry = odometry_noise(self.config, imm.x[:, 0], d, dtheta, dt)
        for kf, accel_sigma in zip(imm.filters, self._accel_sigmas, strict=True):
            kf.F, kf.B = phi, gamma
            kf.Q = accel_sigma**2 * unit + odometry
        imm.predict_step(markov_matrix(dt, *self._stays()), d.reshape(2, 1))
        self.pose, self.stamp_ns = new_pose, new_pose.stamp_ns

"""The EKF of one robot: filterpy's ExtendedKalmanFilter with our process and measurement models.

filterpy's ``ExtendedKalmanFilter`` holds x and P and predicts the covariance (P = F P F^T + Q).
What we add, and why:
* the nonlinear state prediction (``process_model.propagate``; filterpy's predict_x is linear) and
  the white-jerk process noise, substepped so that no step exceeds ``max_step_s``;
* gating on the Mahalanobis distance d = sqrt(y^T S^-1 y) of the innovation BEFORE the update
  (filterpy's ``mahalanobis`` property is computed after it, from the posterior). The update
  itself is filterpy's Joseph-form update written out so that it reuses the gate's S^-1
  (a unit test holds it equal to ``ExtendedKalmanFilter.update``);
* the yaw kept in (-pi, pi] and yaw residuals wrapped;
* the covariance kept symmetric positive definite: filterpy updates in Joseph form, we symmetrise
  after every step, and :meth:`PlanarEkf.ensure_positive_definite` (called at every published
  boundary) floors the eigenvalues if a Cholesky factorisation fails (counted);
* nothing non-finite ever replaces the state: such a step is undone and reported.

Times are integer nanoseconds (lockstep: bit-reproducible), state and covariance as in
``process_model``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from filterpy.kalman import ExtendedKalmanFilter
from scipy.linalg.lapack import dpotrf

from roboat_estimation.measurement_models import MODELS
from roboat_estimation.measurements import Block
from roboat_estimation.process_model import DIM, PSI, process_noise, propagate, wrap

EIGEN_FLOOR = 1e-12  # [state units^2] smallest variance a repaired covariance keeps

FUSED = "fused"
GATED = "gated"
NUMERICAL = "numerical"


@dataclass(frozen=True)
class UpdateResult:
    outcome: str  # FUSED | GATED | NUMERICAL
    mahalanobis: float  # of the innovation, before the update


@dataclass(frozen=True)
class EkfSnapshot:
    t_ns: int
    x: np.ndarray
    P: np.ndarray


class _Ekf(ExtendedKalmanFilter):
    """filterpy's EKF with a nonlinear state prediction (filterpy calls predict_x, then F P F^T + Q)."""

    next_x: np.ndarray

    def predict_x(self, u: object = 0) -> None:
        self.x = self.next_x


class PlanarEkf:
    def __init__(self, jerk_psd_linear: float, jerk_psd_yaw: float, max_step_s: float = 0.05) -> None:
        self.q_linear = jerk_psd_linear
        self.q_yaw = jerk_psd_yaw
        self.max_step_ns = int(round(max_step_s * 1e9))
        self._kf = _Ekf(dim_x=DIM, dim_z=3)
        self._eye = np.eye(DIM)
        self.t_ns: int | None = None
        self.covariance_repairs = 0

    @property
    def initialised(self) -> bool:
        return self.t_ns is not None

    @property
    def x(self) -> np.ndarray:
        return self._kf.x[:, 0].copy()

    @property
    def P(self) -> np.ndarray:
        return self._kf.P.copy()

    def initialise(self, t_ns: int, x0: np.ndarray, P0: np.ndarray) -> None:
        x0 = np.asarray(x0, dtype=float).copy()
        x0[PSI] = wrap(float(x0[PSI]))
        self._kf.x = x0.reshape(DIM, 1)
        self._kf.P = np.asarray(P0, dtype=float).copy()
        self.t_ns = int(t_ns)
        self.ensure_positive_definite()

    def reset(self) -> None:
        self.t_ns = None

    def snapshot(self) -> EkfSnapshot | None:
        if self.t_ns is None:
            return None
        return EkfSnapshot(self.t_ns, self._kf.x.copy(), self._kf.P.copy())

    def restore(self, snap: EkfSnapshot | None) -> None:
        if snap is None:
            self.t_ns = None
            return
        self.t_ns = snap.t_ns
        self._kf.x = snap.x.copy()
        self._kf.P = snap.P.copy()

    def predict_to(self, t_ns: int) -> bool:
        """Propagate to ``t_ns`` (no-op if not later). False if the result was not finite (undone)."""
        if self.t_ns is None or t_ns <= self.t_ns:
            return True
        kf = self._kf
        x_before, P_before, t_before = kf.x, kf.P, self.t_ns  # filterpy rebinds, never mutates, them
        while self.t_ns < t_ns:
            step_ns = min(self.max_step_ns, t_ns - self.t_ns)
            dt = step_ns * 1e-9
            s = kf.x[:, 0]
            nxt, F = propagate(s, dt)
            kf.next_x = nxt.reshape(DIM, 1)
            kf.F = F
            kf.Q = process_noise(s, dt, self.q_linear, self.q_yaw)
            kf.predict()
            self.t_ns += step_ns
        kf.P = 0.5 * (kf.P + kf.P.T)
        if not _finite(kf.x, kf.P):
            kf.x, kf.P, self.t_ns = x_before, P_before, t_before
            return False
        return True

    def update(self, block: Block, gate: float) -> UpdateResult:
        """Fuse one 3-dimensional block at the filter's current time, unless its innovation's
        Mahalanobis distance exceeds ``gate`` (0 = no gate)."""
        h, jacobian, residual = MODELS[block.kind]
        kf = self._kf
        s = kf.x[:, 0]
        hx = h(s)
        H = jacobian(s)
        y = residual(block.z, hx)
        PHt = kf.P @ H.T
        inverse = _inverse3(H @ PHt + block.cov)
        if inverse is None:
            return UpdateResult(NUMERICAL, float("inf"))
        S_inv, rows = inverse
        d2 = _quadratic3(y.tolist(), rows)
        if math.isnan(d2):
            return UpdateResult(NUMERICAL, float("inf"))
        distance = math.sqrt(max(d2, 0.0))  # an overflow (inf) is an innovation beyond any gate
        if gate > 0.0 and distance > gate:
            return UpdateResult(GATED, distance)
        if not math.isfinite(distance):
            return UpdateResult(NUMERICAL, distance)
        x_before, P_before = kf.x, kf.P
        # Joseph form, as filterpy's update, reusing S^-1 of the gate (filterpy's would form and
        # invert S again: 60 of the ~120 us an update cost).
        K = PHt @ S_inv
        kf.x = kf.x + K @ y.reshape(3, 1)
        I_KH = self._eye - K @ H
        kf.P = I_KH @ kf.P @ I_KH.T + K @ block.cov @ K.T
        kf.x[PSI, 0] = wrap(float(kf.x[PSI, 0]))
        kf.P = 0.5 * (kf.P + kf.P.T)
        if not _finite(kf.x, kf.P):
            kf.x, kf.P = x_before, P_before
            return UpdateResult(NUMERICAL, distance)
        return UpdateResult(FUSED, distance)

    def ensure_positive_definite(self) -> None:
        """Keep P symmetric positive definite: floor its eigenvalues if Cholesky fails (counted).
        LAPACK's dpotrf directly: numpy's cholesky wraps the same call in checks that cost
        twice the factorisation at this size."""
        P = 0.5 * (self._kf.P + self._kf.P.T)
        _factor, info = dpotrf(P, lower=1, clean=0)
        if info != 0:
            self.covariance_repairs += 1
            values, vectors = np.linalg.eigh(P)
            P = (vectors * np.maximum(values, EIGEN_FLOOR)) @ vectors.T
        self._kf.P = P


def _finite(x: np.ndarray, P: np.ndarray) -> bool:
    # A sum is non-finite if any term is (inf - inf = nan): one reduction instead of two masks.
    return math.isfinite(float(x.sum()) + float(P.sum()))


def _inverse3(S: np.ndarray) -> tuple[np.ndarray, list[list[float]]] | None:
    """Inverse of a 3x3 matrix by cofactors (scalar math: 5x faster than numpy's at this size),
    as an array and as rows of floats; None if it is singular or not finite."""
    (a, b, c), (d, e, f), (g, h, i) = S.tolist()
    co_a, co_b, co_c = e * i - f * h, f * g - d * i, d * h - e * g
    det = a * co_a + b * co_b + c * co_c
    if not math.isfinite(det) or abs(det) < 1e-300:
        return None
    rows = [
        [co_a / det, (c * h - b * i) / det, (b * f - c * e) / det],
        [co_b / det, (a * i - c * g) / det, (c * d - a * f) / det],
        [co_c / det, (b * g - a * h) / det, (a * e - b * d) / det],
    ]
    return np.array(rows), rows


def _quadratic3(y: list[float], rows: list[list[float]]) -> float:
    """y^T A y for a 3-vector and 3x3 rows, in floats (an overflow gives inf, never a warning)."""
    total = 0.0
    for y_i, row in zip(y, rows):
        total += y_i * (row[0] * y[0] + row[1] * y[1] + row[2] * y[2])
    return total

"""The EKF of one robot: filterpy's ExtendedKalmanFilter with our process and measurement models.

What we add to filterpy, and why:
* the nonlinear prediction (``process_model.propagate``; filterpy's predict is linear in x) and the
  white-jerk process noise, substepped so that no step exceeds ``max_step_s``;
* gating on the Mahalanobis distance d = sqrt(y^T S^-1 y) of the innovation BEFORE the update
  (filterpy's ``mahalanobis`` property is computed after it, from the posterior);
* the yaw kept in (-pi, pi] and yaw residuals wrapped;
* the covariance kept symmetric positive definite: filterpy updates in Joseph form, we symmetrise
  after every step and, if a Cholesky factorisation fails, floor its eigenvalues (counted);
* nothing non-finite ever replaces the state: such a step is undone and reported.

Times are integer nanoseconds (lockstep: bit-reproducible), state and covariance as in
``process_model``.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from filterpy.kalman import ExtendedKalmanFilter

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
        self._kf.P = self._repaired(np.asarray(P0, dtype=float))
        self.t_ns = int(t_ns)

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
        x_before, P_before, t_before = kf.x.copy(), kf.P.copy(), self.t_ns
        while self.t_ns < t_ns:
            step_ns = min(self.max_step_ns, t_ns - self.t_ns)
            dt = step_ns * 1e-9
            s = kf.x[:, 0]
            nxt, F = propagate(s, dt)
            kf.next_x = nxt.reshape(DIM, 1)
            kf.F = F
            kf.Q = process_noise(s, dt, self.q_linear, self.q_yaw)
            kf.predict()
            kf.P = self._repaired(kf.P)
            self.t_ns += step_ns
        if not (np.all(np.isfinite(kf.x)) and np.all(np.isfinite(kf.P))):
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
        S = H @ kf.P @ H.T + block.cov
        try:
            d2 = float(y @ np.linalg.solve(S, y))
        except np.linalg.LinAlgError:
            return UpdateResult(NUMERICAL, float("inf"))
        distance = float(np.sqrt(max(d2, 0.0)))
        if not np.isfinite(distance):
            return UpdateResult(NUMERICAL, float("inf"))
        if gate > 0.0 and distance > gate:
            return UpdateResult(GATED, distance)
        x_before, P_before = kf.x.copy(), kf.P.copy()
        y_col = y.reshape(3, 1)
        kf.update(
            block.z.reshape(3, 1), HJacobian=lambda _x: H, Hx=lambda _x: hx.reshape(3, 1), R=block.cov,
            residual=lambda _z, _hx: y_col,
        )
        kf.x[PSI, 0] = wrap(float(kf.x[PSI, 0]))
        kf.P = self._repaired(kf.P)
        if not (np.all(np.isfinite(kf.x)) and np.all(np.isfinite(kf.P))):
            kf.x, kf.P = x_before, P_before
            return UpdateResult(NUMERICAL, distance)
        return UpdateResult(FUSED, distance)

    def _repaired(self, P: np.ndarray) -> np.ndarray:
        P = 0.5 * (P + P.T)
        try:
            np.linalg.cholesky(P)
            return P
        except np.linalg.LinAlgError:
            if not np.all(np.isfinite(P)):
                return P  # the caller undoes a non-finite step
            self.covariance_repairs += 1
            values, vectors = np.linalg.eigh(P)
            return (vectors * np.maximum(values, EIGEN_FLOOR)) @ vectors.T

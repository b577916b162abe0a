"""Time-parameterised reference trajectories of the structure's centre of mass.

A trajectory is built from segments, then sampled densely (``dt``) into arrays of
t, eta = [x, y, psi] (world), nu = [u, v, r] (body) and nu_dot; :meth:`Trajectory.sample`
interpolates linearly and holds the last pose (at rest) after the end. Velocities are the exact
derivatives of the poses, so a reference is always dynamically consistent.

Segments:
* ``move(dx, dy, dpsi, duration)`` - rest-to-rest translation by (dx, dy) in the world frame with a
  simultaneous heading change dpsi, on a quintic (minimum-jerk) profile. dx = dy = 0 is a rotation
  in place; a move with a heading different from its direction is a holonomic side step.
* ``path(pieces, speed, ramp_s)`` - travel along lines and arcs with the heading on the tangent
  (plus a fixed offset), at ``speed`` with smooth speed ramps at both ends: a canal run.
* ``hold(duration)``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Callable, Sequence

import numpy as np

from roboat_model.errors import ConfigError


def quintic(s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Minimum-jerk profile on [0, 1] and its derivative."""
    s = np.clip(s, 0.0, 1.0)
    return 10 * s**3 - 15 * s**4 + 6 * s**5, 30 * s**2 - 60 * s**3 + 30 * s**4


def _soft_step(x: np.ndarray, width: float) -> np.ndarray:
    """0 -> 1 across [-width/2, width/2] on a quintic (a hard step for width 0)."""
    if width <= 0:
        return (x >= 0).astype(float)
    return quintic(x / width + 0.5)[0]


def _cumtrapz(y: np.ndarray, x: np.ndarray) -> np.ndarray:
    out = np.zeros_like(y)
    out[1:] = np.cumsum(0.5 * (y[1:] + y[:-1]) * np.diff(x))
    return out


@dataclass(frozen=True)
class TrajectoryPoint:
    t: float
    eta: np.ndarray
    nu: np.ndarray
    nu_dot: np.ndarray


class Trajectory:
    def __init__(self, t: np.ndarray, eta: np.ndarray, nu: np.ndarray, nu_dot: np.ndarray | None = None) -> None:
        t = np.asarray(t, dtype=float)
        eta = np.asarray(eta, dtype=float)
        nu = np.asarray(nu, dtype=float)
        if t.ndim != 1 or t.size < 2 or eta.shape != (t.size, 3) or nu.shape != (t.size, 3):
            raise ConfigError("trajectory", "needs t (n), eta (n x 3), nu (n x 3) with n >= 2")
        if not (np.all(np.isfinite(t)) and np.all(np.isfinite(eta)) and np.all(np.isfinite(nu))):
            raise ConfigError("trajectory", "holds non-finite values")
        if np.any(np.diff(t) <= 0):
            raise ConfigError("trajectory.t", "times must increase strictly")
        self.t = t
        self.eta = eta.copy()
        self.eta[:, 2] = np.unwrap(eta[:, 2])  # interpolate headings without a 2 pi jump
        self.nu = nu
        self.nu_dot = nu_dot if nu_dot is not None else np.gradient(nu, t, axis=0)

    @property
    def duration_s(self) -> float:
        return float(self.t[-1] - self.t[0])

    def sample(self, t: float) -> TrajectoryPoint:
        if t >= self.t[-1]:
            return TrajectoryPoint(t, self.eta[-1].copy(), np.zeros(3), np.zeros(3))
        t_c = max(t, self.t[0])
        eta = np.array([np.interp(t_c, self.t, self.eta[:, k]) for k in range(3)])
        nu = np.array([np.interp(t_c, self.t, self.nu[:, k]) for k in range(3)])
        nu_dot = np.array([np.interp(t_c, self.t, self.nu_dot[:, k]) for k in range(3)])
        return TrajectoryPoint(t, eta, nu, nu_dot)

    def sample_many(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Vectorised :meth:`sample`: (eta, nu, nu_dot), each len(times) x 3."""
        times = np.asarray(times, dtype=float)
        after = times >= self.t[-1]
        tc = np.clip(times, self.t[0], self.t[-1])
        eta = np.stack([np.interp(tc, self.t, self.eta[:, k]) for k in range(3)], axis=1)
        nu = np.stack([np.interp(tc, self.t, self.nu[:, k]) for k in range(3)], axis=1)
        nu_dot = np.stack([np.interp(tc, self.t, self.nu_dot[:, k]) for k in range(3)], axis=1)
        nu[after] = 0.0
        nu_dot[after] = 0.0
        return eta, nu, nu_dot

    def resampled(self, dt: float) -> "Trajectory":
        times = np.arange(self.t[0], self.t[-1] + 0.5 * dt, dt)
        eta, nu, nu_dot = self.sample_many(times)
        eta[-1], nu[-1], nu_dot[-1] = self.eta[-1], self.nu[-1], self.nu_dot[-1]
        return Trajectory(times, eta, nu, nu_dot)


class TrajectoryBuilder:
    """Chains segments from a start pose; :meth:`build` samples them every ``dt``."""

    def __init__(self, start_eta: Sequence[float] = (0.0, 0.0, 0.0), dt: float = 0.01) -> None:
        self.dt = dt
        self._segments: list[tuple[float, Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]]] = []
        self._end = np.asarray(start_eta, dtype=float)

    @property
    def end_pose(self) -> np.ndarray:
        return self._end.copy()

    def hold(self, duration: float) -> "TrajectoryBuilder":
        return self.move(0.0, 0.0, 0.0, duration)

    def move(self, dx: float, dy: float, dpsi: float, duration: float) -> "TrajectoryBuilder":
        if duration <= 0:
            raise ConfigError("trajectory.move.duration", f"must be > 0, got {duration}")
        start = self._end.copy()
        delta = np.array([dx, dy, dpsi], dtype=float)

        def world(tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            s, ds = quintic(tau / duration)
            return start + np.outer(s, delta), np.outer(ds / duration, delta)

        self._segments.append((duration, world))
        self._end = start + delta
        return self

    def path(
        self, pieces: Sequence[tuple[str, float, float]], speed: float, ramp_s: float, heading_offset: float = 0.0,
        blend_m: float = 1.0,
    ) -> "TrajectoryBuilder":
        """Travel along ``pieces`` (``("line", length, 0)`` or ``("arc", radius, angle)``, an arc
        turning left for angle > 0) starting along the current heading minus ``heading_offset``,
        with the heading on the tangent plus ``heading_offset``. The curvature changes smoothly
        over ``blend_m`` at every junction (a clothoid-like transition: a step in curvature would
        be a step in yaw rate, an impulse of torque). Speed ramps smoothly from 0 to ``speed``
        over ``ramp_s`` and back at the end."""
        if speed <= 0 or ramp_s <= 0 or blend_m < 0:
            raise ConfigError("trajectory.path", "speed and ramp_s must be > 0, blend_m >= 0")
        lengths, curvatures = [], []
        for kind, a, b in pieces:
            if kind == "line" and a > 0:
                lengths.append(float(a))
                curvatures.append(0.0)
            elif kind == "arc" and a > 0 and b != 0:
                lengths.append(float(a * abs(b)))
                curvatures.append(math.copysign(1.0 / a, b))
            else:
                raise ConfigError("trajectory.path", f"bad piece {(kind, a, b)}")
        total = float(sum(lengths))
        ramp_len = speed * ramp_s / 2.0  # distance covered by a quintic ramp 0 -> speed over ramp_s
        if 2 * ramp_len > total:
            raise ConfigError("trajectory.path", f"path of {total:.2f} m is shorter than its two ramps")
        cruise_s = (total - 2 * ramp_len) / speed
        duration = 2 * ramp_s + cruise_s
        start = self._end.copy()
        # Geometry by integrating a smoothed curvature profile over arc length (1 mm steps).
        s_grid = np.linspace(0.0, total, max(2, int(total / 1e-3) + 1))
        kappa = np.zeros_like(s_grid)
        edges = np.concatenate([[0.0], np.cumsum(lengths)])
        for k, c in enumerate(curvatures):
            kappa += c * (_soft_step(s_grid - edges[k], blend_m) - _soft_step(s_grid - edges[k + 1], blend_m))
        theta = start[2] - heading_offset + _cumtrapz(kappa, s_grid)
        xy = start[:2] + np.column_stack([_cumtrapz(np.cos(theta), s_grid), _cumtrapz(np.sin(theta), s_grid)])

        def distance(tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            s_up, _ = quintic(tau / ramp_s)
            up_int = ramp_s * (2.5 * (tau / ramp_s) ** 4 - 3 * (tau / ramp_s) ** 5 + (tau / ramp_s) ** 6)
            spd = np.where(tau < ramp_s, speed * s_up, speed)
            dist = np.where(tau < ramp_s, speed * up_int, ramp_len + speed * (tau - ramp_s))
            t_down = tau - (ramp_s + cruise_s)
            down = t_down > 0
            s_dn, _ = quintic(t_down / ramp_s)
            dn_int = ramp_s * (2.5 * (t_down / ramp_s) ** 4 - 3 * (t_down / ramp_s) ** 5 + (t_down / ramp_s) ** 6)
            spd = np.where(down, speed * (1 - s_dn), spd)
            dist = np.where(down, ramp_len + speed * cruise_s + speed * t_down - speed * dn_int, dist)
            return np.clip(dist, 0.0, total), spd

        def world(tau: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
            dist, spd = distance(tau)
            ang = np.interp(dist, s_grid, theta)
            k = np.interp(dist, s_grid, kappa)
            pose = np.column_stack([np.interp(dist, s_grid, xy[:, 0]), np.interp(dist, s_grid, xy[:, 1]),
                                    ang + heading_offset])
            vel = np.column_stack([spd * np.cos(ang), spd * np.sin(ang), spd * k])
            return pose, vel

        self._segments.append((duration, world))
        end_pose, _ = world(np.array([duration]))
        self._end = end_pose[0]
        return self

    def build(self) -> Trajectory:
        if not self._segments:
            raise ConfigError("trajectory", "has no segments")
        ts, poses, vels = [], [], []
        t0 = 0.0
        for duration, world in self._segments:
            n = max(2, int(round(duration / self.dt)) + 1)
            tau = np.linspace(0.0, duration, n)
            pose, vel = world(tau)
            if ts:  # drop the duplicate junction sample
                tau, pose, vel = tau[1:], pose[1:], vel[1:]
            ts.append(t0 + tau)
            poses.append(pose)
            vels.append(vel)
            t0 += duration
        t = np.concatenate(ts)
        eta = np.concatenate(poses)
        world_vel = np.concatenate(vels)
        c, s = np.cos(eta[:, 2]), np.sin(eta[:, 2])
        nu = np.column_stack([
            c * world_vel[:, 0] + s * world_vel[:, 1],
            -s * world_vel[:, 0] + c * world_vel[:, 1],
            world_vel[:, 2],
        ])
        return Trajectory(t, eta, nu)

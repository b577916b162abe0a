"""Thrust allocation: a module's wrench tau = [X, Y, N] -> thruster forces f (eq. AppliedForceMaxtrix).

B is 3 x 4, so every reachable wrench has a line of exact solutions f0 + s n (f0 = B^+ tau, the
minimum-norm one; n spans B's null space). Within the thruster box |f_k| <= f_max each component
bounds s to an interval; if the intervals meet, the allocation is exact and we take the feasible s
closest to 0, which is the minimum-norm exact solution within the limits.

Beyond the limits the wrench is outside the zonotope Z = B [-f_max, f_max]^4. Its facets come in
pairs of generators (columns b_i, b_j): with c = b_i x b_j, Z = {tau : |c . tau| <= f_max sum_k |c . b_k|}.
That gives closed-form strategies, chosen by ``priority``:

* ``scale`` (default): keep the wrench's direction and scale it down to Z's boundary - the plant
  moves the way the controller asked, only slower; the consensus law sees a consistent wrench.
* ``torque``: achieve the yaw torque first (clipped to what is reachable with zero force), then
  the largest multiple of the force that still fits - heading control survives saturation.
* ``force``: the same with the roles swapped.

The module's limits follow: |F| up to 16.97 N (12 N along x and y together) and |N| up to
f_max (a + b) = 8.10 N m, the paper's figures.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from roboat_model.errors import ConfigError
from roboat_model.params import ModuleParams
from roboat_model.vessel import thrust_matrix

PRIORITIES = ("scale", "torque", "force")
_EPS = 1e-12


@dataclass(frozen=True)
class Allocation:
    thrusts_n: np.ndarray  # f1..f4 [N]
    wrench: np.ndarray  # B f, what the thrusters actually produce [N, N, N m]
    saturated: bool  # the requested wrench was out of reach


class ThrustAllocator:
    def __init__(self, params: ModuleParams, priority: str = "scale") -> None:
        if priority not in PRIORITIES:
            raise ConfigError("allocation_priority", f"must be one of {', '.join(PRIORITIES)}, got {priority!r}")
        self.priority = priority
        self.f_max = params.thrust_max_n
        self.B = thrust_matrix(params)
        self.B_pinv = np.linalg.pinv(self.B)
        null = np.linalg.svd(self.B)[2][-1]
        self.null = null / np.linalg.norm(null)
        normals, bounds = [], []
        cols = self.B.T
        for i in range(4):
            for j in range(i + 1, 4):
                c = np.cross(cols[i], cols[j])
                norm = np.linalg.norm(c)
                if norm < _EPS:
                    continue
                c = c / norm
                normals.append(c)
                bounds.append(self.f_max * float(np.sum(np.abs(cols @ c))))
        self._normals = np.array(normals)
        self._bounds = np.array(bounds)

    # -- reachability -------------------------------------------------------------------------
    def max_scale(self, wrench: np.ndarray) -> float:
        """Largest lambda with lambda * wrench reachable (inf for the zero wrench)."""
        proj = np.abs(self._normals @ np.asarray(wrench, dtype=float))
        with np.errstate(divide="ignore"):
            ratios = np.where(proj > _EPS, self._bounds / np.maximum(proj, _EPS), np.inf)
        return float(np.min(ratios))

    def max_force_n(self, direction_rad: float) -> float:
        """Largest force magnitude in a body direction with zero torque."""
        return self.max_scale(np.array([np.cos(direction_rad), np.sin(direction_rad), 0.0]))

    def max_torque_nm(self) -> float:
        return self.max_scale(np.array([0.0, 0.0, 1.0]))

    def is_reachable(self, wrench: np.ndarray) -> bool:
        return self.max_scale(wrench) >= 1.0 - 1e-9

    # -- allocation ---------------------------------------------------------------------------
    def exact(self, wrench: np.ndarray) -> np.ndarray | None:
        """Minimum-norm thrusts with B f = wrench within the limits, or None if out of reach."""
        f0 = self.B_pinv @ np.asarray(wrench, dtype=float)
        lo, hi = -np.inf, np.inf
        for fk, nk in zip(f0, self.null):
            if abs(nk) < _EPS:
                if abs(fk) > self.f_max * (1.0 + 1e-9):
                    return None
                continue
            a, b = (-self.f_max - fk) / nk, (self.f_max - fk) / nk
            lo, hi = max(lo, min(a, b)), min(hi, max(a, b))
        if lo > hi + 1e-9:
            return None
        s = min(max(0.0, lo), hi)
        return np.clip(f0 + s * self.null, -self.f_max, self.f_max)

    def allocate(self, wrench: np.ndarray) -> Allocation:
        wrench = np.asarray(wrench, dtype=float)
        if wrench.shape != (3,) or not np.all(np.isfinite(wrench)):
            raise ValueError(f"wrench must be 3 finite numbers, got {wrench!r}")
        f = self.exact(wrench)
        saturated = f is None
        if saturated:
            f = self.exact(self._reachable(wrench) * (1.0 - 1e-12))
            if f is None:  # only possible through rounding on a vertex
                f = np.clip(self.B_pinv @ self._reachable(wrench), -self.f_max, self.f_max)
        return Allocation(f, self.B @ f, saturated)

    def _reachable(self, wrench: np.ndarray) -> np.ndarray:
        if self.priority == "scale":
            return wrench * min(1.0, self.max_scale(wrench))
        first = np.array([0.0, 0.0, 1.0]) if self.priority == "torque" else np.array([1.0, 1.0, 0.0])
        kept = wrench * first
        kept = kept * min(1.0, self.max_scale(kept))
        rest = wrench - wrench * first
        return kept + rest * self._max_added(kept, rest)

    def _max_added(self, base: np.ndarray, extra: np.ndarray) -> float:
        """Largest mu in [0, 1] with base + mu * extra reachable (base itself is reachable)."""
        g = self._normals @ extra
        k = self._normals @ base
        mu = 1.0
        for gi, ki, hi in zip(g, k, self._bounds):
            if gi > _EPS:
                mu = min(mu, (hi - ki) / gi)
            elif gi < -_EPS:
                mu = min(mu, (hi + ki) / -gi)
        return max(0.0, mu)

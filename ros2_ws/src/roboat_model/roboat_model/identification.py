"""The team's identification manoeuvre: every robot applies the same known wrench for a few seconds,
and each one estimates, from its own motion alone, how far the structure's true dynamics are from
the model it believes (pure; the followers and the leader both run it).

Why a manoeuvre. A communication-free follower measures the structure's total wrench through its
model, S_i = alpha (d_L + sum_j d_j) with alpha = model / truth, and knows only its own wrench. In
steady motion any law it runs maps the same S to the same share whatever alpha is, so no law can
make its share independent of alpha (docs/design.md, "Followers robust to model error"): alpha
has to be measured, and that takes a wrench every robot knows. The manoeuvre is that wrench: from
the team's start instant, every robot, the leader included, applies w(t), so the structure's total
is N w(t), known to everyone, and

    S_i[k] = alpha (N w[k] + b),      per axis (surge, sway, yaw),

with b any constant unmodelled wrench (a current, wind). Per axis, a least-squares line through
(N w, S) gives alpha as its slope, b as its intercept. Surge and sway are excited by a doublet
each (+a for T, -a for 2 T, +a for T), which leaves the structure close to where it started and at
rest again, one axis after the other, after ``settle_s`` at rest for the estimators to settle.

Yaw is not excited: its scale is the translations' (their mean). The structure's yaw inertia and
damping are built from the same hulls' mass and drag as its translations, and yaw is the weak axis
to measure: on a large structure its inertia grows as N times its size squared while the robots'
own torques grow as N, and through the EKF's lagging yaw-acceleration estimate a yaw doublet gave
fits 45 % below the truth on parallel3 (docs/design.md).

Sampling. A measurement stamped t_k describes the wrench of the period just ended, so a sample is
used only once the wrench has been constant for ``skip_s`` (at least one period plus the
estimator's lag); the samples right after each switch are left out.

The result, per axis alpha_hat (the model over the truth), weighs the fit against what the robot
believed before (``combine``): the model as given, alpha = 1, known to within PRIOR_SD, and the
fit's slope with its standard error se (from the residuals), in inverse proportion to their
variances. A clean fit (se << PRIOR_SD) is taken as it is; a noisy one moves the model only part
of the way; an axis without enough samples, or with a slope outside [SCALE_MIN, SCALE_MAX],
keeps the model (``IdentifiedScale.ok`` False; yaw then too), which the robot's diagnostics
report.

Notation as in ``roboat_follower.consensus``: wrench [X, Y, N] in body axes [N, N, N m].
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

AXES = ("surge", "sway", "yaw")
EXCITED = (0, 1)  # the axes the manoeuvre pushes (surge, sway); yaw takes their scale
DOUBLET = (1.0, -1.0, -1.0, 1.0)  # signs of the four segments of length T
SCALE_MIN, SCALE_MAX = 0.25, 4.0  # alpha_hat outside: refused
MIN_SAMPLES_PER_LEVEL = 3
PRIOR_SD = 0.25  # the model as given is within 25 % of the truth (one standard deviation)


@dataclass(frozen=True)
class Manoeuvre:
    """The schedule every robot knows. Times on the run's clock [s]."""

    start_s: float = 0.0  # the team's start instant
    settle_s: float = 1.0  # at rest first: the estimators settle
    segment_s: float = 1.2  # T: a doublet is +a T, -a 2T, +a T
    skip_s: float = 0.3  # samples within this long of a wrench switch are left out
    amplitude: tuple[float, float] = (2.0, 2.0)  # a per robot [N, N]: surge, sway

    def __post_init__(self) -> None:
        if self.segment_s <= 0.0 or self.settle_s < 0.0 or not 0.0 <= self.skip_s < self.segment_s:
            raise ValueError("manoeuvre: need segment_s > 0, settle_s >= 0 and 0 <= skip_s < segment_s")
        if len(self.amplitude) != len(EXCITED) or min(self.amplitude) <= 0.0:
            raise ValueError("manoeuvre: amplitude needs two values > 0 (surge N, sway N)")

    @property
    def axis_s(self) -> float:
        return len(DOUBLET) * self.segment_s

    @property
    def end_s(self) -> float:
        """When the manoeuvre is over and the mission starts."""
        return self.start_s + self.settle_s + len(EXCITED) * self.axis_s

    @property
    def duration_s(self) -> float:
        return self.end_s - self.start_s

    def active(self, t_s: float) -> bool:
        """t_s lies within the manoeuvre (the robot applies ``wrench_at`` instead of its law)."""
        return self.start_s - 1e-9 <= t_s < self.end_s - 1e-9

    def _segment(self, t_s: float) -> tuple[int, float, float] | None:
        """(axis, sign, time since the wrench last switched) at t_s; None when no axis is pushed."""
        t = t_s - self.start_s - self.settle_s
        if t < -1e-9 or t_s >= self.end_s - 1e-9:
            return None
        axis = min(int((t + 1e-9) // self.axis_s), len(EXCITED) - 1)
        t_axis = t - axis * self.axis_s
        seg = min(int((t_axis + 1e-9) // self.segment_s), len(DOUBLET) - 1)
        since = t_axis - seg * self.segment_s
        # the two middle segments share a sign: the wrench switched at the first of them
        if seg == 2:
            since += self.segment_s
        return axis, DOUBLET[seg], since

    def wrench_at(self, t_s: float) -> np.ndarray:
        """Each robot's wrench at t_s (zero while settling and after the end)."""
        w = np.zeros(3)
        seg = self._segment(t_s)
        if seg is not None:
            axis, sign, _ = seg
            w[EXCITED[axis]] = sign * self.amplitude[axis]
        return w

    def sample_axis(self, t_s: float, period_s: float) -> int | None:
        """The axis a measurement stamped t_s identifies (None: not used). The wrench it describes,
        the one of the period just ended, has been constant for at least ``skip_s``."""
        seg = self._segment(t_s - period_s)
        if seg is None:
            return None
        axis, _sign, since = seg
        t_end_axis = self.start_s + self.settle_s + (axis + 1) * self.axis_s
        if since < self.skip_s - 1e-9 or t_s > t_end_axis + 1e-9:
            return None
        return EXCITED[axis]


TEAM_MANOEUVRE = Manoeuvre()  # the one schedule of the team: from sim time 0, the same for every robot


@dataclass(frozen=True)
class IdentifiedScale:
    """alpha_hat per axis (the model over the truth; 1 where refused) and what it rests on."""

    alpha: np.ndarray  # (3,)
    offset: np.ndarray  # (3,) b: the constant unmodelled wrench seen through the model [N, N, N m]
    samples: tuple[int, int, int]
    ok: tuple[bool, bool, bool]
    fit: tuple[float, float, float]  # each axis' fitted slope alone (nan: none; yaw: never fitted)
    relative_se: tuple[float, float, float]  # each slope's standard error over the slope (nan: none)

    @property
    def complete(self) -> bool:
        return all(self.ok)


@dataclass
class ScaleEstimator:
    """Collects one robot's (N w, S) pairs during the manoeuvre and fits alpha per axis."""

    manoeuvre: Manoeuvre
    robots: int  # N: the structure's total is N w
    period_s: float
    _x: list[list[float]] = field(default_factory=lambda: [[], [], []])
    _y: list[list[float]] = field(default_factory=lambda: [[], [], []])

    def add(self, t_s: float, s_i: np.ndarray) -> None:
        """The robot's S_i (its model's wrench of its own measured motion) stamped t_s."""
        axis = self.manoeuvre.sample_axis(t_s, self.period_s)
        if axis is None or not np.all(np.isfinite(s_i)):
            return
        total = self.robots * self.manoeuvre.wrench_at(t_s - self.period_s)[axis]
        self._x[axis].append(float(total))
        self._y[axis].append(float(s_i[axis]))

    def fit(self, axis: int) -> tuple[float, float, float] | None:
        """(slope, intercept, standard error of the slope) of one axis, None without enough
        samples at both signs of the wrench."""
        x, y = np.asarray(self._x[axis]), np.asarray(self._y[axis])
        if min(int(np.sum(x > 0)), int(np.sum(x < 0))) < MIN_SAMPLES_PER_LEVEL:
            return None
        xc = x - x.mean()
        slope = float(xc @ (y - y.mean()) / (xc @ xc))
        intercept = float(y.mean() - slope * x.mean())
        residual = y - (slope * x + intercept)
        return slope, intercept, float(np.sqrt(residual @ residual / (len(x) - 2) / (xc @ xc)))

    def result(self) -> IdentifiedScale:
        alpha, offset, ok = np.ones(3), np.zeros(3), [False, False, False]
        fits, rse = [float("nan")] * 3, [float("nan")] * 3
        for axis in EXCITED:
            fitted = self.fit(axis)
            if fitted is None or not SCALE_MIN <= fitted[0] <= SCALE_MAX:
                continue
            slope, intercept, se = fitted
            fits[axis], rse[axis] = slope, se / slope
            alpha[axis] = combine(1.0, PRIOR_SD, slope, se)[0]
            offset[axis], ok[axis] = intercept, True
        if ok[0] and ok[1]:  # yaw: the same hulls' scale
            alpha[2], ok[2] = 0.5 * (alpha[0] + alpha[1]), True
        return IdentifiedScale(alpha, offset, tuple(len(v) for v in self._x), tuple(ok), tuple(fits), tuple(rse))


def combine(prior: float, prior_sd: float, estimate: float, se: float) -> tuple[float, float]:
    """The inverse-variance weighted mean of a prior and an estimate, and its standard deviation."""
    if se <= 0.0:
        return estimate, 0.0
    w_prior, w_fit = 1.0 / prior_sd**2, 1.0 / se**2
    return (w_prior * prior + w_fit * estimate) / (w_prior + w_fit), float(np.sqrt(1.0 / (w_prior + w_fit)))

"""The followers' consensus law (paper eq. DistributedControlLawWithLocalMeasurement) in discrete time,
and its analysis.

Notation (Fossen, as in ``roboat_model.vessel``), SI units, body axes of the robot (headings of all
modules are aligned, so every robot's body axes are the structure's):

  nu_i     = [u_i, v_i, r_i]   robot i's own local body velocity            [m/s, m/s, rad/s]
  nu_dot_i                     the rates of those components                 [m/s^2, m/s^2, rad/s^2]
  d_i      = [X_i, Y_i, N_i]   robot i's wrench (the paper's d_i = [F_i, tau_i])  [N, N, N m]
  M_g, C_g, D_g                the structure model of eqs. Nmassmatrix, NCoriolis, Ndrag, built from
                               what Assumption 1 gives (N, l*a, w*b): paper_structure_model
  S_i = M_g nu_dot_i + C_g(nu_i) nu_i + D_g nu_i
                               robot i's measurement of the structure's total wrench sum_j d_j
                               (eq. NRobotDynamics; the term sum_j r_j x F_j of eq. NForce is left
                               out, as in the paper: it vanishes at consensus since sum_j r_j = 0)

Continuous law (eq. DistributedControlLawWithLocalMeasurement = eq. ConsensusLaw with the sum
measured):   d_i' = S_i - N d_i.

Discrete time. The command for the control period [t_k, t_k + T) is computed at t_k from S_i[k],
measured at t_k; it describes the wrenches of the period just ended. Both laws offered here are
the same "share" update, d_i moving a fraction g of the way to its share S_i / N of the total:

  d_i[k] = d_i[k-1] + g (c S_i[k] / N - d_i[k-1])                       (share update)

with c = 1 (``paper``, ``fixed_gain``) or the ``margin`` law's share scale
c = min(1, L* N / (N - 1)) (``roboat_model.consensus_mode.share_scale``).

* ``paper``: the law's exact solution over dt with S_i held (it is linear in d_i), i.e.
  ``roboat_model.integrators.linear_decay_step`` with rate N, which is the share update with
  g = 1 - exp(-N dt). (RKF45, the paper's integrator, converges to this same solution.) Explicit
  Euler would be g = N dt, unstable for N dt > 2 (N > 20 at 10 Hz): see ``euler_gain``.
* ``fixed_gain``: the share update with a chosen gain g = ``share_gain`` in (0, 1] per control
  period T (for another dt, g_dt = 1 - (1 - g)^(dt / T)). g = 1 is deadbeat: d_i = S_i / N, the
  followers agree after one period.
* ``margin``: ``paper``'s gain with the share scale c < 1 once (N - 1) / N exceeds L*. The analysis
  below holds with alpha replaced by c alpha: the loop gain is c alpha (N - 1) / N <= L* alpha, so
  the team is stable for alpha < 1 / L* whatever N (the paper's law: alpha < N / (N - 1)), and the
  followers carry the steady fraction L* alpha of the thrust (the paper's: alpha (N - 1) / N).

Analysis (N - 1 followers, constant leader wrench d_L, followers' model = alpha x the plant's, ideal
measurement S[k] = alpha sum_j d_j[k-1]; rho = (N - 1) / N, beta = N - alpha (N - 1); the common-mode
formulas live in ``roboat_model.consensus_mode``, which the leader's NMPC reads too):

* disagreement between followers: pole 1 - g (exp(-N T) for ``paper``; 0 for g = 1);
* common mode (the followers' distance to their steady wrench): pole lambda = 1 - g beta / N,
  = 1 - g / N at alpha = 1;
* steady wrench d_f = alpha d_L / beta = alpha / (N - alpha (N - 1)) d_L, for every g: it depends
  only on the law's fixed point S = N d_i, so no variant of the law removes it;
* stable iff |1 - g| < 1 and 0 < g beta / N < 2, i.e. 0 < g < 2 and 0 < alpha < N / (N - 1)
  (1.6 % above 1 at N = 65: the loop's DC gain alpha rho reaches 1; the lower condition
  g beta < 2 N never binds for g < 2 since beta <= N). With one extra period of latency in S (an
  estimator's or a thruster's lag) the common mode obeys z^2 - (1 - g) z - g alpha rho = 0, stable
  only for g < 2 / (1 + alpha rho) ~ 1: that is why ``share_gain`` is limited to 1;
* convergence at alpha = 1 from rest: the error to d_L is lambda^k after k periods, so the 5 %
  time is ceil(ln 0.05 / ln lambda) periods (``convergence_periods``).

At 10 Hz: N = 3 -> ``paper`` 3.4 s, ``fixed_gain`` (g = 1) 0.8 s; N = 65 -> both 19.4 s (lambda =
1 - 1/N up to 1e-5). The slow convergence at large N is not the integration's: a stable share gain
(g < 2) gives lambda >= 1 - 2 / N, and a search over finite-memory laws (3 taps,
``bench.py: fir_latency_search``) that stay stable with and without one extra period of latency
found none faster than 1 - 1 / N. The measured sum of N wrenches carries each follower's own
wrench with weight 1 / N; the followers can only agree as fast as that loop allows.

The analysis above is the translation channel. In rotation a follower's local velocity carries
omega x r_i, so its force rows answer the turn, and the moment of those forces feeds back on the
yaw a second time: with the ``paper`` model the team's one-period map has a spectral radius > 1 for
every layout tried (``roboat_follower.stability``; 1.76 for canal65 with the paper's model as the
plant). The ``modules`` model (N x the module) is the one whose local measurements add up to the
rigid body exactly; on a composite plant the team is then stable without any robot knowing its
position. ``follower_structure_model`` builds each model of ``roboat_follower.variant.MODELS``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from roboat_model.consensus_mode import LAWS, common_pole, share_gain, share_scale
from roboat_model.integrators import linear_decay_step
from roboat_model.layout import StructureDims
from roboat_model.params import ModuleParams
from roboat_model.structure import moment_corrected_model, paper_structure_model
from roboat_model.vessel import Dof3Model, coriolis_matrix, damping_matrix, mass_matrix, module_model

from roboat_follower.variant import MODELS

def follower_structure_model(module: ModuleParams, dims: StructureDims, model: str = "paper_corrected",
                             alpha: float = 1.0) -> Dof3Model:
    """The M_g, C_g, D_g a follower believes: from Assumption 1 only, times ``alpha``.

    * ``paper_verbatim``: ``paper_structure_model`` (eqs. Nmassmatrix, NCoriolis, Ndrag);
    * ``paper_corrected``: the same with its yaw row less the moment of the followers' own answers
      to a rotation (``roboat_model.structure.moment_corrected_model``), which makes the team's yaw
      stable;
    * ``modules``: N x the module model. With local measurements nu_i = H_i nu this is the exact
      rigid-body sum: (1/N) sum_i H_i^T (N M_1 H_i nu_dot + N D_1 H_i nu) = M nu_dot + D nu of
      ``composite_structure_model``, whatever the layout, so the followers need no position.
    """
    if model in ("paper_corrected", "paper_verbatim"):
        built = paper_structure_model(module, dims)
        if model == "paper_corrected":
            built = moment_corrected_model(built, module, dims)
    elif model == "modules":
        built = module_model(module).scaled(float(dims.robots))
    else:
        raise ValueError(f"unknown follower model {model!r} (use one of {', '.join(MODELS)})")
    return built if alpha == 1.0 else built.scaled(alpha)


def structure_wrench_estimate(model: Dof3Model, nu_i: np.ndarray, nu_dot_i: np.ndarray) -> np.ndarray:
    """S_i = M_g nu_dot_i + C_g(nu_i) nu_i + D_g nu_i: the total wrench the motion implies."""
    nu_i = np.asarray(nu_i, dtype=float)
    nu_dot_i = np.asarray(nu_dot_i, dtype=float)
    return mass_matrix(model) @ nu_dot_i + coriolis_matrix(model, nu_i) @ nu_i + damping_matrix(model) @ nu_i


def law_rate(d_i: np.ndarray, s_i: np.ndarray, robots: int) -> np.ndarray:
    """d_i' of the continuous law, for a given measured sum S_i."""
    return np.asarray(s_i, dtype=float) - robots * np.asarray(d_i, dtype=float)


def euler_gain(robots: int, dt_s: float) -> float:
    """g that an explicit Euler step of the continuous law amounts to (for comparison only)."""
    return robots * dt_s


def disagreement_pole(gain: float) -> float:
    return 1.0 - gain


def convergence_periods(gain: float, robots: int, tolerance: float = 0.05, alpha: float = 1.0) -> int:
    """Control periods after the leader's first command until the error is within ``tolerance``
    (followers starting at rest; alpha: the effective model scale c alpha, 1 for the paper's law
    with the exact model): the smallest k with lambda^k <= tolerance."""
    lam = abs(common_pole(gain, robots, alpha))
    if lam <= tolerance:
        return 1
    return math.ceil(math.log(tolerance) / math.log(lam) - 1e-12)


@dataclass(frozen=True)
class ConsensusLaw:
    """One follower's law: the model it believes (Assumption 1 only) and the discrete variant."""

    model: Dof3Model  # M_g, C_g, D_g (already scaled by model_scale)
    robots: int  # N
    law: str  # "paper" | "fixed_gain"
    period_s: float  # T
    share_gain: float  # g for law "fixed_gain"
    loop_gain: float = 1.0  # L* for law "margin"
    row_scale: tuple[float, float, float] = (1.0, 1.0, 1.0)  # S row by row x this (1 / identified scale)

    def __post_init__(self) -> None:
        if self.law not in LAWS:
            raise ValueError(f"unknown law {self.law!r} (use one of {', '.join(LAWS)})")
        object.__setattr__(self, "_c", share_scale(self.law, self.robots, self.loop_gain))
        rows = None if self.row_scale == (1.0, 1.0, 1.0) else np.asarray(self.row_scale, dtype=float)
        object.__setattr__(self, "_rows", rows)
        # M_g and D_g once: the law runs for every follower every period.
        object.__setattr__(self, "_m", mass_matrix(self.model))
        object.__setattr__(self, "_d", damping_matrix(self.model))

    def gain(self, dt_s: float | None = None) -> float:
        return share_gain(self.law, self.robots, self.period_s if dt_s is None else dt_s,
                          self.period_s, self.share_gain)

    @property
    def share_scale(self) -> float:
        """c: the fraction of its measured share S / N the follower applies."""
        return self._c

    def sum_estimate(self, nu_i: np.ndarray, nu_dot_i: np.ndarray) -> np.ndarray:
        """S_i (same as :func:`structure_wrench_estimate`, with the matrices cached)."""
        nu_i = np.asarray(nu_i, dtype=float)
        s_i = self._m @ np.asarray(nu_dot_i, dtype=float) + (coriolis_matrix(self.model, nu_i) + self._d) @ nu_i
        return s_i if self._rows is None else self._rows * s_i

    def step(self, d_i: np.ndarray, s_i: np.ndarray, dt_s: float) -> np.ndarray:
        """d_i after dt_s with the measured sum S_i held."""
        d_i = np.asarray(d_i, dtype=float)
        s_i = np.asarray(s_i, dtype=float)
        if self._c != 1.0:
            s_i = self._c * s_i
        if self.law in ("paper", "margin"):
            return linear_decay_step(d_i, s_i, float(self.robots), dt_s)
        return d_i + self.gain(dt_s) * (s_i / self.robots - d_i)

    def convergence_time_s(self, tolerance: float = 0.05) -> float:
        """Documented convergence time of this law (the followers' model exact, ideal measurement,
        from rest)."""
        return convergence_periods(self.gain(), self.robots, tolerance, self._c) * self.period_s

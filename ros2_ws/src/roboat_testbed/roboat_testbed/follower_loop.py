"""A pure closed-loop simulation of a team: the structure, a prescribed leader wrench and N - 1
follower controllers, each seeing only the velocity and its rate at its own offset.

No ROS and no estimator: it isolates the law (tests, ``bench.py``). Per control period k:

1. every follower measures nu_i = nu + omega x r_i and nu_dot_i at t_k (``roboat_model.kinematics``
   with the layout's offsets), optionally with Gaussian noise (the plant's "paper" preset: std 0.1 on velocity,
   0.03 on acceleration). nu_dot is the left limit at t_k, i.e. the rate the previous period's
   wrenches produced - what the last IMU sample of that period measures;
2. each :class:`~roboat_follower.controller.FollowerController` commands its wrench for [t_k, t_k+T);
   the leader applies the prescribed wrench (through the same allocation);
3. the structure (``plant_model``: the paper's model, or the composite rigid body) integrates
   [t_k, t_k + T] with the total wrench of eq. NForce held, by the Gauss-Legendre method.

The followers' model (``model``, one of ``roboat_follower.variant.MODELS``; the paper's law
verbatim by default, to show what the analysis predicts of it) is scaled by ``model_scale`` (alpha); the plant's is not, so alpha is
the followers' model error. ``yaw_locked`` holds the heading (r = r_dot = 0, as if the yaw inertia
were infinite): the translation-only setting of the paper's analysis
(eq. XTranslationControlWithLocalMeasurement without rotation), which isolates the translation
consensus from the yaw feedback described in ``roboat_follower.stability``.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from roboat_model.allocation import ThrustAllocator
from roboat_model.integrators import gauss_legendre2_step
from roboat_model.kinematics import local_velocity, local_velocity_rate
from roboat_model.layout import Layout
from roboat_model.params import ModuleParams
from roboat_model.structure import structure_wrench
from roboat_model.vessel import nu_dot, state_derivative, state_jacobian

from roboat_follower.controller import FollowerController
from roboat_follower.follower_config import follower_config
from roboat_follower.stability import plant_structure_model

Wrench = Callable[[float], np.ndarray]


def constant(wrench: tuple[float, float, float]) -> Wrench:
    value = np.asarray(wrench, dtype=float)
    return lambda _t: value


@dataclass(frozen=True)
class LoopSetup:
    """One closed-loop case: the team, the leader's wrench, the followers' variant, the plant."""

    layout: Layout
    duration_s: float = 20.0
    leader_wrench: Wrench = field(default_factory=lambda: constant((4.0, 1.5, 0.8)))  # [N, N, N m]
    law: str = "paper"
    share_gain: float = 1.0  # law fixed_gain: g per period
    loop_gain: float = 0.8  # law margin: L*
    model: str = "paper_verbatim"  # the followers' model (the node's default is paper_corrected)
    layout_moments: bool = False  # tell the followers the layout's second moments (as the orchestrator does)
    model_scale: float = 1.0  # alpha: followers' model / plant's model
    identification: str = "none"  # "manoeuvre": the team's identification manoeuvre first (the leader too)
    plant_model: str = "paper"  # "paper" | "composite"
    yaw_locked: bool = False  # hold r = r_dot = 0 (translation only)
    control_rate_hz: float = 10.0
    velocity_noise_std: float = 0.0  # on each component of nu_i [m/s, m/s, rad/s]
    accel_noise_std: float = 0.0  # on each component of nu_dot_i
    actuation_noise_std: float = 0.0  # on each follower's applied wrench [N, N, N m]
    seed: int = 0
    substeps: int = 1  # Gauss-Legendre steps per control period


@dataclass(frozen=True)
class ClosedLoopResult:
    t_s: np.ndarray  # (K,) command times t_k
    leader: np.ndarray  # (K, 3) the leader's applied wrench
    followers: np.ndarray  # (K, N - 1, 3) the followers' commanded (achieved B f) wrenches
    nu: np.ndarray  # (K, 3) the structure's velocity at t_k

    def relative_errors(self) -> tuple[np.ndarray, np.ndarray]:
        """Per period, the worst follower's force error |F_i - F_L| / |F_L| and torque error
        |N_i - N_L| / |N_L| (a leader force or torque below 1e-9 is left out: NaN)."""
        diff = self.followers - self.leader[:, None, :]
        f_lead = np.linalg.norm(self.leader[:, :2], axis=1)
        t_lead = np.abs(self.leader[:, 2])
        with np.errstate(divide="ignore", invalid="ignore"):
            force = np.max(np.linalg.norm(diff[:, :, :2], axis=2), axis=1) / f_lead
            torque = np.max(np.abs(diff[:, :, 2]), axis=1) / t_lead
        force[f_lead < 1e-9] = np.nan
        torque[t_lead < 1e-9] = np.nan
        return force, torque

    def convergence_time_s(self, tolerance: float = 0.05) -> float:
        """First t_k from which every follower stays within ``tolerance`` (inf if never)."""
        force, torque = self.relative_errors()
        worst = np.fmax(force, torque)
        outside = np.nonzero(~(worst <= tolerance))[0]
        if outside.size == 0:
            return float(self.t_s[0])
        if outside[-1] == len(worst) - 1:
            return float("inf")
        return float(self.t_s[outside[-1] + 1])


def simulate(setup: LoopSetup, module: ModuleParams) -> ClosedLoopResult:
    layout = setup.layout
    dims = layout.dims(module)
    truth = plant_structure_model(module, layout, setup.plant_model)
    offsets = layout.offsets(module)
    config = follower_config({
        "robots": layout.robots, "structure_length_m": dims.length_m, "structure_width_m": dims.width_m,
        "law": setup.law, "share_gain": setup.share_gain, "loop_gain": setup.loop_gain, "model": setup.model,
        "model_scale": setup.model_scale, "control_rate_hz": setup.control_rate_hz,
        "identification": setup.identification,
        "structure_second_moments_m2": list(layout.second_moments(module)) if setup.layout_moments else [],
    })
    followers = [FollowerController(config, module) for _ in range(layout.robots - 1)]
    leader_alloc = ThrustAllocator(module)
    rng = np.random.default_rng(setup.seed)
    period_s = config.period_s
    period_ns = round(1e9 * period_s)
    steps = int(round(setup.duration_s / period_s))
    h = period_s / setup.substeps
    keep = np.array([1.0, 1.0, 0.0, 1.0, 1.0, 0.0]) if setup.yaw_locked else np.ones(6)

    def rhs(tau: np.ndarray) -> Callable[[float, np.ndarray], np.ndarray]:
        return lambda _t, y: keep * state_derivative(truth, y, tau)

    def jacobian(_t: float, y: np.ndarray) -> np.ndarray:
        return keep[:, None] * state_jacobian(truth, y)  # the wrench is held over the step

    manoeuvre = followers[0].manoeuvre if followers else None  # the leader runs it too
    q = np.zeros(6)
    tau_prev = np.zeros(3)
    out_t, out_lead, out_fol, out_nu = [], [], [], []
    for k in range(steps):
        t = k * period_s
        nu = q[3:].copy()
        rate = keep[3:] * nu_dot(truth, nu, tau_prev)
        noise = rng.normal(size=(len(followers), 3, 3))
        leader_wrench = (manoeuvre.wrench_at(t) if manoeuvre is not None and manoeuvre.active(t)
                         else setup.leader_wrench(t))
        lead = leader_alloc.allocate(leader_wrench).wrench
        wrenches = [lead]
        for i, follower in enumerate(followers):
            r = offsets[i + 1]
            nu_i = local_velocity(nu, r) + setup.velocity_noise_std * noise[i, 0]
            nu_dot_i = local_velocity_rate(rate, r) + setup.accel_noise_std * noise[i, 1]
            wrenches.append(follower.command(k * period_ns, nu_i, nu_dot_i).wrench)
        commanded = np.array(wrenches)
        applied = commanded.copy()
        applied[1:] += setup.actuation_noise_std * noise[:, 2]
        tau = structure_wrench(offsets, applied)
        for j in range(setup.substeps):
            q = gauss_legendre2_step(rhs(tau), t + j * h, q, h, jac=jacobian)
        tau_prev = tau
        out_t.append(t)
        out_lead.append(lead)
        out_fol.append(commanded[1:])
        out_nu.append(nu)
    return ClosedLoopResult(np.array(out_t), np.array(out_lead), np.array(out_fol), np.array(out_nu))

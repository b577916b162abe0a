"""The plant: the floating structure's dynamics, every module's thrusters and sensors (no ROS).

Notation (Fossen; roboat_model.vessel), SI units, REP-103 axes:

  q   = [eta, nu] = [x, y, psi, u, v, r]   the structure's centre of mass (eta in map, nu in body axes)
  f_i = [left, right, anterior, rear]      module i's thruster forces [N]
  tau_i = B f_i + w_i                      module i's wrench (eq. AppliedForceMaxtrix) plus the
                                           actuation noise w_i (drawn once per period, held)
  tau_g = sum tau_i + [0, 0, sum r_i x F_i]  eq. NForce (roboat_model.structure.structure_wrench)
  M_g nu_dot + C_g(nu) nu + D_g nu = tau_g   eq. NRobotDynamics, with the paper's structure model
                                             (default) or the composite rigid body
  Optionally a truth beyond that model (roboat_sim.truth_model): quadratic drag, a water current
  (the hydrodynamic terms on nu_r = nu - nu_c), a per-module spread of mass and drag; and an
  environment (roboat_sim.environment): tau_g + tau_env(t) with the wind's and the waves' wrench,
  and its current in nu_c, both evaluated at the period's start (the waves' phase moving on within it).

One control period [t_k, t_k + T] with the commands f_cmd held:

1. f_cmd is clipped to +-thrust_max_n per thruster (saturation); an injected failed thruster
   (roboat_sim.plant_faults) gets f_cmd = 0 from the first period starting at or after its time.
2. Thruster lag (time constant tau_f > 0): f(t) = f_cmd + (f(t_k) - f_cmd) exp(-(t - t_k)/tau_f),
   the exact solution of tau_f f' = f_cmd - f; f(t_k + T) comes from integrators.linear_decay_step.
   tau_g is linear in the thrusts, so tau_g(t) = G_cmd + (G_0 - G_cmd) exp(-(t - t_k)/tau_f) is exact.
3. The structure is integrated with the 2-stage Gauss-Legendre method (the paper's plant integrator)
   on vessel.state_derivative (or the truth's, with its analytic Jacobian), with steps no longer than integration_dt_s that land on every sensor
   sample time in (t_k, t_k + T].
4. Each sensor sample is the module's own measurement (roboat_sim.sensor_models) plus noise.

Randomness: one ``np.random.default_rng(seed)``; per period the draws are, in this order, the
actuation noise (N x 3), then each sample's noise in time order (IMU before odometry at equal
times). No wall-clock time enters, so equal seeds and commands give bit-identical runs. The module
spread draws once, at construction, from its own ``default_rng([seed, 1])``, and the environment
from its own ``default_rng([seed, 2])`` (at construction and once per period), so neither changes
the noise. Environment ``none`` leaves every step bit for bit as without one.

What ``truth_thrust`` reports for a period: the mean thrust over the period (equal to the
saturated command without lag) plus the actuation noise mapped to thrusts by B's pseudo-inverse
(B has full row rank, so B (f + B^+ w) = B f + w: the reported efforts produce the applied wrench).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from roboat_model.integrators import gauss_legendre2_step, linear_decay_step
from roboat_model.structure import composite_structure_model, paper_structure_model, structure_wrench
from roboat_model.vessel import Dof3Model, nu_dot, state_derivative, thrust_matrix, state_jacobian

from roboat_sim.environment import EnvironmentPeriod, EnvironmentState, exposure
from roboat_sim.plant_config import NS_PER_S, PlantConfig
from roboat_sim.plant_faults import PlantFaults
from roboat_sim.sensor_models import ImuSample, OdomSample, imu_sample, module_poses, odom_sample
from roboat_sim.truth_model import truth_dynamics


@dataclass(frozen=True)
class Truth:
    t_ns: int
    eta: np.ndarray  # (3,) centre of mass in map [m, m, rad] (psi not wrapped)
    nu: np.ndarray  # (3,) body twist [m/s, m/s, rad/s]
    nu_dot: np.ndarray  # (3,) [m/s^2, m/s^2, rad/s^2] (the left limit at a period boundary)
    module_poses: np.ndarray  # (N, 3) true poses of the modules in map


@dataclass(frozen=True)
class AppliedThrust:
    t_ns: int  # start of the period
    efforts: np.ndarray  # (N, 4) [N]: mean over the period, actuation noise included
    saturated: np.ndarray  # (N,) bool: the command exceeded the thruster limits


@dataclass
class PeriodOutput:
    samples: list[ImuSample | OdomSample] = field(default_factory=list)  # time order
    truth: Truth | None = None
    applied: AppliedThrust | None = None
    environment: EnvironmentPeriod | None = None  # what the environment applied (None: environment none)


def structure_model(cfg: PlantConfig) -> Dof3Model:
    if cfg.structure_model == "composite":
        return composite_structure_model(cfg.module, cfg.layout)
    return paper_structure_model(cfg.module, cfg.layout.dims(cfg.module))


class PlantCore:
    def __init__(self, cfg: PlantConfig) -> None:
        self.cfg = cfg
        self.model = structure_model(cfg)
        self.robots = cfg.robots
        self.offsets = cfg.layout.offsets(cfg.module)  # (N, 2) body axes
        # None: no truth beyond the controllers' model, which is then integrated itself (bit for bit)
        self.truth = truth_dynamics(cfg, self.model, self.offsets)
        # None: environment none (calm water), and the step is the one without an environment
        self.environment = (EnvironmentState(cfg.environment, exposure(cfg.module, cfg.layout), cfg.seed, cfg.channel)
                            if cfg.environment.active else None)
        self._offsets_t = np.ascontiguousarray(self.offsets.T)
        self.B = thrust_matrix(cfg.module)
        self._thrust_to_wrench = self.B.T  # (4, 3): f (N x 4) @ B^T = module wrenches (N x 3)
        self._wrench_to_thrust = np.linalg.pinv(self.B).T  # (3, 4)
        self.thrust_max_n = cfg.module.thrust_max_n
        self.rng = np.random.default_rng(cfg.seed)
        self.q = np.array([*cfg.initial_pose, 0.0, 0.0, 0.0])
        self.thrust = np.zeros((self.robots, 4))  # thruster states f(t) [N]
        self.t_ns: int | None = None
        self.start_ns = 0
        self.periods = 0
        self._imu_n = 0
        self._odom_n = 0
        self._tau_last = np.zeros(3)  # tau_g just before t_ns (for nu_dot at a boundary)
        # injected faults (run --fault): failed thrusters here, sensor dropouts at the node's publication
        self.faults = PlantFaults(self.robots, cfg.thruster_faults, cfg.sensor_dropouts)

    # -- lifecycle --------------------------------------------------------------------------------
    @property
    def started(self) -> bool:
        return self.t_ns is not None

    @property
    def finished(self) -> bool:
        return self.started and self.cfg.duration_ns > 0 and self.t_ns - self.start_ns >= self.cfg.duration_ns

    @property
    def sim_time_s(self) -> float:
        return 0.0 if self.t_ns is None else (self.t_ns - self.start_ns) / NS_PER_S

    def start(self, t0_ns: int = 0) -> PeriodOutput:
        """Begin at ``t0_ns``: the samples stamped t0 and the ground truth at t0."""
        if self.started:
            raise RuntimeError("plant already started")
        self.t_ns = self.start_ns = t0_ns
        out = PeriodOutput()
        nu_dot0 = self._nu_dot(self.q, self._tau_last)
        self._emit_samples(out, t0_ns, nu_dot0)
        out.truth = self._truth(t0_ns, nu_dot0)
        return out

    def skip_to(self, t_ns: int) -> None:
        """Move time on to ``t_ns`` without integrating (a realtime plant that fell behind): the
        state is frozen over the skipped time and the samples in it are not taken."""
        assert self.t_ns is not None and t_ns >= self.t_ns
        self.t_ns = t_ns
        self._imu_n = self.cfg.imu.first_after(self.start_ns, t_ns)
        self._odom_n = self.cfg.odom.first_after(self.start_ns, t_ns)

    # -- one period -------------------------------------------------------------------------------
    def step(self, t_end_ns: int, commands: np.ndarray) -> PeriodOutput:
        """Integrate [t_ns, t_end_ns] with ``commands`` (N x 4, N) held; samples in (t_ns, t_end_ns]."""
        assert self.t_ns is not None, "start() first"
        t_a = self.t_ns
        if t_end_ns <= t_a:
            raise ValueError(f"step must move forward: {t_end_ns} <= {t_a}")
        commands = np.asarray(commands, dtype=float).reshape(self.robots, 4)
        if not np.all(np.isfinite(commands)):
            raise ValueError("commands must be finite (the node rejects bad commands)")
        f_cmd = np.clip(commands, -self.thrust_max_n, self.thrust_max_n)
        failed = self.faults.thrust_mask((t_a - self.start_ns) / NS_PER_S)
        if failed is not None:
            f_cmd = f_cmd * failed  # a failed thruster's command produces no force
        saturated = np.any(np.abs(commands) > self.thrust_max_n, axis=1)
        noise = self.rng.standard_normal((self.robots, 3)) * self.cfg.noise.actuation_std

        span_s = (t_end_ns - t_a) / NS_PER_S
        tau_f = self.cfg.thruster_time_constant_s
        g_cmd = self._structure_wrench(f_cmd, noise)
        g_0 = self._structure_wrench(self.thrust, noise) if tau_f > 0.0 else g_cmd

        def tau_thrust(s: float) -> np.ndarray:
            return g_cmd if tau_f <= 0.0 else g_cmd + (g_0 - g_cmd) * math.exp(-s / tau_f)

        env = None
        if self.environment is None:
            tau_g = tau_thrust
        else:
            env = self.environment.period((t_a - self.start_ns) / NS_PER_S, span_s, self.q)
            if self.environment.env.current is not None:
                self.truth = self.truth.with_current(env.current_mps)

            def tau_g(s: float) -> np.ndarray:
                return tau_thrust(s) + env.wrench(s)

        if self.truth is None:
            def rhs(s: float, q: np.ndarray) -> np.ndarray:
                return state_derivative(self.model, q, tau_g(s))
        else:
            truth = self.truth

            def rhs(s: float, q: np.ndarray) -> np.ndarray:
                return truth.state_derivative(q, tau_g(s))

        out = PeriodOutput()
        for t_b in self._breakpoints(t_a, t_end_ns):
            self._integrate(rhs, t_a, self.t_ns, t_b)
            self.t_ns = t_b
            self._emit_samples(out, t_b, self._nu_dot(self.q, tau_g((t_b - t_a) / NS_PER_S)))
        if not np.all(np.isfinite(self.q)):
            raise FloatingPointError(f"plant state became non-finite: {self.q}")

        f_start = self.thrust
        if tau_f > 0.0:
            self.thrust = linear_decay_step(f_start, f_cmd / tau_f, 1.0 / tau_f, span_s)
            mean = f_cmd + (f_start - f_cmd) * (tau_f / span_s) * (1.0 - math.exp(-span_s / tau_f))
        else:
            self.thrust = f_cmd.copy()
            mean = f_cmd
        self._tau_last = tau_g(span_s)
        self.periods += 1
        out.truth = self._truth(t_end_ns, self._nu_dot(self.q, self._tau_last))
        out.applied = AppliedThrust(t_a, mean + noise @ self._wrench_to_thrust, saturated)
        out.environment = env
        return out

    # -- internals --------------------------------------------------------------------------------
    def _structure_wrench(self, thrusts: np.ndarray, noise: np.ndarray) -> np.ndarray:
        return structure_wrench(self.offsets, thrusts @ self._thrust_to_wrench + noise)

    def _nu_dot(self, q: np.ndarray, tau: np.ndarray) -> np.ndarray:
        if self.truth is not None:
            return self.truth.nu_dot(q, tau)
        return nu_dot(self.model, q[3:6], tau)

    def _breakpoints(self, t_a: int, t_end: int) -> list[int]:
        """Sample times in (t_a, t_end], and t_end."""
        times = {t_end}
        for schedule, n in ((self.cfg.imu, self._imu_n), (self.cfg.odom, self._odom_n)):
            while (t := schedule.time_ns(self.start_ns, n)) <= t_end:
                if t > t_a:
                    times.add(t)
                n += 1
        return sorted(times)

    def _jacobian(self, _s: float, q: np.ndarray) -> np.ndarray:
        # the wrench does not depend on the state
        return state_jacobian(self.model, q) if self.truth is None else self.truth.jacobian(q)

    def _integrate(self, rhs, t_a: int, t_from: int, t_to: int) -> None:
        gap = t_to - t_from
        steps = -(-gap // self.cfg.integration_dt_ns)  # ceil
        h = gap / steps / NS_PER_S
        s = (t_from - t_a) / NS_PER_S
        for j in range(steps):
            self.q = gauss_legendre2_step(rhs, s + j * h, self.q, h, jac=self._jacobian)

    def _emit_samples(self, out: PeriodOutput, t_ns: int, nu_dot_now: np.ndarray) -> None:
        """The samples due at exactly ``t_ns`` (IMU first), noise drawn in that order."""
        eta, nu = self.q[0:3], self.q[3:6]
        if self.cfg.imu.time_ns(self.start_ns, self._imu_n) == t_ns:
            noise = self.rng.standard_normal((self.robots, 3)) * self.cfg.noise.imu_std
            out.samples.append(imu_sample(t_ns, nu, nu_dot_now, self._offsets_t, noise))
            self._imu_n += 1
        if self.cfg.odom.time_ns(self.start_ns, self._odom_n) == t_ns:
            noise = self.rng.standard_normal((self.robots, 6)) * self.cfg.noise.odom_std
            out.samples.append(odom_sample(t_ns, eta, nu, self._offsets_t, noise))
            self._odom_n += 1

    def _truth(self, t_ns: int, nu_dot_now: np.ndarray) -> Truth:
        eta = self.q[0:3].copy()
        return Truth(t_ns, eta, self.q[3:6].copy(), np.asarray(nu_dot_now, dtype=float),
                     module_poses(eta, self._offsets_t))

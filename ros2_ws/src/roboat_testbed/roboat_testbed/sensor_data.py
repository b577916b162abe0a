"""Simulated sensor data with known truth, for the EKF's tests and benchmark (no plant, no ROS).

The structure (``roboat_model.structure.paper_structure_model`` of a layout) is driven by a
wrench held constant over each control period, as the controllers command it: a maneuver (surge
with a varying speed, sway, and a yaw torque that keeps it turning) plus a seeded random part.
Its state q = [eta, nu] is integrated with ``vessel.state_derivative`` and RK4. One module at its
layout offset carries the sensors (``roboat_model.kinematics``):

  truth       module pose, nu_i = local_velocity, nu_dot_i = local_velocity_rate
  IMU         yaw rate r and the specific force local_specific_force, at imu_rate_hz
  odometry    module pose and nu_i, at odom_rate_hz

Noise is the plant's ``paper`` preset (std below), drawn from ``np.random.default_rng(seed)``;
message covariances carry exactly these variances. Stamps are integer nanoseconds; a sample at t
in (t_k, t_k + T] sees the wrench of period k (the plant integrates [t_k, t_k + T] with it, then
publishes the period's samples).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from roboat_model import kinematics, paper_noise
from roboat_model.integrators import rk4_step
from roboat_model.layout import parse_layout
from roboat_model.params import ModuleParams, load_module_params
from roboat_model.structure import paper_structure_model
from roboat_model.vessel import Dof3Model, nu_dot, state_derivative, wrap_angle

from roboat_estimation.ekf_config import EkfConfig
from roboat_estimation.measurements import Measurement, imu_measurement, odometry_measurement

if TYPE_CHECKING:  # fusion imports nothing from here; only the type names are needed
    from roboat_estimation.fusion import EkfFusion, Estimate


@dataclass(frozen=True)
class SensorNoise:
    """Standard deviations (1 sigma); defaults = the plant's ``paper`` preset."""

    odom_position_std_m: float = paper_noise.NDT_POSITION_STD_M
    odom_yaw_std_rad: float = paper_noise.NDT_YAW_STD_RAD
    odom_linear_velocity_std_mps: float = paper_noise.VELOCITY_STD
    odom_yaw_rate_std_radps: float = paper_noise.VELOCITY_STD
    imu_yaw_rate_std_radps: float = paper_noise.VELOCITY_STD
    imu_accel_std_mps2: float = paper_noise.ACCEL_STD_MPS2


PAPER_NOISE = SensorNoise()  # the paper's N(0, 0.1 I3), N(0, 0.03 I3) read as standard deviations
# ... read as covariances (the plant's "paper_covariance" preset)
PAPER_COVARIANCE_NOISE = SensorNoise(
    odom_linear_velocity_std_mps=paper_noise.VELOCITY_COVARIANCE_STD,
    odom_yaw_rate_std_radps=paper_noise.VELOCITY_COVARIANCE_STD,
    imu_yaw_rate_std_radps=paper_noise.VELOCITY_COVARIANCE_STD, imu_accel_std_mps2=paper_noise.ACCEL_COVARIANCE_STD_MPS2,
)


@dataclass(frozen=True)
class Maneuver:
    """Structure wrench tau(t) = mean + amplitude * sin(2 pi t / period) + N(0, random_std), per period."""

    mean: tuple[float, float, float] = (12.0, 0.0, 0.0)  # [N, N, N m]
    amplitude: tuple[float, float, float] = (8.0, 5.0, 9.0)
    period_s: tuple[float, float, float] = (17.0, 11.0, 13.0)
    # the plant's paper actuation noise on a 3-module structure: 0.1 N (N m) per module, sqrt(3) x 0.1 in all
    random_std: tuple[float, float, float] = (0.17, 0.17, 0.17)


@dataclass(frozen=True)
class SimSpec:
    duration_s: float = 30.0
    seed: int = 7
    layout: str = "series3"
    robot: int = 2  # the module carrying the sensors (R2 of series3: the front one, 0.9 m ahead)
    imu_rate_hz: float = 50.0
    odom_rate_hz: float = 10.0
    control_rate_hz: float = 10.0
    substeps: int = 2  # integration steps per IMU period
    start_eta: tuple[float, float, float] = (1.0, -2.0, 0.4)
    noise: SensorNoise = PAPER_NOISE
    maneuver: Maneuver = field(default_factory=Maneuver)


@dataclass(frozen=True)
class ImuSample:
    stamp_ns: int
    yaw_rate: float  # [rad/s]
    accel: np.ndarray  # specific force x, y [m/s^2]
    yaw_rate_var: float
    accel_cov: np.ndarray  # 2 x 2


@dataclass(frozen=True)
class OdomSample:
    stamp_ns: int
    eta: np.ndarray  # module pose in map
    nu: np.ndarray  # module body twist
    pose_cov: np.ndarray  # 3 x 3 (x, y, yaw)
    twist_cov: np.ndarray  # 3 x 3 (u, v, r)


@dataclass(frozen=True)
class SimData:
    spec: SimSpec
    offset: np.ndarray  # module offset from the structure's centre of mass (body axes) [m]
    t_ns: np.ndarray  # truth at every IMU stamp
    eta: np.ndarray  # n x 3 module pose
    nu: np.ndarray  # n x 3 module velocity
    nu_dot: np.ndarray  # n x 3 module velocity rates
    imu: list[ImuSample]
    odom: list[OdomSample]

    def truth_state(self, stamp_ns: int) -> np.ndarray:
        """The module's true EKF state [eta, nu, nu_dot] at a stamp of the truth grid."""
        k = int(np.searchsorted(self.t_ns, stamp_ns))
        if k >= self.t_ns.size or self.t_ns[k] != stamp_ns:
            raise KeyError(f"no truth at {stamp_ns} ns")
        return np.concatenate([self.eta[k], self.nu[k], self.nu_dot[k]])


def structure_model(spec: SimSpec, module: ModuleParams) -> Dof3Model:
    return paper_structure_model(module, parse_layout(spec.layout).dims(module))


def simulate(spec: SimSpec = SimSpec(), module: ModuleParams | None = None) -> SimData:
    module = module or load_module_params()
    layout = parse_layout(spec.layout)
    model = structure_model(spec, module)
    offset = layout.offsets(module)[spec.robot - 1]
    rng = np.random.default_rng(spec.seed)
    imu_ns = _period_ns(spec.imu_rate_hz)
    odom_ns = _period_ns(spec.odom_rate_hz)
    ctrl_ns = _period_ns(spec.control_rate_hz)
    n = int(round(spec.duration_s * 1e9)) // imu_ns + 1
    wrenches = _wrenches(spec, ctrl_ns, n * imu_ns, rng)

    q = np.concatenate([np.asarray(spec.start_eta, dtype=float), np.zeros(3)])
    t_ns = np.arange(n, dtype=np.int64) * imu_ns
    eta, nu, nud = np.zeros((n, 3)), np.zeros((n, 3)), np.zeros((n, 3))
    h = imu_ns * 1e-9 / spec.substeps
    for k in range(n):
        tau = np.zeros(3)  # at rest before the start
        if k > 0:
            tau = wrenches[(int(t_ns[k]) - 1) // ctrl_ns]  # of the period (t_j, t_j + T] this step ends in
            for _ in range(spec.substeps):
                q = rk4_step(lambda _t, y: state_derivative(model, y, tau), 0.0, q, h)
        acc = nu_dot(model, q[3:6], tau)  # the left limit at a period boundary
        eta[k] = kinematics.module_pose(q[0:3], offset)
        eta[k, 2] = wrap_angle(eta[k, 2])
        nu[k] = kinematics.local_velocity(q[3:6], offset)
        nud[k] = kinematics.local_velocity_rate(acc, offset)

    imu, odom = _sensors(spec, t_ns, eta, nu, nud, imu_ns, odom_ns, rng)
    return SimData(spec, offset, t_ns, eta, nu, nud, imu, odom)


def _period_ns(rate_hz: float) -> int:
    return int(round(1e9 / rate_hz))


def _wrenches(spec: SimSpec, ctrl_ns: int, end_ns: int, rng: np.random.Generator) -> np.ndarray:
    m = spec.maneuver
    periods = end_ns // ctrl_ns + 2
    t = np.arange(periods) * ctrl_ns * 1e-9
    # The maneuver ramps in over 3 s, so the structure starts from rest without a jolt.
    ramp = np.clip(t / 3.0, 0.0, 1.0)[:, None]
    mean, amp, per = (np.asarray(v, dtype=float) for v in (m.mean, m.amplitude, m.period_s))
    smooth = mean + amp * np.sin(2.0 * np.pi * t[:, None] / per)
    return ramp * (smooth + rng.normal(0.0, 1.0, (periods, 3)) * np.asarray(m.random_std))


def _sensors(
    spec: SimSpec, t_ns: np.ndarray, eta: np.ndarray, nu: np.ndarray, nud: np.ndarray,
    imu_ns: int, odom_ns: int, rng: np.random.Generator,
) -> tuple[list[ImuSample], list[OdomSample]]:
    nz = spec.noise
    accel_var = nz.imu_accel_std_mps2**2
    pose_cov = np.diag([nz.odom_position_std_m**2] * 2 + [nz.odom_yaw_std_rad**2])
    twist_cov = np.diag([nz.odom_linear_velocity_std_mps**2] * 2 + [nz.odom_yaw_rate_std_radps**2])
    pose_std = np.sqrt(np.diag(pose_cov))
    twist_std = np.sqrt(np.diag(twist_cov))
    imu: list[ImuSample] = []
    odom: list[OdomSample] = []
    for k, stamp in enumerate(t_ns):
        stamp = int(stamp)
        if stamp % imu_ns == 0:
            force = kinematics.specific_force(nu[k], nud[k])
            noise = rng.normal(0.0, 1.0, 3)
            imu.append(ImuSample(
                stamp, float(nu[k, 2] + nz.imu_yaw_rate_std_radps * noise[0]),
                force + nz.imu_accel_std_mps2 * noise[1:], nz.imu_yaw_rate_std_radps**2,
                np.eye(2) * accel_var,
            ))
        if stamp % odom_ns == 0:
            noise = rng.normal(0.0, 1.0, 6)
            pose = eta[k] + pose_std * noise[:3]
            pose[2] = wrap_angle(pose[2])
            odom.append(OdomSample(stamp, pose, nu[k] + twist_std * noise[3:], pose_cov.copy(), twist_cov.copy()))
    return imu, odom


Sample = ImuSample | OdomSample


def arrivals(data: SimData, period_ns: int, rng: np.random.Generator | None = None) -> list[list[Sample]]:
    """The samples as a lockstep plant publishes them: one list per control period (t_{k-1}, t_k]
    (the first holds the samples at t_0), IMU before odometry; with ``rng``, the two topics are
    interleaved at random within each period (their relative order is not defined; each topic's
    own samples stay in order, as one reliable publisher delivers them)."""
    groups: dict[int, tuple[list[Sample], list[Sample]]] = {}
    for stream, samples in enumerate((data.imu, data.odom)):
        for sample in samples:
            groups.setdefault(-(-sample.stamp_ns // period_ns), ([], []))[stream].append(sample)
    out = []
    for key in sorted(groups):
        imu, odom = groups[key]
        if rng is None:
            out.append(imu + odom)
            continue
        picks = rng.permutation([0] * len(imu) + [1] * len(odom))
        streams = (iter(imu), iter(odom))
        out.append([next(streams[p]) for p in picks])
    return out


def to_measurement(sample: Sample, config: EkfConfig) -> Measurement:
    """The measurement the node would build from the message carrying ``sample``."""
    if isinstance(sample, ImuSample):
        return imu_measurement(sample.stamp_ns, sample.yaw_rate, sample.accel, sample.yaw_rate_var,
                               sample.accel_cov, config)
    return odometry_measurement(sample.stamp_ns, sample.eta, sample.nu, sample.pose_cov, sample.twist_cov, config)


def feed(fusion: "EkfFusion", samples: list[Sample], wall_now_s: float = 0.0) -> list["Estimate"]:
    """Give ``samples`` to ``fusion`` in this order (as the node would, message by message)."""
    out = []
    for sample in samples:
        out += fusion.add(to_measurement(sample, fusion.config), wall_now_s)
    return out

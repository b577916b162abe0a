"""Simulated sensor data with known truth, for the EKF's tests and benchmark (no plant, no ROS).

The structure (``roboat_model.structure.paper_structure_model`` of a layout) is driven by a
wrench held constant over each control period, as the controllers command it: a maneuver (surge
with a varying speed, sway, and a yaw torque that keeps it turning) plus a seeded random part.
Its state q = [eta, nu] is integrated with ``vessel.state_derivative`` and RK4. One module at its
layout offset carries the sensors (``roboat_model.kinematics``):

  truth       module pose, nu_i = local_velocity, nu_dot_i = local_velocity_rate
  IMU         yaw rate r and the specific force local_specific_force, at imu_rate_hz
  odometry    module pose and nu_i, at odom_rate_hz

The samples are the plant's own ``roboat_sim.sensor_models.ImuSample`` / ``OdomSample`` for that
one module (N = 1: arrays of length 1, row 0), so whatever takes the plant's samples takes these
(``roboat_sim.ros.plant_msgs.SensorMessages`` turns them into the messages the plant publishes).
The noise is a ``roboat_sim.noise.NoiseSpec``, by default the plant's ``paper`` preset; only its
sensor standard deviations are used (the actuation noise is the maneuver's random part). It is
drawn from ``np.random.default_rng(seed)`` (the wrenches' random part first, then each sample's
noise in time order, IMU before odometry); the plant's core draws in its own order, so the two do
not give the same realisation for one seed. A measurement carries the covariances the plant's
messages carry for the spec (``roboat_sim.noise``), as the EKF node reads them. Stamps are integer
nanoseconds; a sample at t in (t_k, t_k + T] sees the wrench of period k (the plant integrates
[t_k, t_k + T] with it, then publishes the period's samples).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from typing import TYPE_CHECKING

import numpy as np

from roboat_model import kinematics
from roboat_model.integrators import rk4_step
from roboat_model.layout import parse_layout
from roboat_model.params import ModuleParams, load_module_params
from roboat_model.structure import paper_structure_model
from roboat_model.vessel import Dof3Model, nu_dot, state_derivative, wrap_angle

from roboat_estimation.ekf_config import EkfConfig
from roboat_estimation.measurements import Measurement, imu_measurement, odometry_measurement
from roboat_sim.noise import (
    PLANAR_IDX, NoiseSpec, imu_angular_velocity_covariance, imu_linear_acceleration_covariance, noise_spec,
    odom_pose_covariance, odom_twist_covariance,
)
from roboat_sim.sensor_models import ImuSample, OdomSample

if TYPE_CHECKING:  # fusion imports nothing from here; only the type names are needed
    from roboat_estimation.fusion import EkfFusion, Estimate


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
    noise: NoiseSpec = noise_spec("paper")
    maneuver: Maneuver = field(default_factory=Maneuver)


@dataclass(frozen=True)
class SimData:
    spec: SimSpec
    offset: np.ndarray  # module offset from the structure's centre of mass (body axes) [m]
    t_ns: np.ndarray  # truth at every IMU stamp
    eta: np.ndarray  # n x 3 module pose
    nu: np.ndarray  # n x 3 module velocity
    nu_dot: np.ndarray  # n x 3 module velocity rates
    imu: list[ImuSample]  # the plant's samples of one module (N = 1)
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
    imu_std, odom_std = spec.noise.imu_std, spec.noise.odom_std  # yaw rate, a_x, a_y; x, y, psi, u, v, r
    imu: list[ImuSample] = []
    odom: list[OdomSample] = []
    for k, stamp in enumerate(t_ns):
        stamp = int(stamp)
        if stamp % imu_ns == 0:
            noise = imu_std * rng.normal(0.0, 1.0, 3)
            force = kinematics.specific_force(nu[k], nud[k]) + noise[1:]
            imu.append(ImuSample(stamp, np.array([nu[k, 2] + noise[0]]), force[None, :]))
        if stamp % odom_ns == 0:
            noise = odom_std * rng.normal(0.0, 1.0, 6)
            pose = eta[k] + noise[:3]
            pose[2] = wrap_angle(pose[2])
            odom.append(OdomSample(stamp, pose[None, :], (nu[k] + noise[3:])[None, :]))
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
            groups.setdefault(-(-sample.t_ns // period_ns), ([], []))[stream].append(sample)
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


@lru_cache(maxsize=8)
def _message_covariances(noise: NoiseSpec) -> dict[str, float | np.ndarray]:
    """What the EKF node reads from the plant's messages for ``noise``: the gyro z variance, the
    accelerometer's x, y block, the planar (x, y, yaw) blocks of the odometry's pose and twist."""
    def planar(cov6: list[float]) -> np.ndarray:
        return np.asarray(cov6).reshape(6, 6)[np.ix_(PLANAR_IDX, PLANAR_IDX)]

    out: dict[str, float | np.ndarray] = {
        "yaw_rate_var": imu_angular_velocity_covariance(noise)[8],
        "accel_cov": np.asarray(imu_linear_acceleration_covariance(noise)).reshape(3, 3)[0:2, 0:2],
        "pose_cov": planar(odom_pose_covariance(noise)),
        "twist_cov": planar(odom_twist_covariance(noise)),
    }
    for value in out.values():
        if isinstance(value, np.ndarray):
            value.flags.writeable = False  # shared by every measurement of this spec
    return out


def to_measurement(
    sample: Sample, noise: NoiseSpec, config: EkfConfig, **covariances: float | np.ndarray
) -> Measurement:
    """The measurement the EKF node builds from the plant's message carrying ``sample`` (its one
    module, row 0) with ``noise``'s covariances. ``covariances`` replace some of those, as a
    driver publishing other ones would: ``yaw_rate_var``, ``accel_cov`` (2 x 2) for the IMU,
    ``pose_cov``, ``twist_cov`` (3 x 3, x y yaw / u v r) for the odometry."""
    cov = _message_covariances(noise)
    if covariances:
        cov = {**cov, **covariances}
    if isinstance(sample, ImuSample):
        return imu_measurement(sample.t_ns, float(sample.yaw_rate[0]), sample.specific_force[0],
                               cov["yaw_rate_var"], cov["accel_cov"], config)
    return odometry_measurement(sample.t_ns, sample.pose[0], sample.twist[0], cov["pose_cov"], cov["twist_cov"],
                                config)


def feed(fusion: "EkfFusion", samples: list[Sample], noise: NoiseSpec, wall_now_s: float = 0.0) -> list["Estimate"]:
    """Give ``samples`` (with ``noise``'s covariances) to ``fusion`` in this order, as the node
    would, message by message."""
    out = []
    for sample in samples:
        out += fusion.add(to_measurement(sample, noise, fusion.config), wall_now_s)
    return out

"""Parameters of the EKF node, as data, and the frozen configuration the core is built from.

Noise defaults are the plant's ``paper`` preset (``roboat_sim.noise``): the paper's N(0, 0.1 I3)
and N(0, 0.03 I3) read as standard deviations, so velocity-like measurements have std 0.1 and
accelerations std 0.03; the NDT pose has std 0.02 m and 0.01 rad. They are used only with
``covariance_source: config``; by default the messages' covariances are used. The names of
the noise parameters are the plant's ``NoiseSpec`` field names, so one value reads the same in both
YAML files.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

from roboat_model import paper_noise
from roboat_model.errors import ConfigError
from roboat_runtime.paramspec import ParamSpec, resolve

OWNER = "ekf"
COVARIANCE_SOURCES = ("message", "config")
SENSOR_QOS = ("reliable", "best_effort")

PARAM_SPECS: tuple[ParamSpec, ...] = (
    ParamSpec("control_rate_hz", 10.0, "rate of ekf/odom and ekf/accel; boundaries are k * 1/rate", "Hz",
              min=0.1, max=1000.0, role="team"),
    ParamSpec("sensor_qos", "reliable", "reliability of the imu and lidar/odom subscriptions (best_effort "
              "matches a best-effort driver)", choices=SENSOR_QOS),
    ParamSpec("covariance_source", "message", "noise of each measurement: the message's covariance, or the "
              "*_std_* parameters below (for drivers whose covariances are bogus)", choices=COVARIANCE_SOURCES),
    ParamSpec("use_odom_twist", True, "fuse the odometry's twist (u, v, r) as well as its pose"),
    # Measurement noise (used when covariance_source = config).
    ParamSpec("odom_position_std_m", paper_noise.NDT_POSITION_STD_M, "odometry position noise (x, y), 1 sigma", "m", min=1e-6),
    ParamSpec("odom_yaw_std_rad", paper_noise.NDT_YAW_STD_RAD, "odometry heading noise, 1 sigma", "rad", min=1e-6),
    ParamSpec("odom_linear_velocity_std_mps", paper_noise.VELOCITY_STD, "odometry twist noise (u, v), 1 sigma", "m/s",
              min=1e-6),
    ParamSpec("odom_yaw_rate_std_radps", paper_noise.VELOCITY_STD, "odometry twist noise (r), 1 sigma", "rad/s", min=1e-6),
    ParamSpec("imu_yaw_rate_std_radps", paper_noise.VELOCITY_STD, "gyro z noise, 1 sigma", "rad/s", min=1e-6),
    ParamSpec("imu_accel_std_mps2", paper_noise.ACCEL_STD_MPS2, "accelerometer x, y noise, 1 sigma", "m/s^2", min=1e-6),
    # Process model: constant body acceleration driven by white jerk.
    # PSD q ~ (change of the acceleration per control period)^2 / T: the commanded wrench steps
    # once per period. 0.003 <=> 0.017 m/s^2 per 0.1 s; 0.002 <=> 0.014 rad/s^2 per 0.1 s.
    ParamSpec("jerk_psd_linear", 0.003, "power spectral density of the white jerk driving u_dot and v_dot",
              "m^2/s^5", min=1e-9, advanced=True),
    ParamSpec("jerk_psd_yaw", 0.002, "power spectral density of the white yaw jerk driving r_dot", "rad^2/s^5",
              min=1e-9, advanced=True),
    # Gates: Mahalanobis distance of the innovation, computed before the update (0 = no gate).
    ParamSpec("odom_pose_gate", 5.0, "Mahalanobis gate of the odometry pose (3 dof); 0 disables it", min=0.0, advanced=True),
    ParamSpec("odom_twist_gate", 5.0, "Mahalanobis gate of the odometry twist (3 dof); 0 disables it", min=0.0, advanced=True),
    ParamSpec("imu_gate", 6.0, "Mahalanobis gate of the IMU (yaw rate, specific force x, y); 0 disables it",
              min=0.0, advanced=True),
    # Timing.
    ParamSpec("imu_timeout_s", 0.25, "the IMU is not waited for when its newest stamp is this much older than "
              "the newest stamp of any sensor (stamp time); also its health timeout", "s", min=0.0, advanced=True),
    ParamSpec("odom_timeout_s", 0.25, "the same for the odometry", "s", min=0.0, advanced=True),
    ParamSpec("sync_grace_s", 0.25, "realtime: wall-clock bound on waiting for a live sensor to reach a "
              "boundary (a lost sample); the boundary is then published without it. With use_sim_time "
              "(lockstep) a boundary waits for every live sensor, so that a late sample cannot change the "
              "run; the plant's lockstep timeout bounds the wait", "s", min=0.0, max=10.0, advanced=True),
    ParamSpec("history_s", 1.0, "a measurement at most this much older than the last published boundary is "
              "fused by re-processing the stored history; older ones are rejected", "s", min=0.0, max=10.0, advanced=True),
    ParamSpec("reinit_after_s", 5.0, "with no odometry pose fused for this long, the next valid fix "
              "re-initialises the filter", "s", min=0.0, advanced=True),
    # Initial uncertainty of what the first odometry fix does not give.
    ParamSpec("init_velocity_std_mps", 1.0, "initial u, v uncertainty when the twist is not fused", "m/s",
              min=1e-6, advanced=True),
    ParamSpec("init_yaw_rate_std_radps", 0.5, "initial r uncertainty when the twist is not fused", "rad/s",
              min=1e-6, advanced=True),
    ParamSpec("init_accel_std_mps2", 0.3, "initial u_dot, v_dot uncertainty", "m/s^2", min=1e-6, advanced=True),
    ParamSpec("init_yaw_accel_std_radps2", 0.3, "initial r_dot uncertainty", "rad/s^2", min=1e-6, advanced=True),
    ParamSpec("diagnostics_rate_hz", 1.0, "rate of the diagnostics (node clock)", "Hz", min=0.01, max=100.0),
)


@dataclass(frozen=True)
class EkfConfig:
    """Checked values of PARAM_SPECS (build with :func:`ekf_config`; the specs hold the defaults)."""

    control_rate_hz: float
    sensor_qos: str
    covariance_source: str
    use_odom_twist: bool
    odom_position_std_m: float
    odom_yaw_std_rad: float
    odom_linear_velocity_std_mps: float
    odom_yaw_rate_std_radps: float
    imu_yaw_rate_std_radps: float
    imu_accel_std_mps2: float
    jerk_psd_linear: float
    jerk_psd_yaw: float
    odom_pose_gate: float
    odom_twist_gate: float
    imu_gate: float
    imu_timeout_s: float
    odom_timeout_s: float
    sync_grace_s: float
    history_s: float
    reinit_after_s: float
    init_velocity_std_mps: float
    init_yaw_rate_std_radps: float
    init_accel_std_mps2: float
    init_yaw_accel_std_radps2: float
    diagnostics_rate_hz: float

    @property
    def period_ns(self) -> int:
        """The control period T in integer nanoseconds (boundaries are exactly k * T)."""
        return int(round(1e9 / self.control_rate_hz))

    @property
    def use_message_covariance(self) -> bool:
        return self.covariance_source == "message"

    def timeout_ns(self, sensor: str) -> int:
        return _ns(self.imu_timeout_s if sensor == "imu" else self.odom_timeout_s)

    def gate(self, block_kind: str) -> float:
        return {"imu": self.imu_gate, "odom_pose": self.odom_pose_gate, "odom_twist": self.odom_twist_gate}[block_kind]


def _ns(seconds: float) -> int:
    return int(round(seconds * 1e9))


def ekf_config(values: Mapping[str, Any] | None = None) -> EkfConfig:
    """Defaults overlaid with ``values`` (parameter name -> value), checked. Raises ConfigError."""
    checked = resolve(PARAM_SPECS, dict(values or {}), OWNER)
    config = EkfConfig(**checked)
    period_s = 1.0 / config.control_rate_hz
    # A timeout shorter than one control period would make "is this sensor live?" depend on the
    # order in which the samples of one period arrive, i.e. on machine load: lockstep would no
    # longer be bit-reproducible.
    for name in ("imu_timeout_s", "odom_timeout_s"):
        if getattr(config, name) <= period_s:
            raise ConfigError(f"{OWNER}.{name}", f"must be longer than the control period {period_s:g} s, "
                              f"got {getattr(config, name):g} s")
    if config.reinit_after_s <= config.odom_timeout_s:
        raise ConfigError(f"{OWNER}.reinit_after_s", f"must be longer than odom_timeout_s "
                          f"({config.odom_timeout_s:g} s), got {config.reinit_after_s:g} s")
    return config

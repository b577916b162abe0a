"""The plant node's parameters (PARAM_SPECS) and its frozen, validated configuration.

``plant_config(values)`` turns raw parameter values (ROS parameters, YAML, or a test's dict) into a
:class:`PlantConfig`, or raises :class:`~roboat_model.errors.ConfigError` naming the field
(``"plant.<parameter>: <problem>"``). Times are kept as integer nanoseconds so period boundaries
are exactly ``k * T`` (docs/interfaces.md, "The clock and the control cycle").
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from roboat_model.errors import ConfigError
from roboat_model.layout import Layout, layout_from_text, parse_layout
from roboat_model.params import ModuleParams
from roboat_runtime.paramspec import ParamSpec, resolve
from roboat_model.structure import STRUCTURE_MODELS

from roboat_sim.environment import DEFAULT_ENVIRONMENT, ENVIRONMENTS, Channel, Environment, get_environment
from roboat_sim.noise import NOISE_PRESETS, NoiseSpec, noise_spec
from roboat_runtime.command_faults import FaultSpecError
from roboat_sim.plant_faults import SensorDropout, ThrusterFault, parse_dropout, parse_thruster_fault
from roboat_sim.truth_model import QuadraticDrag, load_truth_module

OWNER = "plant"
MODES = ("lockstep", "realtime")
NS_PER_S = 1_000_000_000
MAX_CURRENT_MPS = 5.0  # a current beyond a pool's or a canal's is a typo (the hull's top speed is ~1.5 m/s)

# Custom noise parameters: name -> (NoiseSpec field, unit, description). Defaults are the "paper" preset.
_CUSTOM_NOISE = (
    ("noise_odom_position_std_m", "odom_position_std_m", "m", "LiDAR-NDT position noise (x, y in map), 1 sigma"),
    ("noise_odom_yaw_std_rad", "odom_yaw_std_rad", "rad", "LiDAR-NDT heading noise, 1 sigma"),
    ("noise_odom_linear_velocity_std_mps", "odom_linear_velocity_std_mps", "m/s",
     "LiDAR odometry body velocity noise (u, v), 1 sigma"),
    ("noise_odom_yaw_rate_std_radps", "odom_yaw_rate_std_radps", "rad/s", "LiDAR odometry yaw-rate noise, 1 sigma"),
    ("noise_imu_yaw_rate_std_radps", "imu_yaw_rate_std_radps", "rad/s", "IMU yaw-rate (gyro z) noise, 1 sigma"),
    ("noise_imu_accel_std_mps2", "imu_accel_std_mps2", "m/s^2", "IMU specific-force noise (x, y), 1 sigma"),
    ("noise_actuation_force_std_n", "actuation_force_std_n", "N",
     "actuation noise on each module's force X, Y, 1 sigma, drawn once per control period"),
    ("noise_actuation_torque_std_nm", "actuation_torque_std_nm", "N m",
     "actuation noise on each module's yaw torque N, 1 sigma, drawn once per control period"),
)

_PAPER = NOISE_PRESETS["paper"]

PARAM_SPECS: tuple[ParamSpec, ...] = (
    ParamSpec("module_params_file", "", "the truth plant's module parameter YAML ('' = roboat_model's installed "
              "module.yaml; in a run, the team's --module-params unless set): a plant whose modules differ from "
              "the controllers' model; it may add the quadratic drag keys x_uu_ns2_per_m2, y_vv_ns2_per_m2, "
              "n_rr_nms2_per_rad2 (plant only; roboat_sim/config/module_truth_example.yaml)"),
    ParamSpec("layout", "parallel3", "structure layout: a preset (series3, parallel3, canal65, single), 'LxW' or "
              "'squareN'", role="derived"),
    ParamSpec("layout_rows", [], "layout as text rows (front row first; L leader, F follower, . empty); "
              "overrides layout when not empty", item=str, role="derived"),
    ParamSpec("structure_model", "paper", "the plant's structure dynamics: the paper's scaling laws (the "
              "controllers' model) or the composite rigid body", choices=STRUCTURE_MODELS),
    ParamSpec("current_mps", [0.0, 0.0], "constant water current [v_x, v_y] in map: the hydrodynamic terms act "
              "on the velocity relative to the water, the sensors measure the motion over ground", "m/s"),
    ParamSpec("environment", DEFAULT_ENVIRONMENT, "the water and the weather (roboat_sim.environment, docs/model.md, "
              "'The environment'): none (calm water, the controllers' model), calm, harbour (gusting light breeze, "
              "chop, a weak varying current) or canal (a current along the channel, light wind); any but none sets "
              "the current, so current_mps must then stay [0, 0]", choices=tuple(ENVIRONMENTS), role="derived"),
    ParamSpec("channel_centreline_m", [], "the channel's centreline [x0, y0, x1, y1, ...] in map, from a scenario "
              "whose walls are two banks ([] = open water): the environment's current follows it, faster in the "
              "middle", "m", item=float, role="derived"),
    ParamSpec("channel_half_width_m", 0.0, "the channel's half width (with channel_centreline_m)", "m", min=0.0,
              role="derived"),
    ParamSpec("module_spread", 0.0, "manufacturing spread: each module's mass and drag terms times factors "
              "drawn from N(1, spread) clipped to [0.5, 1.5], seeded from seed apart from the noise (composite "
              "model; the paper's model takes the mean factors)", min=0.0, max=0.5, advanced=True),
    ParamSpec("mode", "lockstep", "lockstep: publish /clock and advance when every robot commanded the period; "
              "realtime: step on the wall clock with the latest commands", choices=MODES, role="derived"),
    ParamSpec("control_rate_hz", 10.0, "control rate (one period = one lockstep step)", "Hz", min=0.1, max=1000.0, role="team"),
    ParamSpec("integration_dt_s", 0.02, "largest internal integration step (must divide the control period)",
              "s", min=1e-5, max=1.0, advanced=True),
    ParamSpec("imu_rate_hz", 50.0, "IMU sample rate (an integer multiple of control_rate_hz in lockstep)", "Hz",
              min=0.1, max=2000.0),
    ParamSpec("odom_rate_hz", 10.0, "LiDAR-NDT odometry rate (an integer multiple of control_rate_hz in lockstep)",
              "Hz", min=0.1, max=2000.0),
    ParamSpec("noise_preset", "paper", "sensor and actuation noise: paper (the paper's N(0, s I3) read as standard deviations), "
              "paper_covariance (read as covariances), "
              "none, or custom (the noise_* parameters)", choices=tuple(NOISE_PRESETS) + ("custom",), role="derived"),
    *(ParamSpec(name, float(getattr(_PAPER, field)), desc + " (noise_preset custom only)", unit, min=0.0, max=100.0,
                advanced=True)
      for name, field, unit, desc in _CUSTOM_NOISE),
    ParamSpec("thruster_time_constant_s", 0.0, "first-order thruster lag time constant (0 = no lag)", "s",
              min=0.0, max=60.0, advanced=True),
    ParamSpec("command_timeout_s", 0.5, "watchdog: a robot's thrusters go to zero when its newest valid command is "
              "older than this (simulated time in lockstep)", "s", min=1e-3, max=3600.0),
    ParamSpec("lockstep_timeout_s", 2.0, "wall-clock wait for the period's commands before stepping without the "
              "missing ones (logged and counted)", "s", min=1e-3, max=3600.0, advanced=True),
    ParamSpec("seed", 0, "seed of the plant's noise generator (all noise); the module spread draws from its "
              "own generator seeded [seed, 1]", min=0, role="derived"),
    ParamSpec("initial_pose", [0.0, 0.0, 0.0], "initial pose [x, y, psi] of the structure's centre of mass in map",
              "m, m, rad", role="derived"),
    ParamSpec("duration_s", 0.0, "simulated time after which the plant stops stepping and reports finished "
              "(0 = unlimited)", "s", min=0.0, role="derived"),
    ParamSpec("autostart", True, "start integrating at once; false = wait for the /sim/start service", role="derived"),
    ParamSpec("start_min_subscribers", 1, "matched subscriptions every imu and lidar/odom publisher needs before "
              "the plant starts (2 with a recorder: the EKF and the recorder), so no robot misses t0", min=1, role="derived"),
    ParamSpec("fault_thrusters", [], "injected thruster failures 'ROBOT:NAME@T': from the first period starting at "
              "or after T [s] that thruster produces no force (run --fault thruster:...; roboat_sim.plant_faults)",
              item=str, role="derived"),
    ParamSpec("fault_dropouts", [], "injected sensor dropouts 'ROBOT:imu|odom@T1-T2': that robot's samples of that "
              "sensor stamped in [T1, T2) [s] are not published (run --fault dropout:...)", item=str, role="derived"),
)


@dataclass(frozen=True)
class SampleSchedule:
    """Sample n of a sensor is taken at ``start + n * num // den`` nanoseconds (exact rational spacing,
    so in lockstep every control-period boundary is a sample time of every sensor)."""

    num: int
    den: int

    def time_ns(self, start_ns: int, n: int) -> int:
        return start_ns + (n * self.num) // self.den

    def first_after(self, start_ns: int, t_ns: int) -> int:
        """The smallest n whose sample time is > t_ns."""
        n = ((t_ns - start_ns) * self.den) // self.num
        while self.time_ns(start_ns, n) <= t_ns:
            n += 1
        while n > 0 and self.time_ns(start_ns, n - 1) > t_ns:
            n -= 1
        return n


@dataclass(frozen=True)
class PlantConfig:
    module: ModuleParams
    layout: Layout
    structure_model: str
    quadratic_drag: QuadraticDrag  # the truth's extra module drag (roboat_sim.truth_model)
    current_mps: tuple[float, float]  # [v_x, v_y] in map
    environment: Environment  # the preset (roboat_sim.environment); "none" = calm water
    channel: Channel | None  # the canal the environment's current follows (None = open water)
    module_spread: float  # 0 = identical modules
    mode: str
    control_period_ns: int
    integration_dt_ns: int
    imu: SampleSchedule
    odom: SampleSchedule
    noise: NoiseSpec
    thruster_time_constant_s: float
    command_timeout_ns: int
    lockstep_timeout_s: float
    seed: int
    initial_pose: tuple[float, float, float]
    duration_ns: int  # 0 = unlimited
    autostart: bool
    start_min_subscribers: int
    thruster_faults: tuple[ThrusterFault, ...] = ()
    sensor_dropouts: tuple[SensorDropout, ...] = ()

    @property
    def robots(self) -> int:
        return self.layout.robots

    @property
    def control_period_s(self) -> float:
        return self.control_period_ns / NS_PER_S


def _field(name: str) -> str:
    return f"{OWNER}.{name}"


def _seconds_to_ns(value_s: float) -> int:
    return int(round(value_s * NS_PER_S))


def _load_module(path: str) -> tuple[ModuleParams, QuadraticDrag]:
    try:
        return load_truth_module(path or None)
    except ConfigError as err:
        if err.field == "module_params_file":
            raise ConfigError(_field("module_params_file"), err.problem) from None
        raise


def _load_layout(spec: str, rows: list[str]) -> Layout:
    field = "layout_rows" if rows else "layout"
    try:
        return layout_from_text(rows) if rows else parse_layout(spec)
    except ConfigError as err:
        detail = err.field.removeprefix("layout").lstrip(".")  # e.g. "rows[2]" says which row is wrong
        problem = f"{detail}: {err.problem}" if detail.startswith("rows[") else err.problem
        raise ConfigError(_field(field), problem) from None


def _schedule(name: str, rate_hz: float, control_rate_hz: float, period_ns: int, mode: str) -> SampleSchedule:
    ratio = rate_hz / control_rate_hz
    multiple = round(ratio)
    if mode == "lockstep":
        if multiple < 1 or abs(ratio - multiple) > 1e-9 * max(1.0, ratio):
            raise ConfigError(
                _field(name),
                f"must be an integer multiple of control_rate_hz ({control_rate_hz:g} Hz) in lockstep mode, "
                f"got {rate_hz:g} Hz",
            )
        return SampleSchedule(period_ns, multiple)
    # Realtime: any rate; picosecond resolution keeps the spacing exact enough for any rate.
    return SampleSchedule(int(round(1e12 / rate_hz)), 1000)


def _fault(parse, name: str, spec: Any):
    try:
        return parse(str(spec))
    except FaultSpecError as err:
        raise ConfigError(_field(name), f"{spec!r}: {err}") from None


def _custom_noise(values: Mapping[str, Any], preset: str) -> NoiseSpec:
    custom = {field: values[name] for name, field, _, _ in _CUSTOM_NOISE}
    return noise_spec(preset, custom)


def _channel(points: list[float], half_width_m: float) -> Channel | None:
    if not points:
        return None
    if len(points) % 2 or len(points) < 4 or not all(math.isfinite(float(p)) for p in points):
        raise ConfigError(_field("channel_centreline_m"), f"expected finite [x0, y0, x1, y1, ...] (2 points or "
                          f"more), got {len(points)} values")
    if half_width_m <= 0.0:
        raise ConfigError(_field("channel_half_width_m"), f"must be > 0 with a centreline, got {half_width_m:g}")
    return Channel(np.array(points, dtype=float).reshape(-1, 2), float(half_width_m))


def plant_config(values: Mapping[str, Any]) -> PlantConfig:
    """Validate ``values`` (missing keys take their defaults) into a :class:`PlantConfig`."""
    v = resolve(PARAM_SPECS, values, OWNER)

    control_rate = v["control_rate_hz"]
    period_ns = _seconds_to_ns(1.0 / control_rate)
    dt = v["integration_dt_s"]
    steps = period_ns / (dt * NS_PER_S)
    if round(steps) < 1 or abs(steps - round(steps)) > 1e-6 * steps:
        raise ConfigError(
            _field("integration_dt_s"),
            f"must divide the control period {period_ns / NS_PER_S:g} s into whole steps, got {dt:g} s",
        )
    dt_ns = period_ns // int(round(steps))

    mode = v["mode"]
    imu = _schedule("imu_rate_hz", v["imu_rate_hz"], control_rate, period_ns, mode)
    odom = _schedule("odom_rate_hz", v["odom_rate_hz"], control_rate, period_ns, mode)

    pose = v["initial_pose"]
    if len(pose) != 3 or not all(isinstance(p, (int, float)) and not isinstance(p, bool) for p in pose):
        raise ConfigError(_field("initial_pose"), f"expected 3 numbers [x, y, psi], got {pose!r}")
    if not all(math.isfinite(p) for p in pose):
        raise ConfigError(_field("initial_pose"), f"must be finite, got {pose!r}")

    rows = v["layout_rows"]
    if any(not isinstance(r, str) for r in rows):
        raise ConfigError(_field("layout_rows"), f"expected a list of strings, got {rows!r}")

    current = v["current_mps"]
    if len(current) != 2:
        raise ConfigError(_field("current_mps"), f"expected 2 numbers [v_x, v_y] in map, got {current!r}")
    if math.hypot(*current) > MAX_CURRENT_MPS:
        raise ConfigError(_field("current_mps"), f"must be at most {MAX_CURRENT_MPS:g} m/s, got {current!r}")

    environment = get_environment(v["environment"], _field("environment"))
    if environment.current is not None and any(current):
        raise ConfigError(_field("current_mps"), f"must be [0, 0] with environment {environment.name!r}, which sets "
                          "the current (a constant current is environment none's)")
    channel = _channel(v["channel_centreline_m"], v["channel_half_width_m"])

    module, quadratic = _load_module(v["module_params_file"])
    layout = _load_layout(v["layout"], rows)
    thruster_faults = tuple(_fault(parse_thruster_fault, "fault_thrusters", f) for f in v["fault_thrusters"])
    dropouts = tuple(_fault(parse_dropout, "fault_dropouts", f) for f in v["fault_dropouts"])
    for name, fault in [("fault_thrusters", f) for f in thruster_faults] + [("fault_dropouts", d) for d in dropouts]:
        if fault.robot > layout.robots:
            raise ConfigError(_field(name), f"{fault.spec}: robot {fault.robot} is not in a team of {layout.robots}")
    return PlantConfig(
        module=module,
        layout=layout,
        structure_model=v["structure_model"],
        quadratic_drag=quadratic,
        current_mps=(float(current[0]), float(current[1])),
        environment=environment,
        channel=channel,
        module_spread=v["module_spread"],
        mode=mode,
        control_period_ns=period_ns,
        integration_dt_ns=dt_ns,
        imu=imu,
        odom=odom,
        noise=_custom_noise(v, v["noise_preset"]),
        thruster_time_constant_s=v["thruster_time_constant_s"],
        command_timeout_ns=_seconds_to_ns(v["command_timeout_s"]),
        lockstep_timeout_s=v["lockstep_timeout_s"],
        seed=v["seed"],
        initial_pose=tuple(float(p) for p in pose),  # type: ignore[arg-type]
        duration_ns=_seconds_to_ns(v["duration_s"]),
        autostart=v["autostart"],
        start_min_subscribers=v["start_min_subscribers"],
        thruster_faults=thruster_faults,
        sensor_dropouts=dropouts,
    )

"""``./scripts/roboat bench --only plant``: the cost of one control period of the plant core.

One period = saturation, actuation noise, Gauss-Legendre integration of the structure over T, and
every module's IMU and odometry samples with noise (what the node then turns into messages).
Measured for the 3-robot (series3) and the paper's 65-robot (canal65) structures at the default
rates (10 Hz control, 50 Hz IMU, 10 Hz odometry, 10 ms internal step), with paper noise and
varying commands. No ROS graph: ``plant.messages_ms_n65`` is the cost of turning one period's
output into its messages (the node adds the publish calls).
"""

from __future__ import annotations

import time

import numpy as np

from roboat_sim.plant_config import plant_config
from roboat_sim.plant_core import PlantCore


def _step_times_ms(layout: str, periods: int, lag_s: float = 0.0) -> np.ndarray:
    cfg = plant_config({"layout": layout, "noise_preset": "paper", "thruster_time_constant_s": lag_s, "seed": 1})
    core = PlantCore(cfg)
    core.start(0)
    rng = np.random.default_rng(7)
    times = np.empty(periods)
    t = 0
    for k in range(periods):
        commands = rng.uniform(-3.0, 3.0, (cfg.robots, 4)) + np.array([2.0, 2.0, 0.0, 0.0])
        t += cfg.control_period_ns
        started = time.perf_counter()
        core.step(t, commands)
        times[k] = (time.perf_counter() - started) * 1e3
    return times


def run(quick: bool = False) -> dict[str, float]:
    periods = 30 if quick else 300
    result: dict[str, float] = {"plant.periods": periods}
    for tag, layout in (("n3", "series3"), ("n65", "canal65")):
        times = _step_times_ms(layout, periods)
        result[f"plant.step_ms_{tag}"] = round(float(np.median(times)), 4)
        result[f"plant.step_ms_{tag}_p99"] = round(float(np.percentile(times, 99)), 4)
        # Real-time factor of the core alone at the default 10 Hz: simulated / computing time.
        result[f"plant.core_realtime_factor_{tag}"] = round(100.0 / float(np.median(times)), 1)
    lagged = _step_times_ms("canal65", periods, lag_s=0.1)
    result["plant.step_ms_n65_lag"] = round(float(np.median(lagged)), 4)
    result["plant.messages_ms_n65"] = round(_message_ms("canal65", 10 if quick else 50), 4)
    return result


def _message_ms(layout: str, periods: int) -> float:
    from roboat_sim.ros import plant_msgs as msgs  # message classes only; no rclpy

    from roboat_sim.sensor_models import ImuSample

    cfg = plant_config({"layout": layout, "noise_preset": "paper"})
    core = PlantCore(cfg)
    core.start(0)
    sensors = msgs.SensorMessages(cfg.robots, cfg.noise)
    names = msgs.applied_thrust_names(cfg.robots)
    times = []
    for k in range(periods):
        out = core.step((k + 1) * cfg.control_period_ns, np.ones((cfg.robots, 4)))
        started = time.perf_counter()
        for sample in out.samples:
            build = sensors.imu_msg if isinstance(sample, ImuSample) else sensors.odom_msg
            for i in range(cfg.robots):
                build(i, sample)
        msgs.structure_odom(out.truth), msgs.structure_accel(out.truth), msgs.module_poses(out.truth)
        msgs.applied_thrust(out.applied, names)
        times.append((time.perf_counter() - started) * 1e3)
    return float(np.median(times))


if __name__ == "__main__":
    import json

    print(json.dumps(run(quick=True), indent=2))

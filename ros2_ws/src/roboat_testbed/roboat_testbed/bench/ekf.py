"""``./scripts/roboat bench --only ekf``: cost and accuracy of the EKF core (pure Python, no ROS).

Replays simulated data (``roboat_testbed.sensor_data``: series3 structure, sensors on R2 at
0.9 m, the plant's paper noise, IMU 50 Hz, odometry 10 Hz) through the core and times, per call,
with ``perf_counter_ns``:

  ekf.predict_us_*        PlanarEkf.predict_to over one IMU period (0.02 s)
  ekf.update_imu_us_*     one IMU update (gate + Joseph update)
  ekf.update_odom_us_*    one odometry measurement (pose and twist blocks)
  ekf.step_us_*           EkfFusion.add of one measurement, the whole pipeline, with the checks
                          that build it from the sample (message fields already read); most
                          samples are only buffered, the work is done by
  ekf.boundary_us_*       the add that closes a boundary: fuses its ~6 samples, predicts, estimates
  ekf.late_us_median      a measurement arriving after its boundary: re-processing the history
  ekf.cpu_per_robot_pct   sum of the step costs over the run / its simulated duration
  ekf.rms_*               errors against the truth at the published boundaries (after 5 s)
"""

from __future__ import annotations

import time

import numpy as np

from roboat_estimation.ekf_config import ekf_config
from roboat_estimation.ekf_core import PlanarEkf
from roboat_estimation.fusion import EkfFusion
from roboat_estimation.measurements import IMU
from roboat_estimation.process_model import wrap
from roboat_testbed.sensor_data import SimData, SimSpec, arrivals, simulate, to_measurement


def run(quick: bool = False) -> dict[str, float | int | str]:
    duration = 20.0 if quick else 60.0
    config = ekf_config({})
    data = simulate(SimSpec(duration_s=duration, seed=11))
    samples = [s for group in arrivals(data, config.period_ns) for s in group]
    measurements = [to_measurement(s, data.spec.noise, config) for s in samples]
    out: dict[str, float | int | str] = {"ekf.samples": len(measurements), "ekf.sim_duration_s": duration}
    out.update(_core_costs(measurements, config))
    out.update(_pipeline_costs(data, samples, config, duration))
    out.update(_late_cost(data, samples, config))
    return out


def _stats(name: str, ns: list[int]) -> dict[str, float]:
    us = np.asarray(ns, dtype=float) / 1e3
    return {
        f"ekf.{name}_us_median": round(float(np.median(us)), 2),
        f"ekf.{name}_us_p99": round(float(np.percentile(us, 99)), 2),
    }


def _core_costs(measurements: list, config) -> dict[str, float]:
    ekf = PlanarEkf(config.jerk_psd_linear, config.jerk_psd_yaw)
    predict, imu, odom = [], [], []
    clock = time.perf_counter_ns
    for m in measurements:
        if not ekf.initialised:
            if m.sensor == IMU:
                continue
            x0 = np.concatenate([m.blocks[0].z, m.blocks[1].z, np.zeros(3)])
            ekf.initialise(m.stamp_ns, x0, np.eye(9) * 0.1)
            continue
        t0 = clock()
        ekf.predict_to(m.stamp_ns)
        t1 = clock()
        for block in m.blocks:
            ekf.update(block, config.gate(block.kind))
        t2 = clock()
        if t1 > t0 and m.sensor == IMU:
            predict.append(t1 - t0)
        (imu if m.sensor == IMU else odom).append(t2 - t1)
    return {**_stats("predict", predict), **_stats("update_imu", imu), **_stats("update_odom", odom)}


def _pipeline_costs(data: SimData, samples: list, config, duration: float) -> dict[str, float]:
    fusion = EkfFusion(config)
    steps, boundaries, estimates = [], [], []
    clock = time.perf_counter_ns
    for sample in samples:
        t0 = clock()
        new = fusion.add(to_measurement(sample, data.spec.noise, config), 0.0)
        steps.append(clock() - t0)
        if new:
            boundaries.append(steps[-1])
        estimates += new
    errors = []
    for est in estimates:
        if est.stamp_ns >= 5_000_000_000:
            err = est.x - data.truth_state(est.stamp_ns)
            err[2] = wrap(float(err[2]))
            errors.append(err)
    rms = np.sqrt(np.mean(np.square(errors), axis=0))
    names = ("x_m", "y_m", "yaw_rad", "u_mps", "v_mps", "r_radps", "u_dot_mps2", "v_dot_mps2", "r_dot_radps2")
    out = {**_stats("step", steps), **_stats("boundary", boundaries),
           "ekf.cpu_per_robot_pct": round(100.0 * sum(steps) * 1e-9 / duration, 3),
           "ekf.published": len(estimates)}
    out.update({f"ekf.rms_{name}": round(float(v), 5) for name, v in zip(names, rms)})
    return out


def _late_cost(data: SimData, samples: list, config) -> dict[str, float]:
    """Hold back every 10th odometry sample until its boundary has been closed by the grace."""
    grace_config = ekf_config({"sync_grace_s": 0.0})
    fusion = EkfFusion(grace_config)
    held, late = [], []
    clock = time.perf_counter_ns
    odom_seen = 0
    for sample in samples:
        m = to_measurement(sample, data.spec.noise, config)
        if m.sensor != IMU:
            odom_seen += 1
            if odom_seen % 10 == 5:
                held.append(m)
                continue
        fusion.add(m, 0.0)
        while held and held[0].stamp_ns < m.stamp_ns:
            t0 = clock()
            fusion.add(held.pop(0), 0.0)
            late.append(clock() - t0)
    return {"ekf.late_us_median": round(float(np.median(late)) / 1e3, 2) if late else 0.0,
            "ekf.late_count": len(late)}

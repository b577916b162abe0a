"""What the EKF reports on ``/diagnostics``: one status per sensor and one for the filter (pure data).

A sensor is healthy while its last FUSED measurement is at most its timeout old (``age_s``, on the
node's clock): a dropout, and a stream whose every sample is rejected, both turn it unhealthy.
"""

from __future__ import annotations

import math

import numpy as np

from roboat_estimation.ekf_core import FUSED, GATED, NUMERICAL
from roboat_estimation.fusion import INIT, EkfFusion
from roboat_estimation.measurements import SENSORS
from roboat_runtime.diagnostics import ERROR, OK, WARN, Status


def statuses(fusion: EkfFusion, now_ns: int) -> list[Status]:
    """One status per sensor ("odometry", "imu"), then the filter's ("filter")."""
    return [sensor_status(fusion, sensor, now_ns) for sensor in SENSORS] + [filter_status(fusion)]


def sensor_status(fusion: EkfFusion, sensor: str, now_ns: int) -> Status:
    stats = fusion.sensors[sensor]
    timeout_s = fusion.config.timeout_ns(sensor) * 1e-9
    last = fusion.last_fused_ns(sensor)
    age_s = (now_ns - last) * 1e-9 if last is not None else math.inf
    fused = sum(n for (_, outcome), n in stats.outcomes.items() if outcome in (FUSED, INIT))
    values: dict[str, object] = {
        "rate_hz": stats.rate_hz(),
        "received_count": stats.received,
        "fused_count": fused,
        "rejected_count": stats.rejected,
        "rejected_invalid_count": stats.invalid,
        "rejected_gated_count": sum(n for (_, o), n in stats.outcomes.items() if o == GATED),
        "rejected_too_old_count": stats.too_old,
        "rejected_duplicate_count": stats.duplicate,
        "rejected_numerical_count": sum(n for (_, o), n in stats.outcomes.items() if o == NUMERICAL),
        "reprocessed_late_count": stats.reprocessed,
        "late_publishes_count": fusion.stats.late_publishes_by_sensor[sensor],
        "age_s": age_s,
        "timeout_s": timeout_s,
    }
    for kind, distance in sorted(stats.last_mahalanobis.items()):
        values[f"{kind}_mahalanobis_last"] = distance
    if stats.received == 0:
        level, message = ERROR, "no data"
    elif last is None:
        level, message = ERROR, f"nothing fused yet ({stats.rejected} rejected)"
    elif age_s > timeout_s:
        level, message = ERROR, f"no {sensor} fused for {age_s:.2f} s (timeout {timeout_s:g} s)"
    else:
        level, message = OK, "ok"
    return Status.from_values(sensor, level, message, values)


def filter_status(fusion: EkfFusion) -> Status:
    est = fusion.last_estimate
    values: dict[str, object] = {
        "initialised": fusion.initialised,
        "published_count": fusion.stats.published,
        "late_publishes_count": fusion.stats.late_publishes,
        "skipped_boundaries_count": fusion.stats.skipped_boundaries,
        "reinitialisations_count": fusion.reinitialisations,
        "numerical_resets_count": fusion.stats.numerical_resets,
        "covariance_repairs_count": fusion.ekf.covariance_repairs,
        "buffered_count": fusion.buffered,
    }
    if est is not None:
        var = np.diag(est.P)
        values.update({
            "stamp_s": est.stamp_ns * 1e-9,
            "position_std_m": math.sqrt(var[0] + var[1]),
            "yaw_std_rad": math.sqrt(var[2]),
            "velocity_std_mps": math.sqrt(var[3] + var[4]),
            "yaw_rate_std_radps": math.sqrt(var[5]),
            "accel_std_mps2": math.sqrt(var[6] + var[7]),
            "yaw_accel_std_radps2": math.sqrt(var[8]),
            "covariance_trace": float(np.trace(est.P)),
        })
    if not fusion.initialised:
        level, message = WARN, "waiting for the first odometry fix"
    else:
        level, message = OK, "ok"
    return Status.from_values("filter", level, message, values)

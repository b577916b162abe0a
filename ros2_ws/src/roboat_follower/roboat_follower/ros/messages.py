"""Follower messages -> arrays: the estimates and the leader's wrench in.

Stamps stay integer nanoseconds end to end, so a command carries exactly its estimate's stamp.
A message that breaks the contract (wrong frame, non-finite numbers) becomes a :class:`Reading`
with ``value=None`` and a reason: the node counts it and the controller decays for that stamp.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from geometry_msgs.msg import WrenchStamped

from roboat_runtime.ros import wire
from roboat_runtime.ros.cdr import MalformedMessage
from roboat_runtime.ros.convert import planar, stamp_to_ns


@dataclass(frozen=True)
class Reading:
    stamp_ns: int | None  # None: the bytes were not a message (nothing to match a command to)
    value: np.ndarray | None  # None: rejected, see reason
    reason: str = ""


def _checked(ns: int, value: np.ndarray, frame: str, expected_frame: str, what: str) -> Reading:
    if expected_frame and frame != expected_frame:
        return Reading(ns, None, f"{what} frame {frame!r}, expected {expected_frame!r}")
    if not np.isfinite(value).all():
        return Reading(ns, None, f"{what} not finite")
    return Reading(ns, value)


def odom_velocity(data: bytes, expected_frame: str) -> Reading:
    """nu_i = [u, v, r] of ekf/odom's twist (body frame ``child_frame_id``), from its bytes."""
    try:
        stamp_ns, (_frame, child_frame), d = wire.ODOMETRY.read(data)
    except MalformedMessage as err:
        return Reading(None, None, str(err))
    nu = planar(d[wire.ODOMETRY_TWIST])
    return _checked(stamp_ns, nu, child_frame, expected_frame, "ekf/odom twist")


def accel_rate(data: bytes, expected_frame: str) -> Reading:
    """nu_dot_i = [u_dot, v_dot, r_dot] of ekf/accel (rates of the body velocity components),
    from its bytes."""
    try:
        stamp_ns, (frame,), d = wire.ACCEL.read(data)
    except MalformedMessage as err:
        return Reading(None, None, str(err))
    return _checked(stamp_ns, planar(d[wire.ACCEL_VALUES]), frame, expected_frame, "ekf/accel")


def wrench_value(msg: WrenchStamped) -> Reading:
    w = msg.wrench
    value = np.array([w.force.x, w.force.y, w.torque.z], dtype=float)
    return _checked(stamp_to_ns(msg.header.stamp), value, "", "", "leader wrench")

"""Which reference a run was flown against: a digest the leader reports and the report matches.

The leader publishes the reference it uses in its ``/diagnostics`` (``reference`` status, key
``digest``); the run report scores the run against the recorded ``/r1/reference`` message with the
same digest, never against one some other process published (roboat_bringup.run_data).

The digest is over the trajectory on the run's clock (``t`` + start), rounded to micro-units:
times [us], x, y [um], the heading as cos/sin (so a wrapped and an unwrapped yaw agree), u, v [um/s]
and r [urad/s]. The rounding makes the message round trip (yaw -> quaternion -> yaw, seconds ->
ns) give the same digest. Pure (no rclpy): the report runs without ROS.
"""

from __future__ import annotations

import hashlib

import numpy as np

from roboat_model.trajectory import Trajectory

DIGEST_HEX = 16


def reference_digest(traj: Trajectory, start_s: float = 0.0) -> str:
    yaw = np.asarray(traj.eta[:, 2], dtype=float)
    columns = np.column_stack([np.asarray(traj.t, dtype=float) + float(start_s), traj.eta[:, 0], traj.eta[:, 1],
                               np.cos(yaw), np.sin(yaw), traj.nu])
    micro = np.rint(columns * 1e6).astype("<i8")
    return hashlib.sha256(micro.tobytes()).hexdigest()[:DIGEST_HEX]

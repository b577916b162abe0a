"""Where the leader's force chatter comes from: a run's leader replayed offline (no ROS).

The leader's controller (``roboat_leader.leader_core``, built from the run's ``params/leader.yaml``)
is fed, period by period along the recorded run, its recorded EKF estimate (``/r1/ekf/odom``) or
that estimate with parts replaced by the truth (the leader module's pose and twist computed from
``/sim/structure/odom``). Open loop: the structure moves as it did in the run, so the differences
between the replays are the leader's answers to its estimate's error, period by period. With
``estimate`` the replay reproduces the recorded command (the controller is deterministic).

    python -m roboat_testbed.leader_replay RUN_DIR [--kinds estimate,truth,...] [--set key=value ...]

``--set`` overrides a leader parameter (e.g. ``thrust_change_weight=0.1``). Kinds: ``estimate``,
``truth``, ``truth_r`` (the estimate with the true yaw rate), ``truth_velocity`` (the true body
twist), ``truth_pose``. Figures from the reference's start (``reference_start_s``) on.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np
import yaml
from rosbags.highlevel import AnyReader

from roboat_leader.leader_config import leader_config
from roboat_leader.leader_core import LeaderController
from roboat_model.kinematics import (
    local_velocity, module_pose, structure_pose_from_module, structure_velocity_from_local,
)
from roboat_model.params import load_module_params
from roboat_model.trajectory_io import load_csv
from roboat_model.vessel import wrap_angle

KINDS = ("estimate", "truth", "truth_r", "truth_velocity", "truth_pose")


def _yaw(q) -> float:  # noqa: ANN001 - rosbags message
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


def read_states(run: Path) -> tuple[dict[int, np.ndarray], dict[int, np.ndarray]]:
    """({stamp_ns: the leader's estimate [x, y, psi, u, v, r] of its module}, {stamp_ns: the
    structure's true centre-of-mass state})."""
    est: dict[int, np.ndarray] = {}
    truth: dict[int, np.ndarray] = {}
    with AnyReader([run / "bag"]) as reader:
        conns = [c for c in reader.connections if c.topic in ("/r1/ekf/odom", "/sim/structure/odom")]
        for conn, _, raw in reader.messages(connections=conns):
            msg = reader.deserialize(raw, conn.msgtype)
            stamp = msg.header.stamp.sec * 10**9 + msg.header.stamp.nanosec
            p, tw = msg.pose.pose, msg.twist.twist
            state = np.array([p.position.x, p.position.y, _yaw(p.orientation), tw.linear.x, tw.linear.y,
                              tw.angular.z])
            (est if conn.topic == "/r1/ekf/odom" else truth)[stamp] = state
    return est, truth


def replay(run: Path, kinds: tuple[str, ...] = KINDS, overrides: dict[str, object] | None = None) -> dict[str, object]:
    run = Path(run)
    values = yaml.safe_load((run / "params" / "leader.yaml").read_text())["/**"]["ros__parameters"]
    values["reference_file"] = str(run / "reference.csv")
    values.update(overrides or {})
    cfg = leader_config(values)
    module = load_module_params(cfg.module_params_file or None)
    traj = load_csv(cfg.reference_file)
    est, truth = read_states(run)
    stamps = sorted(t for t in est if t in truth)
    start_ns = int(round(cfg.reference_start_s * 1e9))
    offset = cfg.leader_offset
    errors = []
    for t in stamps:
        if t >= start_ns:
            e, q = est[t], truth[t]
            centre = np.r_[structure_pose_from_module(e[:3], offset), structure_velocity_from_local(e[3:], offset)]
            d = centre - q
            d[2] = float(wrap_angle(d[2]))
            errors.append(d)
    out: dict[str, object] = {"centre_estimate_error_sd": np.std(np.array(errors), axis=0).round(4).tolist()}
    for kind in kinds:
        leader = LeaderController(cfg, module)
        leader.set_reference(traj, cfg.reference_start_s)
        forces = []
        for t in stamps:
            eta, nu = est[t][:3].copy(), est[t][3:].copy()
            q = truth[t]
            true_eta, true_nu = module_pose(q[:3], offset), local_velocity(q[3:], offset)
            if kind == "truth":
                eta, nu = true_eta, true_nu
            elif kind == "truth_r":
                nu[2] = true_nu[2]
            elif kind == "truth_velocity":
                nu = true_nu
            elif kind == "truth_pose":
                eta = true_eta
            elif kind != "estimate":
                raise ValueError(f"unknown kind {kind!r} (known: {', '.join(KINDS)})")
            cmd = leader.step(t, eta, nu, t * 1e-9)
            if t >= start_ns:
                forces.append(cmd.wrench[:2])
        f = np.array(forces)
        out[kind] = {
            "force_sd_n": round(float(np.sqrt(np.mean(np.var(f, axis=0)))), 3),  # as metrics.leader_force_sd
            "force_x_sd_n": round(float(np.std(f[:, 0])), 3), "force_y_sd_n": round(float(np.std(f[:, 1])), 3),
            "step_change_rms_n": round(float(np.sqrt(np.mean(np.diff(f, axis=0) ** 2))), 3),
        }
    return out


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("run", type=Path)
    ap.add_argument("--kinds", default=",".join(KINDS))
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    args = ap.parse_args(argv)
    overrides = {k: yaml.safe_load(v) for k, v in (item.split("=", 1) for item in args.set)}
    for key, value in replay(args.run, tuple(args.kinds.split(",")), overrides).items():
        print(f"{key}: {value}")


if __name__ == "__main__":
    main()

"""A recorded run as numpy arrays, read from its bag with the ``rosbags`` reader (pure Python:
a run's report can be regenerated on a machine without ROS).

The reference a run is scored against is the one the leader used, never one anyone published on
``/r1/reference``: the leader reports its reference's digest (roboat_model.reference_digest) in
its ``reference`` diagnostics, and :func:`choose_reference` takes the recorded message with that
digest, else the run directory's ``reference.csv`` if it has it, else none (no tracking figures;
``reference_note`` says why). A bag whose leader reported no digest (recorded before it did) is
scored as it was: against its last recorded reference.
"""

from __future__ import annotations

import math
import re
from collections import defaultdict
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from rosbags.highlevel import AnyReader

from roboat_model.errors import ConfigError
from roboat_model.reference_digest import reference_digest
from roboat_model.trajectory import Trajectory
from roboat_model.trajectory_io import load_csv

_ROBOT = re.compile(r"^/r(\d+)/(.+)$")


def _t(stamp) -> float:  # noqa: ANN001 - rosbags message
    return stamp.sec + stamp.nanosec * 1e-9


def _yaw(q) -> float:  # noqa: ANN001
    return math.atan2(2.0 * (q.w * q.z + q.x * q.y), 1.0 - 2.0 * (q.y * q.y + q.z * q.z))


@dataclass
class Series:
    t: list[float] = field(default_factory=list)
    v: list[list[float]] = field(default_factory=list)

    def arrays(self) -> tuple[np.ndarray, np.ndarray]:
        if not self.t:
            return np.zeros(0), np.zeros((0, 3))
        t, v = np.asarray(self.t), np.asarray(self.v, dtype=float)
        order = np.argsort(t, kind="stable")
        return t[order], v[order]


@dataclass
class RunData:
    truth_t: np.ndarray
    truth_eta: np.ndarray  # structure centre of mass, map
    truth_nu: np.ndarray
    modules_t: np.ndarray
    modules_eta: np.ndarray  # T x N x 3
    wrench: dict[int, tuple[np.ndarray, np.ndarray]]  # robot -> (t, [X, Y, N])
    measured_nu: dict[int, tuple[np.ndarray, np.ndarray]]  # robot -> (t, [u, v, r]) from lidar/odom
    reference: Trajectory | None
    message_count: int
    messages_by_topic: dict[str, int]
    diagnostics: list[tuple[float, str, dict[str, str]]]
    # the leader's /r1/thrusters/command: (t, [left, right, anterior, rear] thrusts [N]) per period
    leader_thrust: tuple[np.ndarray, np.ndarray] = field(default_factory=lambda: (np.zeros(0), np.zeros((0, 4))))
    reference_note: str = ""  # which reference the run is scored against, and why
    # robot -> (t, [u, v, r]) of its own estimate (ekf/odom twist): the velocities the figures draw
    estimated_nu: dict[int, tuple[np.ndarray, np.ndarray]] = field(default_factory=dict)


LEADER_COMMAND = "/r1/thrusters/command"
WANTED = ("/sim/structure/odom", "/sim/modules/poses", "/r1/reference", "/diagnostics", LEADER_COMMAND)
LEADER_REFERENCE_STATUS = "/r1/leader: reference"


def leader_reference(diagnostics: list[tuple[float, str, dict[str, str]]]) -> tuple[str | None, float]:
    """(digest, start [s]) of the reference the leader last reported using; digest None when it
    never reported one (an older bag), "" when it reported having none."""
    reports = [(t, kv) for t, name, kv in diagnostics if name == LEADER_REFERENCE_STATUS and "digest" in kv]
    if not reports:
        return None, 0.0
    named = [(t, kv) for t, kv in reports if kv["digest"]]
    if not named:
        return "", 0.0
    _t, kv = max(named, key=lambda item: item[0])
    try:
        start = float(kv.get("start_s", "0"))
    except ValueError:
        start = 0.0
    return kv["digest"], start


def choose_reference(recorded: list[Trajectory], digest: str | None, start_s: float,
                     csv: Trajectory | None) -> tuple[Trajectory | None, str]:
    """The reference the leader used and a note on where it came from (see the module's doc)."""
    if digest is None:
        chosen = recorded[-1] if recorded else csv
        return chosen, "the leader reported no reference digest: the last recorded reference, unverified"
    if not digest:
        return None, "the leader reported no reference in use: no tracking figures"
    for traj in reversed(recorded):
        if reference_digest(traj) == digest:
            return traj, f"/r1/reference with the leader's digest {digest}"
    if csv is not None:
        shifted = Trajectory(csv.t + start_s, csv.eta, csv.nu)
        if reference_digest(shifted) == digest:
            return shifted, f"reference.csv, matching the leader's digest {digest}"
    return None, (f"no recorded reference matches the leader's digest {digest} ({len(recorded)} recorded): "
                  "no tracking figures")


def read_run(run_dir: Path) -> RunData:
    bag = Path(run_dir) / "bag"
    truth, meas, est, wrench, thrust = Series(), defaultdict(Series), defaultdict(Series), defaultdict(Series), Series()
    mod_t: list[float] = []
    mod_eta: list[list[list[float]]] = []
    recorded: list[Trajectory] = []
    diagnostics: list[tuple[float, str, dict[str, str]]] = []
    with AnyReader([bag]) as reader:
        total = reader.message_count
        by_topic: dict[str, int] = defaultdict(int)
        conns = []
        for c in reader.connections:
            by_topic[c.topic] += c.msgcount
            m = _ROBOT.match(c.topic)
            if c.topic in WANTED or (m and m.group(2) in ("wrench", "lidar/odom", "ekf/odom")):
                conns.append(c)
        for conn, _log_ns, raw in reader.messages(connections=conns):
            msg = reader.deserialize(raw, conn.msgtype)
            topic = conn.topic
            if topic == "/sim/structure/odom":
                p, tw = msg.pose.pose, msg.twist.twist
                truth.t.append(_t(msg.header.stamp))
                truth.v.append([p.position.x, p.position.y, _yaw(p.orientation), tw.linear.x, tw.linear.y, tw.angular.z])
            elif topic == "/sim/modules/poses":
                mod_t.append(_t(msg.header.stamp))
                mod_eta.append([[p.position.x, p.position.y, _yaw(p.orientation)] for p in msg.poses])
            elif topic == "/r1/reference":
                traj = _trajectory(msg)
                if traj is not None:
                    recorded.append(traj)
            elif topic == LEADER_COMMAND:
                thrust.t.append(_t(msg.header.stamp))
                thrust.v.append([float(f) for f in msg.effort])
            elif topic == "/diagnostics":
                for st in msg.status:
                    diagnostics.append((_t(msg.header.stamp), st.name, {kv.key: kv.value for kv in st.values}))
            else:
                k, what = _ROBOT.match(topic).groups()
                if what == "wrench":
                    w = msg.wrench
                    wrench[int(k)].t.append(_t(msg.header.stamp))
                    wrench[int(k)].v.append([w.force.x, w.force.y, w.torque.z])
                else:
                    tw = msg.twist.twist
                    series = meas[int(k)] if what == "lidar/odom" else est[int(k)]
                    series.t.append(_t(msg.header.stamp))
                    series.v.append([tw.linear.x, tw.linear.y, tw.angular.z])
    csv_path = Path(run_dir) / "reference.csv"
    csv = load_csv(csv_path) if csv_path.exists() else None
    reference, note = choose_reference(recorded, *leader_reference(diagnostics), csv)
    tt, tv = truth.arrays()
    order = np.argsort(mod_t, kind="stable") if mod_t else []
    leader_thrust = thrust.arrays() if thrust.t else (np.zeros(0), np.zeros((0, 4)))
    return RunData(
        truth_t=tt, truth_eta=tv[:, :3] if len(tv) else np.zeros((0, 3)), truth_nu=tv[:, 3:] if len(tv) else np.zeros((0, 3)),
        modules_t=np.asarray(mod_t)[order] if mod_t else np.zeros(0),
        modules_eta=np.asarray(mod_eta, dtype=float)[order] if mod_eta else np.zeros((0, 0, 3)),
        wrench={k: s.arrays() for k, s in sorted(wrench.items())},
        measured_nu={k: s.arrays() for k, s in sorted(meas.items())},
        reference=reference, message_count=total, messages_by_topic=dict(sorted(by_topic.items())), diagnostics=diagnostics,
        leader_thrust=leader_thrust, reference_note=note,
        estimated_nu={k: s.arrays() for k, s in sorted(est.items())},
    )


def _trajectory(msg) -> Trajectory | None:  # noqa: ANN001
    rows = []
    for p in msg.points:
        if not p.transforms or not p.velocities:
            return None
        tf, tw = p.transforms[0], p.velocities[0]
        rows.append([p.time_from_start.sec + p.time_from_start.nanosec * 1e-9, tf.translation.x, tf.translation.y,
                     _yaw(tf.rotation), tw.linear.x, tw.linear.y, tw.angular.z])
    if len(rows) < 2:
        return None
    data = np.asarray(rows)
    start = _t(msg.header.stamp)
    try:
        return Trajectory(data[:, 0] + start, data[:, 1:4], data[:, 4:7])
    except ConfigError:  # not a trajectory (times not increasing): no leader would have used it
        return None

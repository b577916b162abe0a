"""Test-side helpers of the plant's node tests (imported by test_plant_*.py; holds no tests).

* :class:`LockstepResponder` plays every robot's controller by the lockstep protocol: on each
  robot's LiDAR odometry sample stamped at a period boundary t_k it publishes that robot's
  ``thrusters/command`` stamped t_k, from a policy ``(k, t_ns, odom) -> efforts | JointState | None``.
* :class:`Recorder` keeps every ground-truth and sensor message it receives (deep queues, so a
  single-threaded executor that takes one message per topic per round loses nothing).
* :func:`run_lockstep` starts a plant with autostart false, waits until every topic matched, calls
  ``/sim/start`` and spins until the plant reports finished.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

import numpy as np
from nav_msgs.msg import Odometry
from rclpy.qos import QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_srvs.srv import Trigger

from roboat_runtime.contract import THRUSTER_NAMES, topic, topic_name
from roboat_runtime.ros.qos import message_class, qos_profile

from roboat_sim.plant_node import PlantNode

DEEP = QoSProfile(depth=10_000, reliability=ReliabilityPolicy.RELIABLE)
T_NS = 100_000_000
Policy = Callable[[int, int, Odometry], Any]


def stamp_of(msg: Any) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def command(efforts, names=THRUSTER_NAMES) -> JointState:
    msg = JointState()
    msg.name = list(names)
    msg.effort = [float(e) for e in efforts]
    return msg


class LockstepResponder:
    def __init__(self, ros: Any, robots: int, policy: Policy, period_ns: int = T_NS) -> None:
        self.node = ros.node("responder")
        self.policy = policy
        self.period_ns = period_ns
        self.sent: list[tuple[int, int]] = []  # (robot k, stamp)
        spec = topic("thrust_command")
        self.pubs = [
            self.node.create_publisher(message_class(spec.msg_type), topic_name("thrust_command", k),
                                       qos_profile(spec.qos))
            for k in range(1, robots + 1)
        ]
        self.subs = [
            self.node.create_subscription(Odometry, topic_name("lidar_odom", k),
                                          lambda msg, k=k: self._on_odom(k, msg), DEEP)
            for k in range(1, robots + 1)
        ]

    def _on_odom(self, k: int, odom: Odometry) -> None:
        t = stamp_of(odom)
        if t % self.period_ns:
            return
        out = self.policy(k, t, odom)
        if out is None:
            return
        msg = out if isinstance(out, JointState) else command(out)
        msg.header.stamp = odom.header.stamp
        self.pubs[k - 1].publish(msg)
        self.sent.append((k, t))


class Recorder:
    TRUTH = ("truth_structure", "truth_structure_accel", "truth_modules", "truth_thrust", "clock")

    def __init__(self, ros: Any, robots: int, diagnostics: bool = False) -> None:
        self.node = ros.node("recorder")
        self.msgs: dict[str, list[Any]] = {}
        self._subs = []
        for key in self.TRUTH + (("diagnostics",) if diagnostics else ()):
            self._listen(key, topic_name(key))
        for k in range(1, robots + 1):
            for key in ("imu", "lidar_odom"):
                self._listen(f"{key}{k}", topic_name(key, k), topic(key).msg_type)

    def _listen(self, key: str, name: str, msg_type: str | None = None) -> None:
        self.msgs[key] = []
        cls = message_class(msg_type or topic(key).msg_type)
        self._subs.append(self.node.create_subscription(cls, name, self.msgs[key].append, DEEP))

    def by_stamp(self, key: str) -> dict[int, Any]:
        return {stamp_of(m): m for m in self.msgs[key]}


@dataclass
class Run:
    plant: PlantNode
    responder: LockstepResponder
    recorder: Recorder

    def close(self, ros: Any) -> None:
        """Destroy this run's nodes, so another run can follow in the same test."""
        for node in (self.plant, self.responder.node, self.recorder.node):
            ros.executor.remove_node(node)
            ros.nodes.remove(node)
            node.destroy_node()

    def truth_rows(self) -> np.ndarray:
        """(periods + 1) x 8: t, x, y, qz, qw, u, v, r of /sim/structure/odom in stamp order."""
        rows = []
        for t, m in sorted(self.recorder.by_stamp("truth_structure").items()):
            p, tw = m.pose.pose, m.twist.twist
            rows.append([t, p.position.x, p.position.y, p.orientation.z, p.orientation.w,
                         tw.linear.x, tw.linear.y, tw.angular.z])
        return np.array(rows)


def matched(plant: PlantNode, recorder: Recorder) -> bool:
    pubs_ok = all(p.get_subscription_count() >= 2 for p in plant._odom_pubs)  # responder + recorder
    truth_ok = all(p.get_subscription_count() >= 1 for p in plant._truth_pubs.values())
    cmds_ok = all(s.get_publisher_count() >= 1 for s in plant._command_subs)
    return pubs_ok and truth_ok and cmds_ok and all(
        s.get_publisher_count() >= 1 for s in recorder._subs if "diagnostics" not in s.topic_name
    )


def expected_counts(plant: PlantNode, periods: int) -> dict[str, int]:
    """Messages a lockstep run of ``periods`` periods publishes on each recorded topic."""
    counts = {"truth_structure": periods + 1, "truth_structure_accel": periods + 1, "truth_modules": periods + 1,
              "truth_thrust": periods, "clock": periods + 1}
    for k in range(1, plant.cfg.robots + 1):
        counts[f"imu{k}"] = periods * plant.cfg.imu.den + 1
        counts[f"lidar_odom{k}"] = periods * plant.cfg.odom.den + 1
    return counts


def call_start(ros: Any, client_node: Any) -> Trigger.Response:
    client = client_node.create_client(Trigger, "/sim/start")
    assert ros.spin_until(client.service_is_ready, 10.0), "/sim/start not available"
    future = client.call_async(Trigger.Request())
    assert ros.spin_until(future.done, 10.0), "/sim/start did not answer"
    return future.result()


def run_lockstep(
    ros: Any,
    params: dict[str, Any],
    policy: Policy,
    robots: int,
    duration_s: float,
    diagnostics: bool = False,
    timeout_s: float = 30.0,
) -> Run:
    plant = ros.make(PlantNode, namespace="sim",
                     params={"mode": "lockstep", "autostart": False, "duration_s": duration_s} | params)
    assert plant.cfg.robots == robots
    responder = LockstepResponder(ros, robots, policy)
    recorder = Recorder(ros, robots, diagnostics)
    assert ros.spin_until(lambda: matched(plant, recorder), 10.0), "topics did not match"
    assert call_start(ros, responder.node).success
    periods = int(round(duration_s * 1e9)) // T_NS
    expected = expected_counts(plant, periods)
    done = ros.spin_until(
        lambda: plant.core.finished and all(len(recorder.msgs[k]) >= n for k, n in expected.items()), timeout_s
    )
    got = {k: len(recorder.msgs[k]) for k in expected}
    assert done, f"plant at {plant.core.sim_time_s:.2f} s of {duration_s} s; expected {expected}, got {got}"
    return Run(plant, responder, recorder)

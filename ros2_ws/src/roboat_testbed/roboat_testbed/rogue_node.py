"""A hostile process on the team's domain: ``run --fault rogue:ROBOT@T1-T2`` and the tests of docs/security.md.

It is not part of the team and has no command key. Between sim times ``--from-s`` and ``--to-s``
(on ``/clock``, the newest time it saw) it publishes on ``/r<robot>/thrusters/command``, for every
``/clock`` tick, two commands stamped with that time: all-NaN efforts and 1e6 N on every thruster
(the period the plant waits for, so only the missing tag tells them apart). Optionally:

* ``--reference``: once, at ``--from-s``, a latched ``/r1/reference`` 50 m away (the leader reads
  its own file: the run report must not score against this one);
* ``--clock-back``: on every tick, a ``/clock`` one second behind the plant's.

    python -m roboat_testbed.rogue_node --robot 2 --from-s 5 --to-s 15 [--reference] [--clock-back] [--spec SPEC]

With ``--spec`` (the orchestrator's ``--fault rogue``) it records on ``/roboat/faults`` when its
window began and, once past it, how many commands it sent (``roboat_runtime.ros.fault_events``).

It needs the team's ``ROS_DOMAIN_ID`` and ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST`` in its
environment (the caller's child environment). On exit it prints one JSON line of what it sent.
"""

from __future__ import annotations

import argparse
import json
import math
import signal
import sys

import numpy as np
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from diagnostic_msgs.msg import DiagnosticStatus
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState
from trajectory_msgs.msg import MultiDOFJointTrajectory

from roboat_model.trajectory import Trajectory
from roboat_runtime.contract import topic, topic_name
from roboat_runtime.ros.cdr import clock_ns
from roboat_runtime.ros.convert import ns_to_stamp, thrust_command_msg
from roboat_runtime.ros.fault_events import fault_status
from roboat_runtime.ros.qos import qos_profile
from roboat_runtime.ros.trajectory_msg import trajectory_to_msg

HUGE_N = 1e6
OFFSET_M = 50.0


def foreign_reference(start_s: float) -> MultiDOFJointTrajectory:
    t = np.array([0.0, 60.0])
    eta = np.array([[OFFSET_M, OFFSET_M, 0.0], [OFFSET_M + 6.0, OFFSET_M, 0.0]])
    nu = np.array([[0.1, 0.0, 0.0], [0.1, 0.0, 0.0]])
    return trajectory_to_msg(Trajectory(t, eta, nu), start_s, dt=None)


class Rogue(Node):
    def __init__(self, robot: int, from_s: float, to_s: float, reference: bool, clock_back: bool,
                 spec: str = "") -> None:
        super().__init__("rogue", namespace="intruder")
        self.robot, self.from_ns, self.to_ns = robot, int(from_s * 1e9), int(to_s * 1e9)
        self.sent = {"commands": 0, "references": 0, "clocks": 0}
        self._newest_ns = -1
        self._frame = f"r{robot}/base_link"
        self._command = self.create_publisher(JointState, topic_name("thrust_command", robot),
                                              qos_profile(topic("thrust_command").qos))
        self._reference = self.create_publisher(MultiDOFJointTrajectory, topic_name("reference", 1),
                                                qos_profile(topic("reference").qos)) if reference else None
        self._clock = self.create_publisher(Clock, "/clock", qos_profile("clock")) if clock_back else None
        self.create_subscription(Clock, "/clock", self._on_clock, qos_profile("clock"), raw=True)
        self._spec = spec
        self._events = self.create_publisher(DiagnosticStatus, topic_name("faults"),
                                             qos_profile(topic("faults").qos)) if spec else None
        self._window = "before"  # before, inside, after

    def _record(self, t_ns: int) -> None:
        """The fault record of the window's start and end (``--spec`` only)."""
        if self._events is None:
            return
        if self._window == "inside":
            what = f"a foreign publisher sends NaN and {HUGE_N:g} N commands on {self._command.topic_name}"
            self._events.publish(fault_status(self._spec, "rogue", self.robot, what, t_ns * 1e-9))
        else:
            what = f"the foreign publisher stopped after {self.sent['commands']} commands"
            self._events.publish(fault_status(self._spec, "rogue", self.robot, what, t_ns * 1e-9,
                                              commands=self.sent["commands"]))

    def _on_clock(self, data: bytes) -> None:
        t_ns = clock_ns(data)
        if t_ns <= self._newest_ns:
            return  # our own step back, or a repeat
        self._newest_ns = t_ns
        window = "before" if t_ns < self.from_ns else "inside" if t_ns <= self.to_ns else "after"
        if window != self._window:
            self._window = window
            self._record(t_ns)
        if window != "inside":
            return
        for efforts in ([math.nan] * 4, [HUGE_N] * 4):
            self._command.publish(thrust_command_msg(t_ns, self._frame, efforts))
            self.sent["commands"] += 1
        if self._reference is not None and self.sent["references"] == 0:
            self._reference.publish(foreign_reference(t_ns * 1e-9))
            self.sent["references"] += 1
        if self._clock is not None and t_ns >= 1_000_000_000:
            self._clock.publish(Clock(clock=ns_to_stamp(t_ns - 1_000_000_000)))
            self.sent["clocks"] += 1


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--robot", type=int, required=True)
    parser.add_argument("--from-s", type=float, default=0.0)
    parser.add_argument("--to-s", type=float, default=math.inf)
    parser.add_argument("--reference", action="store_true")
    parser.add_argument("--clock-back", action="store_true")
    parser.add_argument("--spec", default="", help="the --fault spec: record the window on /roboat/faults")
    args = parser.parse_args(argv)
    rclpy.init()
    node = Rogue(args.robot, args.from_s, min(args.to_s, 1e9), args.reference, args.clock_back, args.spec)
    signal.signal(signal.SIGTERM, lambda *_: rclpy.try_shutdown())
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        print(json.dumps(node.sent), flush=True)
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())

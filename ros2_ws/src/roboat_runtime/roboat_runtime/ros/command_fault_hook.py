"""Where a robot's injected command faults happen: its own ``thrusters/command`` publication.

``ContractNode.contract_publisher("thrust_command")`` passes its publisher through
:func:`with_command_faults`; when ``ROBOAT_COMMAND_FAULTS`` (roboat_runtime.command_faults) names
this node's robot, the publisher it returns

* replaces the efforts of the commands stamped in a ``nan`` fault's second by NaN (the header, so
  the period they claim, stays), and
* publishes every command ``delay`` ms (wall clock) after the controller made it, in order, from a
  thread of its own (the controller's callback is not held up);

and records each fault on ``/roboat/faults`` (its start, and for nan how many commands it made
NaN). Without faults for its robot the node's own publisher comes back unchanged.
"""

from __future__ import annotations

import math
import os
import threading
import time
from collections import deque
from typing import Any

from roboat_runtime.command_faults import ENV, CommandFaultSchedule, faults_for
from roboat_runtime.ros.cdr import MalformedMessage, read_joint_state
from roboat_runtime.ros.convert import thrust_command_msg
from roboat_runtime.ros.fault_events import fault_status

NS_PER_S = 1_000_000_000


def robot_of(namespace: str) -> int | None:
    """``/r2`` -> 2; None outside a robot's namespace."""
    ns = namespace.strip("/")
    return int(ns[1:]) if ns[:1] == "r" and ns[1:].isdigit() else None


def with_command_faults(node: Any, publisher: Any) -> Any:
    """``publisher`` itself, or a :class:`FaultyCommandPublisher` around it."""
    robot = robot_of(node.get_namespace())
    spec = os.environ.get(ENV, "")
    if robot is None or not spec:
        return publisher
    schedule = CommandFaultSchedule(faults_for(spec, robot))
    return FaultyCommandPublisher(node, publisher, robot, schedule) if schedule.any else publisher


class FaultyCommandPublisher:
    def __init__(self, node: Any, publisher: Any, robot: int, schedule: CommandFaultSchedule) -> None:
        self._node = node
        self._pub = publisher
        self.topic_name: str = publisher.topic_name
        self.robot = robot
        self.schedule = schedule
        # lockstep stamps are the run's time from 0; real-time ones count from the first command
        self._origin_ns: int | None = 0 if node.get_parameter("use_sim_time").value else None
        self._events = node.contract_publisher("faults")
        self._open: dict[str, float] = {}  # nan fault spec -> its first NaN command's time
        self._queue: deque[tuple[float, Any]] = deque()
        self._wake = threading.Condition()
        if schedule.delay_s > 0.0:
            threading.Thread(target=self._send_delayed, name="command-delay", daemon=True).start()
            self._record(f"delay:{robot}:{schedule.delay_s * 1e3:g}", "delay",
                         f"every command published {schedule.delay_s * 1e3:g} ms late", None)

    def _record(self, spec: str, kind: str, what: str, t_s: float | None, **values: Any) -> None:
        self._events.publish(fault_status(spec, kind, self.robot, what, t_s, **values))

    def publish(self, data: Any) -> None:
        data = self._with_nan(data)
        if self.schedule.delay_s <= 0.0:
            self._pub.publish(data)
            return
        with self._wake:
            self._queue.append((time.monotonic() + self.schedule.delay_s, data))
            self._wake.notify()

    def _with_nan(self, data: Any) -> Any:
        if not self.schedule.nans:
            return data
        try:
            stamp_ns, frame, _names, _efforts = read_joint_state(data)
        except MalformedMessage:
            return data
        if self._origin_ns is None:
            self._origin_ns = stamp_ns
        t_s = (stamp_ns - self._origin_ns) / NS_PER_S
        fault = self.schedule.nan_fault(stamp_ns, self._origin_ns)
        for spec in [s for s in self._open if fault is None or fault.spec != s]:
            self._record(spec, "nan", f"{self.schedule.nan_sent[spec]} NaN commands sent, then its own again",
                         t_s, commands=self.schedule.nan_sent[spec])
            del self._open[spec]
        if fault is None:
            return data
        if fault.spec not in self._open and self.schedule.nan_sent[fault.spec] == 0:
            self._open[fault.spec] = t_s
            self._record(fault.spec, "nan", "commands with NaN efforts from here", t_s)
        self.schedule.nan_sent[fault.spec] += 1
        return thrust_command_msg(stamp_ns, frame, [math.nan] * 4)

    def _send_delayed(self) -> None:
        while True:
            with self._wake:
                while not self._queue:
                    self._wake.wait()
                due, data = self._queue[0]
            wait = due - time.monotonic()
            if wait > 0.0:
                time.sleep(wait)
            with self._wake:
                self._queue.popleft()
            try:
                self._pub.publish(data)
            except Exception:  # noqa: BLE001 - the node is shutting down: the late command is lost
                return

    def get_subscription_count(self) -> int:
        return self._pub.get_subscription_count()

    def wait_for_all_acked(self, timeout_s: float) -> bool:
        return self._pub.wait_for_all_acked(timeout_s)

"""A use_sim_time node's clock that only moves forward: a foreign ``/clock`` going back is ignored.

rclpy's TimeSource sets the node's ROS time to every ``/clock`` message it receives, from any
publisher: a second publisher replaying older times throws the node's time back and forth (the
leader then finds its estimates "stale" and holds). In lockstep only the plant publishes
``/clock`` and its time never decreases, so a step back can only come from someone else: the
guard takes over the node's ``/clock`` subscription (deeper than rclpy's depth 1, so a flood of
foreign messages cannot push the plant's out of the queue), ignores any time before the newest one
it accepted, and counts it (``backward_steps``; logged at most once a second). A foreign time
*ahead* of the plant's cannot be told from the plant's own (Clock carries nothing to sign):
docs/security.md says what that can still do.

rclpy Jazzy keeps a node's TimeSource in ``Node._time_source``; ``detach_node`` (public) drops
its subscription and leaves the node's clock on ROS time, which the guard then sets with the
public ``set_ros_time_override``.
"""

from __future__ import annotations

from typing import Any

from rclpy.clock_type import ClockType
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.time import Time
from rosgraph_msgs.msg import Clock

from roboat_runtime.contract import QOS
from roboat_runtime.rejects import RejectCounter
from roboat_runtime.ros.cdr import MalformedMessage, clock_ns

CLOCK_TOPIC = "/clock"


class MonotonicTime:
    """The newest accepted time [ns]; :meth:`offer` is False (and counts) for a step back."""

    def __init__(self) -> None:
        self.now_ns: int | None = None
        self.backward_steps = 0

    def offer(self, t_ns: int) -> bool:
        if self.now_ns is not None and t_ns < self.now_ns:
            self.backward_steps += 1
            return False
        self.now_ns = t_ns
        return True


class SimClockGuard:
    def __init__(self, node: Any) -> None:
        self._node = node
        self.time = MonotonicTime()
        self.malformed = 0
        self._log = RejectCounter()
        node._time_source.detach_node()  # noqa: SLF001 - rclpy has no public accessor
        # best effort as rclpy's own time source, but deep: with depth 1 a second publisher's
        # message displaces the plant's between two spins, and the node's time lags behind
        depth = QOS["clock"].depth
        self._sub = node.create_subscription(
            Clock, CLOCK_TOPIC, self._on_clock, QoSProfile(depth=depth, reliability=ReliabilityPolicy.BEST_EFFORT),
            raw=True)

    @property
    def backward_steps(self) -> int:
        return self.time.backward_steps

    def _on_clock(self, data: bytes) -> None:
        try:
            t_ns = clock_ns(data)
        except MalformedMessage:
            self.malformed += 1
            return
        before = self.time.now_ns
        if self.time.offer(t_ns):
            self._node.get_clock().set_ros_time_override(Time(nanoseconds=t_ns, clock_type=ClockType.ROS_TIME))
            return
        line = self._log.reject("/clock", f"a time {(before - t_ns) * 1e-9:.3f} s before the newest one: "
                                          "not the plant's (ignored)")
        if line:
            self._node.get_logger().warning(line)

"""The orchestrator's own node: watches the graph, starts the plant, follows sim time and the
structure's ground truth for the progress line. It is not a robot: it may read /sim/... ."""

from __future__ import annotations

import threading
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticStatus
from nav_msgs.msg import Odometry
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.node import Node
from rosgraph_msgs.msg import Clock
from std_srvs.srv import Trigger

from roboat_runtime import contract
from roboat_runtime.ros.convert import pose_to_eta, to_sec
from roboat_runtime.ros.qos import qos_profile

MATCHES_QUEUE = 5000  # one report per node and match change: a canal65 run recorded 724 of them


class RunMonitor:
    def __init__(self, domain_id: int, follow_truth: bool, follow_clock: bool) -> None:
        """Run time is followed on /clock (lockstep), the ground truth (a simulated plant) or, with
        neither (real boats in real time), the leader's estimate; it counts from the first stamp
        seen, so wall-clock stamps work as well as simulated time."""
        self.context = Context()
        rclpy.init(context=self.context, domain_id=domain_id)
        self.node = Node("orchestrator", context=self.context)
        self._lock = threading.Lock()
        self._first_s: float | None = None
        self.sim_time_s: float | None = None  # since the first stamp
        self.truth: tuple[float, list[float]] | None = None  # (time since the first stamp, eta)
        if follow_clock:
            self.node.create_subscription(Clock, "/clock", self._on_clock, qos_profile("clock"))
        if follow_truth:
            self.node.create_subscription(
                Odometry, contract.topic_name("truth_structure"), self._on_truth, qos_profile("state")
            )
        if not (follow_truth or follow_clock):
            self.node.create_subscription(
                Odometry, contract.topic_name("ekf_odom", 1), self._on_estimate, qos_profile("state")
            )
        self._matches: dict[str, dict[str, int]] = {}  # node -> {topic: matched subscriptions}
        # latched, and deep: one sample per writer (node) arrives at once, the depth is per reader
        matches_qos = qos_profile("latched")
        matches_qos.depth = MATCHES_QUEUE
        self.node.create_subscription(DiagnosticStatus, contract.topic_name("publisher_matches"),
                                      self._on_matches, matches_qos)
        self._start = self.node.create_client(Trigger, "/sim/start")
        self._stop_drivers = None if follow_truth else self.node.create_client(Trigger, "/sim/stop")
        self._recorder_ready = self.node.create_client(Trigger, "/recorder/ready")
        self._executor = SingleThreadedExecutor(context=self.context)
        self._executor.add_node(self.node)
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._spin, name="monitor", daemon=True)
        self._thread.start()

    def _spin(self) -> None:
        while not self._stop.is_set():
            try:
                self._executor.spin_once(timeout_sec=0.05)
            except Exception:  # noqa: BLE001 - the context was shut down under us
                return

    def _elapsed(self, stamp_s: float) -> float:
        if self._first_s is None:
            self._first_s = stamp_s
        elapsed = stamp_s - self._first_s
        if self.sim_time_s is None or elapsed > self.sim_time_s:
            self.sim_time_s = elapsed
        return elapsed

    def _on_clock(self, msg: Clock) -> None:
        with self._lock:
            self._elapsed(to_sec(msg.clock))

    def _on_estimate(self, msg: Odometry) -> None:
        with self._lock:
            self._elapsed(to_sec(msg.header.stamp))

    def _on_truth(self, msg: Odometry) -> None:
        with self._lock:
            self.truth = (self._elapsed(to_sec(msg.header.stamp)), pose_to_eta(msg.pose.pose).tolist())

    def _on_matches(self, msg: DiagnosticStatus) -> None:
        counts = {kv.key: int(kv.value) for kv in msg.values if kv.value.isdigit()}
        with self._lock:
            self._matches[msg.name] = counts

    def publisher_matches(self) -> dict[str, dict[str, int]]:
        """The latest report of every node: node -> {topic: subscriptions DDS matched}."""
        with self._lock:
            return {node: dict(counts) for node, counts in self._matches.items()}

    def latest(self) -> tuple[float | None, tuple[float, list[float]] | None]:
        with self._lock:
            return self.sim_time_s, self.truth

    # -- graph --------------------------------------------------------------------------------
    def missing(self, expectations: dict[str, tuple[int, int]]) -> list[str]:
        """What the graph does not show yet, as 'topic: 0/1 publishers' lines."""
        gaps = []
        for topic_name, (pubs, subs) in expectations.items():
            have_pub = self.node.count_publishers(topic_name)
            have_sub = self.node.count_subscribers(topic_name)
            if have_pub < pubs:
                gaps.append(f"{topic_name}: {have_pub}/{pubs} publishers")
            elif have_sub < subs:
                gaps.append(f"{topic_name}: {have_sub}/{subs} subscribers")
        return gaps

    def start_plant(self, timeout_s: float) -> tuple[bool, str]:
        """Call /sim/start until it succeeds (the plant refuses while its publishers are unmatched)."""
        return self._trigger_until(self._start, "/sim/start", timeout_s)

    def stop_drivers(self, timeout_s: float) -> tuple[bool, str]:
        """--plant none: call the drivers' /sim/stop (docs/drivers.md), so they publish nothing
        while the team shuts down, as the plant is stopped first."""
        if self._stop_drivers is None:
            return False, "a simulated plant: no drivers"
        return self._trigger_until(self._stop_drivers, "/sim/stop", timeout_s)

    def recorder_ready(self, timeout_s: float) -> tuple[bool, str]:
        """Ask the recorder until every one of its subscriptions has matched a publisher."""
        return self._trigger_until(self._recorder_ready, "/recorder/ready", timeout_s)

    def _trigger_until(self, client: object, name: str, timeout_s: float) -> tuple[bool, str]:
        end = time.monotonic() + timeout_s
        message = f"service {name} not available"
        while time.monotonic() < end:
            if not client.wait_for_service(timeout_sec=0.5):
                continue
            future = client.call_async(Trigger.Request())
            while not future.done() and time.monotonic() < end:
                time.sleep(0.02)
            if future.done() and future.result() is not None:
                if future.result().success:
                    return True, future.result().message
                message = future.result().message
            time.sleep(0.1)
        return False, message

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2.0)
        self._executor.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)

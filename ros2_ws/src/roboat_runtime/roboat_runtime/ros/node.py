"""Base class of every Roboat node: contract-aware publishers and subscriptions, counted."""

from __future__ import annotations

import sys
import time
from collections import Counter
from typing import Any, Callable, Sequence

from diagnostic_msgs.msg import DiagnosticStatus, KeyValue
from rclpy.duration import Duration
from rclpy.event_handler import PublisherEventCallbacks
from rclpy.node import Node

from roboat_runtime.contract import topic
from roboat_runtime.diagnostics import publish_phase_s
from roboat_runtime.paramspec import ParamSpec
from roboat_runtime.ros.command_fault_hook import with_command_faults
from roboat_runtime.ros.params import declare_parameters
from roboat_runtime.ros.qos import message_class, qos_profile
from roboat_runtime.ros.sim_clock import SimClockGuard

FLUSH_POLL_S = 0.02  # the exit flush's polling interval
FLUSH_MAX_S = 30.0  # ... and its bound (the orchestrator's SIGINT allowance is longer)


class CountedPublisher:
    """A publisher that counts what it sent to at least one matched subscriber (the recorder
    compares these counts with what it got; a message nobody could receive yet, e.g. diagnostics
    before the recorder matched, is not one the recorder missed)."""

    def __init__(self, publisher: Any, counts: Counter[str]) -> None:
        self._pub = publisher
        self._counts = counts
        self._matched = False
        self.topic_name: str = publisher.topic_name

    def publish(self, msg: Any) -> None:
        self._pub.publish(msg)
        # ask the middleware only until the first subscriber matched, not on every message
        self._matched = self._matched or self._pub.get_subscription_count() > 0
        if self._matched:
            self._counts[self.topic_name] += 1

    def get_subscription_count(self) -> int:
        return self._pub.get_subscription_count()

    def wait_for_all_acked(self, timeout_s: float) -> bool:
        return self._pub.wait_for_all_acked(Duration(nanoseconds=int(timeout_s * 1e9)))


class ContractNode(Node):
    """A node whose topics come from ``roboat_runtime.contract`` by key."""

    def __init__(self, node_name: str, namespace: str | None = None, **kwargs: Any) -> None:
        super().__init__(node_name, namespace=namespace or "", **kwargs)
        self.published: Counter[str] = Counter()
        self._counted: list[CountedPublisher] = []
        self._matches_pub: Any = None
        # use_sim_time: the node's time only moves forward, whoever else publishes /clock
        self.clock_guard = SimClockGuard(self) if self.get_parameter("use_sim_time").value else None

    def declare_specs(self, specs: Sequence[ParamSpec]) -> dict[str, Any]:
        return declare_parameters(self, specs, owner=self.get_name())

    @property
    def robot_frame(self) -> str:
        """``r<k>/base_link`` for a node in robot namespace ``/r<k>``."""
        return f"{self.get_namespace().strip('/')}/base_link"

    def _topic_name(self, key: str, robot_index: int | None) -> str:
        spec = topic(key)
        if spec.per_robot and robot_index is None:
            if self.get_namespace() in ("", "/"):
                raise ValueError(f"{key!r} is a per-robot topic: run the node in a robot namespace or give robot_index")
            return spec.name  # relative: resolves in this node's namespace
        return spec.resolve(robot_index)

    def contract_publisher(self, key: str, robot_index: int | None = None) -> CountedPublisher:
        """Publisher for contract topic ``key``; per-robot topics resolve in the node's own
        namespace unless ``robot_index`` names another robot (the plant serves every robot)."""
        spec = topic(key)
        pub = self.create_publisher(
            message_class(spec.msg_type), self._topic_name(key, robot_index), qos_profile(spec.qos),
            event_callbacks=PublisherEventCallbacks(matched=lambda _status: self.report_matches()),
        )
        counted = CountedPublisher(pub, self.published)
        self._counted.append(counted)
        self.report_matches()
        # run --fault nan/delay: made faulty where the robot publishes them (its own hook)
        return with_command_faults(self, counted) if key == "thrust_command" else counted

    def report_matches(self) -> None:
        """Publish (latched) how many subscriptions DDS matched to each contract publisher: the
        orchestrator starts the plant once these reach what the graph shows."""
        if self._matches_pub is None:
            spec = topic("publisher_matches")
            self._matches_pub = self.create_publisher(message_class(spec.msg_type), spec.name, qos_profile(spec.qos))
        self._matches_pub.publish(DiagnosticStatus(
            level=DiagnosticStatus.OK, name=self.get_fully_qualified_name(), message="publisher matches",
            values=[KeyValue(key=p.topic_name, value=str(p.get_subscription_count())) for p in self._counted],
        ))

    def flush_publishers(self, max_s: float | None = None) -> bool:
        """Wait until every reliable subscriber acknowledged what we sent (a process that exits
        right after publishing would otherwise drop its last samples: a recorder seconds behind
        on a loaded machine takes each publisher's last samples only at the end of its backlog,
        so there is no earlier sign of progress to wait for). All publishers are polled together
        in rounds, at most ``max_s`` in all. Topics still unacknowledged are named on stderr, so
        a drop has its cause."""
        max_s = FLUSH_MAX_S if max_s is None else max_s
        deadline = time.monotonic() + max_s
        pending = list(self._counted)
        while pending:
            pending = [pub for pub in pending if not pub.wait_for_all_acked(0.0)]
            if not pending or time.monotonic() >= deadline:
                break
            time.sleep(FLUSH_POLL_S)
        if pending:
            names = ", ".join(sorted(pub.topic_name for pub in pending))
            print(f"{self.get_name()}: not acknowledged by every subscriber at exit: {names}", file=sys.stderr,
                  flush=True)
        return not pending

    def contract_subscription(
        self,
        key: str,
        callback: Callable[[Any], None],
        robot_index: int | None = None,
        reliability: str | None = None,
        raw: bool = False,
    ) -> Any:
        """Subscribe the contract's topic ``key``; ``raw``: the callback gets the serialised
        bytes (for a reader of ``roboat_runtime.ros.wire``), not a message."""
        spec = topic(key)
        return self.create_subscription(
            message_class(spec.msg_type), self._topic_name(key, robot_index), callback,
            qos_profile(spec.qos, reliability), raw=raw,
        )

    def create_diagnostics_timer(self, period_s: float, callback: Callable[[], None], **kwargs: Any) -> None:
        """Call ``callback`` every ``period_s``, first at this node's phase in the period
        (roboat_runtime.diagnostics.publish_phase_s), then every period after it."""
        phase_s = publish_phase_s(self.get_fully_qualified_name(), period_s)
        if phase_s <= 0.0:
            self.create_timer(period_s, callback, **kwargs)
            return

        def first() -> None:
            start.cancel()
            self.create_timer(period_s, callback, **kwargs)
            callback()

        start = self.create_timer(phase_s, first, **kwargs)

    def on_shutdown(self) -> None:
        """Called once by the runner before the node is destroyed (flush files, final stats)."""

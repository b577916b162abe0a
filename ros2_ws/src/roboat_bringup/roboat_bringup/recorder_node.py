"""The recorder: every topic of the run, as raw CDR, into a rosbag2-compatible MCAP bag.

Subscriptions take the serialized bytes (``raw=True``): nothing is deserialised or re-serialised.
Expected topics are subscribed up front with the contract's QoS (so nothing published after the
start is missed); others are discovered on a steady-clock timer and subscribed with a QoS that
matches their publishers' offered QoS, as rosbag2 does. Each message's log time is when it was
received and its publish time when it was sent, from the middleware's timestamps, on the bag's
clock (roboat_bringup.bag_clock: simulated time when the node uses it; a ``/clock`` going back
is ignored, so times never decrease). A subscription is emptied whenever the executor announces
one of its messages (roboat_bringup.ros.message_info.take_pending), every subscription every
SWEEP_PERIOD_S, and once more at shutdown. ``~/ready`` answers success once every expected topic
has matched every publisher the graph shows. At shutdown the bag is closed and what was received per topic is written to
``$ROBOAT_STATS_DIR/recorder.received.json`` for the orchestrator's drop check.

The record stays true (roboat_bringup.ros.record_filter): a message with a non-finite value, a
malformed one, or a thruster command without the run's tag is not written; it is counted per
reason and topic in ``$ROBOAT_STATS_DIR/recorder.rejected.json`` and the first of each topic is
logged.
"""

from __future__ import annotations

import time
from pathlib import Path
from typing import Any

from rclpy.clock import Clock, ClockType
from rclpy.duration import Infinite
from rclpy.qos import DurabilityPolicy, HistoryPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from std_srvs.srv import Trigger

from roboat_bringup.bag import qos_yaml
from roboat_bringup.bag_clock import BagClock, leading_stamp_ns
from roboat_bringup.bag.writer import BagWriter
from roboat_bringup.ros.message_info import take_pending, with_message_info
from roboat_bringup.derived_topics import derived_topics
from roboat_bringup.ros.record_filter import RecordFilter
from roboat_bringup.recorder_config import PARAM_SPECS, recorder_config
from roboat_runtime import command_auth, contract
from roboat_model.errors import ConfigError
from roboat_runtime.ros.cdr import MalformedMessage, clock_ns
from roboat_runtime.ros.node import ContractNode
from roboat_runtime.ros.qos import message_class
from roboat_runtime.ros.runner import main_single
from roboat_runtime.run_stats import write_stats

CLOCK_TOPIC = contract.topic_name("clock")
SWEEP_PERIOD_S = 0.1  # how often every subscription is emptied, announced or not (wall clock)


class RecorderNode(ContractNode):
    def __init__(self, namespace: str = "", **kwargs: Any) -> None:
        super().__init__("recorder", namespace=namespace, **kwargs)
        self.config = recorder_config(self.declare_specs(PARAM_SPECS))
        self.bag = BagWriter(Path(self.config.output_dir), flush_period_s=self.config.flush_period_s)
        self.received: dict[str, int] = {}
        try:
            key = command_auth.key_from_env()
        except ValueError as err:
            raise ConfigError("recorder.command_key", str(err)) from None
        self.filter = RecordFilter(key, deserialize_message)
        # /tf and the scene, derived from what is recorded (roboat_bringup.derived_topics)
        self.derived = derived_topics([name for name, _ in self.config.topics], self.config.scene_file)
        self._classes: dict[str, Any] = {}
        self._subs: dict[str, Any] = {}
        self._types: dict[str, str] = {}
        self._stamped: dict[str, bool] = {}
        self._unrecordable: set[str] = set()  # discovered topics whose type has no Python class here
        for name, msg_type in self.config.topics:
            self._subscribe(name, msg_type, self._contract_qos(name))
        # simulated time: the bag's clock is the /clock this recorder takes (recorded, so subscribed);
        # simulated time without /clock recorded: the node's clock when a message is taken
        sim_time = bool(self.get_parameter("use_sim_time").value)
        self.clock = BagClock(sim_time=sim_time, period_ns=round(1e9 / self.config.control_rate_hz))
        self._node_clock_times = sim_time and CLOCK_TOPIC not in self._subs
        self._clock_first = sim_time and not self._node_clock_times
        self._clock_taken_ns = 0  # wall clock [ns] when the pending /clock was last taken
        steady = Clock(clock_type=ClockType.STEADY_TIME)
        self.create_timer(self.config.discovery_period_s, self._discover, clock=steady)
        self.create_timer(SWEEP_PERIOD_S, self._sweep, clock=steady)
        self.create_service(Trigger, "~/ready", self._on_ready)

    def _on_ready(self, _request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        """Success once every expected topic's subscription has matched a publisher, and every
        publisher the graph shows, so nothing published after the start is lost (the orchestrator
        asks before starting the plant). A writer can match this reader before the reader matches
        it; what it sends meanwhile is acknowledged but never delivered: with 131 /diagnostics
        writers at N = 65 the first seconds' reports were lost that way on a loaded machine."""
        waiting = [name for name, _ in self.config.topics
                   if name in self._subs
                   and self._subs[name].get_publisher_count() < max(1, self.count_publishers(name))]
        response.success = not waiting
        response.message = "ready" if not waiting else f"{len(waiting)} unmatched, e.g. {', '.join(waiting[:3])}"
        return response

    # -- subscriptions ----------------------------------------------------------------------
    def _contract_qos(self, name: str) -> QoSProfile:
        if name == "/rosout":  # rcl's rosout QoS is transient_local: get the log from before we matched
            return QoSProfile(history=HistoryPolicy.KEEP_LAST, depth=self.config.queue_depth,
                              reliability=ReliabilityPolicy.RELIABLE, durability=DurabilityPolicy.TRANSIENT_LOCAL)
        key = next((t.qos for t in contract.TOPICS if _matches(t, name)), "state")
        spec = contract.QOS[key]
        return QoSProfile(
            history=HistoryPolicy.KEEP_LAST,
            depth=self.config.queue_depth,
            reliability=ReliabilityPolicy.RELIABLE if spec.reliability == "reliable" else ReliabilityPolicy.BEST_EFFORT,
            durability=(
                DurabilityPolicy.TRANSIENT_LOCAL if spec.durability == "transient_local" else DurabilityPolicy.VOLATILE
            ),
        )

    def _subscribe(self, name: str, msg_type: str, qos: QoSProfile) -> None:
        if name in self._subs or self.config.excluded(name):
            return
        self.received.setdefault(name, 0)
        self._classes[name] = message_class(msg_type)
        self._types[name] = msg_type
        self._stamped[name] = starts_with_stamp(self._classes[name])
        self._subs[name] = self.create_subscription(
            message_class(msg_type), name,
            with_message_info(lambda data, info, n=name, t=msg_type: self._on_announced(n, t, data, info)), qos,
            # No message_lost event: with the EventsExecutor, taking it while the middleware reports
            # a loss deadlocks rmw_fastrtps (an AB-BA lock order, ros2/rmw_fastrtps#890, not in
            # the Jazzy wheel); the recorder's main thread hung in it in canal65 runs. Losses are
            # counted as published minus recorded (messages_dropped) instead.
            raw=True,
        )

    def _discover(self) -> None:
        if not self.config.record_all:
            return
        for name, types in self.get_topic_names_and_types():
            if name in self._subs or self.config.excluded(name) or len(types) != 1:
                continue
            infos = self.get_publishers_info_by_topic(name)
            if not infos or name in self._unrecordable:
                continue
            try:
                message_class(types[0])
            except (ImportError, AttributeError, ValueError):  # e.g. a driver's /tf: no tf2_msgs wheel
                self._unrecordable.add(name)
                self.get_logger().warning(f"recorder: not recording {name}: no Python type {types[0]} here")
                continue
            self._subscribe(name, types[0], _adapted_qos(infos, self.config.queue_depth))

    # -- writing ------------------------------------------------------------------------------
    def _on_announced(self, name: str, msg_type: str, data: bytes, info: dict[str, Any]) -> None:
        """The message the executor took, then every one its subscription still holds."""
        self._on_message(name, msg_type, data, info)
        self._take_all(name)

    def _sweep(self) -> None:
        """Every subscription emptied, announced or not, so that no topic waits for its next
        announcement (announcements alone let topics fall behind on a loaded machine:
        roboat_bringup.ros.message_info.take_pending)."""
        for name in list(self._subs):
            self._take_all(name)

    def _take_all(self, name: str) -> None:
        msg_type = self._types[name]
        for data, info in take_pending(self._subs[name]):
            self._on_message(name, msg_type, data, info)

    def _on_message(self, name: str, msg_type: str, data: bytes, info: dict[str, Any]) -> None:
        self.received[name] += 1
        reason = self.filter.reject(name, self._classes[name], data)
        if reason is not None:
            if self.filter.counts[reason][name] == 1:
                self.get_logger().warning(f"recorder: not recording a {reason} message on {name} (counted)")
            return
        if name not in self.bag.topics:
            infos = self.get_publishers_info_by_topic(name)
            offered = [_offered(i.qos_profile) for i in infos]
            type_hash = str(infos[0].topic_type_hash) if infos else ""
            self.bag.add_topic(name, msg_type, offered, type_hash)
        sent_ns, received_ns = info.get("source_timestamp", 0), info.get("received_timestamp", 0)
        if self._clock_first and name != CLOCK_TOPIC and received_ns > self._clock_taken_ns:
            # every /clock that arrived before this message is taken first: the bag's clock then
            # knows every /clock the plant had sent by then
            self._clock_taken_ns = time.time_ns()
            self._take_all(CLOCK_TOPIC)
        if self.clock.sim_time and name == CLOCK_TOPIC and sent_ns:
            try:
                self.clock.on_clock(sent_ns, clock_ns(data))
            except MalformedMessage:
                pass  # the node's time source would not take it either: the time stays
        if sent_ns and received_ns and not self._node_clock_times:
            stamp_ns = leading_stamp_ns(data) if self._stamped[name] else None
            log_ns, publish_ns = self.clock.times(sent_ns, received_ns, stamp_ns)
        else:  # a middleware that gives no timestamps: now, on the node's clock
            log_ns = publish_ns = self.get_clock().now().nanoseconds
        self.bag.write(name, data, log_ns, publish_ns)
        self.derived.record(self.bag, name, data, log_ns, time.monotonic())

    def drain_progress(self) -> int:
        """Messages written so far: the runner keeps spinning after a stop while this grows."""
        return self.bag.message_count

    def on_shutdown(self) -> None:
        for name in list(self._subs):  # what arrived but was never announced
            self._take_all(name)
        self.derived.finish(self.bag, self.bag.last_ns or 0)
        self.bag.close()
        write_stats("recorder.received", self.received)
        write_stats("recorder.rejected", self.filter.summary())
        write_stats("recorder.derived_skipped", dict(self.derived.skipped))


def starts_with_stamp(msg_class: type) -> bool:
    """Whether a message's first field is a std_msgs/Header (its stamp then sits right after the
    CDR encapsulation). Not a bare builtin_interfaces/Time: /rosout's is the logger's wall clock."""
    fields = list(msg_class.get_fields_and_field_types().values())
    return bool(fields) and fields[0] == "std_msgs/Header"


def _matches(spec: contract.TopicSpec, name: str) -> bool:
    if not spec.per_robot:
        return spec.name == name
    parts = name.strip("/").split("/", 1)
    return len(parts) == 2 and parts[0].startswith("r") and parts[0][1:].isdigit() and parts[1] == spec.name


def _offered(qos: QoSProfile) -> dict[str, Any]:
    def dur(d: Any) -> dict[str, int]:
        ns = d.nanoseconds
        return qos_yaml.duration(ns // 1_000_000_000, ns % 1_000_000_000, d == Infinite)

    return qos_yaml.qos_dict(
        history=int(qos.history), depth=qos.depth, reliability=int(qos.reliability),
        durability=int(qos.durability), liveliness=int(qos.liveliness),
        deadline=dur(qos.deadline), lifespan=dur(qos.lifespan), lease=dur(qos.liveliness_lease_duration),
    )


def _adapted_qos(infos: list[Any], depth: int) -> QoSProfile:
    """rosbag2's adaptation: reliable only if every publisher offers it, transient_local likewise."""
    reliable = all(i.qos_profile.reliability == ReliabilityPolicy.RELIABLE for i in infos)
    latched = all(i.qos_profile.durability == DurabilityPolicy.TRANSIENT_LOCAL for i in infos)
    return QoSProfile(
        history=HistoryPolicy.KEEP_LAST,
        depth=depth,
        reliability=ReliabilityPolicy.RELIABLE if reliable else ReliabilityPolicy.BEST_EFFORT,
        durability=DurabilityPolicy.TRANSIENT_LOCAL if latched else DurabilityPolicy.VOLATILE,
    )


def main() -> None:
    main_single(RecorderNode, "recorder", executor="events", specs=PARAM_SPECS)


if __name__ == "__main__":
    main()

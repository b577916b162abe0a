"""What the recorder adds to the bag from what it records: ``/tf`` and the scene (pure).

:class:`DerivedTopics` sees every message the recorder writes (after its record filter, so only
well-formed, finite ones) and answers with the records to write beside it, at the same log time:

* ``/roboat/scene`` (visualization_msgs/msg/MarkerArray, roboat_bringup.scene_markers), once,
  with the first message: the log time of the run's first record;
* ``/tf``: one TFMessage per ``/sim/modules/poses`` message with every robot's true transform
  (one record per truth period, not one per robot: at canal65's 65 robots and 10 Hz that is 10
  records a second, not 650); one per ``/sim/structure/odom`` message; and one per period of the
  estimates, written once every robot's ``ekf/odom`` came in, or one came again before (a robot
  that stopped holds nobody back; in real time each estimate has its own stamp). Each source is
  a record of its own, so the truth's records do not depend on the order in which the plant's
  and the robots' messages reach the recorder. In a run without the plant's truth
  (``--plant none``) the estimates are the only poses of the bodies: ``map -> r<k>/base_link`` is
  then robot r<k>'s estimate too.

No ``/tf_static``: every frame a message of the run uses moves (``r<k>/base_link``, the
estimates, ``structure``) except ``map``, the root; the pool's and the canal's walls are drawn in
``map`` (docs/outputs.md).

A message that gives no transform (bytes the fast reader refuses, a quaternion that is not a
rotation) is skipped and counted per topic in :attr:`DerivedTopics.skipped`; nothing else is lost.
"""

from __future__ import annotations

from collections import Counter, deque
from functools import lru_cache
from typing import Any, Iterable, Protocol

from roboat_bringup import bag_tf
from roboat_bringup.bag import qos_yaml
from roboat_bringup.bag_tf import BadTransform, Transform
from roboat_runtime import contract

SCENE_TOPIC = contract.topic_name("scene")
TRUTH_TOPIC = contract.topic_name("truth_modules")
STRUCTURE_TOPIC = contract.topic_name("truth_structure")
# how long a period of estimates waits for a robot's late estimate: a recorder behind on some
# topics takes one robot's several periods before another's first (50 at a time measured on a
# loaded machine); beyond this (wall clock, or periods) the robot has stopped
OPEN_WALL_S = 2.0
OPEN_PERIODS = 1000

# rmw enum values: keep_last 1, reliable 1, transient_local 1, volatile 2
# /tf as tf2_ros' TransformBroadcaster offers it (reliable, volatile, depth 100)
_TF_QOS = qos_yaml.qos_dict(history=1, depth=100, reliability=1, durability=2)


def _contract_qos(key: str) -> dict[str, Any]:
    spec = contract.QOS[contract.topic(key).qos]
    return qos_yaml.qos_dict(history=1, depth=spec.depth, reliability=1 if spec.reliability == "reliable" else 2,
                             durability=1 if spec.durability == "transient_local" else 2)


class Bag(Protocol):
    topics: dict[str, Any]

    def add_topic(self, name: str, msg_type: str, offered_qos: list[dict[str, Any]], type_hash: str = "") -> Any: ...

    def write(self, name: str, data: bytes, log_time_ns: int) -> None: ...


@lru_cache(maxsize=None)
def type_hash(msg_type: str) -> str:
    """The RIHS01 type hash a Jazzy publisher of ``msg_type`` would report."""
    return bag_tf.typestore().hash_rihs01(msg_type)


class DerivedTopics:
    def __init__(self, recorded: Iterable[str], scene_cdr: bytes | None = None) -> None:
        """``recorded``: the names of the topics the run records (which robots, whether the plant's
        truth is there); ``scene_cdr``: the MarkerArray to write first, or None."""
        names = set(recorded)
        robots = contract_robots(names)
        self._estimates = {contract.topic_name("ekf_odom", k): k for k in range(1, robots + 1)}
        self.truth = TRUTH_TOPIC in names
        self._sources = {TRUTH_TOPIC, STRUCTURE_TOPIC} | set(self._estimates)
        self._truth_frames = [contract.base_frame(k) for k in range(1, robots + 1)]
        self._batch = len(self._estimates)  # estimates a complete period has
        # the estimates of the periods under way, by stamp: a period is one record, written once
        # every robot's estimate of it came in, whatever order the recorder took them in (so a
        # lockstep run's /tf is the same every time)
        self._open: dict[int, tuple[list[Transform], set[int], float]] = {}  # + when it opened [s]
        self._written: deque[int] = deque(maxlen=4 * OPEN_PERIODS)  # stamps of the periods written last
        self._scene = scene_cdr
        self.skipped: Counter[str] = Counter()
        self.topics = {bag_tf.TF_TOPIC: (bag_tf.TF_TYPE, _TF_QOS)}
        if scene_cdr is not None:
            self.topics[SCENE_TOPIC] = (contract.topic("scene").msg_type, _contract_qos("scene"))

    def on_message(self, name: str, data: bytes, wall_s: float = 0.0) -> list[tuple[str, str, bytes]]:
        """The (topic, type, CDR bytes) records to write with the message ``data`` of ``name``."""
        if name not in self._sources and self._scene is None:  # most messages: nothing to derive
            return []
        out: list[tuple[str, str, bytes]] = []
        if self._scene is not None:
            out.append((SCENE_TOPIC, self.topics[SCENE_TOPIC][0], self._scene))
            self._scene = None
        try:
            transforms = self._transforms(name, data, wall_s)
        except BadTransform:
            self.skipped[name] += 1
            return out
        if transforms:
            out.append((bag_tf.TF_TOPIC, bag_tf.TF_TYPE, bag_tf.encode_tf_message(transforms)))
        return out

    def record(self, bag: Bag, name: str, data: bytes, log_time_ns: int, wall_s: float = 0.0) -> None:
        """Write what ``on_message`` derives from ``data`` into ``bag`` at ``log_time_ns``."""
        for topic, msg_type, payload in self.on_message(name, data, wall_s):
            self._write(bag, topic, msg_type, payload, log_time_ns)

    def _write(self, bag: Bag, topic: str, msg_type: str, payload: bytes, log_time_ns: int) -> None:
        if topic not in bag.topics:
            bag.add_topic(topic, msg_type, [self.topics[topic][1]], type_hash(msg_type))
        bag.write(topic, payload, log_time_ns)

    # -- batching ---------------------------------------------------------------------------
    def _transforms(self, name: str, data: bytes, wall_s: float) -> list[Transform]:
        """The transforms to write now (empty: none, or an estimate kept for its period's record)."""
        if name == TRUTH_TOPIC:
            truth, bad = bag_tf.truth_transforms(data, self._truth_frames)
            if bad:
                self.skipped[name] += 1
            return truth
        if name == STRUCTURE_TOPIC:
            return [bag_tf.odometry_transform(data, contract.STRUCTURE_FRAME)]
        robot = self._estimates.get(name)
        if robot is None:
            return []
        estimate = bag_tf.odometry_transform(data, bag_tf.estimate_frame(robot))
        new = [estimate] if self.truth else [estimate, estimate._replace(child=contract.base_frame(robot))]
        stamp = estimate.stamp_ns
        if stamp not in self._open and (stamp in self._written or (self._written and stamp < min(self._written))):
            return new  # a straggler of a period already written: a record of its own
        transforms, robots, _opened_s = self._open.setdefault(stamp, ([], set(), wall_s))
        transforms.extend(new)
        robots.add(robot)
        if len(robots) >= self._batch:  # complete
            return self._close(lambda s: s == stamp)
        # a robot that stopped: its periods close incomplete, OPEN_WALL_S after they opened (the
        # recorder takes a lagging robot's estimates well within it), or beyond OPEN_PERIODS
        oldest = min(self._open)
        if wall_s - self._open[oldest][2] > OPEN_WALL_S or len(self._open) > OPEN_PERIODS:
            return self._close(lambda s: s == oldest)
        return []

    def _close(self, which) -> list[Transform]:  # noqa: ANN001 - a predicate on stamps
        ready: list[Transform] = []
        for s in sorted(k for k in self._open if which(k)):
            ready.extend(self._open.pop(s)[0])
            self._written.append(s)
        return ready

    def finish(self, bag: Bag, log_time_ns: int) -> None:
        """Write the periods still open (the last, or those of a robot that stopped) at the end."""
        ready = self._close(lambda _s: True)
        if ready:
            self._write(bag, bag_tf.TF_TOPIC, bag_tf.TF_TYPE, bag_tf.encode_tf_message(ready), log_time_ns)


def contract_robots(names: set[str]) -> int:
    """The team size the recorded names show: the highest k with a ``/r<k>/ekf/odom``."""
    k = 0
    while contract.topic_name("ekf_odom", k + 1) in names:
        k += 1
    return k


def derived_topics(recorded: Iterable[str], scene_file: str) -> DerivedTopics:
    """The recorder's DerivedTopics: ``scene_file`` (roboat_bringup.scene_markers; empty = no
    scene) read and serialised once, a ConfigError naming the field if it cannot be read."""
    from roboat_bringup.scene_markers import load_scene, marker_array_cdr

    return DerivedTopics(recorded, marker_array_cdr(load_scene(scene_file)) if scene_file else None)

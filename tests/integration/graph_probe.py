"""Look at a live team's ROS graph from a separate node: who subscribes to what."""

from __future__ import annotations

import time
from typing import Any

import rclpy
from rclpy.context import Context
from rclpy.node import Node

IGNORED_NAMESPACES = ("", "/")


def graph_snapshot(team: Any, timeout_s: float = 30.0) -> dict[str, Any]:
    """{"subscriptions": {node fqn: [topic, ...]}, "topics": {topic: [types]}} of the team, once
    this new participant has discovered every node the team runs (bounded wait)."""
    expected = 2 * team.plan.layout.robots + (1 if team.plan.with_plant else 0) + (1 if team.options.record else 0)
    context = Context()
    rclpy.init(context=context, domain_id=team.domain_id)
    node = Node("graph_probe", context=context)
    try:
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            names = [n for n, _ in node.get_node_names_and_namespaces() if n not in ("graph_probe", "orchestrator")]
            if len(names) >= expected:
                break
            time.sleep(0.2)
        time.sleep(1.0)  # and their endpoints
        subs: dict[str, list[str]] = {}
        for name, namespace in node.get_node_names_and_namespaces():
            if name == "graph_probe":
                continue
            fqn = (namespace.rstrip("/") + "/" + name) if namespace not in IGNORED_NAMESPACES else "/" + name
            topics = node.get_subscriber_names_and_types_by_node(name, namespace)
            subs[fqn] = sorted(t for t, _ in topics)
        topics = {t: types for t, types in node.get_topic_names_and_types()}
        return {"subscriptions": subs, "topics": topics}
    finally:
        node.destroy_node()
        rclpy.shutdown(context=context)

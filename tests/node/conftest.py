"""Node tier: rclpy in-process. Each test gets its own rclpy Context (and executor), so nodes of
one test never meet another's; the process-wide ROS_DOMAIN_ID is leased per test session."""

from __future__ import annotations

import time
from typing import Any, Callable, Iterator

import pytest
import rclpy
from rclpy.context import Context
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter


class RosHarness:
    def __init__(self, context: Context) -> None:
        self.context = context
        self.executor = SingleThreadedExecutor(context=context)
        self.nodes: list[Any] = []

    def add(self, node: Any) -> Any:
        self.nodes.append(node)
        self.executor.add_node(node)
        return node

    def make(self, cls: type, namespace: str = "", params: dict[str, Any] | None = None, **kwargs: Any) -> Any:
        """Build a node of ``cls`` in this context with parameter overrides."""
        overrides = [Parameter(k, value=v) for k, v in (params or {}).items()]
        return self.add(cls(namespace=namespace, context=self.context, parameter_overrides=overrides, **kwargs))

    def node(self, name: str, namespace: str = "") -> Any:
        return self.add(rclpy.create_node(name, namespace=namespace, context=self.context))

    def spin_for(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.executor.spin_once(timeout_sec=0.01)

    def spin_until(self, predicate: Callable[[], bool], timeout_s: float = 10.0) -> bool:
        """Spin until ``predicate()`` is true; False on timeout (tests assert on it)."""
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            if predicate():
                return True
            self.executor.spin_once(timeout_sec=0.01)
        return predicate()

    def close(self) -> None:
        for node in self.nodes:
            try:
                getattr(node, "on_shutdown", lambda: None)()
            finally:
                self.executor.remove_node(node)
                node.destroy_node()
        self.executor.shutdown()


@pytest.fixture
def ros() -> Iterator[RosHarness]:
    context = Context()
    rclpy.init(context=context)
    harness = RosHarness(context)
    try:
        yield harness
    finally:
        harness.close()
        rclpy.shutdown(context=context)

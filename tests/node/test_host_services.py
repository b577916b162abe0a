"""``host --no-parameter-services``: a process hosting several robots builds its nodes without
rclpy's parameter and type-description services (roboat_bringup.team, docs/performance.md)."""

from __future__ import annotations

from roboat_bringup.ros.host import without_services
from roboat_estimation.ekf_node import EkfNode

RCLPY_SERVICES = ("get_parameters", "set_parameters", "set_parameters_atomically", "list_parameters",
                  "describe_parameters", "get_parameter_types", "get_type_description")


def _service_names(node) -> set[str]:
    return {s.srv_name.rsplit("/", 1)[-1] for s in node.services}


def test_a_node_built_without_services_serves_none_of_rclpys(ros):
    node = ros.add(EkfNode(namespace="r7", context=ros.context, **without_services()))
    assert not _service_names(node) & set(RCLPY_SERVICES)
    assert node.get_parameter("odom_timeout_s").value > 0  # its own parameters are declared as before


def test_a_node_built_as_usual_serves_them(ros):
    node = ros.make(EkfNode, namespace="r8")
    assert set(RCLPY_SERVICES) <= _service_names(node)

"""Node parameters from ParamSpecs: descriptors with units and ranges, one-line errors."""

import pytest

from roboat_model.errors import ConfigError
from roboat_runtime.paramspec import ParamSpec
from roboat_runtime.ros.node import ContractNode

SPECS = [
    ParamSpec("rate_hz", 10.0, "control rate", "Hz", min=1.0, max=100.0),
    ParamSpec("names", [], "thruster names", item=str),
    ParamSpec("gains", [1.0, 2.0], "gains"),
    ParamSpec("mode", "a", "mode", choices=("a", "b")),
]


class SpecNode(ContractNode):
    def __init__(self, namespace: str = "r2", **kwargs):
        super().__init__("spec", namespace=namespace, **kwargs)
        self.values = self.declare_specs(SPECS)


def test_declared_values_descriptors_and_int_for_float(ros):
    node = ros.make(SpecNode, "r2", {"rate_hz": 20, "names": ["left", "right"]})
    assert node.values == {"rate_hz": 20.0, "names": ["left", "right"], "gains": [1.0, 2.0], "mode": "a"}
    assert node.get_parameter("rate_hz").value == 20.0
    desc = node.describe_parameter("rate_hz")
    assert desc.read_only and "[Hz]" in desc.description
    assert desc.floating_point_range[0].from_value == 1.0 and desc.floating_point_range[0].to_value == 100.0
    assert ros.make(SpecNode, "r3").values["names"] == []  # empty-list default declares fine


def test_bad_values_raise_one_line_config_errors(ros):
    with pytest.raises(ConfigError, match=r"^spec\.rate_hz: must be <= 100 Hz, got 500$"):
        ros.make(SpecNode, "r2", {"rate_hz": 500.0})
    with pytest.raises(ConfigError, match=r"^spec\.mode: must be one of a, b"):
        ros.make(SpecNode, "r4", {"mode": "c"})


def test_contract_topics_resolve_in_the_robots_namespace(ros):
    node = ros.make(SpecNode, "r2")
    pub = node.contract_publisher("wrench")
    assert pub.topic_name == "/r2/wrench"
    assert node.contract_publisher("imu", robot_index=5).topic_name == "/r5/imu"
    assert node.robot_frame == "r2/base_link"

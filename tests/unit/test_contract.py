import importlib

import pytest

from roboat_runtime import contract, docgen


def test_docs_tables_are_generated_from_the_contract(repo):
    text = (repo / "docs/interfaces.md").read_text()
    assert docgen.render(text) == text, "run python -m roboat_bringup.docgen"
    for spec in contract.TOPICS:
        assert spec.name.split("/")[-1] in text


def test_expected_topics_of_a_team(repo):
    names = contract.expected_topics(3)
    assert names["/r2/imu"] == "sensor_msgs/msg/Imu"
    assert names["/r3/thrusters/command"] == "sensor_msgs/msg/JointState"
    assert "/r1/reference" in names and "/r2/reference" not in names
    assert "/sim/structure/odom" in names and "/baseline/leader_wrench" not in names
    assert "/sim/structure/odom" not in contract.expected_topics(3, with_sim=False)


@pytest.mark.parametrize("spec", contract.TOPICS, ids=lambda s: s.key)
def test_every_topic_type_exists_in_the_common_interfaces(spec):
    pkg, kind, name = spec.msg_type.split("/")
    assert hasattr(importlib.import_module(f"{pkg}.{kind}"), name)
    assert spec.qos in contract.QOS


def test_per_robot_topics_resolve_into_the_robots_namespace():
    assert contract.topic_name("lidar_odom", 7) == "/r7/lidar/odom"
    assert contract.topic_name("clock") == "/clock"
    with pytest.raises(ValueError):
        contract.topic_name("imu")

"""House rule 5: one YAML per node type, '/**: ros__parameters:', every key declared and commented
with its unit; every parameter documented with a description."""

import re

import pytest

from roboat_bringup.node_types import NODE_TYPES
from roboat_bringup.run_config import validate_node_params
from roboat_runtime.paramspec import ros_parameters


@pytest.mark.parametrize("kind", sorted(NODE_TYPES))
def test_every_yaml_key_is_a_declared_parameter(kind):
    node_type = NODE_TYPES[kind]
    files = ros_parameters(node_type.default_yaml())
    assert list(files) == ["/**"], "one file serves every namespace"
    declared = {s.name for s in node_type.param_specs()}
    unknown = set(files["/**"]) - declared - {"use_sim_time"}
    assert not unknown, f"{kind}.yaml has undeclared keys {sorted(unknown)}"


@pytest.mark.parametrize("kind", sorted(NODE_TYPES))
def test_every_yaml_key_has_a_unit_comment(kind):
    text = NODE_TYPES[kind].default_yaml().read_text()
    for line in text.splitlines():
        if re.match(r"^\s{4,}\w+:", line) and not line.strip().startswith("#"):
            assert re.search(r"#\s*\[[^\]]+\]", line), f"{kind}.yaml: no [unit] comment on {line.strip()!r}"


@pytest.mark.parametrize("kind", sorted(NODE_TYPES))
def test_package_defaults_pass_the_nodes_own_validation(kind):
    values = ros_parameters(NODE_TYPES[kind].default_yaml())["/**"]
    if kind == "recorder":
        values = values | {"output_dir": "/tmp/x"}
    if kind == "leader":
        values = values | {"reference_source": "topic"}
    validate_node_params(kind, values)


@pytest.mark.parametrize("kind", sorted(NODE_TYPES))
def test_every_parameter_is_described(kind):
    for spec in NODE_TYPES[kind].param_specs():
        assert len(spec.description) > 8, f"{kind}.{spec.name} needs a description"

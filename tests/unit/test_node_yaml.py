"""House rule 5: one YAML per node type, '/**: ros__parameters:', generated from its PARAM_SPECS
(roboat_bringup.param_yaml) so it cannot drift from the specs; every parameter described."""

from dataclasses import dataclass

import pytest
import yaml

from roboat_bringup import docgen, param_yaml
from roboat_bringup.node_types import NODE_TYPES
from roboat_bringup.team_plan import validate_node_params
from roboat_runtime.paramspec import ParamSpec, ros_parameters


@dataclass
class FakeNodeType:
    specs: list
    name: str = "fake"
    node_module: str = "fake_pkg.fake_node"
    node_class: str = "FakeNode"
    config_module: str = "fake_pkg.fake_config"

    def param_specs(self):
        return list(self.specs)


def _read_back(tmp_path, text):
    path = tmp_path / "params.yaml"
    path.write_text(text)
    files = ros_parameters(path)
    assert list(files) == ["/**"], "one file serves every namespace"
    return files["/**"]


def _written_defaults(specs):
    """The defaults a parameter file can give: empty arrays other than doubles are left out."""
    return {s.name: s.default for s in specs if param_yaml.value_text(s) is not None}


@pytest.mark.parametrize("kind", sorted(NODE_TYPES))
def test_committed_yaml_is_the_generated_one(kind):
    node_type = NODE_TYPES[kind]
    assert node_type.default_yaml().read_text() == param_yaml.render(node_type), \
        "run python -m roboat_bringup.docgen"


def test_docgen_writes_each_yaml_in_its_package_config(repo):
    files = docgen.generated(repo)
    for node_type in NODE_TYPES.values():
        path = repo / "ros2_ws/src" / node_type.package / "config" / node_type.yaml_file
        assert path.resolve() == node_type.default_yaml().resolve()
        assert files[path] == param_yaml.render(node_type)
    assert repo / "docs/interfaces.md" in files


def test_docgen_check_names_stale_files_and_changes_nothing(tmp_path, monkeypatch, capsys):
    (tmp_path / "docs").mkdir()
    doc = tmp_path / "docs/plain.md"
    doc.write_text("no generated blocks\n")
    stale = tmp_path / "ros2_ws/src/roboat_leader/config/leader.yaml"
    stale.parent.mkdir(parents=True)
    stale.write_text("# edited by hand\n")
    monkeypatch.setattr(docgen, "ROOT", tmp_path)
    assert docgen.main(["--check"]) == 1
    out = capsys.readouterr().out
    assert "ros2_ws/src/roboat_leader/config/leader.yaml" in out and "plain.md" not in out
    assert stale.read_text() == "# edited by hand\n"
    assert docgen.main([]) == 0
    assert stale.read_text() == param_yaml.render(NODE_TYPES["leader"])
    assert docgen.main(["--check"]) == 0


@pytest.mark.parametrize("kind", sorted(NODE_TYPES))
def test_yaml_reads_back_to_the_spec_defaults(kind):
    node_type = NODE_TYPES[kind]
    specs = node_type.param_specs()
    values = ros_parameters(node_type.default_yaml())["/**"]
    assert values == _written_defaults(specs)
    for spec in specs:
        if spec.name in values:
            assert type(values[spec.name]) is type(spec.default), f"{kind}.{spec.name}"
        else:
            assert spec.default == [], f"{kind}.{spec.name}: only empty arrays are left out"


@pytest.mark.parametrize("kind", sorted(NODE_TYPES))
def test_every_yaml_key_is_a_declared_parameter(kind):
    node_type = NODE_TYPES[kind]
    files = ros_parameters(node_type.default_yaml())
    assert list(files) == ["/**"], "one file serves every namespace"
    declared = {s.name for s in node_type.param_specs()}
    unknown = set(files["/**"]) - declared - {"use_sim_time"}
    assert not unknown, f"{kind}.yaml has undeclared keys {sorted(unknown)}"


def test_values_round_trip_with_their_types(tmp_path):
    specs = [
        ParamSpec("rate_hz", 1.0, "a float that looks like an int", "Hz", min=0.1, max=100.0),
        ParamSpec("tol", 1e-6, "a float YAML 1.1 would read as a string without a dot"),
        ParamSpec("count", 3, "an integer", min=1),
        ParamSpec("on", False, "a bool"),
        ParamSpec("word", "yes", "a string YAML would read as a bool"),
        ParamSpec("number_text", "1e3", "a string rcl would read as a number"),
        ParamSpec("colon", "a: b # c", "a string with YAML syntax in it"),
        ParamSpec("empty", "", "an empty string"),
        ParamSpec("mode", "lockstep", "a plain string", choices=("lockstep", "realtime")),
        ParamSpec("gains", [1.0, 0.5], "a double array"),
        ParamSpec("names", ["a|b", "off"], "a string array"),
        ParamSpec("moments", [], "an empty double array", item=float),
    ]
    text = param_yaml.render(FakeNodeType(specs))
    values = _read_back(tmp_path, text)
    assert values == {s.name: s.default for s in specs}
    assert {k: type(v) for k, v in values.items()} == {s.name: type(s.default) for s in specs}
    assert "    gains: [1.0, 0.5]\n" in text  # flow style


def test_empty_string_array_is_a_commented_out_key_with_a_note(tmp_path):
    specs = [ParamSpec("rate_hz", 10.0, "control rate", "Hz"),
             ParamSpec("rows", [], "layout rows", item=str)]
    text = param_yaml.render(FakeNodeType(specs))
    assert "    # rows: []\n" in text and "empty string array" in text
    assert _read_back(tmp_path, text) == {"rate_hz": 10.0}


def test_dotted_names_are_nested_and_read_back_flat(tmp_path):
    specs = [
        ParamSpec("robots", 3, "robots in the team", min=1),
        ParamSpec("followers.law", "paper", "the followers' law", choices=("paper", "fixed_gain")),
        ParamSpec("horizon_s", 4.0, "horizon", "s"),
        ParamSpec("followers.gain", 0.5, "the followers' gain"),
        ParamSpec("a.b.c", [0.0], "three levels deep"),
    ]
    text = param_yaml.render(FakeNodeType(specs))
    data = yaml.safe_load(text)["/**"]["ros__parameters"]
    assert data["followers"] == {"law": "paper", "gain": 0.5}
    assert data["a"] == {"b": {"c": [0.0]}}
    assert _read_back(tmp_path, text) == {s.name: s.default for s in specs}


def test_tags_unit_range_and_choices_are_in_the_key_comment():
    specs = [
        ParamSpec("robots", 3, "robots in the structure", role="team", min=2, max=1000),
        ParamSpec("offset_m", 0.0, "the leader's offset", "m", role="derived"),
        ParamSpec("gain", 1.0, "a tuning gain", advanced=True, min=0.0, max=1.0),
        ParamSpec("copied", "paper", "another type's value", role="derived", advanced=True,
                  choices=("paper", "fixed_gain")),
        ParamSpec("plain", True, "an own, everyday key"),
    ]
    text = param_yaml.render(FakeNodeType(specs))
    comments = {}
    block = []
    for line in text.split("ros__parameters:\n", 1)[1].splitlines():
        if line.strip().startswith("#"):
            block.append(line.strip())
        elif line.strip():
            comments[line.split(":")[0].strip()] = " ".join(block)
            block = []
    assert comments["robots"].startswith("# [TEAM] robots in the structure") and "Range [2, 1000]" in comments["robots"]
    assert "[DERIVED]" in comments["offset_m"] and "[m]" in comments["offset_m"]
    assert "[ADVANCED]" in comments["gain"] and "[TEAM]" not in comments["gain"]
    assert "[DERIVED] [ADVANCED]" in comments["copied"] and "One of: paper, fixed_gain" in comments["copied"]
    assert not any(tag in comments["plain"] for tag in ("[TEAM]", "[DERIVED]", "[ADVANCED]"))


def test_header_names_the_node_the_source_and_the_command():
    text = param_yaml.render(FakeNodeType([ParamSpec("rate_hz", 10.0, "control rate", "Hz")]))
    lines = text.split("/**:", 1)[0].splitlines()
    assert all(line.startswith("#") for line in lines)
    header = " ".join(line.lstrip("#").strip() for line in lines)
    assert "fake_pkg.fake_node.FakeNode" in header
    assert "fake_pkg.fake_config.PARAM_SPECS" in header and "python -m roboat_bringup.docgen" in header
    assert "do not edit by hand" in header
    for tag in ("[TEAM]", "[DERIVED]", "[ADVANCED]"):
        assert header.count(tag) == 1
    assert "\n/**:\n  ros__parameters:\n" in text


def test_long_descriptions_are_wrapped():
    text = param_yaml.render(FakeNodeType([ParamSpec("x", 1.0, "word " * 60)]))
    assert max(len(line) for line in text.splitlines()) <= param_yaml.WIDTH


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

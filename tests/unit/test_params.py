from pathlib import Path

import pytest
import yaml

from roboat_model.errors import ConfigError
from roboat_model.params import load_module_params, module_params_from_mapping


def _good(module):
    return dict(module.as_dict())


def test_default_file_has_the_papers_values(module):
    assert module.mass_kg == 15.0
    assert (module.length_a_m, module.width_b_m, module.height_m) == (0.90, 0.45, 0.15)
    assert module.thrust_max_n == 6.0


def test_every_value_in_the_file_is_commented_with_a_unit(repo):
    text = (repo / "ros2_ws/src/roboat_model/config/module.yaml").read_text()
    for line in text.splitlines():
        if line and not line.startswith("#") and ":" in line and not line.startswith(" "):
            assert "# [" in line, f"no unit comment on: {line}"


def test_missing_field_is_named(module):
    data = _good(module)
    del data["m11_kg"]
    with pytest.raises(ConfigError, match=r"^module\.m11_kg: missing$"):
        module_params_from_mapping(data)


def test_negative_mass_is_rejected(module):
    data = _good(module) | {"mass_kg": -15.0}
    with pytest.raises(ConfigError, match=r"^module\.mass_kg: must be > 0"):
        module_params_from_mapping(data)


def test_added_mass_below_rigid_mass_is_rejected(module):
    data = _good(module) | {"m22_kg": 10.0}
    with pytest.raises(ConfigError, match=r"^module\.m22_kg: must be >= mass_kg"):
        module_params_from_mapping(data)


def test_unknown_and_non_numeric_fields_are_named(module):
    with pytest.raises(ConfigError, match=r"^module\.mass: unknown parameter$"):
        module_params_from_mapping(_good(module) | {"mass": 1.0})
    with pytest.raises(ConfigError, match=r"^module\.x_u_ns_per_m: expected a number"):
        module_params_from_mapping(_good(module) | {"x_u_ns_per_m": "eight"})


def test_bad_files_fail_with_one_line(tmp_path: Path, module):
    broken = tmp_path / "broken.yaml"
    broken.write_text("mass_kg: [15\n")
    with pytest.raises(ConfigError, match=r"^module_params_file: .* not valid YAML") as err:
        load_module_params(broken)
    assert "\n" not in str(err.value)
    with pytest.raises(ConfigError, match=r"^module_params_file: cannot read"):
        load_module_params(tmp_path / "absent.yaml")
    ok = tmp_path / "ok.yaml"
    ok.write_text(yaml.safe_dump(_good(module) | {"mass_kg": 14.0}))
    assert load_module_params(ok).mass_kg == 14.0

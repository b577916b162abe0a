"""The follower's parameters: specs, YAML, validation (roboat_follower.follower_config)."""

import pytest

from roboat_model.errors import ConfigError
from roboat_runtime.paramspec import ros_parameters
from roboat_model.paths import package_config
from roboat_follower.follower_config import PARAM_SPECS, follower_config


def test_yaml_holds_exactly_the_spec_defaults():
    values = ros_parameters(package_config("roboat_follower", "follower.yaml"))["/**"]
    assert set(values) == {s.name for s in PARAM_SPECS}
    for spec in PARAM_SPECS:
        assert values[spec.name] == spec.default, spec.name
    cfg = follower_config(values)
    assert (cfg.law, cfg.structure_model, cfg.baseline, cfg.model_scale) == ("paper", "paper", "none", 1.0)
    assert cfg.period_s == pytest.approx(0.1)


@pytest.mark.parametrize("values,message", [
    ({"law": "euler"}, r"^follower\.law: must be one of paper, discrete"),
    ({"convergence_gain": 0.0}, r"^follower\.convergence_gain: must be > 0"),
    ({"convergence_gain": 1.5}, r"^follower\.convergence_gain: must be <= 1"),
    ({"robots": 1}, r"^follower\.robots: must be >= 2"),
    ({"baseline": "radio"}, r"^follower\.baseline: must be one of none, oracle, passive"),
    ({"structure_model": "composite"}, r"^follower\.structure_model: must be one of paper, modules"),
    ({"decay_time_s": 0.0}, r"^follower\.decay_time_s: must be > 0 s"),
    ({"estimate_timeout_s": 0.0}, r"^follower\.estimate_timeout_s: must be > 0 s"),
    ({"layout": "canal65"}, r"^follower\.layout: unknown parameter"),
])
def test_bad_values_name_the_field(values, message):
    with pytest.raises(ConfigError, match=message):
        follower_config(values)


def test_model_scale_stability_is_reported_not_rejected():
    assert follower_config({"robots": 65, "model_scale": 1.01}).model_stable
    assert not follower_config({"robots": 65, "model_scale": 1.02}).model_stable  # N/(N-1) = 1.0156

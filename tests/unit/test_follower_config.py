"""The follower's parameters: specs, YAML, validation (roboat_follower.follower_config)."""

import pytest

from roboat_model.errors import ConfigError
from roboat_follower.follower_config import follower_config
from roboat_follower.variant import FollowerVariant


def test_the_defaults_are_the_papers_law_with_the_corrected_model():
    cfg = follower_config({})
    assert cfg.variant == FollowerVariant("paper", 1.0, 0.8, "paper_corrected", 1.0, "none", "none")
    assert cfg.variant.corrects_yaw and cfg.variant.structure_model == "paper"
    assert cfg.period_s == pytest.approx(0.1)


def test_the_variants_models_say_what_a_predictor_of_the_team_needs():
    assert not FollowerVariant(model="paper_verbatim").corrects_yaw
    assert FollowerVariant(model="modules").structure_model == "composite"
    assert FollowerVariant(model="modules").corrects_yaw


@pytest.mark.parametrize("values,message", [
    ({"law": "euler"}, r"^follower\.law: must be one of paper, fixed_gain"),
    ({"law": "discrete"}, r"^follower\.law: must be one of paper, fixed_gain"),
    ({"share_gain": 0.0}, r"^follower\.share_gain: must be >= 1e-06"),
    ({"share_gain": 1.5}, r"^follower\.share_gain: must be <= 1"),
    ({"loop_gain": 1.0}, r"^follower\.loop_gain: must be <= 0\.999"),
    ({"robots": 1}, r"^follower\.robots: must be >= 2"),
    ({"baseline": "radio"}, r"^follower\.baseline: must be one of none, oracle, passive"),
    ({"model": "composite"}, r"^follower\.model: must be one of paper_corrected, paper_verbatim, modules"),
    ({"structure_model": "paper"}, r"^follower\.structure_model: unknown parameter"),
    ({"decay_time_s": 0.0}, r"^follower\.decay_time_s: must be >= 0.001 s"),
    ({"estimate_timeout_s": 0.0}, r"^follower\.estimate_timeout_s: must be >= 0.001 s"),
    ({"layout": "canal65"}, r"^follower\.layout: unknown parameter"),
])
def test_bad_values_name_the_field(values, message):
    with pytest.raises(ConfigError, match=message):
        follower_config(values)


def test_model_scale_stability_is_reported_not_rejected():
    assert follower_config({"robots": 65, "law": "paper", "model_scale": 1.01}).model_stable
    assert not follower_config({"robots": 65, "law": "paper", "model_scale": 1.02}).model_stable  # N/(N-1) = 1.0156
    # law margin: stable while L* x model_scale < 1, whatever N
    assert follower_config({"robots": 65, "law": "margin", "loop_gain": 0.8, "model_scale": 1.24}).model_stable
    assert not follower_config({"robots": 65, "law": "margin", "loop_gain": 0.8, "model_scale": 1.26}).model_stable

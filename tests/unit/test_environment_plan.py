"""run --environment through the team plan: the plant's derived parameters, the canal's channel
from canal65's banks, and the one-line refusals."""

from __future__ import annotations

import numpy as np
import pytest

from roboat_bringup.cli import build_parser
from roboat_bringup.scenarios import CANAL_HALF_WIDTH_M, canal_trajectory
from roboat_bringup.team_plan import RunOptions, build_team_plan
from roboat_model.errors import ConfigError

from roboat_sim.plant_config import plant_config


def test_the_environment_is_a_run_option_the_plant_is_given(tmp_path):
    args = build_parser().parse_args(["run", "--environment", "harbour"])
    assert args.environment == "harbour" and build_parser().parse_args(["run"]).environment == "none"
    plant = build_team_plan(RunOptions(scenario="parallel3", environment="harbour"), tmp_path).params["plant"]
    assert plant["environment"] == "harbour"
    assert plant["channel_centreline_m"] == [] and plant["channel_half_width_m"] == 0.0, "a pool is open water"
    assert build_team_plan(RunOptions(scenario="parallel3"), tmp_path).params["plant"]["environment"] == "none"


def test_canal65s_plant_gets_the_canal_the_reference_runs_along(tmp_path):
    plant = build_team_plan(RunOptions(scenario="canal65", environment="canal"), tmp_path).params["plant"]
    cfg = plant_config(plant)
    assert cfg.channel.half_width_m == pytest.approx(CANAL_HALF_WIDTH_M, rel=1e-3)
    eta = canal_trajectory().eta
    for x, y, _psi in eta[:: max(1, len(eta) // 40)]:
        _tangent, lateral = cfg.channel.locate(np.array([x, y]))
        assert abs(lateral) < 0.05, "the reference is the canal's centreline"


@pytest.mark.parametrize("options, message", [
    (RunOptions(environment="storm"), r"^environment: unknown preset 'storm' \(presets: none, calm, harbour, canal\)$"),
    (RunOptions(environment="harbour", sets=("plant.current_mps=[0.1,0.0]",)), r"^plant\.current_mps: must be \[0, 0\]"),
    (RunOptions(sets=("plant.environment=calm",)), r"^plant\.environment: derived for each run: set it with --environment$"),
    (RunOptions(sets=("plant.channel_half_width_m=2",)), r"^plant\.channel_half_width_m: derived"),
    (RunOptions(environment="harbour", plant="none"), r"^environment: 'harbour' is the simulated plant's"),
])
def test_a_bad_environment_is_refused_in_one_line_naming_the_field(tmp_path, options, message):
    with pytest.raises(ConfigError) as err:
        build_team_plan(options, tmp_path)
    assert "\n" not in str(err.value)
    assert err.match(message)

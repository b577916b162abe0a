"""``roboat compare``: recorded runs side by side, with what differs between them."""

from __future__ import annotations

import json

import pytest

from roboat_bringup.compare import compare_table, configuration, differences, load_run
from roboat_model.errors import ConfigError


def manifest(**follower):
    return {"scenario": "parallel3", "seed": 1, "noise": "paper", "mode": "lockstep", "plant": "sim",
            "layout": {"name": "parallel3"},
            "parameters": {"follower": {"law": "paper", "convergence_gain": 1.0, **follower},
                           "recorder": {"output_dir": "/somewhere/else", "topics": ["/a|x/msg/Y"]}}}


def test_the_table_says_what_each_run_changed_and_shows_its_figures():
    runs = [("base", manifest(), {"position_rms_m": 0.0338, "consensus_force_rel_error": 0.156}),
            ("fast", manifest(law="discrete", convergence_gain=0.5), {"position_rms_m": 0.028,
                                                                     "consensus_force_rel_error": 0.185}),
            ("same", manifest(), {"position_rms_m": 0.0338})]
    table = compare_table(runs, ("position_rms_m", "consensus_force_rel_error")).splitlines()
    assert table[0] == "| run | differs from the first | position_rms_m | consensus_force_rel_error |"
    assert table[2] == "| base | (baseline) | 0.0338 | 0.156 |"
    assert table[3] == "| fast | follower.convergence_gain=0.5, follower.law=discrete | 0.028 | 0.185 |"
    assert table[4] == "| same | (same configuration) | 0.0338 | — |"


def test_per_run_paths_are_not_differences_and_missing_parameters_are_named():
    a, b = manifest(), manifest(model_scale=0.95)
    b["parameters"]["recorder"]["output_dir"] = "/another/run"
    assert "recorder.output_dir" not in configuration(a)
    assert differences(configuration(a), configuration(b)) == "follower.model_scale=0.95"
    assert differences(configuration(b), configuration(a)) == "follower.model_scale=(absent)"


def test_unknown_metrics_and_unfinished_runs_are_refused(tmp_path):
    with pytest.raises(ConfigError, match="compare.keys: no run has bogus"):
        compare_table([("a", manifest(), {"rtf": 5.0})], ("rtf", "bogus"))
    (tmp_path / "manifest.json").write_text(json.dumps(manifest()))
    with pytest.raises(ConfigError, match="no metrics.json"):
        load_run(tmp_path)


def test_a_run_on_another_trajectory_file_says_so():
    base, other = manifest(), manifest()
    other["trajectory_file"] = "/data/my_pool.csv"
    assert differences(configuration(base), configuration(other)) == "trajectory_file=/data/my_pool.csv"


def test_default_keys_an_older_run_lacks_show_a_dash_but_asked_for_keys_are_refused():
    old = {"position_rms_m": 0.05, "rtf": 3.0}  # recorded before follower_thrust_fraction existed
    table = compare_table([("old", manifest(), old)]).splitlines()
    keys = [c.strip() for c in table[0].strip("|").split("|")][2:]
    assert "follower_thrust_fraction" in keys and "leader_force_sd_n" in keys
    cells = dict(zip(keys, [c.strip() for c in table[2].strip("|").split("|")][2:]))
    assert cells["follower_thrust_fraction"] == "—" and cells["position_rms_m"] == "0.05"
    with pytest.raises(ConfigError, match="no run has bogus"):
        compare_table([("old", manifest(), old)], ("position_rms_m", "bogus"))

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


def write_group(root, name, values, follower=None):
    """A repeat directory as run --repeat leaves it: summary.json and each seed's manifest."""
    from roboat_bringup.repeat import SeedRun, aggregate, write_summary

    group = root / name
    seeds = list(range(1, len(values) + 1))
    for seed in seeds:
        (group / f"seed-{seed}").mkdir(parents=True)
        seeded = manifest(**(follower or {})) | {"seed": seed}
        seeded["parameters"]["plant"] = {"seed": seed, "dt_s": 0.1}
        (group / f"seed-{seed}" / "manifest.json").write_text(json.dumps(seeded))
    write_summary(group, aggregate([SeedRun(s, 0, {"position_rms_m": v, "rtf": 5.0 + s})
                                    for s, v in zip(seeds, values)], seeds))
    return group


def test_repeat_groups_show_mean_and_sd_and_say_when_a_difference_is_within_the_seeds_spread(tmp_path):
    import statistics

    from roboat_bringup.compare import entry_label, load_entry

    base = write_group(tmp_path, "paper", [0.050, 0.054, 0.046])
    close = write_group(tmp_path, "close", [0.052, 0.057, 0.049], {"law": "margin"})  # Δ 0.0027 < 0.004 + 0.004
    far = write_group(tmp_path, "far", [0.080, 0.082, 0.078], {"law": "fixed_gain"})
    runs = []
    for d in (base, close, far):
        m, metrics = load_entry(d)
        runs.append((entry_label(d, m), m, metrics))
    assert runs[0][0] == "paper (seeds [1,2,3])"
    assert configuration(runs[0][1])["plant.seed"] == [1, 2, 3] and configuration(runs[0][1])["plant.dt_s"] == 0.1
    lines = compare_table(runs, ("position_rms_m",)).splitlines()
    mean, sd = statistics.fmean([0.050, 0.054, 0.046]), statistics.stdev([0.050, 0.054, 0.046])
    assert lines[2] == f"| paper (seeds [1,2,3]) | (baseline) | {mean:.3g} ± {sd:.2g} |"
    assert lines[3].startswith("| close (seeds [1,2,3]) | follower.law=margin | 0.0527 ± 0.004") and lines[3].endswith(
        " ≈ |")
    assert lines[4].startswith("| far (seeds [1,2,3]) | follower.law=fixed_gain | 0.08 ± 0.002")
    assert "≈" not in lines[4]
    assert "sample sd" in lines[-1] and "no more than the two rows' sample sds together" in lines[-1]


def test_a_single_run_against_a_group_and_a_group_with_no_good_seed(tmp_path):
    from roboat_bringup.compare import load_entry

    group = write_group(tmp_path, "paper", [0.050, 0.054, 0.046])
    single = tmp_path / "single"
    single.mkdir()
    (single / "manifest.json").write_text(json.dumps(manifest()))
    (single / "metrics.json").write_text(json.dumps({"position_rms_m": 0.053}))
    runs = [("paper", *load_entry(group)), ("single", *load_entry(single))]
    lines = compare_table(runs, ("position_rms_m",)).splitlines()
    # within the group's sd (0.004) of its mean; the plant's parameters: the single run has none
    assert lines[3] == "| single | plant.dt_s=(absent), plant.seed=(absent), seed=1 | 0.053 ≈ |"
    two_singles = compare_table([("a", manifest(), {"position_rms_m": 0.05}),
                                 ("b", manifest(), {"position_rms_m": 0.0501})], ("position_rms_m",))
    assert "≈" not in two_singles and "±" not in two_singles  # no seeds, no spread to judge by
    (group / "summary.json").write_text(json.dumps({"seeds_ok": [], "metrics": {}}))
    with pytest.raises(ConfigError, match="no seed of the repeat ran ok"):
        load_entry(group)

"""The team's identification manoeuvre over real topics: a plant 20 % heavier and draggier than
every controller's model, identified by each follower from its own estimate, then the mission."""

from __future__ import annotations

from teamkit import assert_clean_exit, run_team
from roboat_bringup.run_data import read_run
from roboat_bringup.team_plan import RETURN_TO_START_S
from roboat_model.identification import Manoeuvre
from roboat_sim.truth_model import write_scaled_module_params

MISSION_S = 12.0


def test_the_followers_identify_a_heavier_plant_and_the_mission_starts_after_it(tmp_path):
    module_file = write_scaled_module_params(None, tmp_path / "module_x1.2.yaml", 1.2, 1.2)
    run = run_team(tmp_path / "run", scenario="parallel3", seed=1, duration_s=MISSION_S,
                   sets=(f"plant.module_params_file={module_file}", "follower.identification=manoeuvre"))
    assert_clean_exit(run.summary)
    m, end = run.metrics, Manoeuvre().end_s + RETURN_TO_START_S  # the manoeuvre, back to the start pose
    assert m["messages_dropped"] == 0 and m["abort_reason"] is None
    assert abs(m["duration_s"] - (end + MISSION_S)) < 0.2  # the run: the manoeuvre, the return, the mission
    assert m["team_span_from_s"] >= end + 10.0 - 1e-6  # the team's figures are the mission's
    data = read_run(run.run_dir)
    assert abs(float(data.reference.t[0]) - end) < 1e-6  # the leader's reference starts after it
    # every follower's estimate of its model over the truth (1 / 1.2 = 0.833 on every axis, yaw
    # taking the translations'; the EKF's noise allows a few per cent, the 20 % error it measures
    # is far outside that)
    last: dict[str, dict[str, str]] = {}
    for _t, name, kv in data.diagnostics:
        if "identified_scale_surge" in kv:
            last[name] = kv
    assert len(last) == 2, sorted(last)
    for kv in last.values():
        for axis in ("surge", "sway", "yaw"):
            assert abs(float(kv[f"identified_scale_{axis}"]) - 1.0 / 1.2) < 0.06, (axis, kv)

"""run --environment on a whole team: one short parallel3 run in the harbour (no identification
manoeuvre, so the mission starts at t = 0), shared by its assertions: what the plant applied is in
the bag, one message a period on each /sim/environment topic, every value finite, and the run's
manifest says which environment it ran in."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from rosbags.highlevel import AnyReader

from roboat_sim.environment import ENVIRONMENTS, GM_BOUND_STD
from teamkit import FinishedRun, assert_clean_exit, run_team

DURATION_S = 4.0
TOPICS = ("/sim/environment/wrench", "/sim/environment/current", "/sim/environment/wind")


@pytest.fixture(scope="module")
def harbour(tmp_path_factory: pytest.TempPathFactory) -> FinishedRun:
    run_dir = tmp_path_factory.mktemp("harbour") / "run"
    return run_team(run_dir, scenario="parallel3", seed=1, duration_s=DURATION_S, environment="harbour",
                    sets=("follower.identification=none",))


def _rows(run: FinishedRun) -> dict[str, np.ndarray]:
    rows: dict[str, list] = {t: [] for t in TOPICS}
    with AnyReader([run.run_dir / "bag"]) as reader:
        for conn, _t, raw in reader.messages(connections=[c for c in reader.connections if c.topic in TOPICS]):
            m = reader.deserialize(raw, conn.msgtype)
            values = ([m.wrench.force.x, m.wrench.force.y, m.wrench.force.z, m.wrench.torque.x, m.wrench.torque.y,
                       m.wrench.torque.z] if conn.topic.endswith("wrench") else [m.vector.x, m.vector.y, m.vector.z])
            rows[conn.topic].append([m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec, *values])
    return {t: np.array(r) for t, r in rows.items()}


def test_what_the_environment_applied_is_recorded_every_period_and_finite(harbour):
    assert_clean_exit(harbour.summary)
    rows = _rows(harbour)
    periods = round(DURATION_S * 10)
    for topic, r in rows.items():
        assert r.shape[0] == periods, topic
        assert np.all(np.isfinite(r)), topic
        assert r[:, 0] == pytest.approx(0.1 * np.arange(periods), abs=1e-9), "stamped at each period's start"
    env = ENVIRONMENTS["harbour"]
    current = np.hypot(rows[TOPICS[1]][:, 1], rows[TOPICS[1]][:, 2])
    assert np.all(current <= env.current.speed_mps + GM_BOUND_STD * env.current.speed_std_mps) and current.min() > 0
    wind = np.hypot(rows[TOPICS[2]][:, 1], rows[TOPICS[2]][:, 2])
    assert np.all(np.abs(wind - env.wind.u10_mps) <= GM_BOUND_STD * env.wind.gust_std_mps)
    wrench = rows[TOPICS[0]]
    assert np.std(wrench[:, 1]) > 0.5 and np.std(wrench[:, 2]) > 0.5, "the chop pushes the structure"
    assert not np.any(wrench[:, [3, 4, 5]]), "planar: no heave force, roll or pitch moment"


def test_the_manifest_and_the_plants_parameters_name_the_environment(harbour):
    manifest = json.loads((harbour.run_dir / "manifest.json").read_text())
    assert manifest["environment"] == "harbour"
    assert manifest["parameters"]["plant"]["environment"] == "harbour"
    assert manifest["parameters"]["plant"]["channel_centreline_m"] == [], "the pool is open water"
    assert math.isfinite(harbour.metrics["position_rms_m"])

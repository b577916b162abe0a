"""The leader's parameters: specs, checks, the YAML, and the benchmark's key contract."""

import numpy as np
import pytest

from roboat_testbed.bench import nmpc as bench
from roboat_testbed.leader_loop import ClosedLoopResult
from roboat_leader.leader_config import leader_config
from roboat_model.errors import ConfigError

FILE = {"reference_file": "/tmp/reference.csv"}


def test_defaults_are_the_papers_and_need_a_reference_file():
    with pytest.raises(ConfigError, match="leader.reference_file: required"):
        leader_config({})
    cfg = leader_config(FILE)
    assert cfg.horizon_steps == 40 and cfg.period_ns == 100_000_000
    assert cfg.q_m_diag == (20.0, 20.0, 20.0, 40.0, 40.0, 40.0) and cfg.r_m_diag == (1.0,) * 4
    assert cfg.q_nm_diag == cfg.q_m_diag
    assert (cfg.solver, cfg.qp_solver, cfg.team.kind, cfg.thrust_feedforward) == ("sqp", "hpipm", "consensus", True)
    assert leader_config({"reference_source": "topic"}).reference_file == ""


@pytest.mark.parametrize("values, field", [
    ({"horizon_s": 4.05}, "leader.horizon_s"),
    ({"horizon_s": 0.1}, "leader.horizon_s"),
    ({"q_m_diag": [1.0, 2.0]}, "leader.q_m_diag"),
    ({"q_m_diag": [1.0, 1.0, 1.0, 1.0, 1.0, -1.0]}, "leader.q_m_diag"),
    ({"r_m_diag": [1.0, 1.0, 1.0, 0.0]}, "leader.r_m_diag"),
    ({"q_m_diag": [0.0] * 6, "q_nm_diag": [0.0] * 6}, "leader.q_m_diag"),
    ({"leader_offset_x_m": 2.0}, "leader.leader_offset_x_m"),
    ({"leader_offset_y_m": -0.3}, "leader.leader_offset_y_m"),
    ({"solver": "qpoases"}, "leader.solver"),
    ({"team_model": "consensus"}, "leader.team_model"),  # retired: derived from the followers' variant
    ({"followers.law": "discrete"}, "leader.followers.law"),
    ({"robots": 0}, "leader.robots"),
    ({"bogus": 1}, "leader.bogus"),
    ({"robots": 65, "followers.law": "paper", "followers.model_scale": 1.02}, "leader.followers.model_scale"),
    ({"robots": 65, "followers.law": "margin", "followers.loop_gain": 0.8, "followers.model_scale": 1.26},
     "leader.followers.model_scale"),
    ({"robots": 3, "followers.model_scale": 1.5}, "leader.followers.model_scale"),
])
def test_bad_values_name_their_field(values, field):
    with pytest.raises(ConfigError) as err:
        leader_config(FILE | values)
    assert str(err.value).startswith(field + ":")


def test_follower_pole_matches_the_followers_law():
    paper = leader_config(FILE | {"robots": 65, "followers.law": "paper"}).team
    assert paper.pole == pytest.approx(1.0 - (1.0 - np.exp(-6.5)) / 65)
    # margin: beta = N - c (N - 1) = 65 - 0.8 * 65 = 13, so lambda = 1 - g 13 / 65 = 1 - g / 5
    margin = leader_config(FILE | {"robots": 65, "followers.law": "margin", "followers.loop_gain": 0.8}).team
    assert margin.pole == pytest.approx(1.0 - (1.0 - np.exp(-6.5)) / 5)
    deadbeat = leader_config(FILE | {"robots": 3, "followers.law": "fixed_gain", "followers.share_gain": 1.0}).team
    assert deadbeat.pole == pytest.approx(2.0 / 3.0)
    assert deadbeat.input_gain == pytest.approx(1.0 / 3.0)  # steady: the leader's wrench


def test_the_team_model_follows_the_followers_baseline_and_model(module):
    """What the NMPC assumes cannot be set apart from the followers: it is their variant's."""
    from roboat_leader.leader_core import prediction_model
    from roboat_leader.team_model import InstantFollowers, LaggedFollowers, LeaderAlone
    from roboat_model.structure import moment_corrected_model, paper_structure_model, structure_model_from_dims

    assert isinstance(leader_config(FILE).team, LaggedFollowers)
    assert leader_config(FILE | {"followers.baseline": "oracle"}).team == InstantFollowers(3)
    assert leader_config(FILE | {"followers.baseline": "oracle"}).publishes_oracle_wrench
    assert leader_config(FILE | {"followers.baseline": "passive"}).team == LeaderAlone()
    cfg = leader_config(FILE)
    paper = paper_structure_model(module, cfg.dims)
    assert prediction_model(cfg, module) == moment_corrected_model(paper, module, cfg.dims)
    assert prediction_model(leader_config(FILE | {"followers.model": "paper_verbatim"}), module) == paper
    assert prediction_model(leader_config(FILE | {"followers.baseline": "oracle"}), module) == paper
    modules = leader_config(FILE | {"followers.model": "modules"})
    composite = structure_model_from_dims("composite", module, modules.dims)
    assert prediction_model(modules, module) == moment_corrected_model(composite, module, modules.dims)


def test_followers_with_a_scaled_model_settle_where_their_law_does(module):
    """model_scale alpha: the leader's recursion of the followers' common mode has the pole and the
    steady share of roboat_follower.consensus (the followers' own analysis)."""
    from roboat_model.consensus_mode import common_pole, share_gain, steady_fraction

    g = {n: share_gain("paper", n, 0.1, 0.1, 1.0) for n in (3, 65)}
    for law, n, alpha, effective in (("paper", 3, 1.0, 1.0), ("paper", 3, 0.9, 0.9), ("paper", 65, 0.95, 0.95),
                                     ("margin", 3, 1.0, 1.0), ("margin", 65, 1.0, 0.8 * 65 / 64),
                                     ("margin", 65, 1.2, 1.2 * 0.8 * 65 / 64)):
        team = leader_config(FILE | {"robots": n, "followers.law": law, "followers.loop_gain": 0.8,
                                     "followers.model_scale": alpha}).team
        assert team.pole == pytest.approx(common_pole(g[n], n, effective), abs=1e-12)
        assert team.input_gain / (1.0 - team.pole) == pytest.approx(steady_fraction(n, effective))
        assert team.steady_fraction == pytest.approx(steady_fraction(n, effective))


def test_bench_reports_the_required_keys(module, monkeypatch):
    """The registry's contract (roboat_testbed.bench): flat keys, the N = 3 and N = 65 timings of the
    default solver and IPOPT. The closed loop is replaced by a stub: this checks keys, not speed."""
    def fake(cfg, module, traj, duration_s=None, **kwargs):
        n = 20
        return ClosedLoopResult(np.arange(n) * 0.1, np.zeros((n, 6)), np.zeros((n, 6)), np.zeros((n, 4)),
                                ["solved"] * n, np.full(n, 2.0), np.ones(n), np.zeros(n), np.zeros(n),
                                np.full(n, 8.0) if kwargs.get("shadow") else np.zeros(0), 0.0)
    monkeypatch.setattr(bench, "run_closed_loop", fake)
    out = bench.run(quick=True)
    for prefix in ("nmpc.", "nmpc.n65."):
        for key in ("median_ms", "p99_ms", "ipopt_median_ms", "ipopt_p99_ms", "speedup_vs_ipopt"):
            assert isinstance(out[prefix + key], float), prefix + key
    assert out["nmpc.speedup_vs_ipopt"] == 4.0
    assert all(k.startswith("nmpc.") and isinstance(v, (int, float, str)) for k, v in out.items())
    assert "nmpc.tracking.n65.consensus.ff_on.position_rms_m" in out

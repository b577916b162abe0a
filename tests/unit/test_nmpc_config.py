"""The leader's parameters: specs, checks, the YAML, and the benchmark's key contract."""

import numpy as np
import pytest
import yaml

from roboat_testbed.bench import nmpc as bench
from roboat_testbed.leader_loop import ClosedLoopResult
from roboat_leader.leader_config import PARAM_SPECS, leader_config
from roboat_model.errors import ConfigError
from roboat_runtime.paramspec import ros_parameters
from roboat_model.paths import package_config

FILE = {"reference_file": "/tmp/reference.csv"}


def test_defaults_are_the_papers_and_need_a_reference_file():
    with pytest.raises(ConfigError, match="leader.reference_file: required"):
        leader_config({})
    cfg = leader_config(FILE)
    assert cfg.horizon_steps == 40 and cfg.period_ns == 100_000_000
    assert cfg.q_m_diag == (20.0, 20.0, 20.0, 40.0, 40.0, 40.0) and cfg.r_m_diag == (1.0,) * 4
    assert cfg.q_nm_diag == cfg.q_m_diag
    assert (cfg.solver, cfg.qp_solver, cfg.team_model, cfg.thrust_feedforward) == ("sqp", "hpipm", "consensus", True)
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
    ({"team_model": "everyone"}, "leader.team_model"),
    ({"robots": 0}, "leader.robots"),
    ({"bogus": 1}, "leader.bogus"),
    ({"robots": 65, "follower_model_scale": 1.02}, "leader.follower_model_scale"),
    ({"robots": 3, "follower_model_scale": 1.5}, "leader.follower_model_scale"),
])
def test_bad_values_name_their_field(values, field):
    with pytest.raises(ConfigError) as err:
        leader_config(FILE | values)
    assert str(err.value).startswith(field + ":")


def test_follower_pole_matches_the_followers_law():
    paper = leader_config(FILE | {"robots": 65})
    assert paper.follower_pole == pytest.approx(1.0 - (1.0 - np.exp(-6.5)) / 65)
    deadbeat = leader_config(FILE | {"robots": 3, "follower_law": "discrete", "follower_convergence_gain": 1.0})
    assert deadbeat.follower_pole == pytest.approx(2.0 / 3.0)
    assert deadbeat.follower_input_gain == pytest.approx(1.0 / 3.0)  # steady: the leader's wrench


def test_followers_with_a_scaled_model_settle_where_their_law_does(module):
    """model_scale alpha: the leader's recursion of the followers' common mode has the pole and the
    steady share of roboat_follower.consensus (the followers' own analysis)."""
    from roboat_model.consensus_mode import common_pole, share_gain, steady_fraction

    for n, alpha in ((3, 1.0), (3, 0.9), (65, 0.95)):
        cfg = leader_config(FILE | {"robots": n, "follower_model_scale": alpha})
        g = share_gain("paper", n, 0.1, 0.1, 1.0)
        assert cfg.follower_pole == pytest.approx(common_pole(g, n, alpha), abs=1e-12)
        assert cfg.follower_input_gain / (1.0 - cfg.follower_pole) == pytest.approx(steady_fraction(n, alpha))


def test_yaml_declares_only_known_keys_with_valid_values_and_unit_comments():
    path = package_config("roboat_leader", "leader.yaml")
    values = ros_parameters(path)["/**"]
    specs = {s.name: s for s in PARAM_SPECS}
    assert set(values) == set(specs)
    for name, spec in specs.items():
        assert values[name] == spec.default, name
    leader_config(values | FILE)
    lines = [ln for ln in path.read_text().splitlines() if ":" in ln and not ln.strip().startswith("#")]
    keyed = [ln for ln in lines if ln.strip().split(":")[0] in specs]
    assert len(keyed) == len(specs) and all("#" in ln and "[" in ln.split("#", 1)[1] for ln in keyed)
    assert yaml.safe_load(path.read_text())["/**"]["ros__parameters"]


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

"""The scaling benchmark's contract (roboat_testbed.bench.scaling): a row's figures come from its
run's metrics.json, run_stats.json and the CPU read over the simulated run; every N runs the same
reference with the recorder on, in its squareN layout, and keeps clear of the basin's walls. The
team is replaced by a stand-in where a run is needed: this checks the table, not the team (the
runs are measured by the bench)."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pytest

from roboat_bringup.geometry import footprint_clearance
from roboat_bringup.scenarios import get_scenario
from roboat_bringup.team_plan import build_team_plan
from roboat_testbed.bench import scaling

METRICS = {"layout": "square9", "rtf": 2.5, "peak_rss_mb": 900.0, "ready_s": 7.5, "messages_dropped": 0,
           "nmpc_solve_ms_median": 3.1, "nmpc_solve_ms_p99": 9.0, "lockstep_timeouts": 0,
           "min_wall_clearance_m": 2.8, "position_rms_m": 0.02, "duration_s": 20.0, "wall_s": 8.0}
# the processes' whole lives, start-up and shutdown included
RUN_STATS = {"cpu_s_by_process": {"plant": 9.0, "recorder": 7.0, "r1": 12.0, "robots-2-9": 30.0},
             "peak_rss_mb": 950.0, "ready_s": 7.5, "messages_dropped": 0, "wall_s": 8.0}
AT_START = {"plant": 2.0, "recorder": 1.0, "r1": 5.0, "robots-2-9": 10.0}
AT_END = {"plant": 8.0, "recorder": 5.0, "r1": 11.0, "robots-2-9": 28.0}


def test_a_row_counts_the_teams_cpu_over_the_simulated_periods_only():
    row = scaling.scaling_row(9, METRICS, RUN_STATS, AT_START, AT_END, control_rate_hz=10.0)
    assert row["robots"] == 9 and row["layout"] == "square9" and row["processes"] == 4
    assert row["periods"] == 200
    # (6 + 4 + 6 + 18) s of CPU between the plant's start and the run's end, over 200 periods
    assert row["cpu_ms_per_period"] == pytest.approx(170.0)
    assert row["cpu_ms_per_period_by_type"] == pytest.approx({"plant": 30.0, "robots": 120.0, "recorder": 20.0})
    assert row["cpu_s_total"] == pytest.approx(58.0)  # the whole lives, kept apart
    for key in ("rtf", "peak_rss_mb", "ready_s", "messages_dropped", "nmpc_solve_ms_median", "min_wall_clearance_m"):
        assert row[key] == METRICS[key], key
    # the same run at 20 Hz has twice the periods
    assert scaling.scaling_row(9, METRICS, RUN_STATS, AT_START, AT_END, 20.0)["cpu_ms_per_period"] == pytest.approx(85.0)


def test_a_run_that_never_reached_its_end_has_no_cpu_per_period_but_keeps_its_stats():
    row = scaling.scaling_row(129, {}, RUN_STATS, AT_START, None, control_rate_hz=10.0)
    assert row["cpu_ms_per_period"] is None and row["cpu_ms_per_period_by_type"] is None and row["rtf"] is None
    assert row["peak_rss_mb"] == 950.0 and row["ready_s"] == 7.5 and row["messages_dropped"] == 0  # run_stats.json's
    assert scaling.scaling_row(3, METRICS, RUN_STATS, None, AT_END, 10.0)["cpu_ms_per_period"] is None


@pytest.mark.parametrize("robots", scaling.ROBOTS)
def test_every_team_runs_its_square_layout_on_the_same_reference(tmp_path, robots):
    plan = build_team_plan(scaling.team_options(robots), tmp_path)
    assert plan.layout.robots == robots and plan.params["plant"]["layout"] == f"square{robots}"
    assert plan.scenario.name == scaling.SCENARIO
    assert plan.duration_s == scaling.DURATION_S and plan.mission_start_s == 0.0
    assert plan.lockstep and plan.options.record and plan.options.seed == 1


def test_the_largest_team_keeps_metres_from_the_walls_along_its_reference(tmp_path, module):
    """N = 129 is 10.8 x 4.95 m: 4 m of open water all round leaves room for its heading to swing
    (10 deg turns its corners 1 m sideways)."""
    robots = max(scaling.ROBOTS)
    layout = build_team_plan(scaling.team_options(robots), tmp_path).layout
    scenario = get_scenario(scaling.SCENARIO)
    trajectory = scenario.trajectory()
    eta = trajectory.eta[trajectory.t <= scaling.DURATION_S][::50]  # every 0.5 s
    r = layout.offsets(module)
    c, s = np.cos(eta[:, 2:3]), np.sin(eta[:, 2:3])
    modules = np.stack([eta[:, :1] + c * r[:, 0] - s * r[:, 1], eta[:, 1:2] + s * r[:, 0] + c * r[:, 1],
                        np.repeat(eta[:, 2:3], robots, axis=1)], axis=-1)
    walls = [np.asarray(w) for w in scenario.walls]
    assert footprint_clearance(modules, module.length_a_m, module.width_b_m, walls) > 4.0


@dataclass
class FakeSummary:
    metrics: dict
    ok: bool = True
    failures: list = field(default_factory=list)


def test_quick_runs_small_teams_through_the_api_and_draws_the_figure(tmp_path, monkeypatch):
    seen = []

    class FakePlan:
        control_rate_hz = 10.0

    class FakeTeam:
        plan = FakePlan()

        def __init__(self, options, run_dir, echo):
            self.options, self.run_dir, self.calls = options, run_dir, []
            seen.append(self)

        def start(self):
            self.calls.append("start")
            self.run_dir.mkdir(parents=True)

        def wait_ready(self, timeout_s):
            self.calls.append("ready")

        def start_plant(self):
            self.calls.append("plant")

        def wait_done(self):
            self.calls.append("done")
            return True

        def finish(self):
            self.calls.append("finish")
            (self.run_dir / "run_stats.json").write_text('{"cpu_s_by_process": {"plant": 1.0}}')
            n = int(self.options.layout.removeprefix("square"))
            return FakeSummary(dict(METRICS, layout=self.options.layout, rtf=10.0 / n))

    # the CPU read at the plant's start, then at the end: 2 s of the plant per robot
    reads = iter(v for n in scaling.QUICK_ROBOTS for v in ({"plant": 1.0}, {"plant": 1.0 + 2.0 * n}))
    monkeypatch.setattr(scaling, "Team", FakeTeam)
    monkeypatch.setattr(scaling, "cpu_s_by_process", lambda team: next(reads))
    result = scaling.run(quick=True, out=tmp_path / "bench.json")
    rows = result["scaling"]
    assert [r["robots"] for r in rows] == list(scaling.QUICK_ROBOTS) == [1, 3]
    assert [t.options.layout for t in seen] == ["square1", "square3"]
    assert all(t.calls == ["start", "ready", "plant", "done", "finish"] for t in seen)
    assert {t.options.duration_s for t in seen} == {scaling.DURATION_S}
    assert [r["cpu_ms_per_period"] for r in rows] == pytest.approx([10.0, 30.0])
    assert [r["rtf"] for r in rows] == pytest.approx([10.0, 10.0 / 3])
    assert all(r["ok"] for r in rows)
    assert (tmp_path / "scaling.png").stat().st_size > 10_000


def test_the_basin_runs_canal65s_parameters_and_the_first_20_s_of_its_reference():
    """What the bench measures at N = 65 is canal65's own start, in open water."""
    basin, canal = get_scenario("basin"), get_scenario("canal65")
    assert basin.params == canal.params and basin.layout == "canal65"
    t = np.arange(0.0, scaling.DURATION_S + 1e-9, 0.1)
    (eta_b, nu_b, _), (eta_c, nu_c, _) = basin.trajectory().sample_many(t), canal.trajectory().sample_many(t)
    np.testing.assert_allclose(eta_b - eta_b[0], eta_c - eta_c[0], atol=1e-6)
    np.testing.assert_allclose(nu_b, nu_c, atol=1e-6)
    assert nu_b[-1, 0] == pytest.approx(0.4)  # at speed by the end

"""The robustness benchmark's contract (roboat_testbed.bench.robustness): every run is told a plant
scaled as its row says, and the rows carry the issue's keys. The team itself is replaced by a
stand-in here: this checks the table, not the control (the runs are measured by the bench)."""

from dataclasses import dataclass, field

import yaml

from roboat_model.params import load_module_params
from roboat_testbed.bench import robustness


@dataclass
class FakeSummary:
    metrics: dict = field(default_factory=dict)
    ok: bool = True


def test_each_row_runs_its_scenario_on_a_plant_scaled_as_it_says(tmp_path, monkeypatch):
    nominal = load_module_params()
    seen = []

    class FakeTeam:
        def __init__(self, options, run_dir, echo):
            seen.append(options)

        def run_to_end(self):
            module_file = next(s.split("=", 1)[1] for s in seen[-1].sets if s.startswith("plant.module_params_file="))
            scaled = yaml.safe_load(open(module_file))
            return FakeSummary({"position_rms_m": scaled["m11_kg"] / nominal.m11_kg, "heading_rms_deg": 1.0,
                                "follower_thrust_fraction": 0.6, "abort_reason": None})

    monkeypatch.setattr(robustness, "Team", FakeTeam)
    result = robustness.run(quick=True, out=tmp_path / "bench.json")
    rows = result["robustness"]
    assert [(r["scenario"], r["follower"], r["plant_scale"]) for r in rows] == [
        (s, f, k) for s in ("parallel3", "series3") for f in ("paper", "identified") for k in (0.8, 1.0, 1.2)]
    # each row's followers are told their variant, both with the paper's alpha
    for options, row in zip(seen, rows):
        assert set(robustness.FOLLOWER_VARIANTS[row["follower"]]) <= set(options.sets)
        assert "follower.model_scale=1.0" in options.sets
    for row in rows:
        assert abs(row["position_rms_m"] - row["plant_scale"]) < 1e-9  # the plant was scaled as the row says
        assert {"scenario", "plant_scale", "follower", "position_rms_m", "heading_rms_deg", "min_wall_clearance_m",
                "follower_thrust_fraction"} <= set(row)
    assert all(o.seed == 1 and o.duration_s == 30.0 and o.mode == "lockstep" and o.record for o in seen)
    assert (tmp_path / "robustness.png").stat().st_size > 10_000

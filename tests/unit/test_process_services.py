"""Which processes start their nodes with rclpy's parameter services (roboat_bringup.team)."""

from __future__ import annotations

from pathlib import Path

from roboat_bringup.team import process_specs
from roboat_bringup.team_plan import RunOptions, build_team_plan


def _services(options: RunOptions, tmp_path: Path) -> dict[str, bool]:
    plan = build_team_plan(options, tmp_path)
    return {s.name: s.parameter_services for s in process_specs(plan, tmp_path)}


def test_a_robot_with_a_process_of_its_own_keeps_them(tmp_path: Path) -> None:
    assert _services(RunOptions(scenario="parallel3"), tmp_path) == {
        "recorder": True, "r1": True, "r2": True, "r3": True, "plant": True}


def test_robots_packed_into_one_process_start_without_them(tmp_path: Path) -> None:
    services = _services(RunOptions(scenario="canal65"), tmp_path)
    packed = {name: on for name, on in services.items() if name.startswith("robots-")}
    assert len(packed) == 8 and not any(packed.values())
    assert services["plant"] and services["recorder"]
    # the last group of canal65's 65 = 8 x 9 + 2 robots is packed too
    assert "robots-64-65" in packed
    # packing by hand: a group of one robot keeps them, a group of two does not
    mixed = _services(RunOptions(scenario="parallel3", robots_per_process=2), tmp_path)
    assert mixed["robots-1-2"] is False and mixed["r3"] is True

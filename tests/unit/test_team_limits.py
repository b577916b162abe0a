"""Bounds of a run refused before it starts: the team's size, a layout that does not fit the
scenario's water, the run's and the reference's duration, the reference file's size."""

from __future__ import annotations

import math
import time

import numpy as np
import pytest

from roboat_bringup.fit import FIT_MARGIN_M, check_fit, inside, modules_eta, outer_modules, sweep_clearance
from roboat_bringup.scenarios import MAX_DURATION_S, POOL, SCENARIOS
from roboat_bringup.team_plan import MAX_ROBOTS, RunOptions, build_team_plan, declared_robots, layout_for
from roboat_model.errors import ConfigError
from roboat_model.layout import parse_layout
from roboat_model.params import load_module_params
from roboat_model.trajectory import TrajectoryBuilder
from roboat_model.trajectory_io import MAX_FILE_BYTES, load_csv, save_csv

MODULE = load_module_params(None)
POOL_WALLS = [np.asarray(POOL, dtype=float)]


def refusal(options: RunOptions, tmp_path) -> ConfigError:
    with pytest.raises(ConfigError) as err:
        build_team_plan(options, tmp_path)
    return err.value


def test_the_team_size_is_bounded_before_any_layout_is_built(tmp_path):
    err = refusal(RunOptions(robots=1000), tmp_path)
    assert err.field == "robots" and f"1..{MAX_ROBOTS}" in str(err) and "got 1000" in str(err)
    assert refusal(RunOptions(robots=0), tmp_path).field == "robots"
    started = time.monotonic()
    for spec in ("100000x100000", "square99999999"):
        err = refusal(RunOptions(layout=spec), tmp_path)
        assert err.field == "layout" and f"at most {MAX_ROBOTS}" in str(err)
    assert time.monotonic() - started < 1.0  # refused from its name, not by building 1e10 cells
    assert declared_robots("4x2") == 8 and declared_robots("square17") == 17 and declared_robots("canal65") is None
    basin = SCENARIOS["basin"]
    assert layout_for(RunOptions(layout=f"square{MAX_ROBOTS}"), basin).robots == MAX_ROBOTS


def test_robots_and_a_layout_that_disagree_are_refused(tmp_path):
    err = refusal(RunOptions(robots=4, layout="3x1"), tmp_path)
    assert str(err) == "robots: --robots 4 but layout 3x1 has 3"


def test_the_paper_teams_fit_their_water(tmp_path):
    for name in ("parallel3", "series3", "canal65", "basin"):
        build_team_plan(RunOptions(scenario=name), tmp_path)
    build_team_plan(RunOptions(scenario="basin", layout=f"square{MAX_ROBOTS}"), tmp_path)
    build_team_plan(RunOptions(layout="single"), tmp_path)
    build_team_plan(RunOptions(layout="4x2"), tmp_path)  # docs/results.md runs it in the pool: 0.18 m to spare


def test_a_team_too_large_for_the_pool_is_refused_naming_the_layout(tmp_path):
    err = refusal(RunOptions(robots=24), tmp_path)  # 6 x 4 modules: 5.4 x 1.8 m, from (2, 1.2)
    assert err.field == "layout"
    assert str(err).startswith("layout: 24 robots (6x4) does not fit parallel3's water: along the reference")
    assert "touches or crosses a wall at t = 0 s" in str(err)
    # 4 x 3 modules fit at the start but pass within 6 cm of the wall in the turn: less than a tracking error
    err = refusal(RunOptions(robots=12), tmp_path)
    assert "comes within 0.06 m of a wall" in str(err)


def test_the_sweep_finds_the_closest_module_and_when():
    traj = TrajectoryBuilder((3.0, 3.0, 0.0)).hold(1.0).move(7.5, 0.0, 0.0, 20.0).hold(1.0).build()  # to x = 10.5
    lay = parse_layout("parallel3")  # 0.9 m along x, 1.35 m across
    args = (lay.offsets(MODULE), MODULE.length_a_m, MODULE.width_b_m, POOL_WALLS)
    clearance, t, robot = sweep_clearance(traj, *args, near_m=10.0)  # exact up to 10 m
    # the front edge at x = 10.5 + 0.45 ends 1.05 m from the far wall (the sides 2.325 m, the start 2.55 m)
    assert clearance == pytest.approx(12.0 - 10.5 - 0.45, abs=1e-6) and t == pytest.approx(21.0) and robot in (1, 2, 3)
    # only the first second: still at the start
    clearance, t, _ = sweep_clearance(traj, *args, until_s=1.0, near_m=10.0)
    assert clearance == pytest.approx(3.0 - 0.675, abs=1e-6) and t == 0.0  # its sides
    # beyond near_m only a lower bound is computed (the structure's circle): never above the truth
    bound, _, _ = sweep_clearance(traj, *args, until_s=1.0)
    assert FIT_MARGIN_M <= bound <= 3.0 - 0.675
    # outside a closed wall counts as touching it, however far from it
    far = TrajectoryBuilder((30.0, 3.0, 0.0)).hold(2.0).build()
    assert sweep_clearance(far, *args)[0] == 0.0
    # rotated by 90 deg the structure's 1.35 m side lies along x
    turned = TrajectoryBuilder((0.45 + 0.675 + 0.2, 3.0, math.pi / 2)).hold(1.0).build()
    clearance, _, _ = sweep_clearance(turned, *args, near_m=10.0)
    assert clearance == pytest.approx(0.45 + 0.2, abs=1e-6)
    with pytest.raises(ConfigError, match=r"comes within 0\.65 m of a wall"):
        check_fit("3 robots", turned, lay.offsets(MODULE), MODULE.length_a_m, MODULE.width_b_m, POOL_WALLS, "pool",
                  margin_m=1.0)
    check_fit("3 robots", turned, lay.offsets(MODULE), MODULE.length_a_m, MODULE.width_b_m, POOL_WALLS, "pool",
              margin_m=FIT_MARGIN_M)


def test_geometry_helpers():
    offsets = np.array([[0.0, 0.0], [1.0, 0.0]])
    eta = modules_eta(np.array([[1.0, 2.0, math.pi / 2]]), offsets)
    assert np.allclose(eta[0], [[1.0, 2.0, math.pi / 2], [1.0, 3.0, math.pi / 2]])
    square = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0], [0.0, 0.0]])
    assert inside(np.array([[1.0, 1.0], [3.0, 1.0], [-0.5, 1.0]]), square).tolist() == [True, False, False]
    grid = parse_layout("3x3")
    assert sorted(outer_modules(grid.offsets(MODULE), MODULE.length_a_m, MODULE.width_b_m)) == \
        [k for k in range(9) if not np.allclose(grid.offsets(MODULE)[k], 0.0)]  # all but the centre


def test_durations_are_bounded(tmp_path):
    err = refusal(RunOptions(duration_s=MAX_DURATION_S + 1), tmp_path)
    assert err.field == "duration" and f"{MAX_DURATION_S:g}" in str(err)
    long_ref = TrajectoryBuilder((2.0, 1.2, 0.0)).hold(MAX_DURATION_S + 10.0).build()
    csv = tmp_path / "long.csv"
    save_csv(long_ref, csv)
    err = refusal(RunOptions(trajectory_file=str(csv)), tmp_path)
    assert err.field == "trajectory" and f"at most {MAX_DURATION_S:g} s" in str(err)


def test_a_huge_reference_file_is_refused_by_its_size_before_it_is_parsed(tmp_path, monkeypatch):
    big = tmp_path / "big.csv"
    with open(big, "w") as f:
        f.write("t,x,y,psi,u,v,r\n")
        f.truncate(MAX_FILE_BYTES + 1)  # sparse: MAX_FILE_BYTES + 1 bytes, mostly NULs
    parsed = []
    monkeypatch.setattr(np, "loadtxt", lambda *a, **k: parsed.append(a) or np.zeros((2, 7)))
    with pytest.raises(ConfigError) as err:
        load_csv(big, "trajectory")
    assert err.value.field == "trajectory" and f"at most {MAX_FILE_BYTES // 1048576} MB" in str(err.value)
    assert parsed == []  # refused before parsing
    small = tmp_path / "small.csv"
    save_csv(TrajectoryBuilder((2.0, 1.2, 0.0)).hold(2.0).build(), small)
    monkeypatch.undo()
    assert load_csv(small).duration_s == pytest.approx(2.0)
    for bad in (tmp_path, tmp_path / "missing.csv"):
        with pytest.raises(ConfigError, match="cannot read"):
            load_csv(bad, "trajectory")

"""The orchestrator's pure parts: plans, process layout, graph expectations, drops, geometry."""

import json
import math
from pathlib import Path

import numpy as np
import pytest

from roboat_bringup.drops import count_drops
from roboat_bringup.geometry import footprint_clearance, module_corners, segment_distances
from roboat_bringup.metrics import consensus_errors, tracking_errors
from roboat_bringup.team_plan import RunOptions, build_team_plan, layout_for, parse_set, robot_groups
from roboat_bringup.scenarios import SCENARIOS, get_scenario
from roboat_model.errors import ConfigError
from roboat_model.params import default_module_params_path
from roboat_model.trajectory import TrajectoryBuilder


def test_small_teams_get_a_process_per_robot_large_ones_at_most_eight():
    assert robot_groups(3, None) == ((1,), (2,), (3,))
    groups = robot_groups(65, None)
    assert len(groups) <= 8 and sorted(sum(groups, ())) == list(range(1, 66))
    assert robot_groups(5, 2) == ((1, 2), (3, 4), (5,))


def test_layout_from_the_command_line():
    s = get_scenario("parallel3")
    assert layout_for(RunOptions(layout="4x2"), s).robots == 8
    assert (layout_for(RunOptions(robots=6), s).l, layout_for(RunOptions(robots=6), s).w) == (3, 2)
    assert layout_for(RunOptions(), s).name == "parallel3"
    with pytest.raises(ConfigError, match="^robots: --robots 5 but layout 4x2 has 8"):
        layout_for(RunOptions(robots=5, layout="4x2"), s)


def test_set_overrides_are_parsed_and_checked():
    assert parse_set("follower.law=fixed_gain") == ("follower", "law", "fixed_gain")
    assert parse_set("team.control_rate_hz=20") == ("team", "control_rate_hz", 20)
    assert parse_set("plant.imu_rate_hz=20") == ("plant", "imu_rate_hz", 20)
    # YAML 1.1 would leave these strings; on a command line they are numbers
    assert parse_set("ekf.jerk_psd_yaw=1e-5") == ("ekf", "jerk_psd_yaw", 1e-5)
    assert parse_set("leader.r_m_diag=[2E+1, 1e1, 3, .5e0]") == ("leader", "r_m_diag", [20.0, 10.0, 3, 0.5])
    assert parse_set("follower.law=e5") == ("follower", "law", "e5")
    with pytest.raises(ConfigError, match="^set: unknown node type 'boat'"):
        parse_set("boat.speed=3")
    with pytest.raises(ConfigError, match="^set: expected TYPE.KEY=VALUE"):
        parse_set("follower.law")
    with pytest.raises(ConfigError, match="^set.team.robots: not a team setting"):
        parse_set("team.robots=5")


def test_scenarios_stay_inside_their_walls():
    """The references keep the structure's footprint off the walls (before any tracking error)."""
    from roboat_bringup.team_plan import layout_for as lay_for
    from roboat_model.kinematics import module_pose
    from roboat_model.params import load_module_params

    module = load_module_params()
    for s in SCENARIOS.values():
        layout = lay_for(RunOptions(scenario=s.name), s)
        traj = s.trajectory().resampled(1.0)
        offsets = layout.offsets(module)
        poses = np.array([[module_pose(eta, r) for r in offsets] for eta in traj.eta])
        clearance = footprint_clearance(poses, module.length_a_m, module.width_b_m, [np.asarray(w) for w in s.walls])
        assert clearance > 0.4, (s.name, clearance)


def test_drop_count_compares_published_and_received(tmp_path):
    (tmp_path / "r1.published.json").write_text(json.dumps({"/r1/wrench": 10, "/r1/ekf/odom": 10}))
    (tmp_path / "plant.published.json").write_text(json.dumps({"/r1/imu": 50}))
    (tmp_path / "recorder.received.json").write_text(json.dumps({"/r1/wrench": 10, "/r1/ekf/odom": 8, "/r1/imu": 50}))
    assert count_drops(tmp_path) == (2, {"/r1/ekf/odom": 2})
    (tmp_path / "recorder.received.json").unlink()
    assert count_drops(tmp_path) == (None, {})


def test_segment_distance_and_footprint_clearance():
    d = segment_distances(np.array([[0.0, 0.0]]), np.array([[1.0, 0.0]]),
                          np.array([[0.5, 1.0], [0.5, -1.0]]), np.array([[0.5, 2.0], [0.5, 1.0]]))
    np.testing.assert_allclose(d, [[1.0, 0.0]])  # the second one crosses
    corners = module_corners(np.array([1.0, 2.0, math.pi / 2]), 0.9, 0.45)
    np.testing.assert_allclose(corners.min(axis=0), [1.0 - 0.225, 2.0 - 0.45], atol=1e-12)
    wall = np.array([[-5.0, 3.0], [5.0, 3.0]])
    clearance = footprint_clearance(np.array([[[0.0, 0.0, 0.0]]]), 0.9, 0.45, [wall])
    assert clearance == pytest.approx(3.0 - 0.225)


def test_tracking_and_consensus_metrics():
    ref = TrajectoryBuilder().move(2.0, 0.0, 0.0, 10.0).build()
    t = np.linspace(0, 10, 101)
    eta, _, _ = ref.sample_many(t)
    shifted = eta + [0.0, 0.1, math.radians(2.0)]
    m = tracking_errors(t, shifted, ref)
    assert m["position_rms_m"] == pytest.approx(0.1) and m["heading_rms_deg"] == pytest.approx(2.0)
    stamps = np.arange(0, 20, 0.1)
    lead = np.tile([4.0, 0.0, 1.0], (len(stamps), 1))
    follower = lead * [0.5, 1.0, 1.0]  # half the leader's force, same torque
    errs = consensus_errors({1: (stamps, lead), 2: (stamps, follower)})
    assert errs["consensus_force_rel_error"] == pytest.approx(2.0 / 5.0)
    assert errs["consensus_torque_rel_error"] == pytest.approx(0.0)


def test_the_deadline_counts_come_from_the_plants_last_report():
    from roboat_bringup.report import deadline_metrics

    diags = [(1.0, "plant: clock", {"lockstep_timeouts_count": "0", "late_commands_count": "1"}),
             (2.0, "r1/leader", {"solve_ms": "3.1"}),
             (3.0, "plant: clock", {"lockstep_timeouts_count": "2", "late_commands_count": "4",
                                    "missed_periods_count": "3", "commands_received_count": "300"})]
    assert deadline_metrics(diags) == {"lockstep_timeouts": 2, "commands_received": 300, "late_commands": 4,
                                       "missed_periods": 3}
    assert set(deadline_metrics(diags[1:2]).values()) == {None}


@pytest.mark.parametrize("scenario", ["parallel3", "canal65"])
def test_leader_and_followers_are_told_the_layouts_second_moments(tmp_path, scenario, module):
    plan = build_team_plan(RunOptions(scenario=scenario), tmp_path)
    exact = plan.layout.second_moments(module)
    for kind in ("leader", "follower"):
        assert plan.params[kind]["structure_second_moments_m2"] == pytest.approx(exact, abs=1e-8), kind


@pytest.mark.parametrize("entry, message", [
    ("follower.control_rate_hz=20", "follower.control_rate_hz: a team fact, the same for every node: set it once "
                                    "with --set team.control_rate_hz=HZ"),
    ("follower.robots=5", "follower.robots: a team fact, the same for every node: set it once with --robots or "
                          "--layout"),
    ("leader.structure_second_moments_m2=[]", "leader.structure_second_moments_m2: a team fact"),
    ("ekf.control_rate_hz=20", "ekf.control_rate_hz: a team fact"),
    ("leader.followers.law=fixed_gain", "leader.followers.law: derived from the followers' own value: set "
                                        "follower.law"),
    ("leader.followers.model_scale=0.9", "leader.followers.model_scale: derived from the followers' own value"),
    ("plant.seed=3", "plant.seed: derived for each run: set it with --seed"),
    ("leader.leader_offset_x_m=0.5", "leader.leader_offset_x_m: derived for each run: set it with --layout"),
    ("recorder.output_dir=/tmp/x", "recorder.output_dir: derived for each run: set it with --out"),
    ("leader.team_model=leader_only", "leader.team_model: unknown parameter"),
    ("leader.follower_law=discrete", "leader.follower_law: unknown parameter"),
])
def test_a_set_that_contradicts_the_plan_is_refused_naming_the_field(tmp_path, entry, message):
    with pytest.raises(ConfigError) as err:
        build_team_plan(RunOptions(sets=(entry,)), tmp_path)
    assert str(err.value).startswith(message) and "\n" not in str(err.value)


def test_the_control_rate_is_set_once_for_every_node(tmp_path):
    rate = ("team.control_rate_hz=20", "plant.integration_dt_s=0.01", "plant.odom_rate_hz=20")
    plan = build_team_plan(RunOptions(sets=(*rate, "plant.imu_rate_hz=100")), tmp_path)
    assert plan.control_rate_hz == 20.0
    assert {plan.params[kind]["control_rate_hz"] for kind in ("plant", "ekf", "leader", "follower")} == {20.0}
    with pytest.raises(ConfigError, match="^plant.imu_rate_hz: must be an integer multiple of control_rate_hz"):
        build_team_plan(RunOptions(sets=rate), tmp_path)  # a 50 Hz IMU in 20 Hz periods


def test_the_leaders_model_of_the_followers_is_derived_from_theirs(tmp_path):
    """The leader cannot be told another team than the one its followers make."""
    from roboat_follower.variant import VARIANT_KEYS

    for sets in ((), ("follower.law=fixed_gain", "follower.share_gain=0.5"), ("follower.model=paper_verbatim",),
                 ("follower.model=modules", "follower.model_scale=0.95"), ("follower.baseline=oracle",)):
        plan = build_team_plan(RunOptions(scenario="series3", sets=sets), tmp_path)
        leader, follower = plan.params["leader"], plan.params["follower"]
        assert {k: leader["followers." + k] for k in VARIANT_KEYS} == {k: follower[k] for k in VARIANT_KEYS}, sets
    assert build_team_plan(RunOptions(), tmp_path).team_model == "consensus"
    assert build_team_plan(RunOptions(sets=("follower.baseline=oracle",)), tmp_path).team_model == "instant"
    assert build_team_plan(RunOptions(sets=("follower.baseline=passive",)), tmp_path).team_model == "leader_only"
    canal = build_team_plan(RunOptions(scenario="canal65"), tmp_path)
    assert canal.params["follower"]["model_scale"] == canal.params["leader"]["followers.model_scale"] == 0.9
    assert canal.params["follower"]["identification"] == "none" and canal.mission_start_s == 0.0


def test_the_identification_manoeuvre_comes_before_the_mission_in_lockstep_only(tmp_path):
    from roboat_bringup.team_plan import RETURN_TO_START_S
    from roboat_model.identification import Manoeuvre

    plain = build_team_plan(RunOptions(scenario="series3", sets=("follower.identification=none",)), tmp_path)
    plan = build_team_plan(RunOptions(scenario="series3"), tmp_path)  # the scenario's own
    end = Manoeuvre().end_s + RETURN_TO_START_S  # the manoeuvre, then back to the start pose
    assert plain.mission_start_s == 0.0 and plan.mission_start_s == pytest.approx(end)
    assert plan.params["leader"]["reference_start_s"] == pytest.approx(end)
    assert plan.params["leader"]["followers.identification"] == "manoeuvre"
    # the mission keeps its length; the run is longer by the manoeuvre
    assert plan.duration_s == pytest.approx(plain.duration_s + end)
    assert plan.params["plant"]["duration_s"] == pytest.approx(plan.duration_s)
    assert plain.notes == plan.notes == ()
    with pytest.raises(ConfigError, match=r"^follower\.identification: manoeuvre needs the team's common start"):
        build_team_plan(RunOptions(scenario="series3", mode="realtime", sets=("follower.identification=manoeuvre",)),
                        tmp_path)
    # a scenario's own manoeuvre in real time: the model as given, and the run says so
    realtime = build_team_plan(RunOptions(scenario="series3", mode="realtime"), tmp_path)
    assert realtime.params["follower"]["identification"] == "none" and realtime.mission_start_s == 0.0
    assert len(realtime.notes) == 1 and "lockstep" in realtime.notes[0]
    # a baseline does not run the law, nor the manoeuvre
    oracle = build_team_plan(RunOptions(scenario="series3", sets=("follower.identification=manoeuvre",
                                                                  "follower.baseline=oracle")), tmp_path)
    assert oracle.mission_start_s == 0.0


def test_the_truth_plant_is_set_apart_from_the_controllers(tmp_path):
    """plant.structure_model and plant.module_params_file describe the truth: no controller is told them."""
    plan = build_team_plan(RunOptions(scenario="series3", sets=("plant.structure_model=composite",)), tmp_path)
    assert plan.params["plant"]["structure_model"] == "composite"
    assert "structure_model" not in plan.params["leader"]
    assert plan.params["leader"]["followers.model"] == "paper_corrected"
    path = tmp_path / "heavier.yaml"
    path.write_text(Path(default_module_params_path()).read_text())
    heavier = build_team_plan(RunOptions(sets=(f"plant.module_params_file={path}",)), tmp_path)
    assert heavier.params["plant"]["module_params_file"] == str(path)
    assert heavier.params["leader"]["module_params_file"] == heavier.params["follower"]["module_params_file"] == ""
    team = build_team_plan(RunOptions(module_params_file=str(path)), tmp_path)
    assert {team.params[k]["module_params_file"] for k in ("plant", "leader", "follower")} == {str(path)}


def test_a_team_of_one_has_no_follower_parameters(tmp_path):
    plan = build_team_plan(RunOptions(layout="single"), tmp_path)
    assert "follower" not in plan.params and plan.params["leader"]["robots"] == 1


def test_the_pool_scenarios_weigh_position_less_and_a_set_or_another_scenario_keeps_its_own(tmp_path):
    from roboat_bringup.team_plan import build_team_plan
    from roboat_bringup.scenarios import POOL_LEADER_WEIGHTS
    from roboat_leader.leader_config import PARAM_SPECS

    paper = next(s.default for s in PARAM_SPECS if s.name == "q_m_diag")
    for name in ("parallel3", "series3"):
        leader = build_team_plan(RunOptions(scenario=name), tmp_path).params["leader"]
        assert leader["q_m_diag"] == leader["q_nm_diag"] == POOL_LEADER_WEIGHTS["q_m_diag"]
        assert leader["q_m_diag"][0] < paper[0]
    mine = build_team_plan(RunOptions(scenario="series3", sets=("leader.q_m_diag=[20,20,20,40,40,40]",)), tmp_path)
    assert mine.params["leader"]["q_m_diag"] == [20.0, 20.0, 20.0, 40.0, 40.0, 40.0]  # --set has the last word
    assert mine.params["leader"]["q_nm_diag"] == POOL_LEADER_WEIGHTS["q_nm_diag"]
    assert build_team_plan(RunOptions(scenario="canal65"), tmp_path).params["leader"]["q_m_diag"] == list(paper)


def test_the_leader_estimates_the_unmodelled_force_except_in_the_65_robot_canal(tmp_path):
    for name, model in (("parallel3", "wrench"), ("series3", "wrench"), ("canal65", "none")):
        assert build_team_plan(RunOptions(scenario=name), tmp_path).params["leader"]["disturbance_model"] == model


def test_a_scenarios_listed_sets_give_back_its_parameters(tmp_path):
    from roboat_bringup.team_plan import build_team_plan

    for scenario in SCENARIOS.values():
        parsed = [parse_set(entry) for entry in scenario.sets]
        assert len(parsed) == sum(len(values) for values in scenario.params.values())
        for kind, key, value in parsed:
            assert value == scenario.params[kind][key], (scenario.name, key)
    # typed on a command line they do what the scenario does: canal65's given to a pool team
    canal = get_scenario("canal65")
    assert "follower.model_scale=0.9" in canal.sets
    pool = build_team_plan(RunOptions(scenario="parallel3", sets=canal.sets), tmp_path).params
    assert pool["follower"]["model_scale"] == 0.9 and pool["plant"]["imu_rate_hz"] == 20.0
    assert pool["leader"]["followers.model_scale"] == 0.9  # and what the scenario implies follows


def test_the_plant_starts_only_once_every_writer_of_ours_matched_the_graphs_subscribers(tmp_path):
    from roboat_bringup.team_plan import build_team_plan
    from roboat_bringup.team import graph_expectations, own_topics, unmatched_publishers

    plan = build_team_plan(RunOptions(scenario="parallel3"), tmp_path)
    expect, own = graph_expectations(plan), own_topics(plan)
    assert "/r2/imu" in own and "/clock" in own and "/r2/wrench" in own
    full = {"/sim/plant": {t: expect[t][1] for t in own if not t.startswith("/r")}}
    for k in (1, 2, 3):
        full[f"/r{k}/ekf"] = {t: expect[t][1] for t in own if t.startswith(f"/r{k}/")}
    assert unmatched_publishers(expect, own, full) == []
    # the graph lists the recorder on /r2/wrench, but r2's writer has matched nobody yet
    late = {node: dict(counts) for node, counts in full.items()}
    late["/r2/ekf"]["/r2/wrench"] = 0
    assert unmatched_publishers(expect, own, late) == ["/r2/wrench: a publisher matched 0/1 subscriptions"]
    silent = {node: counts for node, counts in full.items() if node != "/r3/ekf"}  # r3 has not reported yet
    assert any(line.startswith("/r3/wrench: 0/1 publishers") for line in unmatched_publishers(expect, own, silent))
    # with --plant none the drivers publish the sensors and /clock: they report nothing, and are not waited for
    drivers = build_team_plan(RunOptions(scenario="parallel3", plant="none"), tmp_path)
    assert not {"/r1/imu", "/r1/lidar/odom", "/clock"} & own_topics(drivers)
    assert "/r1/thrusters/command" in own_topics(drivers)
    planner = build_team_plan(RunOptions(scenario="parallel3", sets=("leader.reference_source=topic",)), tmp_path)
    assert "/r1/reference" in own and "/r1/reference" not in own_topics(planner)  # a planner publishes it


def test_the_oracle_baseline_waits_for_its_broadcast_to_match_the_followers_and_the_recorder(tmp_path):
    from roboat_bringup.team_plan import build_team_plan
    from roboat_bringup.team import graph_expectations, own_topics

    name = "/baseline/leader_wrench"
    oracle = build_team_plan(RunOptions(scenario="parallel3", sets=("follower.baseline=oracle",)), tmp_path)
    assert graph_expectations(oracle)[name] == (1, 2 + 1) and name in own_topics(oracle)
    unrecorded = build_team_plan(RunOptions(scenario="parallel3", record=False, sets=("follower.baseline=oracle",)),
                            tmp_path)
    assert graph_expectations(unrecorded)[name] == (1, 2)
    assert name not in graph_expectations(build_team_plan(RunOptions(scenario="parallel3"), tmp_path))


def test_a_trajectory_file_replaces_the_scenarios_reference_and_keeps_its_layout_and_walls(tmp_path):
    from roboat_bringup.manifest import trajectory_source
    from roboat_bringup.team_plan import build_team_plan
    from roboat_model.trajectory_io import save_csv

    mine = TrajectoryBuilder((3.0, 2.0, 0.5)).hold(1.0).move(2.0, 1.0, 0.3, 6.0).build()
    path = tmp_path / "mine.csv"
    save_csv(mine, path)
    plan = build_team_plan(RunOptions(scenario="series3", trajectory_file=str(path)), tmp_path / "run")
    assert plan.duration_s == pytest.approx(plan.mission_start_s + 7.0)  # its duration, after the manoeuvre
    assert plan.params["plant"]["initial_pose"] == pytest.approx([3.0, 2.0, 0.5])
    assert plan.scenario.walls == get_scenario("series3").walls and plan.layout.name == "series3"
    ref = plan.scenario.trajectory()
    assert ref.sample(4.0).eta == pytest.approx(mine.sample(4.0).eta, abs=1e-6)  # what the leader is given
    short = build_team_plan(RunOptions(trajectory_file=str(path), duration_s=3.0), tmp_path / "run")
    assert short.duration_s == pytest.approx(short.mission_start_s + 3.0)
    assert get_scenario("series3").duration_s > 60  # the registry's own scenario is untouched
    source = trajectory_source(str(path))
    assert source["trajectory_file"] == str(path.resolve()) and len(source["trajectory_sha256"]) == 64
    assert trajectory_source("") == {"trajectory_file": None, "trajectory_sha256": None}


@pytest.mark.parametrize("content, problem", [
    ("t,x,y\n0,1,2\n", "header must be"),
    ("t,x,y,psi,u,v,r\n1,0,0,0,0,0,0\n2,1,0,0,0,0,0\n", "must start at t = 0 s"),
    ("t,x,y,psi,u,v,r\n0,0,0,0,0,0,0\n1,nan,0,0,0,0,0\n", "non-finite"),
    ("t,x,y,psi,u,v,r\n0,0,0,0,0,0,0\n0,1,0,0,0,0,0\n", "increase strictly"),
    ("t,x,y,psi,u,v,r\n0,0,0,0,0,0\n", "expected 7 columns"),
])
def test_a_bad_trajectory_file_stops_the_run_naming_the_option(tmp_path, content, problem):
    from roboat_bringup.team_plan import build_team_plan

    path = tmp_path / "bad.csv"
    path.write_text(content)
    with pytest.raises(ConfigError) as err:
        build_team_plan(RunOptions(trajectory_file=str(path)), tmp_path / "run")
    assert err.value.field == "trajectory" and problem in str(err.value) and "\n" not in str(err.value)
    with pytest.raises(ConfigError, match="trajectory: cannot read"):
        build_team_plan(RunOptions(trajectory_file=str(tmp_path / "missing.csv")), tmp_path / "run")


def test_every_team_gets_its_transports_small_ones_the_fast_heartbeat_unless_the_user_has_a_profile(tmp_path):
    import xml.etree.ElementTree as ET

    from roboat_bringup.dds_profile import FASTDDS_PROFILES_ENV, SHM_PORT_QUEUE_MESSAGES, SHM_SEGMENT_BYTES
    from roboat_bringup.orchestrator import dds_profile_env

    ns = {"dds": "http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles"}
    for robots, heartbeat in ((3, 0.5), (65, None)):
        run_dir = tmp_path / f"n{robots}"
        run_dir.mkdir()
        env = dds_profile_env(robots, {}, run_dir)
        profile = ET.parse(env[FASTDDS_PROFILES_ENV]).getroot()  # written into the run, well-formed
        assert env[FASTDDS_PROFILES_ENV].startswith(str(run_dir))
        period = profile.find("dds:profiles/dds:data_writer/dds:times/dds:heartbeatPeriod", ns)
        if heartbeat is None:
            assert period is None  # heartbeats cost a 65-robot team's RTF
        else:
            assert float(period.find("dds:sec", ns).text) + 1e-9 * float(period.find("dds:nanosec", ns).text) == 0.5
        shm, udp = profile.findall("dds:profiles/dds:transport_descriptors/dds:transport_descriptor", ns)
        assert shm.find("dds:type", ns).text == "SHM"
        assert int(shm.find("dds:segment_size", ns).text) == SHM_SEGMENT_BYTES > 512 * 1024
        assert int(shm.find("dds:port_queue_capacity", ns).text) == SHM_PORT_QUEUE_MESSAGES > 512
        # every packet stays on this machine: UDP on the loopback only, no built-in transports
        assert udp.find("dds:type", ns).text == "UDPv4"
        assert [a.text for a in udp.findall("dds:interfaceWhiteList/dds:address", ns)] == ["127.0.0.1"]
        participant = profile.find("dds:profiles/dds:participant", ns)
        assert participant.get("is_default_profile") == "true"
        assert participant.find("dds:rtps/dds:useBuiltinTransports", ns).text == "false"
        assert [t.text for t in participant.findall("dds:rtps/dds:userTransports/dds:transport_id", ns)] == [
            shm.find("dds:transport_id", ns).text, udp.find("dds:transport_id", ns).text]
    mine = tmp_path / "mine"
    mine.mkdir()
    assert dds_profile_env(3, {FASTDDS_PROFILES_ENV: "/my/profiles.xml"}, mine) == {}
    assert not any(mine.iterdir())  # nothing written


def test_the_consensus_figure_shades_each_run_of_a_phase():
    from roboat_bringup.figures import _runs

    t = np.arange(8.0)
    assert _runs(t, np.array([0, 1, 1, 0, 0, 1, 0, 1], dtype=bool)) == [(1.0, 2.0), (5.0, 5.0), (7.0, 7.0)]
    assert _runs(t, np.zeros(8, dtype=bool)) == []

"""run --fault: the specs' grammar, their checks against the plan, the plant-side faults on the core
(roboat_sim, no ROS), the command faults' schedule and hook, and the report's fault entries."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from roboat_bringup.fault_driver import respawn_argv
from roboat_bringup.fault_report import _number, fault_metrics
from roboat_bringup.faults import Kill, Rogue, parse_fault, plan_faults, plant_fault_params
from roboat_bringup.team_plan import RunOptions, build_team_plan
from roboat_model.errors import ConfigError
from roboat_runtime.command_faults import (ENV, CommandFaultSchedule, DelayedCommands, NanCommands, faults_for)
from roboat_sim.plant_config import plant_config
from roboat_sim.plant_core import PlantCore
from roboat_sim.plant_faults import PlantFaults, SensorDropout, ThrusterFault
from roboat_sim.sensor_models import OdomSample

T = 100_000_000  # one control period [ns]
GROUPS3 = ((1,), (2,), (3,))


@pytest.mark.parametrize("spec, fault", [
    ("kill:2@20", Kill(2, 20.0)),
    ("kill:r3@1.5", Kill(3, 1.5)),
    ("thruster:2:left@12.5", ThrusterFault(2, "left", 12.5)),
    ("dropout:3:odom@5-7.5", SensorDropout(3, "odom", 5.0, 7.5)),
    ("nan:2@20", NanCommands(2, 20.0)),
    ("delay:1:250", DelayedCommands(1, 250.0)),
    ("rogue:2@5-15", Rogue(2, 5.0, 15.0)),
])
def test_every_kind_parses_into_its_frozen_dataclass_and_back(spec, fault):
    parsed = parse_fault(spec)
    assert parsed == fault
    assert parse_fault(parsed.spec) == fault  # the record's spec reads back the same


@pytest.mark.parametrize("spec, words", [
    ("explode:2@3", "KIND one of"),
    ("kill2@3", "KIND one of"),
    ("kill:0@3", "index >= 1"),
    ("kill:x@3", "index >= 1"),
    ("kill:2@soon", "number of seconds"),
    ("kill:2@-1", ">= 0 s"),
    ("kill:2@nan", "finite"),
    ("kill:2", "ROBOT@T"),
    ("thruster:2:middle@3", "unknown thruster 'middle'"),
    ("thruster:2@3", "ROBOT:NAME@T"),
    ("dropout:2:gps@1-2", "unknown sensor 'gps'"),
    ("dropout:2:imu@3", "window T1-T2"),
    ("dropout:2:imu@3-3", "end after it starts"),
    ("delay:2:0", "(0, 10000] ms"),
    ("delay:2:fast", "milliseconds"),
    ("rogue:2@9-4", "end after it starts"),
])
def test_a_bad_spec_is_one_line_naming_it(spec, words):
    with pytest.raises(ConfigError) as err:
        parse_fault(spec)
    text = str(err.value)
    assert text.startswith(f"fault: {spec!r}: ") and words in text and "\n" not in text


def _plan(specs, respawn=False, robots=3, duration_s=60.0, groups=GROUPS3, with_plant=True, lockstep=True):
    return plan_faults(tuple(specs), respawn, robots, duration_s, groups, with_plant, lockstep)


@pytest.mark.parametrize("specs, respawn, kwargs, words", [
    (["kill:4@1"], False, {}, "robot 4 is not in this team of 3"),
    (["nan:2@60"], False, {}, "not inside the run"),
    (["rogue:2@50-61"], False, {}, "not inside the run"),
    (["kill:2@5"], False, {"groups": ((1, 2), (3,))}, "shares its process"),
    (["thruster:2:left@5"], False, {"with_plant": False}, "--plant none"),
    (["kill:2@5", "kill:r2@9"], False, {}, "a second kill of r2"),
    (["delay:2:5", "delay:2:9"], False, {}, "a second delay of r2"),
    (["nan:2@5"], True, {}, "respawn: restarts a killed robot"),
    (["rogue:2@1-2"], False, {"lockstep": False}, "only --mode lockstep has"),
])
def test_the_plan_refuses_what_this_run_cannot_do(specs, respawn, kwargs, words):
    with pytest.raises(ConfigError, match=words):
        _plan(specs, respawn, **kwargs)


def test_a_valid_plan_keeps_every_fault_and_hands_the_robots_their_command_faults():
    plan = _plan(["kill:3@10", "nan:2@20", "delay:3:40", "rogue:2@5-15", "dropout:2:imu@1-2"], respawn=True)
    assert plan.kills == (Kill(3, 10.0),) and plan.rogues == (Rogue(2, 5.0, 15.0),) and plan.respawn
    env = plan.command_env()[ENV]
    assert faults_for(env, 2) == (NanCommands(2, 20.0),)
    assert faults_for(env, 3) == (DelayedCommands(3, 40.0),)
    assert faults_for(env, 1) == ()
    assert _plan([]).command_env() == {}


def test_the_team_plan_gives_the_plant_its_faults_and_the_recorder_the_fault_record(tmp_path):
    plain = build_team_plan(RunOptions(duration_s=5.0), tmp_path)
    faulty = build_team_plan(RunOptions(duration_s=5.0, faults=("thruster:2:rear@21", "dropout:3:odom@21-22",
                                                                "kill:2@22")), tmp_path)
    assert plain.params["plant"]["fault_thrusters"] == [] and plain.params["plant"]["fault_dropouts"] == []
    assert faulty.params["plant"]["fault_thrusters"] == ["2:rear@21"]
    assert faulty.params["plant"]["fault_dropouts"] == ["3:odom@21-22"]
    recorded = lambda plan: {t.split("|")[0] for t in plan.params["recorder"]["topics"]}  # noqa: E731
    assert "/roboat/faults" in recorded(faulty) and "/roboat/faults" not in recorded(plain)
    cfg = plant_config(faulty.params["plant"])
    assert cfg.thruster_faults == (ThrusterFault(2, "rear", 21.0),)
    assert cfg.sensor_dropouts == (SensorDropout(3, "odom", 21.0, 22.0),)


def test_the_plant_refuses_a_fault_of_a_robot_it_does_not_have():
    with pytest.raises(ConfigError, match=r"plant.fault_thrusters: thruster:4:left@1: robot 4 is not in a team of 3"):
        plant_config({"layout": "parallel3", **plant_fault_params(("thruster:4:left@1",))})
    with pytest.raises(ConfigError, match=r"plant.fault_dropouts: '3:lidar@1-2': unknown sensor"):
        plant_config({"layout": "parallel3", "fault_dropouts": ["3:lidar@1-2"]})


def _core(thrusters=(), dropouts=()) -> PlantCore:
    core = PlantCore(plant_config({"layout": "parallel3", "noise_preset": "none", "fault_thrusters": list(thrusters),
                                   "fault_dropouts": list(dropouts)}))
    core.start(0)
    return core


def test_a_failed_thruster_produces_no_force_from_the_first_period_at_or_after_its_time():
    command = np.tile([2.0, 3.0, 1.0, -1.0], (3, 1))
    healthy, failed = _core(), _core(thrusters=["2:right@0.25"])
    applied = []
    for k in range(6):
        a = healthy.step((k + 1) * T, command).applied.efforts
        b = failed.step((k + 1) * T, command).applied.efforts
        applied.append((a, b))
    for k, (a, b) in enumerate(applied):
        off = k * 0.1 >= 0.25 - 1e-9  # periods starting at 0.3 s and later
        assert b[1, 1] == (0.0 if off else 3.0), k
        assert np.array_equal(np.delete(b.ravel(), 4 + 1), np.delete(a.ravel(), 4 + 1))  # nothing else changes
    assert not np.array_equal(healthy.q, failed.q)  # the structure feels the missing force


def test_a_dropout_withholds_that_robots_samples_of_that_sensor_in_its_window_and_says_so_once():
    faults = PlantFaults(3, dropouts=(SensorDropout(2, "odom", 1.0, 1.5),))
    assert not faults.drops(1, "odom", int(0.9 * 1e9)) and faults.drops(1, "odom", int(1.0 * 1e9))
    assert faults.drops(1, "odom", int(1.4 * 1e9)) and not faults.drops(1, "odom", int(1.5 * 1e9))
    assert not faults.drops(0, "odom", int(1.2 * 1e9)) and not faults.drops(1, "imu", int(1.2 * 1e9))
    assert faults.dropped == {"dropout:2:odom@1-1.5": 2}
    assert faults.events(0.9) == []
    begin = faults.events(1.0)
    assert [e.what for e in begin] == ["odom samples withheld"] and faults.events(1.2) == []
    end = faults.events(1.5)
    assert [e.what for e in end] == ["odom samples published again (2 withheld)"] and faults.events(9.0) == []


def test_the_core_still_takes_every_sample_the_node_then_withholds():
    # the dropout lives at the node's publication: the core's samples and noise stream stay the same
    healthy, faulty = _core(), _core(dropouts=["2:odom@0-1"])
    a = healthy.step(T, np.zeros((3, 4))).samples
    b = faulty.step(T, np.zeros((3, 4))).samples
    assert [type(s) for s in a] == [type(s) for s in b] and any(isinstance(s, OdomSample) for s in b)


def test_a_nan_fault_covers_one_second_of_command_stamps():
    schedule = CommandFaultSchedule((NanCommands(2, 20.0), DelayedCommands(2, 30.0)))
    hits = [schedule.nan_fault(int(round(t * 1e9))) is not None for t in np.arange(19.8, 21.3, 0.1)]
    assert hits == [False, False] + [True] * 10 + [False] * 3
    assert schedule.delay_s == pytest.approx(0.03) and schedule.any
    assert not CommandFaultSchedule(()).any


class _FakePublisher:
    def __init__(self, topic_name: str) -> None:
        self.topic_name = topic_name
        self.sent: list = []

    def publish(self, msg) -> None:
        self.sent.append(msg)


class _FakeNode:
    def __init__(self) -> None:
        self.events = _FakePublisher("/roboat/faults")

    def get_namespace(self) -> str:
        return "/r2"

    def get_parameter(self, _name: str):
        return type("P", (), {"value": True})()

    def contract_publisher(self, key: str):
        assert key == "faults"
        return self.events


def test_the_command_hook_makes_the_faulted_seconds_commands_nan_and_records_it(monkeypatch):
    from roboat_runtime.ros.command_fault_hook import FaultyCommandPublisher, with_command_faults
    from roboat_runtime.ros.control_messages import ControlMessages

    node, inner = _FakeNode(), _FakePublisher("/r2/thrusters/command")
    monkeypatch.setenv(ENV, "nan:3@1,nan:2@1")
    hooked = with_command_faults(node, inner)
    assert isinstance(hooked, FaultyCommandPublisher)
    monkeypatch.setenv(ENV, "nan:3@1")
    assert with_command_faults(node, inner) is inner, "another robot's fault leaves this one's publisher alone"
    messages = ControlMessages("r2/base_link")
    for k in range(25):
        hooked.publish(messages.command_data(k * T, [1.0, 2.0, 3.0, 4.0]))
    nan_sent = [not isinstance(m, bytes) for m in inner.sent]
    assert nan_sent == [False] * 10 + [True] * 10 + [False] * 5
    assert all(math.isnan(e) for m in inner.sent[10:20] for e in m.effort)
    assert [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec for m in inner.sent[10:20]] == [k * T for k in range(10, 20)]
    records = [(e.name, e.message) for e in node.events.sent]
    assert records == [("nan:2@1", "commands with NaN efforts from here"),
                       ("nan:2@1", "10 NaN commands sent, then its own again")]


def test_a_respawn_runs_the_same_host_command_under_its_own_name():
    argv = ["python", "-m", "roboat_bringup.ros.host", "--name", "r2", "--executor", "events", "--node", "ekf@r2=x"]
    assert respawn_argv(argv, "r2-respawn") == [*argv[:4], "r2-respawn", *argv[5:]]


def test_the_report_lists_every_fault_even_one_that_never_happened(tmp_path: Path):
    entries = fault_metrics(["kill:2@20", "dropout:3:imu@1-2"], tmp_path / "no-bag")
    assert entries == [
        {"spec": "kill:2@20", "kind": "kill", "robot": 2, "t_s": 20.0, "events": []},
        {"spec": "dropout:3:imu@1-2", "kind": "dropout", "robot": 3, "t0_s": 1.0, "t1_s": 2.0, "events": []},
    ]
    assert _number("-9") == -9 and _number("22.200") == 22.2 and _number("nan") == "nan" and _number("") is None


def test_a_tripped_robot_that_commands_again_is_waited_for_and_taken_back():
    """--respawn in lockstep: the restarted robot's first command comes after the plant stepped
    (it was not waited for); from the next period on it is, and the watchdog takes it back."""
    from roboat_sim.command_buffer import CommandBuffer

    buf = CommandBuffer(2, 5 * T, T)
    buf.start(0)
    buf.offer_stamped(0, 0, np.full(4, 2.0))
    buf.offer_stamped(1, 0, np.full(4, 1.0))
    buf.take_period(0)
    for k in range(1, 8):  # robot 1 died: silent
        buf.offer_stamped(0, k * T, np.full(4, 2.0))
        buf.take_period(k * T)
    assert buf.stats[1].zeroed and 1 not in buf.missing(8 * T), "a tripped robot is not waited for"
    buf.offer_stamped(0, 8 * T, np.full(4, 2.0))
    buf.take_period(8 * T)
    assert buf.offer_stamped(1, 8 * T, np.full(4, 3.0)) == "stale", "its first command is stale"
    assert 1 in buf.missing(9 * T), "from now on it is waited for"
    buf.offer_stamped(0, 9 * T, np.full(4, 2.0))
    assert buf.offer_stamped(1, 9 * T, np.full(4, 3.0)) is None
    assert buf.take_period(9 * T)[1].tolist() == [3.0] * 4 and not buf.stats[1].zeroed


def test_a_bag_without_fault_records_has_no_events(tmp_path: Path):
    """Every run without --fault: its bag has other topics but no /roboat/faults (rosbags reads
    every connection when given none, which once fed /rosout's Log to the fault reader)."""
    from rclpy.serialization import serialize_message
    from rcl_interfaces.msg import Log

    from roboat_bringup.bag import qos_yaml
    from roboat_bringup.bag.writer import BagWriter
    from roboat_bringup.fault_report import recorded_fault_events

    bag = BagWriter(tmp_path / "bag", flush_period_s=0.0)
    bag.add_topic("/rosout", "rcl_interfaces/msg/Log", [qos_yaml.qos_dict(history=3, depth=0, reliability=1, durability=2)])
    bag.write("/rosout", serialize_message(Log(msg="hello")), 1_000_000_000)
    bag.close()
    assert recorded_fault_events(tmp_path / "bag") == []

"""The running plant's interface against the contract: topics, types, frames, covariances, the start
service, autostart, realtime mode, and configuration errors."""

from __future__ import annotations

import time

import numpy as np
import pytest
from rclpy.parameter import Parameter
from sensor_msgs.msg import JointState

from roboat_runtime import contract
from roboat_model.errors import ConfigError
from roboat_runtime.ros.convert import twist_to_nu

from roboat_sim.plant_node import PlantNode
from test_plant_support import LockstepResponder, Recorder, call_start, command, run_lockstep, stamp_of

IGNORED = {"/rosout", "/parameter_events"}


def test_the_running_plants_topics_and_types_match_the_contract(ros, repo):
    # use_sim_time as the orchestrator sets it in lockstep: the plant's own timers stay on the wall clock
    run = run_lockstep(ros, {"layout": "series3", "use_sim_time": True}, lambda k, t, odom: [1.0, 1.0, 0.0, 0.0],
                       robots=3, duration_s=0.5)
    probe = run.responder.node
    expected = contract.expected_topics(3)
    scopes = {spec.resolve(k) if spec.per_robot else spec.name: spec.scope
              for spec in contract.TOPICS for k in (1, 2, 3)}
    published = {name: types for name, types in probe.get_publisher_names_and_types_by_node("plant", "/sim")
                 if name not in IGNORED}
    subscribed = dict(probe.get_subscriber_names_and_types_by_node("plant", "/sim"))
    subscribed = {n: t for n, t in subscribed.items() if n not in IGNORED}

    want_pub = {n: t for n, t in expected.items()
                if scopes[n] == "sim" or n in ("/clock", "/diagnostics", "/roboat/publisher_matches")
                or n.endswith(("/imu", "/lidar/odom"))}
    want_sub = {n: t for n, t in expected.items() if n.endswith("/thrusters/command")}
    want_sub["/clock"] = expected["/clock"]  # rclpy's time source under use_sim_time (harmless for the plant)
    assert {n: t for n, (t, *_) in published.items()} == want_pub
    assert {n: t for n, (t, *_) in subscribed.items()} == want_sub
    services = dict(probe.get_service_names_and_types_by_node("plant", "/sim"))
    for name, srv_type, server, _ in contract.SERVICES:
        assert server == "plant" and services[name] == [srv_type]
    docs = (repo / "docs/interfaces.md").read_text()
    for name in list(want_pub) + list(want_sub):
        generic = name.replace("/r1/", "/r<k>/").replace("/r2/", "/r<k>/").replace("/r3/", "/r<k>/")
        assert f"`{generic}`" in docs, f"{generic} missing from docs/interfaces.md"


def test_sensor_messages_carry_the_contracts_frames_and_the_presets_covariances(ros):
    run = run_lockstep(ros, {"layout": "series3", "noise_preset": "paper"},
                       lambda k, t, odom: [1.0, 1.0, 0.0, 0.0], robots=3, duration_s=0.3)
    odom = run.recorder.msgs["lidar_odom2"][-1]
    assert (odom.header.frame_id, odom.child_frame_id) == ("map", "r2/base_link")
    pose_cov = np.array(odom.pose.covariance).reshape(6, 6)
    twist_cov = np.array(odom.twist.covariance).reshape(6, 6)
    assert np.diag(pose_cov)[[0, 1, 5]] == pytest.approx([0.02**2, 0.02**2, 0.01**2])
    assert np.diag(twist_cov)[[0, 1, 5]] == pytest.approx([0.1**2] * 3)  # std 0.1: the paper preset
    assert np.diag(pose_cov)[[2, 3, 4]] == pytest.approx([1e6] * 3)
    imu = run.recorder.msgs["imu3"][-1]
    assert imu.header.frame_id == "r3/base_link"
    assert imu.orientation_covariance[0] == -1.0
    assert imu.angular_velocity_covariance[8] == pytest.approx(0.01)
    assert (imu.linear_acceleration_covariance[0], imu.linear_acceleration_covariance[4]) == pytest.approx(
        (0.03**2, 0.03**2))
    assert imu.linear_acceleration.z == 9.80665
    truth = run.recorder.msgs["truth_structure"][-1]
    assert (truth.header.frame_id, truth.child_frame_id) == ("map", "structure")
    assert run.recorder.msgs["truth_structure_accel"][-1].header.frame_id == "structure"
    assert run.recorder.msgs["truth_modules"][-1].header.frame_id == "map"
    assert len(run.recorder.msgs["truth_modules"][-1].poses) == 3
    applied = run.recorder.msgs["truth_thrust"][-1]
    assert applied.name[:4] == ["r1/left", "r1/right", "r1/anterior", "r1/rear"] and len(applied.effort) == 12
    # Samples of one robot arrive in stamp order, every 20 ms (IMU) and 100 ms (odometry).
    imu_stamps = [stamp_of(m) for m in run.recorder.msgs["imu1"]]
    assert imu_stamps == [20_000_000 * n for n in range(16)]
    assert [m.clock.sec * 10**9 + m.clock.nanosec for m in run.recorder.msgs["clock"]] == [10**8 * n for n in range(4)]


def test_with_autostart_false_the_plant_waits_for_the_start_service_and_a_matched_graph(ros):
    plant = ros.make(PlantNode, namespace="sim", params={"layout": "single", "autostart": False})
    client = ros.node("client")
    early = call_start(ros, client)
    assert not early.success and "/r1/imu (0/1 subscribers)" in early.message
    assert "/r1/thrusters/command (no publisher)" in early.message
    recorder = Recorder(ros, robots=1)
    responder = LockstepResponder(ros, 1, lambda k, t, odom: [0.0] * 4)
    ros.spin_for(0.5)
    assert not plant.core.started and recorder.msgs["truth_structure"] == [], "autostart false: no start by itself"
    assert ros.spin_until(lambda: not plant._unmatched(), 10.0)
    assert call_start(ros, responder.node).success
    assert ros.spin_until(lambda: len(recorder.msgs["clock"]) >= 3, 5.0)
    assert recorder.msgs["lidar_odom1"][0].header.stamp.sec == 0 and stamp_of(recorder.msgs["imu1"][0]) == 0
    again = call_start(ros, responder.node)
    assert not again.success and again.message == "already started"


def test_autostart_starts_once_every_robot_is_connected_and_no_t0_sample_is_lost(ros):
    plant = ros.make(PlantNode, namespace="sim", params={"layout": "parallel3", "autostart": True})
    ros.spin_for(0.3)
    assert not plant.core.started, "no robot connected yet"
    responder = LockstepResponder(ros, 3, lambda k, t, odom: [0.5, 0.5, 0.0, 0.0])
    ros.spin_for(0.3)
    assert not plant.core.started, "nobody listens to the IMUs yet"
    recorder = Recorder(ros, robots=3)  # stands in for the EKFs' IMU subscriptions
    assert ros.spin_until(lambda: plant.core.periods >= 3, 10.0)
    assert {(k, 0) for k in (1, 2, 3)} <= set(responder.sent), "every robot got its t0 sample and answered it"
    assert ros.spin_until(lambda: len(recorder.msgs["imu3"]) >= 16, 5.0)
    assert stamp_of(recorder.msgs["imu3"][0]) == 0
    assert plant.stepping.lockstep_timeouts == 0


def test_realtime_mode_steps_on_the_wall_clock_and_the_watchdog_zeroes_silent_robots(ros):
    plant = ros.make(PlantNode, namespace="sim",
                     params={"layout": "single", "mode": "realtime", "noise_preset": "none", "command_timeout_s": 0.3})
    recorder = Recorder(ros, robots=1)
    driver = ros.node("driver")
    pub = driver.create_publisher(JointState, "/r1/thrusters/command", 10)
    started = time.time()
    sent = []

    def send():
        if time.time() - started < 1.0:
            pub.publish(command([3.0, 3.0, 0.0, 0.0]))
            sent.append(time.time())

    driver.create_timer(0.05, send)
    ros.spin_for(2.0)
    assert recorder.msgs["clock"] == [], "realtime publishes no /clock"
    applied = sorted(recorder.by_stamp("truth_thrust").items())
    assert len(applied) >= 10
    stamps_s = np.array([t for t, _ in applied]) * 1e-9
    assert abs(stamps_s[-1] - time.time()) < 0.5, "stamps are wall time"
    assert np.all(np.diff(stamps_s) > 0)
    pushed = [t for t, m in applied if m.effort[0] == 3.0]
    zeroed_after = [t * 1e-9 for t, m in applied if m.effort[0] == 0.0 and t * 1e-9 > sent[-1]]
    assert pushed, "the structure was driven while commands arrived"
    assert zeroed_after and zeroed_after[0] - sent[-1] < 0.3 + 0.25, "watchdog zeroes within its timeout"
    assert twist_to_nu(recorder.msgs["truth_structure"][-1].twist.twist)[0] > 0.1
    assert plant.stepping.realtime_skipped_s == 0.0


@pytest.mark.parametrize("params, field", [
    ({"imu_rate_hz": 25.0}, "plant.imu_rate_hz"),
    ({"integration_dt_s": 0.03}, "plant.integration_dt_s"),
    ({"layout": "zigzag"}, "plant.layout"),
    ({"noise_preset": "loud"}, "plant.noise_preset"),
    ({"mode": "realtime", "use_sim_time": True}, "plant.use_sim_time"),
])
def test_bad_parameters_fail_with_the_field_named(ros, params, field):
    overrides = [Parameter(k, value=v) for k, v in params.items()]
    with pytest.raises(ConfigError) as err:
        PlantNode(context=ros.context, parameter_overrides=overrides)
    assert str(err.value).startswith(field + ":")
    assert "\n" not in str(err.value)


def test_layout_rows_parameter_overrides_the_layout(ros):
    plant = ros.make(PlantNode, namespace="sim", params={"layout": "canal65", "layout_rows": ["F", "L", "F"]})
    assert plant.cfg.robots == 3 and plant.cfg.layout.l == 3
    assert plant.get_parameter("layout_rows").value == ["F", "L", "F"]
    assert {name for name, _ in plant.get_topic_names_and_types()} >= {"/r3/imu", "/r3/lidar/odom"}

"""A stand-in for real boats' drivers: serves the hardware contract of every robot from a plain
rigid-body simulation, in real time, with no noise. It is deliberately not roboat_sim: the test
with ``--plant none`` shows that any plant serving the contract can replace the simulator. Like the
plant it publishes nothing before the orchestrator calls ``/sim/start`` (docs/drivers.md), refuses
the call while one of its writers has matched fewer subscriptions than the graph shows, and
publishes nothing after ``/sim/stop``.

    python tests/integration/fake_boats.py --layout parallel3 --count-file out.json
"""

from __future__ import annotations

import argparse
import json
import signal
import sys
import threading

import numpy as np
import rclpy
from nav_msgs.msg import Odometry
from rclpy.node import Node
from sensor_msgs.msg import Imu, JointState
from std_srvs.srv import Trigger

from roboat_runtime import contract
from roboat_model.integrators import rk4_step
from roboat_model.kinematics import local_specific_force, local_velocity, module_pose
from roboat_model.layout import parse_layout
from roboat_model.params import load_module_params
from roboat_runtime.ros.convert import set_pose, set_twist, to_stamp
from roboat_runtime.ros.qos import qos_profile
from roboat_model.structure import paper_structure_model, structure_wrench
from roboat_model.vessel import nu_dot, state_derivative, thrust_matrix


class FakeBoats(Node):
    def __init__(self, layout_name: str, rate_hz: float) -> None:
        super().__init__("fake_boats", namespace="drivers")
        self.module = load_module_params()
        self.layout = parse_layout(layout_name)
        self.offsets = self.layout.offsets(self.module)
        self.model = paper_structure_model(self.module, self.layout.dims(self.module))
        self.B = thrust_matrix(self.module)
        n = self.layout.robots
        self.thrust = np.zeros((n, 4))
        self.commands = [0] * n
        self.q = np.zeros(6)
        self.dt = 1.0 / rate_hz
        self.imu = [self.create_publisher(Imu, contract.topic_name("imu", k + 1), qos_profile("sensor")) for k in range(n)]
        self.odom = [self.create_publisher(Odometry, contract.topic_name("lidar_odom", k + 1), qos_profile("sensor"))
                     for k in range(n)]
        for k in range(n):
            self.create_subscription(JointState, contract.topic_name("thrust_command", k + 1),
                                     lambda m, k=k: self._on_command(k, m), qos_profile("command"))
        self.started = False
        self.create_service(Trigger, "/sim/start", self._on_start)
        self.create_service(Trigger, "/sim/stop", self._on_stop)
        self.create_timer(self.dt, self._step)

    def _on_start(self, _request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        unmatched = [p.topic_name for p in self.imu + self.odom
                     if p.get_subscription_count() < max(1, self.count_subscribers(p.topic_name))]
        response.success = not self.started and not unmatched
        response.message = "already started" if self.started else f"waiting for {unmatched}" if unmatched else "started"
        self.started = self.started or response.success
        return response

    def _on_stop(self, _request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        self.started = False  # the run is over: nothing more while the team shuts down
        response.success, response.message = True, "stopped"
        return response

    def _on_command(self, k: int, msg: JointState) -> None:
        order = {name: i for i, name in enumerate(msg.name)}
        if set(order) == set(contract.THRUSTER_NAMES) and all(np.isfinite(msg.effort)):
            self.thrust[k] = np.clip([msg.effort[order[n]] for n in contract.THRUSTER_NAMES], -6, 6)
            self.commands[k] += 1

    def _step(self) -> None:
        if not self.started:
            return
        tau = structure_wrench(self.offsets, self.thrust @ self.B.T)
        self.q = rk4_step(lambda _t, q: state_derivative(self.model, q, tau), 0.0, self.q, self.dt)
        acc = nu_dot(self.model, self.q[3:], tau)
        stamp = to_stamp(self.get_clock().now().nanoseconds * 1e-9)
        for k, r in enumerate(self.offsets):
            nu_i = local_velocity(self.q[3:], r)
            imu = Imu()
            imu.header.stamp, imu.header.frame_id = stamp, contract.base_frame(k + 1)
            imu.orientation_covariance[0] = -1.0
            imu.angular_velocity.z = float(nu_i[2])
            a = local_specific_force(self.q[3:], acc, r)
            imu.linear_acceleration.x, imu.linear_acceleration.y, imu.linear_acceleration.z = float(a[0]), float(a[1]), 9.80665
            imu.angular_velocity_covariance = [1e-4 if i in (0, 4, 8) else 0.0 for i in range(9)]
            imu.linear_acceleration_covariance = [1e-3 if i in (0, 4, 8) else 0.0 for i in range(9)]
            self.imu[k].publish(imu)
            od = Odometry()
            od.header.stamp, od.header.frame_id = stamp, contract.WORLD_FRAME
            od.child_frame_id = contract.base_frame(k + 1)
            set_pose(od.pose.pose, module_pose(self.q[:3], r))
            set_twist(od.twist.twist, nu_i)
            od.pose.covariance = [1e-4 if i in (0, 7, 35) else (1e6 if i in (14, 21, 28) else 0.0) for i in range(36)]
            od.twist.covariance = [1e-3 if i in (0, 7, 35) else (1e6 if i in (14, 21, 28) else 0.0) for i in range(36)]
            self.odom[k].publish(od)


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--layout", default="parallel3")
    parser.add_argument("--rate-hz", type=float, default=10.0)
    parser.add_argument("--count-file", required=True)
    args = parser.parse_args()
    rclpy.init(signal_handler_options=rclpy.signals.SignalHandlerOptions.NO)
    node = FakeBoats(args.layout, args.rate_hz)
    stop = threading.Event()
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    while not stop.is_set():
        rclpy.spin_once(node, timeout_sec=0.05)
    with open(args.count_file, "w") as fh:
        json.dump({"commands": node.commands, "final_state": node.q.tolist()}, fh)
    node.destroy_node()
    rclpy.try_shutdown()
    sys.exit(0)


if __name__ == "__main__":
    main()

"""A minimal boat driver for ``./scripts/roboat run --plant none --mode realtime``: copy this file
and replace :class:`PlaceholderBoats` with your boats (docs/drivers.md answers the questions).

    ./scripts/roboat run --plant none --mode realtime --domain-id 42          # one shell
    ROS_DOMAIN_ID=42 ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST \\
        .venv/bin/python examples/minimal_driver.py --scenario parallel3      # another

What a driver does (the contract: docs/interfaces.md), and where it does it here:

* For every robot ``r<k>`` (k = 1 .. N, R1 the leader): publish ``/r<k>/imu`` and
  ``/r<k>/lidar/odom`` and subscribe ``/r<k>/thrusters/command``, with the contract's QoS
  (``DriverNode.__init__``).
* Serve ``/sim/start`` and publish nothing before it: the orchestrator calls it once the team,
  the recorder and every DDS match are ready, so nothing is lost. Refuse it (success false)
  while a sensor writer has matched fewer subscriptions than the graph shows (``_on_start``).
* Serve ``/sim/stop``: the orchestrator calls it when the run ends, before it stops the team;
  publish nothing after it, zero the thrusters (``_on_stop``). This driver then exits.
* Check each command before it moves a thruster: the four names, finite efforts and, with the
  run's key in ``ROBOAT_COMMAND_KEY``, its HMAC tag (``_on_command``, roboat_runtime.command_auth).
  A bad one is dropped and counted, never applied.
* Apply the newest valid command on receipt, and zero a robot's thrusters when its commands stop
  for ``command_timeout_s`` (the plant's command watchdog, ``_on_tick``).
* Stamp with the wall clock, in SI units, in the contract's frames: the module's pose in ``map``
  (ENU, yaw counter-clockwise), twist and specific force in ``r<k>/base_link`` (x forward, y port).
* Serve one run only: refuse ``/sim/start`` when the domain has a simulated plant (``/sim/plant``:
  not a ``--plant none`` run), and stop once the run's orchestrator has left the graph without
  calling ``/sim/stop`` (a run that crashed: it released its ROS_DOMAIN_ID, which the next run on
  the machine may lease).

Only :class:`PlaceholderBoats` stands for hardware: it integrates the rigid structure with
roboat_model, without noise, so the example runs as it is. It stops with its run, or on Ctrl-C
or SIGTERM.
"""

from __future__ import annotations

import argparse
import math
import signal
import sys
import threading
import time
from dataclasses import dataclass

import numpy as np
import rclpy
from nav_msgs.msg import Odometry
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from sensor_msgs.msg import Imu, JointState
from std_srvs.srv import Trigger

from roboat_bringup.scenarios import get_scenario
from roboat_model.integrators import rk4_step
from roboat_model.kinematics import local_specific_force, local_velocity, module_pose
from roboat_model.layout import parse_layout
from roboat_model.params import load_module_params
from roboat_model.structure import paper_structure_model, structure_wrench
from roboat_model.vessel import nu_dot, state_derivative, thrust_matrix
from roboat_runtime import command_auth, contract
from roboat_runtime.ros.convert import set_pose, set_twist, to_stamp
from roboat_runtime.ros.qos import qos_profile

GRAVITY_MPS2 = 9.80665
UNOBSERVED_VAR = 1e6  # what the contract puts on the axes a planar sensor does not measure
IMU_RATE_HZ = 50.0  # the plant's defaults (docs/interfaces.md); the EKF takes any rate
ODOM_EVERY = 5  # LiDAR odometry at IMU_RATE_HZ / 5 = 10 Hz
COMMAND_TIMEOUT_S = 0.5  # the plant's command watchdog
ORCHESTRATOR = ("orchestrator", "/")  # the run's own node (name, namespace)
SIM_PLANT = ("plant", "/sim")  # the simulator's: its run does not need a driver
RUN_CHECK_S = 1.0  # how often a started driver checks that its run goes on


@dataclass(frozen=True)
class ModuleSample:
    """What one module's sensors measured: pose (x, y, psi) [m, m, rad] in map, body twist
    (u, v, r) [m/s, m/s, rad/s], specific force (x, y) [m/s^2] in the body frame."""

    eta: np.ndarray
    nu: np.ndarray
    specific_force: np.ndarray


class PlaceholderBoats:
    """Stands for the boats: replace ``apply`` (send one module's thrusts) and ``sample`` (read
    every module's sensors). This one integrates the rigid structure (roboat_model, no noise)."""

    def __init__(self, layout: str, start_pose: list[float], dt_s: float) -> None:
        module = load_module_params()
        lay = parse_layout(layout)
        self.robots = lay.robots
        self.offsets = lay.offsets(module)  # r_k: module k's centre from the centre of mass [m]
        self.model = paper_structure_model(module, lay.dims(module))
        self.B = thrust_matrix(module)
        self.limit_n = module.thrust_max_n
        self.thrusts = np.zeros((self.robots, len(contract.THRUSTER_NAMES)))
        self.q = np.array([*start_pose, 0.0, 0.0, 0.0])  # eta (centre of mass), nu
        self.dt_s = dt_s

    def apply(self, robot: int, thrusts_n: np.ndarray) -> None:
        """Robot ``robot`` (0-based) sets its four thrusters (contract order) [N]."""
        self.thrusts[robot] = np.clip(thrusts_n, -self.limit_n, self.limit_n)

    def sample(self) -> list[ModuleSample]:
        """Advance one sensor period and measure every module."""
        tau = structure_wrench(self.offsets, self.thrusts @ self.B.T)
        self.q = rk4_step(lambda _t, q: state_derivative(self.model, q, tau), 0.0, self.q, self.dt_s)
        acc = nu_dot(self.model, self.q[3:], tau)
        return [ModuleSample(module_pose(self.q[:3], r), local_velocity(self.q[3:], r),
                             local_specific_force(self.q[3:], acc, r)) for r in self.offsets]


class DriverNode(Node):
    def __init__(self, boats: PlaceholderBoats) -> None:
        super().__init__("driver", namespace="drivers")
        self.boats = boats
        n = boats.robots
        self.key = command_auth.key_from_env()  # None: the run's key was not given, tags unchecked
        if self.key is None:
            self.get_logger().warning(f"no {command_auth.COMMAND_KEY_ENV}: commands are not authenticated")
        self.imu_pubs = [self.create_publisher(Imu, contract.topic_name("imu", k), qos_profile("sensor"))
                         for k in range(1, n + 1)]
        self.odom_pubs = [self.create_publisher(Odometry, contract.topic_name("lidar_odom", k), qos_profile("sensor"))
                          for k in range(1, n + 1)]
        for k in range(1, n + 1):
            self.create_subscription(JointState, contract.topic_name("thrust_command", k),
                                     lambda msg, i=k - 1: self._on_command(i, msg), qos_profile("command"))
        self.create_service(Trigger, "/sim/start", self._on_start)
        self.create_service(Trigger, "/sim/stop", self._on_stop)
        self.started = False
        self.ticks = 0
        self.accepted = [0] * n
        self.rejected: dict[str, int] = {}
        self.last_command_s: list[float | None] = [None] * n
        self.last_stamp_ns: list[int | None] = [None] * n
        self.run_over = threading.Event()  # set once the run's orchestrator has left the graph
        self._orchestrator_missed = 0
        self.create_timer(1.0 / IMU_RATE_HZ, self._on_tick)
        self.create_timer(RUN_CHECK_S, self._check_run)

    # -- start ------------------------------------------------------------------------------------
    def _on_start(self, _request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        """Start once every sensor writer has matched as many subscriptions as the graph shows (the
        EKF, the recorder): a sample sent before that would be lost."""
        unmatched = [p.topic_name for p in self.imu_pubs + self.odom_pubs
                     if p.get_subscription_count() < max(1, self.count_subscribers(p.topic_name))]
        if self.started:
            response.success, response.message = False, "already started"
        elif SIM_PLANT in self.get_node_names_and_namespaces():
            response.success, response.message = False, "a simulated plant serves this domain: not a --plant none run"
        elif unmatched:
            response.success, response.message = False, f"waiting for subscribers of {', '.join(unmatched[:3])}"
        else:
            self.started, response.success, response.message = True, True, "started"
            self.get_logger().info("driver: started")
        return response

    def _on_stop(self, _request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        """The run is over: publish nothing more (the team is about to shut down), zero every thruster."""
        for i in range(self.boats.robots):
            self.boats.apply(i, np.zeros(len(contract.THRUSTER_NAMES)))
        self.started = False
        self.run_over.set()
        response.success, response.message = True, "stopped"
        self.get_logger().info("driver: stopped")
        return response

    def _check_run(self) -> None:
        """Two checks in a row without the orchestrator in the graph: the run is over."""
        gone = self.started and ORCHESTRATOR not in self.get_node_names_and_namespaces()
        self._orchestrator_missed = self._orchestrator_missed + 1 if gone else 0
        if self._orchestrator_missed >= 2:
            self.get_logger().info("driver: the run's orchestrator has left the graph: stopping")
            self.run_over.set()

    # -- commands ---------------------------------------------------------------------------------
    def _on_command(self, robot: int, msg: JointState) -> None:
        stamp_ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
        reason = self._check(robot, msg)
        if reason is None and stamp_ns < (self.last_stamp_ns[robot] or 0):
            reason = "out_of_order"  # older than the robot's last accepted command
        if reason is not None:
            self.rejected[reason] = self.rejected.get(reason, 0) + 1
            if self.rejected[reason] == 1:
                self.get_logger().warning(f"driver: rejected a command of r{robot + 1}: {reason} (counted)")
            return
        order = {name: i for i, name in enumerate(msg.name)}
        self.boats.apply(robot, np.array([msg.effort[order[n]] for n in contract.THRUSTER_NAMES]))
        self.last_command_s[robot] = time.monotonic()  # it applies on receipt, not at its stamp
        self.last_stamp_ns[robot] = stamp_ns
        self.accepted[robot] += 1

    def _check(self, robot: int, msg: JointState) -> str | None:
        """None for a command to obey, else why not."""
        if sorted(msg.name) != sorted(contract.THRUSTER_NAMES) or len(msg.effort) != len(msg.name):
            return "malformed"
        if not all(math.isfinite(f) for f in msg.effort):
            return "non-finite"
        if self.key is not None:
            order = {name: i for i, name in enumerate(msg.name)}
            efforts = [msg.effort[order[n]] for n in contract.THRUSTER_NAMES]  # the tag's order
            stamp_ns = msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec
            try:
                command_auth.verify(self.key, f"r{robot + 1}", stamp_ns, command_auth.thrust_bytes(efforts),
                                    msg.header.frame_id)
            except command_auth.UnauthenticatedCommand:
                return "unauthenticated"
        return None

    # -- sensors ----------------------------------------------------------------------------------
    def _on_tick(self) -> None:
        if not self.started:
            return
        now = time.monotonic()
        for i, last in enumerate(self.last_command_s):  # the command watchdog
            if last is not None and now - last > COMMAND_TIMEOUT_S:
                self.boats.apply(i, np.zeros(len(contract.THRUSTER_NAMES)))
                self.last_command_s[i] = None
        stamp = to_stamp(self.get_clock().now().nanoseconds * 1e-9)  # the wall clock (realtime)
        publish_odom = self.ticks % ODOM_EVERY == 0
        self.ticks += 1
        for k, sample in enumerate(self.boats.sample(), start=1):
            self.imu_pubs[k - 1].publish(imu_message(k, stamp, sample))
            if publish_odom:
                self.odom_pubs[k - 1].publish(odometry_message(k, stamp, sample))


def imu_message(k: int, stamp, s: ModuleSample) -> Imu:
    """Robot k's IMU. The EKF reads angular_velocity.z with angular_velocity_covariance[8] and
    linear_acceleration.x/y with their 2 x 2 covariance block; z carries +g and is not used."""
    msg = Imu()
    msg.header.stamp, msg.header.frame_id = stamp, contract.base_frame(k)
    msg.orientation_covariance[0] = -1.0  # no orientation (REP-145)
    msg.angular_velocity.z = float(s.nu[2])
    msg.linear_acceleration.x, msg.linear_acceleration.y = float(s.specific_force[0]), float(s.specific_force[1])
    msg.linear_acceleration.z = GRAVITY_MPS2
    msg.angular_velocity_covariance = diagonal3(UNOBSERVED_VAR, UNOBSERVED_VAR, 1e-4)  # [(rad/s)^2]
    msg.linear_acceleration_covariance = diagonal3(1e-3, 1e-3, UNOBSERVED_VAR)  # [(m/s^2)^2]
    return msg


def odometry_message(k: int, stamp, s: ModuleSample) -> Odometry:
    """Robot k's LiDAR odometry: its module's pose in map and body twist, 6 x 6 covariances."""
    msg = Odometry()
    msg.header.stamp, msg.header.frame_id = stamp, contract.WORLD_FRAME
    msg.child_frame_id = contract.base_frame(k)
    set_pose(msg.pose.pose, s.eta)
    set_twist(msg.twist.twist, s.nu)
    msg.pose.covariance = diagonal6(1e-4, 1e-4, 1e-4)  # x, y [m^2], yaw [rad^2]
    msg.twist.covariance = diagonal6(1e-3, 1e-3, 1e-3)  # u, v [(m/s)^2], r [(rad/s)^2]
    return msg


def diagonal3(a: float, b: float, c: float) -> list[float]:
    return [a, 0.0, 0.0, 0.0, b, 0.0, 0.0, 0.0, c]


def diagonal6(x: float, y: float, yaw: float) -> list[float]:
    """x, y, yaw on the diagonal; z, roll, pitch unobserved."""
    diag = (x, y, UNOBSERVED_VAR, UNOBSERVED_VAR, UNOBSERVED_VAR, yaw)
    return [diag[i // 6] if i % 7 == 0 else 0.0 for i in range(36)]


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", default="parallel3", help="the run's scenario: its layout and start pose")
    ap.add_argument("--layout", help="the run's --layout, if it set one (default: the scenario's)")
    args = ap.parse_args(argv)
    scenario = get_scenario(args.scenario)
    boats = PlaceholderBoats(args.layout or scenario.layout, scenario.start_pose, 1.0 / IMU_RATE_HZ)
    rclpy.init(signal_handler_options=SignalHandlerOptions.NO)
    node = DriverNode(boats)
    stop = threading.Event()
    signal.signal(signal.SIGINT, lambda *_: stop.set())
    signal.signal(signal.SIGTERM, lambda *_: stop.set())
    try:
        while not (stop.is_set() or node.run_over.is_set()):
            rclpy.spin_once(node, timeout_sec=0.05)
        end = time.monotonic() + 0.5  # deliver the answer to /sim/stop before leaving
        while node.run_over.is_set() and time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.05)
    finally:
        print(f"driver: commands accepted per robot {node.accepted}, rejected {node.rejected}", flush=True)
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())

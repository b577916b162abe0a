"""The EKF node of one robot: its own IMU and LiDAR odometry in, its estimate out, at the control rate.

Runs in the robot's namespace (``r<k>``) and subscribes only to that robot's ``imu`` and
``lidar/odom`` (plus ``/clock`` with use_sim_time, and parameter events), raw: the values are read
from the bytes (``roboat_runtime.ros.wire``), a malformed message is rejected and counted. Publishes ``ekf/odom``
and ``ekf/accel`` stamped exactly at the period boundaries, once every live sensor has reached
them (``roboat_estimation.fusion``), and ``/diagnostics`` at ``diagnostics_rate_hz``.
"""

from __future__ import annotations

import math
import time
from typing import Any

from rclpy.clock import Clock, ClockType

from roboat_runtime.rejects import RejectCounter
from roboat_runtime.ros import wire
from roboat_runtime.ros.cdr import MalformedMessage, StampedDoubles
from roboat_runtime.ros.diagnostics import diagnostic_array
from roboat_runtime.ros.node import ContractNode
from roboat_runtime.ros.runner import main_single
from roboat_estimation.ekf_config import PARAM_SPECS, ekf_config
from roboat_estimation.fusion import EkfFusion, Estimate
from roboat_estimation.health import statuses
from roboat_estimation.measurements import IMU, ODOMETRY, InvalidMeasurement
from roboat_estimation.ros.messages import EstimateMessages, imu_from_wire, odometry_from_wire


class EkfNode(ContractNode):
    def __init__(self, namespace: str = "r1", **kwargs: Any) -> None:
        super().__init__("ekf", namespace=namespace, **kwargs)
        self.config = ekf_config(self.declare_specs(PARAM_SPECS))
        # Lockstep (simulated time): a boundary waits for every live sensor, so a sample that is
        # late on a loaded machine is still fused in its period and the run stays reproducible;
        # the plant's lockstep timeout bounds the team's wait (and counts it). sync_grace_s is
        # the wall-clock bound of realtime runs, where a lost sample must not stall the robot.
        lockstep = bool(self.get_parameter("use_sim_time").value)
        self.fusion = EkfFusion(self.config, grace_s=math.inf if lockstep else None)
        self._rejects = RejectCounter()
        self._odom_pub = self.contract_publisher("ekf_odom")
        self._accel_pub = self.contract_publisher("ekf_accel")
        self._diag_pub = self.contract_publisher("diagnostics")
        self._messages = EstimateMessages(self.robot_frame)
        qos = self.config.sensor_qos
        self.contract_subscription(
            "imu", lambda data: self._on_sensor(IMU, wire.IMU, imu_from_wire, data), reliability=qos, raw=True)
        self.contract_subscription(
            "lidar_odom", lambda data: self._on_sensor(ODOMETRY, wire.ODOMETRY, odometry_from_wire, data),
            reliability=qos, raw=True,
        )
        # The grace is wall time by definition (a lost sample); this timer runs only while a
        # boundary waits, so an idle team costs nothing.
        self._grace_timer = self.create_timer(
            max(self.config.sync_grace_s / 4.0, 0.005), self._on_grace_timer,
            clock=Clock(clock_type=ClockType.STEADY_TIME), autostart=False,
        )
        self.create_diagnostics_timer(1.0 / self.config.diagnostics_rate_hz, self._on_diagnostics)

    def _on_sensor(self, sensor: str, reader: StampedDoubles, convert: Any, data: bytes) -> None:
        try:
            measurement = convert(reader.read(data), self.config)
        except (MalformedMessage, InvalidMeasurement) as err:
            self.fusion.reject(sensor, str(err))
            estimates: list[Estimate] = []
        else:
            estimates = self.fusion.add(measurement, time.monotonic())
        self._publish(estimates)

    def _on_grace_timer(self) -> None:
        self._publish(self.fusion.poll(time.monotonic()))

    def _publish(self, estimates: list[Estimate]) -> None:
        for est in estimates:
            self._odom_pub.publish(self._messages.odometry_data(est))
            self._accel_pub.publish(self._messages.acceleration_data(est))
        for source, reason in self.fusion.drain_events():
            line = self._rejects.reject(source, reason)
            if line is not None:
                self.get_logger().warning(line)
        if self.fusion.waiting and self._grace_timer.is_canceled():
            self._grace_timer.reset()
        elif not self.fusion.waiting and not self._grace_timer.is_canceled():
            self._grace_timer.cancel()

    def _on_diagnostics(self) -> None:
        now_ns = self.get_clock().now().nanoseconds
        self._diag_pub.publish(diagnostic_array(
            statuses(self.fusion, now_ns), self.get_fully_qualified_name(), self.get_namespace().strip("/"), now_ns,
        ))


def main() -> None:
    main_single(EkfNode, "ekf", specs=PARAM_SPECS)


if __name__ == "__main__":
    main()

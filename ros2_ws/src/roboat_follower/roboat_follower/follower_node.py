"""The follower node: robot r<k>'s consensus law on its own estimate (no robot-to-robot topics).

Subscribes (relative, in its namespace) ``ekf/odom`` and ``ekf/accel`` (raw: the values are read
from the bytes, ``roboat_runtime.ros.wire``); when it holds both with the
same new stamp t_k it publishes ``thrusters/command`` and ``wrench`` stamped t_k: exactly one
command per estimate stamp, which the plant's lockstep waits for. A NaN, malformed or stale
estimate still gets its command: the wrench decays to zero. If estimates stop altogether, a
watchdog on the node clock keeps commanding the decay once the last one is older than
estimate_timeout_s. Baseline 'oracle' (off by default, outside the communication-free system) also
subscribes /baseline/leader_wrench and applies it.
"""

from __future__ import annotations

import time
from typing import Any

from rclpy.clock import Clock, ClockType

from roboat_model.params import load_module_params
from roboat_runtime.rejects import RejectCounter
from roboat_runtime.ros.control_messages import ControlMessages
from roboat_runtime.ros.diagnostics import diagnostic_array
from roboat_runtime.ros.node import ContractNode
from roboat_runtime.ros.runner import main_single

from roboat_follower.controller import Command, FollowerController
from roboat_follower.follower_config import PARAM_SPECS, follower_config
from roboat_follower.health import estimate_status, law_status
from roboat_follower.ros.messages import (
    Reading, accel_rate, odom_velocity, wrench_value,
)
from roboat_follower.stamp_sync import Match, StampMatcher

ESTIMATE_KEYS = ("odom", "accel")


class FollowerNode(ContractNode):
    def __init__(self, namespace: str = "r2", **kwargs: Any) -> None:
        super().__init__("follower", namespace=namespace, **kwargs)
        self.config = follower_config(self.declare_specs(PARAM_SPECS))
        self.controller = FollowerController(self.config, load_module_params(self.config.module_params_file or None))
        oracle = self.config.variant.baseline == "oracle"
        keys = ESTIMATE_KEYS + (("oracle",) if oracle else ())
        self.matcher = StampMatcher(keys, required=ESTIMATE_KEYS, grace_s=self.config.oracle_grace_s)
        self.rejects = RejectCounter()
        self.last_reject = ""
        self.last_estimate_ns: int | None = None  # newest estimate stamp commanded (valid or not)
        self.last_valid_ns: int | None = None  # newest valid estimate stamp
        self.oracle_held: tuple[int, Any] = (-(2**62), None)  # baseline oracle: newest leader wrench
        self._messages = ControlMessages(self.robot_frame)
        self._command_pub = self.contract_publisher("thrust_command")
        self._wrench_pub = self.contract_publisher("wrench")
        self._diagnostics_pub = self.contract_publisher("diagnostics")
        self.contract_subscription(
            "ekf_odom", lambda data: self._offer("odom", odom_velocity(data, self.robot_frame)), raw=True)
        self.contract_subscription(
            "ekf_accel", lambda data: self._offer("accel", accel_rate(data, self.robot_frame)), raw=True)
        if oracle:
            self.contract_subscription("oracle_wrench", lambda msg: self._offer("oracle", wrench_value(msg)))
            self.create_timer(0.05, self._expire, clock=Clock(clock_type=ClockType.STEADY_TIME))
        self.create_timer(self.config.period_s, self._watchdog)
        self.create_diagnostics_timer(1.0, self._publish_diagnostics)
        self._announce()

    # -- callbacks ------------------------------------------------------------------------------
    def _offer(self, key: str, reading: Reading) -> None:
        if reading.stamp_ns is None:
            self._reject(key, reading.reason)
            return
        if reading.value is None:
            self._reject(key, reading.reason)
        elif key == "oracle" and reading.stamp_ns > self.oracle_held[0]:
            self.oracle_held = (reading.stamp_ns, reading.value)
        for match in self.matcher.offer(key, reading.stamp_ns, reading.value, time.monotonic()):
            self._command(match)

    def _expire(self) -> None:
        """Baseline oracle: the leader's wrench for a stamp is overdue; command without it."""
        for match in self.matcher.expire(time.monotonic()):
            self._command(match)

    def _command(self, match: Match) -> None:
        if self.controller.last_stamp_ns is not None and match.stamp_ns <= self.controller.last_stamp_ns:
            # the watchdog commanded past this stamp on the node clock; the estimates are back, so
            # it stops, and the first estimate stamped after its last decay is commanded again
            self.last_estimate_ns = max(self.last_estimate_ns or match.stamp_ns, match.stamp_ns)
            self._reject("estimate", "stamp not after the last command (the watchdog already decayed it)")
            return
        nu, rate = match.values.get("odom"), match.values.get("accel")
        stale = self._now_ns() - match.stamp_ns > self.config.estimate_timeout_s * 1e9
        if stale:
            self._reject("estimate", f"stale: stamp {match.stamp_ns * 1e-9:.3f} s")
        self.last_estimate_ns = match.stamp_ns
        if nu is not None and rate is not None and not stale:
            self.last_valid_ns = match.stamp_ns
        self._publish(self.controller.command(match.stamp_ns, nu, rate, stale, self._oracle_for(match)))

    def _watchdog(self) -> None:
        """Estimates stopped: keep commanding the decay, stamped with the node clock."""
        now = self._now_ns()
        newest = self.last_estimate_ns
        if newest is None or now - newest <= self.config.estimate_timeout_s * 1e9:
            return
        if now > (self.controller.last_stamp_ns or 0):
            self._publish(self.controller.decay(now, "no estimate"))

    def _publish_diagnostics(self) -> None:
        now = self._now_ns()
        age = None if self.last_valid_ns is None else (now - self.last_valid_ns) * 1e-9
        statuses = [
            law_status(self.controller),
            estimate_status(self.controller, age, self.rejects.counts, self.matcher.counts, self.last_reject),
        ]
        self._diagnostics_pub.publish(diagnostic_array(
            statuses, self.get_fully_qualified_name(), self.get_namespace().strip("/"), now,
        ))

    # -- helpers --------------------------------------------------------------------------------
    def _oracle_for(self, match: Match) -> Any:
        """The leader's wrench of this stamp; if it was lost, the newest one if not too old."""
        if match.complete or self.config.variant.baseline != "oracle":
            return match.values.get("oracle")
        held_ns, value = self.oracle_held
        return value if match.stamp_ns - held_ns <= self.config.estimate_timeout_s * 1e9 else None

    def _publish(self, cmd: Command) -> None:
        self._command_pub.publish(self._messages.command_data(cmd.stamp_ns, cmd.thrusts_n))
        self._wrench_pub.publish(self._messages.wrench_data(cmd.stamp_ns, cmd.wrench))

    def _reject(self, source: str, reason: str) -> None:
        self.last_reject = f"{source}: {reason}"
        line = self.rejects.reject(source, reason)
        if line:
            self.get_logger().warning(line)

    def _now_ns(self) -> int:
        return self.get_clock().now().nanoseconds

    def _announce(self) -> None:
        cfg, log = self.config, self.get_logger()
        variant = cfg.variant
        if variant.baseline != "none":
            log.warning(f"baseline '{variant.baseline}': an experiment baseline outside the communication-free system")
        if not cfg.model_stable:
            log.warning(f"model_scale {variant.model_scale:g} >= N/(N-1) = {cfg.robots / (cfg.robots - 1):.4g}: "
                        "the consensus law diverges (sensitivity study?)")
        log.info(f"{variant.law} law, {variant.model} model, N = {cfg.robots}, convergence "
                 f"{self.controller.law.convergence_time_s():.1f} s (5 %, exact estimate)")


def main() -> None:
    main_single(FollowerNode, "follower", specs=PARAM_SPECS)


if __name__ == "__main__":
    main()

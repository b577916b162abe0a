"""The leader node (/r1/leader): the NMPC of roboat_leader.leader_core on ROS topics.

Subscribes its own ``ekf/odom`` (and ``reference`` when reference_source is topic). For every
estimate with a new stamp t_k it publishes exactly one ``thrusters/command`` stamped t_k (zero
thrust when it holds), its ``wrench`` and the predicted ``nmpc/path``: in lockstep the plant
waits for that command, so a period is never left without one. With reference_source file the
reference is loaded at start and published latched on ``reference`` so the run records it.
The reference in use is named by its digest (roboat_model.reference_digest) in the ``reference``
diagnostics: the run report scores the run against the recorded reference with that digest.
``/diagnostics`` at diagnostics_rate_hz (node clock). On shutdown the solve times go to
``<stats dir>/nmpc_solve_ms.json`` (roboat_runtime.run_stats; the run report reads them).
"""

from __future__ import annotations

from typing import Any

from trajectory_msgs.msg import MultiDOFJointTrajectory

from roboat_leader.leader_config import PARAM_SPECS, LeaderConfig, leader_config
from roboat_leader.leader_core import LeaderCommand, LeaderController
from roboat_leader.leader_diagnostics import leader_statuses
from roboat_leader.ros import leader_msgs as msgs
from roboat_runtime.contract import WORLD_FRAME
from roboat_model.errors import ConfigError
from roboat_model.params import load_module_params
from roboat_model.reference_digest import reference_digest
from roboat_runtime.rejects import RejectCounter
from roboat_runtime.run_stats import write_stats
from roboat_runtime.ros.control_messages import ControlMessages
from roboat_runtime.ros.diagnostics import diagnostic_array
from roboat_runtime.ros.node import ContractNode
from roboat_runtime.ros.runner import main_single
from roboat_runtime.ros.trajectory_msg import trajectory_from_msg, trajectory_to_msg
from roboat_model.trajectory_io import load_csv


class LeaderNode(ContractNode):
    def __init__(self, namespace: str = "r1", **kwargs: Any) -> None:
        super().__init__("leader", namespace=namespace, **kwargs)
        self.cfg: LeaderConfig = leader_config(self.declare_specs(PARAM_SPECS))
        self.core = LeaderController(self.cfg, load_module_params(self.cfg.module_params_file or None))
        self.rejects = RejectCounter()
        self.last: LeaderCommand | None = None
        self.solve_ms: list[float] = []
        self._reported = 0
        self._messages = ControlMessages(self.robot_frame)
        self.pub_command = self.contract_publisher("thrust_command")
        self.pub_wrench = self.contract_publisher("wrench")
        self.pub_path = self.contract_publisher("nmpc_path")
        self.pub_diagnostics = self.contract_publisher("diagnostics")
        self.pub_oracle = self.contract_publisher("oracle_wrench") if self.cfg.publishes_oracle_wrench else None
        self._file_reference = None
        self.reference_digest = ""  # of the reference in use ("" before one)
        if self.cfg.reference_source == "file":
            self._file_reference = load_csv(self.cfg.reference_file)
            self.pub_reference = self.contract_publisher("reference")
            if self.cfg.reference_start_s >= 0.0:
                self._start_file_reference(self.cfg.reference_start_s)
        else:
            self.contract_subscription("reference", self.on_reference)
        self.contract_subscription("ekf_odom", self.on_estimate, raw=True)
        self.create_diagnostics_timer(1.0 / self.cfg.diagnostics_rate_hz, self.publish_diagnostics)
        self.get_logger().info(
            f"leader: N = {self.cfg.robots}, {self.core.team.kind} team model, solver {self.cfg.solver}, "
            f"H = {self.cfg.horizon_steps} x {self.cfg.period_s:g} s, reference from {self.cfg.reference_source}"
        )

    def _start_file_reference(self, start_s: float) -> None:
        self.core.set_reference(self._file_reference, start_s)
        self.reference_digest = reference_digest(self._file_reference, start_s)
        self.pub_reference.publish(trajectory_to_msg(self._file_reference, start_s, dt=None))
        self._file_reference = None

    def on_estimate(self, data: bytes) -> None:
        stamp, eta, nu, problem = msgs.odometry_planar(data)
        if problem:
            self._reject("ekf/odom", problem)  # the core still holds and commands this period
        if stamp is None:
            return  # not an Odometry: no period to command
        if self._file_reference is not None:  # reference_start_s < 0: it starts now
            self._start_file_reference(stamp * 1e-9)
        cmd = self.core.step(stamp, eta, nu, self.get_clock().now().nanoseconds * 1e-9)
        if cmd is None:
            self._reject("ekf/odom", f"stamp {stamp} ns is not newer than the last commanded period")
            return
        self.last = cmd
        if cmd.nmpc is not None:
            self.solve_ms.append(cmd.nmpc.solve_ms)
        self._publish(cmd)

    def _publish(self, cmd: LeaderCommand) -> None:
        self.pub_command.publish(self._messages.command_data(cmd.stamp_ns, cmd.thrusts_n))
        wrench = self._messages.wrench_data(cmd.stamp_ns, cmd.wrench)
        self.pub_wrench.publish(wrench)
        if self.pub_oracle is not None:
            self.pub_oracle.publish(wrench)
        if (self.core.stats.commands - 1) % self.cfg.path_every_n == 0:  # the first period, then every n-th
            self.pub_path.publish(msgs.predicted_path(cmd, self.cfg.period_ns))

    def on_reference(self, msg: MultiDOFJointTrajectory) -> None:
        try:
            if msg.header.frame_id not in (WORLD_FRAME, ""):
                raise ConfigError("reference", f"frame_id {msg.header.frame_id!r} is not {WORLD_FRAME!r}")
            traj, start_s = trajectory_from_msg(msg)
        except ConfigError as err:
            self._reject("reference", str(err))
            return
        self.core.set_reference(traj, start_s)
        self.reference_digest = reference_digest(traj, start_s)
        self.get_logger().info(f"leader: new reference, {traj.duration_s:.1f} s from t = {start_s:.3f} s "
                               f"(digest {self.reference_digest})")

    def publish_diagnostics(self) -> None:
        recent, self._reported = self.solve_ms[self._reported:], len(self.solve_ms)
        statuses = leader_statuses(self.core, self.last, recent, dict(self.rejects.counts), self.cfg.reference_source,
                                   self.reference_digest)
        self.pub_diagnostics.publish(diagnostic_array(
            statuses, self.get_fully_qualified_name(), self.get_namespace().strip("/"),
            self.get_clock().now().nanoseconds,
        ))

    def _reject(self, source: str, reason: str) -> None:
        line = self.rejects.reject(source, reason)
        if line:
            self.get_logger().warning(line)

    def on_shutdown(self) -> None:
        write_stats("nmpc_solve_ms", [round(v, 4) for v in self.solve_ms])  # only with a stats dir


def main() -> None:
    main_single(LeaderNode, "leader", specs=PARAM_SPECS)


if __name__ == "__main__":
    main()

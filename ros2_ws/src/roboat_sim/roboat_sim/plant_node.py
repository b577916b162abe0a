"""The plant node (/sim/plant): serves every robot's hardware topics from roboat_sim.plant_core.

Publishes each robot's ``imu`` and ``lidar/odom``, the ground truth (``/sim/...``), ``/clock`` in
lockstep mode and ``/diagnostics``; subscribes each robot's ``thrusters/command``; serves
``/sim/start``. The clock protocol is docs/interfaces.md, "The clock and the control cycle".
The plant's time is its own: in lockstep it steps on its core's time and wall-clock timers and reads
no ``/clock`` (rclpy's time source under use_sim_time subscribes it, unused), so a foreign
``/clock`` cannot move it.

Commands (docs/security.md): given the run's key (roboat_runtime.command_auth, from the
environment) the plant accepts only commands whose tag verifies, before they can take a robot's
slot; without one (a plant started by hand) it accepts every well-formed command and says so once.
Then the stamp rules of roboat_sim.command_buffer; every rejection is counted with its reason.

When to step, to what time and with which commands is roboat_sim.stepping's decision; the node
asks it from its callbacks and runs what it returns.
Lockstep: the node asks on every valid command and on its 20 ms wall-clock tick (which also
measures the wall-clock wait for the lockstep timeout), so the executor keeps spinning. Stamps are
simulated time from 0. When no robot is live any more, the plant steps on that tick.
Realtime: a wall-clock timer steps the core up to the node clock's now with the latest commands,
skipping (and reporting as realtime_skipped_s) what an overloaded machine fell behind.

Starting: /sim/start refuses (success false, the message lists what is missing) until every
robot's imu and lidar/odom have a matched subscriber and its thrusters/command a matched
publisher, so no t0 sample is lost; the orchestrator sets autostart false and retries the call.
With autostart true a lockstep plant starts by itself under the same condition (a team started by
hand); a realtime plant autostarts at once, as a real boat's driver would.
"""

from __future__ import annotations

import time
from functools import partial
from typing import Any

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.clock import Clock, ClockType
from rclpy.parameter import Parameter
from std_srvs.srv import Trigger

from roboat_model.errors import ConfigError
from roboat_model.layout import robot_namespace
from roboat_runtime import command_auth
from roboat_runtime.rejects import RejectCounter
from roboat_runtime.ros.diagnostics import diagnostic_array
from roboat_runtime.ros.fault_events import fault_status
from roboat_runtime.ros.node import ContractNode
from roboat_runtime.ros.runner import main_single

from roboat_sim import plant_diagnostics as diag
from roboat_sim.command_buffer import CommandBuffer
from roboat_sim.plant_config import PARAM_SPECS, PlantConfig, plant_config
from roboat_sim.plant_core import PeriodOutput, PlantCore
from roboat_sim.ros import plant_msgs as msgs
from roboat_sim.sensor_models import ImuSample
from roboat_sim.stepping import Step, SteppingPolicy
from roboat_sim.ros.command_reader import read_command, verify_command
from roboat_sim.thrust_command import BadCommand
from roboat_sim.truth_model import describe_truth

START_SERVICE = "/sim/start"


class PlantNode(ContractNode):
    def __init__(self, namespace: str = "sim", **kwargs: Any) -> None:
        super().__init__("plant", namespace=namespace, **kwargs)
        self.cfg: PlantConfig = plant_config(self._declare_parameters())
        if self.cfg.mode == "realtime" and self.get_parameter("use_sim_time").value:
            raise ConfigError("plant.use_sim_time", "a realtime plant stamps with the wall clock: set it false")
        try:
            self._command_key = command_auth.key_from_env()
        except ValueError as err:
            raise ConfigError("plant.command_key", str(err)) from None
        if self._command_key is None:
            self.get_logger().warning(
                f"plant: no {command_auth.COMMAND_KEY_ENV}: commands are not authenticated (any publisher "
                "on a command topic is obeyed); the orchestrator sets it")
        self.core = PlantCore(self.cfg)
        self.commands = CommandBuffer(self.cfg.robots, self.cfg.command_timeout_ns, self.cfg.control_period_ns)
        self.stepping = SteppingPolicy(self.commands, self.cfg.control_period_ns, self.cfg.lockstep_timeout_s)
        self._reject_log = RejectCounter()  # the log lines, at most one per robot per second
        self.saturated = [0] * self.cfg.robots
        self.stats = diag.ClockStats(self.cfg.mode, current_mps=self.cfg.current_mps,
                                     environment=self.cfg.environment.name)
        self._sensor_msgs = msgs.SensorMessages(self.cfg.robots, self.cfg.noise)
        self._thrust_names = msgs.applied_thrust_names(self.cfg.robots)
        self._make_interfaces()
        self._wall = Clock(clock_type=ClockType.STEADY_TIME)  # timers independent of use_sim_time
        self._step_s: list[float] = []
        self._waiting_since = 0.0
        self._last_report = (time.monotonic(), 0.0)
        self.create_timer(1.0, self._publish_diagnostics, clock=self._wall)
        self._tick = self.create_timer(
            0.02 if self.cfg.mode == "lockstep" else self.cfg.control_period_s, self._on_tick, clock=self._wall
        )
        self.get_logger().info(
            f"plant: {self.cfg.layout.name} ({self.cfg.robots} robots), {self.cfg.structure_model} model, "
            f"{self.cfg.mode}, T = {self.cfg.control_period_s:g} s, seed {self.cfg.seed}; {describe_truth(self.cfg)}"
        )

    def _declare_parameters(self) -> dict[str, Any]:
        # Workaround: roboat_runtime.ros.params declares an empty-list default as a type together with
        # a dynamic_typing descriptor, which rclpy refuses; declare those as typed arrays here.
        empty = [s for s in PARAM_SPECS if s.kind is list and not s.default]
        values = self.declare_specs([s for s in PARAM_SPECS if s not in empty])
        for spec in empty:
            kind = Parameter.Type.DOUBLE_ARRAY if spec.item is float else Parameter.Type.STRING_ARRAY
            param = self.declare_parameter(spec.name, kind,
                                           ParameterDescriptor(description=spec.describe(), read_only=True))
            values[spec.name] = list(param.value or [])
        return values

    def _make_interfaces(self) -> None:
        robots = range(1, self.cfg.robots + 1)
        self._imu_pubs = [self.contract_publisher("imu", robot_index=k) for k in robots]
        self._odom_pubs = [self.contract_publisher("lidar_odom", robot_index=k) for k in robots]
        self._truth_pubs = {key: self.contract_publisher(key) for key in
                            ("truth_structure", "truth_structure_accel", "truth_modules", "truth_thrust")}
        # what the environment applied, every period (zeros, and the constant current, with environment none)
        self._env_pubs = {key: self.contract_publisher(key) for key in ("env_wrench", "env_current", "env_wind")}
        self._clock_pub = self.contract_publisher("clock") if self.cfg.mode == "lockstep" else None
        self._diag_pub = self.contract_publisher("diagnostics")
        self._fault_pub = self.contract_publisher("faults") if self.core.faults.any else None  # run --fault
        self._command_subs = [
            self.contract_subscription("thrust_command", partial(self._on_command, k - 1), robot_index=k, raw=True)
            for k in robots
        ]
        self.create_service(Trigger, START_SERVICE, self._on_start_service)

    # -- start ------------------------------------------------------------------------------------
    def _on_start_service(self, _request: Trigger.Request, response: Trigger.Response) -> Trigger.Response:
        unmatched = [] if self.core.started else self._unmatched()
        if self.core.started:
            response.success, response.message = False, "already started"
        elif unmatched:
            response.success, response.message = False, "not started, waiting for " + ", ".join(unmatched)
        else:
            self.start()
            response.success, response.message = True, "started"
        return response

    def start(self) -> None:
        t0 = 0 if self.cfg.mode == "lockstep" else self.get_clock().now().nanoseconds
        self.commands.start(t0)
        self._publish(self.core.start(t0))
        if self.cfg.mode == "realtime":
            self.commands.stepped(t0)  # the first samples: the first commands answer them
            # ticks at t0 + k T: a sample due at a tick (every LiDAR sample, every fifth IMU one)
            # goes out with that tick's step, as a sensor's would at once, not a period later
            self._tick.reset()
        self.stats.started = True
        self._waiting_since = time.monotonic()
        self.get_logger().info(f"plant: started ({self.cfg.mode})")

    def _unmatched(self, limit: int = 4) -> list[str]:
        """Robot topics without a matched peer yet (the first ``limit``): a start now would lose samples."""
        need = self.cfg.start_min_subscribers
        counts = [(p.topic_name, p.get_subscription_count()) for p in self._imu_pubs + self._odom_pubs]
        gaps = [f"{name} ({n}/{need} subscribers)" for name, n in counts if n < need]
        gaps += [f"{s.topic_name} (no publisher)" for s in self._command_subs if s.get_publisher_count() == 0]
        return gaps[:limit] + ([f"{len(gaps) - limit} more"] if len(gaps) > limit else [])

    # -- commands ---------------------------------------------------------------------------------
    def _on_command(self, robot: int, data: bytes) -> None:
        if self.core.finished:
            # the run is over: the commands for the period after the last one arrive at a time
            # that depends on the machine, and counting them would make two runs' counts differ
            return
        ns = robot_namespace(robot + 1)
        try:
            t, frame, thrusts = read_command(data)
        except BadCommand as err:
            self._rejected(robot, "malformed", str(err))
            return
        if self._command_key is not None:
            try:
                verify_command(self._command_key, ns, t, frame, thrusts)
            except command_auth.UnauthenticatedCommand as err:
                self._rejected(robot, "unauthenticated", f"{err} (not the robot's controller)")
                return
        if self.cfg.mode == "realtime":
            now = self.get_clock().now().nanoseconds
            reason = self.commands.offer_latest(robot, now, thrusts, t)
            if reason is not None:
                self._log(robot, f"{reason} command stamped {t * 1e-9:.3f} s (plant at {now * 1e-9:.3f} s)")
            return
        reason = self.commands.offer_stamped(robot, t, thrusts)
        if reason is not None:
            self._log(robot, f"{reason} command stamped {t * 1e-9:.3f} s "
                             f"(plant waits for {self.commands.due_ns * 1e-9:.3f} s)")
        elif self._can_step():
            self._run(self.stepping.after_command(self.core.t_ns))

    def _rejected(self, robot: int, reason: str, why: str) -> None:
        self.commands.reject(robot, reason)
        self._log(robot, f"{reason}: {why}")

    def _log(self, robot: int, text: str) -> None:
        line = self._reject_log.reject(robot_namespace(robot + 1), text)
        if line:
            self.get_logger().warning(line)

    # -- stepping ---------------------------------------------------------------------------------
    def _can_step(self) -> bool:
        return self.core.started and not self.core.finished

    def _on_tick(self) -> None:
        if not self.core.started:
            if self.cfg.autostart and (self.cfg.mode == "realtime" or not self._unmatched()):
                self.start()
        elif not self._can_step():
            return
        elif self.cfg.mode == "realtime":
            self._run(self.stepping.realtime_tick(self.core.t_ns, self.get_clock().now().nanoseconds))
        else:
            self._run(self.stepping.lockstep_tick(self.core.t_ns, time.monotonic() - self._waiting_since))

    def _run(self, step: Step | None) -> None:
        if step is None:
            return
        if step.timed_out:
            names = ", ".join(robot_namespace(i + 1) for i in step.missing)
            self.get_logger().warning(
                f"lockstep timeout at t = {self.core.sim_time_s:.3f} s: no command from {names}; holding their "
                f"last valid command ({self.stepping.lockstep_timeouts} timeouts so far)"
            )
        if step.skip_to_ns is not None:
            self.core.skip_to(step.skip_to_ns)
        self._publish(self._timed_step(step.t_end_ns, step.commands))
        self._waiting_since = time.monotonic()
        if self.core.finished:
            self._on_finished()

    def _timed_step(self, t_end_ns: int, commands) -> PeriodOutput:
        started = time.perf_counter()
        out = self.core.step(t_end_ns, commands)
        self._step_s.append(time.perf_counter() - started)
        for i in out.applied.saturated.nonzero()[0]:
            self.saturated[i] += 1
        return out

    def _on_finished(self) -> None:
        self.get_logger().info(f"plant: finished at t = {self.core.sim_time_s:.3f} s ({self.core.periods} periods)")
        self._publish_diagnostics()

    # -- output -----------------------------------------------------------------------------------
    def _publish(self, out: PeriodOutput) -> None:
        # robot by robot, the leader first: its estimate and NMPC solve are the longest chain of a
        # lockstep period, and each robot can start once its own samples are out
        faults = self.core.faults
        for i, (imu_pub, odom_pub) in enumerate(zip(self._imu_pubs, self._odom_pubs)):
            for sample in out.samples:
                imu = isinstance(sample, ImuSample)
                if faults.dropouts and faults.drops(i, "imu" if imu else "odom", sample.t_ns, self.core.start_ns):
                    continue  # an injected dropout (run --fault dropout:...)
                if imu:
                    imu_pub.publish(self._sensor_msgs.imu_data(i, sample))
                else:
                    odom_pub.publish(self._sensor_msgs.odom_data(i, sample))
        if self._fault_pub is not None:
            for e in faults.events(self.core.sim_time_s):
                self._fault_pub.publish(fault_status(e.spec, e.kind, e.robot, e.what, e.t_s))
        truth = out.truth
        self._truth_pubs["truth_structure"].publish(msgs.structure_odom(truth))
        self._truth_pubs["truth_structure_accel"].publish(msgs.structure_accel(truth))
        self._truth_pubs["truth_modules"].publish(msgs.module_poses(truth))
        if out.applied is not None:
            self._truth_pubs["truth_thrust"].publish(msgs.applied_thrust(out.applied, self._thrust_names))
            self._publish_environment(out)
        if self._clock_pub is not None:
            self._clock_pub.publish(msgs.clock(truth.t_ns))

    def _publish_environment(self, out: PeriodOutput) -> None:
        env, t_ns = out.environment, out.applied.t_ns
        if env is None:
            wrench, current, wind = (0.0, 0.0, 0.0), self.cfg.current_mps, (0.0, 0.0)
        else:
            wrench, current, wind = env.mean_wrench(), env.current_mps, env.wind_mps
            self.stats.current_mps = (float(current[0]), float(current[1]))
        self._env_pubs["env_wrench"].publish(msgs.environment_wrench(t_ns, wrench))
        self._env_pubs["env_current"].publish(msgs.map_vector(t_ns, current))
        self._env_pubs["env_wind"].publish(msgs.map_vector(t_ns, wind))

    def _now_ns(self) -> int:
        if self.cfg.mode == "lockstep":
            return self.core.t_ns or 0
        return self.get_clock().now().nanoseconds

    def _publish_diagnostics(self) -> None:
        wall, sim = time.monotonic(), self.core.sim_time_s
        last_wall, last_sim = self._last_report
        s = self.stats
        s.finished, s.sim_time_s, s.periods = self.core.finished, sim, self.core.periods
        s.lockstep_timeouts, s.realtime_skipped_s = self.stepping.lockstep_timeouts, self.stepping.realtime_skipped_s
        s.commands_received, s.late_commands = self.commands.commands_received, self.commands.late_commands
        s.missed_periods = self.stepping.missed_periods
        s.rejected_by_reason = self.commands.rejected_by_reason()
        s.commands_authenticated = self._command_key is not None
        s.clock_backward_ignored = self.clock_guard.backward_steps if self.clock_guard is not None else 0
        s.realtime_factor = (sim - last_sim) / max(wall - last_wall, 1e-9)
        s.step_ms_mean = 1e3 * sum(self._step_s) / len(self._step_s) if self._step_s else 0.0
        now = self._now_ns()
        statuses = [diag.clock_status(s), *diag.robot_statuses(self.commands, self.saturated, now)]
        s.lockstep_timeouts_reported = s.lockstep_timeouts
        self._last_report, self._step_s = (wall, sim), []
        self._diag_pub.publish(diagnostic_array(statuses, self.get_fully_qualified_name(), "sim", now))


def main() -> None:
    main_single(PlantNode, "plant", specs=PARAM_SPECS)


if __name__ == "__main__":
    main()

"""The orchestrator's side of ``run --fault``: kills (and ``--respawn``), the rogue publishers, and
the record of both on ``/roboat/faults``.

The orchestrator calls :meth:`FaultDriver.start` once the team's processes are spawned (the rogue
processes start then, so they are discovered long before their window), :meth:`tick` with each
simulated time it sees while the run goes on, and :meth:`stop` first thing when it stops the team.

A killed robot's process is an expected death: it leaves the team's process list (so neither the
run's check of its children nor its exit codes count it as a failure) and its kill is recorded
with the simulated time it took effect and how the process ended. With ``--respawn`` the same
process (same nodes, same parameter files) is started again as ``r<k>-respawn`` and joins the
team: its EKF initialises from the sensors as at a start, its controller commands the current
period, and the plant's watchdog takes it back on its first valid command.
"""

from __future__ import annotations

import os
import signal
from pathlib import Path
from typing import IO, Any, Callable

from roboat_bringup.faults import FaultPlan, Kill, Rogue
from roboat_bringup.process import ManagedProcess, describe_exit, python_argv
from roboat_model.layout import robot_namespace
from roboat_runtime import contract
from roboat_runtime.command_auth import COMMAND_KEY_ENV

KILL_WAIT_S = 5.0  # a SIGKILLed process is gone at once; this bounds a zombie's reaping
ROGUE_MODULE = "roboat_testbed.rogue_node"


def respawn_argv(argv: list[str], name: str) -> list[str]:
    """The host's command line with its ``--name`` (logs, stats files) replaced by ``name``."""
    out = list(argv)
    i = out.index("--name")
    out[i + 1] = name
    return out


def rogue_argv(rogue: Rogue) -> list[str]:
    return python_argv(ROGUE_MODULE, "--robot", str(rogue.robot), "--from-s", f"{rogue.t0_s:g}",
                       "--to-s", f"{rogue.t1_s:g}", "--spec", rogue.spec)


class FaultDriver:
    def __init__(self, plan: FaultPlan, run_dir: Path) -> None:
        self.plan = plan
        self.run_dir = Path(run_dir)
        self.pending: list[Kill] = sorted(plan.kills, key=lambda k: k.t_s)
        self.outcomes: list[dict[str, Any]] = []  # what happened, for run_stats.json
        self.rogues: list[ManagedProcess] = []
        self._publisher: Any = None
        self._env: dict[str, str] = {}
        self._echo: Any = None
        self._preexec: Callable[[], None] | None = None

    @property
    def active(self) -> bool:
        return bool(self.plan.faults)

    def child_env(self) -> dict[str, str]:
        return self.plan.command_env()

    def start(self, node: Any, env: dict[str, str], echo: IO[str] | Any = None,
              preexec: Callable[[], None] | None = None) -> None:
        """Before the graph is awaited: the record's publisher (the recorder waits for one) and
        the rogue processes."""
        if not self.active:
            return
        from diagnostic_msgs.msg import DiagnosticStatus  # rclpy only once the team starts

        from roboat_runtime.ros.qos import qos_profile

        self._publisher = node.create_publisher(DiagnosticStatus, contract.topic_name("faults"),
                                                qos_profile(contract.topic("faults").qos))
        self._env, self._echo, self._preexec = env, echo, preexec
        foreign_env = {k: v for k, v in env.items() if k != COMMAND_KEY_ENV}  # a rogue has no key
        for rogue in self.plan.rogues:
            name = f"rogue-{robot_namespace(rogue.robot)}"
            self.rogues.append(ManagedProcess(name, rogue_argv(rogue), foreign_env, self.run_dir / "logs" / f"{name}.log",
                                              echo=echo, preexec=preexec))

    def _record(self, spec: str, kind: str, robot: int, what: str, t_s: float | None, **values: Any) -> None:
        from roboat_runtime.ros.fault_events import fault_status

        self.outcomes.append({"spec": spec, "kind": kind, "robot": robot, "sim_time_s": t_s, "what": what, **values})
        if self._publisher is not None:
            self._publisher.publish(fault_status(spec, kind, robot, what, t_s, **values))

    def tick(self, sim_t: float | None, processes: list[ManagedProcess], now: Callable[[], float | None]) -> None:
        """Kill what is due at ``sim_t`` (removed from ``processes``; with --respawn its successor
        is appended). ``now()`` reads simulated time again, for when the kill took effect."""
        while self.pending and sim_t is not None and sim_t >= self.pending[0].t_s - 1e-9:
            self._kill(self.pending.pop(0), processes, now)

    def _kill(self, kill: Kill, processes: list[ManagedProcess], now: Callable[[], float | None]) -> None:
        name = robot_namespace(kill.robot)
        process = next((p for p in processes if p.name == name), None)
        if process is None or not process.running:
            self._record(kill.spec, "kill", kill.robot, f"{name}'s process was not running", now())
            return
        processes.remove(process)
        try:
            os.killpg(process.pid, signal.SIGKILL)
        except (ProcessLookupError, PermissionError):
            pass
        code = process.wait(KILL_WAIT_S)
        t_s = now()
        process.stop()  # reaps the group, closes its log
        self._record(kill.spec, "kill", kill.robot, f"{name} ({', '.join(n.split('@')[0] for n in _nodes(process))}) "
                     f"{describe_exit(code)}", t_s, exit=code, pid=process.pid)
        if self.plan.respawn:
            successor = ManagedProcess(f"{name}-respawn", respawn_argv(process.argv, f"{name}-respawn"), self._env,
                                       self.run_dir / "logs" / f"{name}-respawn.log", echo=self._echo,
                                       preexec=self._preexec)
            processes.append(successor)
            self._record(kill.spec, "respawn", kill.robot, f"{name}'s nodes started again as {successor.name}",
                         now(), pid=successor.pid)

    def stop(self) -> list[str]:
        """Stop the rogue processes; a line for each that did not end cleanly."""
        problems = []
        for rogue in self.rogues:
            code = rogue.stop()
            if code not in (0, -signal.SIGINT):
                problems.append(f"[{rogue.name}] {describe_exit(code)}; see {rogue.log_path}")
        self.rogues = []
        return problems


def _nodes(process: ManagedProcess) -> list[str]:
    """The node specs (``type@namespace=file``) on a host process's command line."""
    argv = process.argv
    return [argv[i + 1].split("=")[0] for i, a in enumerate(argv[:-1]) if a == "--node"]

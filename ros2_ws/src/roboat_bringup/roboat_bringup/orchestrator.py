"""The orchestrator (the replacement for ``ros2 launch``): plan a run, spawn the team, wait for
the graph, start the plant, follow the run, stop everyone, finalise the bag, report.

    team = Team(RunOptions(scenario="parallel3", seed=1))
    team.start(); team.wait_ready(); team.start_plant(); team.wait_done()
    summary = team.finish()          # stops the team (safe twice), drop check, report

``run(options)`` is what ``./scripts/roboat run`` calls: the same, with signals handled (Ctrl-C or
SIGTERM stop the team cleanly and still finalise the bag) and an exit code.

A team over several hosts (``--only``, ``--peers``: roboat_bringup.hosts) runs one orchestrator per
host, each with its own processes, run directory and stop: every host waits for the whole graph;
the plant's host starts the run, the others follow its clock; at the end STOP_ORDER holds across
hosts (a host stops its robots once the plant has left the graph, its recorder once everyone else
has), so the robots answer the plant's last samples and the recorder keeps everyone's last
messages, as on one host.
"""

from __future__ import annotations

import ctypes
import os
import signal
import sys
import threading
import time
from dataclasses import dataclass, field
from datetime import datetime
from pathlib import Path
from typing import IO, Any, Callable

import yaml

from roboat_bringup.bag.repair import is_complete, repair_bag
from roboat_bringup.echo import NodeEcho
from roboat_bringup.fault_driver import FaultDriver
from roboat_bringup.hosts import HostPlan, Network, describe, left_early, plan_hosts, remote_nodes
from roboat_bringup.faults import plan_faults
from roboat_bringup.manifest import write_manifest
from roboat_bringup.process import (EARLY_STOP_TIMEOUTS_S, STOP_TIMEOUTS_S, ManagedProcess, describe_exit,
                                    describe_stop, python_argv, stop_all, teardown_grace_s)
from roboat_bringup.preflight import DiskReserve, check_domain_id, check_out_dir, create_out_dir, low_space_reason
from roboat_bringup.progress import Progress, gap_text
from roboat_bringup.resources import RssSampler, process_started_monotonic
from roboat_bringup.scene_markers import scene_of, write_scene
from roboat_bringup.shm_segments import remove_leftovers
from roboat_bringup.team_plan import RunOptions, TeamPlan, build_team_plan
from roboat_bringup.team import (graph_expectations, node_group, node_names, own_topics, process_group,
                                 process_specs, unmatched_publishers)
from roboat_bringup.watchdog import TrackingWatchdog
from roboat_runtime import command_auth
from roboat_runtime.domain import DomainLease, lease_domain
from roboat_model.errors import ConfigError
from roboat_bringup.dds_profile import FASTDDS_PROFILES_ENV, PROFILE_FILE, profile_xml
from roboat_runtime.run_stats import STATS_DIR_ENV, cleanup_exit_code, write_json_atomic
from roboat_model.trajectory_io import save_csv

REPO_ROOT = Path(__file__).resolve().parents[4]
# the order in which a team stops: producers first, the recorder last so it keeps everything
STOP_ORDER = ("plant", "robots", "recorder")
# the recorder drains what is still queued before it closes the bag: it gets longer
RECORDER_STOP_TIMEOUTS_S = (15.0, 5.0)
DRIVER_STOP_TIMEOUT_S = 2.0  # --plant none: how long the drivers' /sim/stop may take
# several hosts: how long a host waits for the other hosts' nodes of the groups STOP_ORDER stops
# before its own to leave the graph (their stop: SIGINT's allowance for the exit flush, a margin)
REMOTE_STOP_WAIT_S = STOP_TIMEOUTS_S[0] + 10.0
# several hosts: how long a host without the plant waits for the plant's host to start the run
REMOTE_START_WAIT_S = 60.0
# several hosts: how often a running host looks for the other hosts' nodes in the graph, and how
# near the end their leaving is their normal stop (each host ends when its monitor sees the end)
REMOTE_CHECK_S = 1.0
REMOTE_END_GRACE_S = 2.0


def dds_profile_env(robots: int, env: dict[str, str], run_dir: Path, network: Network | None = None) -> dict[str, str]:
    """The Fast DDS profile for a team's processes (``roboat_bringup.dds_profile``), written into
    the run directory, unless the user set their own profile file."""
    if FASTDDS_PROFILES_ENV in env:
        return {}
    path = Path(run_dir) / PROFILE_FILE
    path.write_text(profile_xml(robots, network))
    return {FASTDDS_PROFILES_ENV: str(path)}


# every DDS packet of a run stays on this machine: the children's and the orchestrator's own
LOCAL_DDS_ENV = {"ROS_AUTOMATIC_DISCOVERY_RANGE": "LOCALHOST", "ROS_STATIC_PEERS": ""}
# several hosts: the generated profile's static peers decide, rmw_fastrtps leaves them as they are
HOSTS_DDS_ENV = {"ROS_AUTOMATIC_DISCOVERY_RANGE": "SYSTEM_DEFAULT", "ROS_STATIC_PEERS": ""}


def discovery_env(network: Network | None) -> dict[str, str]:
    return LOCAL_DDS_ENV if network is None else HOSTS_DDS_ENV


def run_command_key(with_plant: bool, env: dict[str, str] | None = None) -> bytes:
    """The run's command key (docs/security.md): a new one for every simulated run; with --plant
    none the one in ``ROBOAT_COMMAND_KEY`` if set, so drivers started beside the run can verify
    the tags (docs/drivers.md), else a new one. A malformed key is refused (ConfigError)."""
    if not with_plant:
        try:
            key = command_auth.key_from_env(os.environ if env is None else env)
        except ValueError as err:
            raise ConfigError("command_key", str(err)) from None
        if key is not None:
            return key
    return command_auth.new_key()


class TeamError(RuntimeError):
    """The team could not start or a process failed; ``str()`` says which and why."""


@dataclass
class Summary:
    run_dir: Path
    exit_codes: dict[str, int]
    failures: list[str]
    interrupted: bool
    metrics: dict[str, Any] = field(default_factory=dict)
    warnings: list[str] = field(default_factory=list)  # noticed, the run still counts

    @property
    def ok(self) -> bool:
        return not self.failures


DISK_CHECK_S = 1.0  # how often a running team checks the free space of its run directory
GRAPH_PHASE = "the graph: topics with their publishers and subscribers"


def exit_problem(process: ManagedProcess, code: int, cleanup_code: int | None,
                 ran: bool = True) -> tuple[str, str] | None:
    """None for exit 0; else ("failure" | "warning", the line to print). A process that our stop
    signals ended (SIGTERM or SIGKILL) after its clean-up was done with exit 0 (``cleanup_code``,
    the runner's marker) was in DDS teardown: its exit flush and message counts are in, so the
    run's data is complete: a warning. The run's exit code reflects lost data, not a slow
    teardown. Nor is a process our stop killed before the run ran (``ran``: the plant had not
    stepped yet), e.g. the leader still building its NMPC: there was no data to lose."""
    if code == 0:
        return None
    message = f"[{process.name}] {describe_stop(process, code)}"
    ended_by_our_stop = process.stopped_by_us and code in (-signal.SIGTERM, -signal.SIGKILL)
    if ended_by_our_stop and cleanup_code == 0:
        return "warning", (f"{message} (in DDS teardown: its clean-up, exit flush and message counts were done, so "
                           "the run's data is complete)")
    if ended_by_our_stop and not ran:
        return "warning", f"{message} (stopped before the run started: no data of the run was lost)"
    return "failure", message


def _die_with_parent() -> None:
    """In the child, before exec: get SIGTERM if the orchestrator dies (even by SIGKILL), so a
    crash never leaves orphans."""
    libc = ctypes.CDLL("libc.so.6", use_errno=True)
    libc.prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG


def default_run_dir(options: RunOptions) -> Path:
    stamp = datetime.now().strftime("%Y%m%d-%H%M%S")
    return REPO_ROOT / "runs" / f"{stamp}-{options.scenario}-s{options.seed}"


class Team:
    def __init__(self, options: RunOptions, run_dir: Path | None = None, echo: IO[str] | None = sys.stdout,
                 argv: list[str] | None = None, status: IO[str] | None = None,
                 started: float | None = None) -> None:
        # the start of the command (time.monotonic()), from which ready_s counts; default: now
        self.command_started = time.monotonic() if started is None else started
        self.options = options
        self.run_dir = Path(run_dir or options.out or default_run_dir(options)).resolve()
        # the nodes' output, prefixed [process]; identical start-up lines of a node type folded
        self.echo = NodeEcho(echo) if echo is not None else None
        self.plan: TeamPlan = build_team_plan(options, self.run_dir)  # ConfigError before anything starts
        # this host's share of a team over several hosts (the whole team without --only)
        self.hosts: HostPlan = plan_hosts(options.only, options.peers, options.key_file, self.plan.layout.robots,
                                          options.domain_id, options.record, options.faults)
        # the orchestrator's own progress lines on ``status``: the phases, then the running line
        self.progress = Progress(self.plan.duration_s, stream=status) if status is not None else None
        self.node_names: list[str] = []  # every node of the team, by its full name (the start-up's count)
        self.local_node_names: list[str] = []  # those this host runs (all of them without --only)
        self.argv = argv or []
        self.faults = FaultDriver(plan_faults(options.faults, options.respawn, self.plan.layout.robots,  # --fault
                                              self.plan.duration_s, self.plan.robot_groups, self.plan.with_plant,
                                              self.plan.lockstep),
                                  self.run_dir)
        self.processes: list[ManagedProcess] = []
        # the run's command key (docs/security.md): in the children's environment only, never on disk
        self._command_key = (self.hosts.key or run_command_key(self.plan.with_plant)).hex()
        self.lease: DomainLease | None = None
        self.monitor: Any = None
        self.sim_s_seen: float | None = None  # the monitor's last /clock, kept when it closes
        self.rss = RssSampler(lambda: [p.pid for p in self.processes if p.running])
        self.started_wall: float | None = None
        self.ready_wall: float | None = None  # every node ready: the graph, the recorder, the DDS matches
        self.plant_started_wall: float | None = None
        self.ended_wall: float | None = None
        self.failures: list[str] = []
        self.warnings: list[str] = []
        self.interrupted = False
        self.abort_reason: str | None = None  # why the run ended early (the first reason), else None
        self.owns_run_dir = False  # start() created the run directory: finish() may write into it
        self.reserve: DiskReserve | None = None
        self._stop = threading.Event()
        self.stop_requested: str | None = None  # what interrupted the run (e.g. "SIGTERM")
        self.stop_s_by_group: dict[str, float] = {}  # how long each group of STOP_ORDER took to stop
        self.shm_removed = [0, 0]  # leftover Fast DDS shared-memory segments and ports removed, bytes
        self._finished: Summary | None = None

    # -- start ------------------------------------------------------------------------------
    @property
    def domain_id(self) -> int:
        assert self.lease is not None
        return self.lease.domain_id

    def _write_files(self) -> list[dict[str, Any]]:
        for sub in ("params", "logs", "stats"):
            (self.run_dir / sub).mkdir(parents=True, exist_ok=True)
        save_csv(self.plan.scenario.trajectory(), self.run_dir / "reference.csv")
        write_scene(scene_of(self.plan), self.run_dir / "scene.json")  # the recorder's /roboat/scene
        for kind, values in self.plan.params.items():
            (self.run_dir / "params" / f"{kind}.yaml").write_text(
                yaml.safe_dump({"/**": {"ros__parameters": values}}, sort_keys=False)
            )
        return [{"name": s.name, "nodes": list(s.nodes), "executor": s.executor,
                 "parameter_services": s.parameter_services}
                for s in process_specs(self.plan, self.run_dir / "params", self.hosts.parts)]

    def _child_env(self) -> dict[str, str]:
        env = dict(os.environ)
        env.update(discovery_env(self.hosts.network))
        env.update({
            "ROS_DOMAIN_ID": str(self.domain_id),
            "RMW_IMPLEMENTATION": env.get("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp"),
            STATS_DIR_ENV: str(self.run_dir / "stats"),
            "ROS_LOG_DIR": str(self.run_dir / "logs" / "ros"),
            "PYTHONUNBUFFERED": "1",
            "RCUTILS_COLORIZED_OUTPUT": "0",
            command_auth.COMMAND_KEY_ENV: self._command_key,
        })
        env.update(dds_profile_env(self.plan.layout.robots, env, self.run_dir, self.hosts.network))
        env.update(self.faults.child_env())
        return env

    def start(self) -> None:
        # the run directory and the domain are checked before anything is written (preflight)
        check_out_dir(self.run_dir)
        check_domain_id(self.options.domain_id)
        try:
            self.lease = lease_domain(self.options.domain_id)
        except RuntimeError as err:  # the id asked for is leased by another run
            raise ConfigError("domain_id", str(err)) from None
        try:
            create_out_dir(self.run_dir)
        except ConfigError:
            self.lease.release()
            self.lease = None
            raise
        self.owns_run_dir = True
        self.reserve = DiskReserve(self.run_dir)  # freed when the run stops: room to close the bag and report
        specs = process_specs(self.plan, self.run_dir / "params", self.hosts.parts)
        # the whole team's nodes, also those of other hosts: the start-up line names what is missing
        self.node_names = node_names(process_specs(self.plan, self.run_dir / "params"))
        self.local_node_names = node_names(specs)
        try:
            write_manifest(self.run_dir / "manifest.json", self.plan, self.argv, self.domain_id, self._write_files())
        except OSError as err:  # a disk that filled since the check, a directory made read-only
            raise ConfigError("out", f"cannot write the run's files in {self.run_dir}: {err.strerror or err}") from None
        self._remove_shm_leftovers()  # those of earlier runs: this run's domain may reuse their ports
        from roboat_bringup.ros.monitor import RunMonitor  # rclpy only from here on

        env = self._child_env()
        # the orchestrator's own participant too: a Team used as a library may come from a
        # process whose environment says nothing of the discovery range
        os.environ.update(discovery_env(self.hosts.network))
        if self.hosts.network is not None:  # across hosts: the children's profile (its peers) too
            os.environ[FASTDDS_PROFILES_ENV] = env[FASTDDS_PROFILES_ENV]
        # every host follows the plant's ground truth (its time and the watchdog): in real time a
        # host that counted from the leader's first estimate would end a period short of the plant
        self.monitor = RunMonitor(self.domain_id, follow_truth=self.plan.with_plant,
                                  follow_clock=self.plan.lockstep)
        self.started_wall = time.monotonic()
        for spec in specs:
            args = ["--name", spec.name, "--executor", spec.executor]
            if not spec.parameter_services:
                args.append("--no-parameter-services")
            for n in spec.nodes:
                args += ["--node", n]
            self.processes.append(ManagedProcess(
                spec.name, python_argv("roboat_bringup.ros.host", *args), env,
                self.run_dir / "logs" / f"{spec.name}.log", echo=self.echo, preexec=_die_with_parent,
                cleanup_done=lambda name=spec.name: cleanup_exit_code(self.run_dir / "stats", name) is not None,
                teardown_grace=teardown_grace_s(len(spec.nodes)),
            ))
        self.faults.start(self.monitor.node, env, self.echo, _die_with_parent)
        self.rss.start()

    def _sim_time_text(self) -> str:
        sim_t = self.monitor.latest()[0] if self.monitor is not None else self.sim_s_seen
        return "before the clock started" if sim_t is None else f"at t = {sim_t:.1f} s"

    def _abort(self, reason: str, failure: str | None = None) -> TeamError:
        """Record why the run ends early (the first reason counts: ``abort_reason``) and the error
        to raise; ``failure`` is the line to print if it says more than the reason."""
        if self.abort_reason is None:
            self.abort_reason = reason
        if self.ended_wall is None:
            self.ended_wall = time.monotonic()
        return TeamError(failure or reason)

    def _check_children(self) -> None:
        for p in self.processes:
            code = p.poll()
            if code is not None and not p.stopped_by_us:
                disk = low_space_reason(self.run_dir)
                why = f"{p.name} ended unexpectedly ({describe_exit(code)}) {self._sim_time_text()}"
                why += f"; {disk}" if disk else ""
                raise self._abort(why, f"[{p.name}] {why.removeprefix(p.name + ' ')}; see {p.log_path}")

    def wait_ready(self, timeout_s: float = 90.0) -> None:
        """Until every expected publisher and subscriber shows in the graph, the recorder's
        subscriptions have matched, and our publishers' writers have matched as many
        subscriptions as the graph shows (their publisher_matches reports)."""
        expectations = graph_expectations(self.plan)
        end = time.monotonic() + timeout_s
        try:
            self._wait_for(f"graph not ready after {timeout_s:.0f} s", end,
                           lambda: self.monitor.missing(expectations),
                           GRAPH_PHASE, len(expectations))
            if self.options.record:
                self._phase("waiting for the recorder", "its subscriptions to match every publisher")
                ok, message = self.monitor.recorder_ready(max(1.0, end - time.monotonic()))
                if not ok:
                    raise self._abort(f"the recorder did not match every publisher: {message}")
            own = own_topics(self.plan)
            self._wait_for(f"publishers not matched after {timeout_s:.0f} s", end,
                           lambda: unmatched_publishers(expectations, own, self.monitor.publisher_matches()),
                           "our publishers matched by DDS", len(own))
            self.ready_wall = time.monotonic()
        finally:
            if self.echo is not None:
                self.echo.end_startup()  # the start-up lines, one per node type and message

    def _phase(self, name: str, detail: str = "") -> None:
        if self.progress is not None:
            self.progress.phase(name, detail)

    def _graph_nodes(self) -> set[str]:
        """The full names of the nodes the graph lists now."""
        return {f"{ns.rstrip('/')}/{name}" for name, ns in self.monitor.node.get_node_names_and_namespaces()}

    def _nodes_missing(self) -> list[str]:
        """The team's nodes the graph does not list yet."""
        up = self._graph_nodes()
        return [n for n in self.node_names if n not in up]

    def _report_wait(self, phase: str, missing: list[str], total: int) -> None:
        """The start-up's phase: the nodes coming up, then ``phase`` (what is ready, the first gap)."""
        if self.progress is None or not phase:
            return
        nodes = self._nodes_missing() if phase == GRAPH_PHASE else []
        if nodes:
            self._phase("starting nodes", gap_text(nodes, len(self.node_names), "up"))
        else:
            self._phase(f"waiting for {'the graph' if phase == GRAPH_PHASE else phase}",
                        gap_text(missing, total, "topics ready" if phase == GRAPH_PHASE else "ready"))

    def _wait_for(self, what: str, end: float, gaps: Callable[[], list[str]], phase: str = "",
                  total: int = 0) -> None:
        """Until ``gaps()`` is empty, saying on the progress stream what is still missing."""
        missing: list[str] = []
        while time.monotonic() < end:
            self._check_children()
            missing = gaps()
            if not missing:
                return
            if self._stop.is_set():
                raise self._abort(f"interrupted by {self.stop_requested} while waiting for {phase or what}")
            self._report_wait(phase, missing, total)
            time.sleep(0.2)
        raise self._abort(f"{what}: {len(missing)} missing, e.g. {missing[:3]}")

    def start_plant(self, timeout_s: float = 30.0) -> None:
        """Call ``/sim/start`` until it succeeds: the plant's, or with --plant none the drivers'
        (docs/drivers.md). Either publishes nothing before it, so the run starts only once the graph,
        the recorder and the DDS matches are ready (``wait_ready``): nothing is lost at the start,
        and the run's wall time and the reference's t = 0 (realtime: the leader's first estimate)
        count from here."""
        if not self.hosts.starts_run:
            self._wait_remote_start(REMOTE_START_WAIT_S)
            return
        early = None if self.plan.with_plant else self.monitor.latest()[0]
        self._phase("starting the plant" if self.plan.with_plant else "starting the drivers", "/sim/start")
        ok, message = self.monitor.start_plant(timeout_s)
        if not ok:
            who = "the plant" if self.plan.with_plant else "the drivers (--plant none: a driver serves /sim/start)"
            raise self._abort(f"{who} did not start: {message}")
        self.plant_started_wall = time.monotonic()
        if early is not None:
            self.warnings.append("[drivers] the team ran before /sim/start (a driver published its sensors early): "
                                 "its first messages may be missing from the bag (docs/drivers.md)")

    def _wait_remote_start(self, timeout_s: float) -> None:
        """A host without the plant: until the run's time starts (the plant's host called
        /sim/start), which this host's run counts from."""
        self._phase("waiting for the start", "the plant's host calls /sim/start")
        end = time.monotonic() + timeout_s
        while self.monitor.latest()[0] is None:
            self._check_children()
            if self._stop.is_set():
                raise self._abort(f"interrupted by {self.stop_requested} while waiting for the start")
            if time.monotonic() > end:
                raise self._abort(f"the run did not start within {timeout_s:.0f} s of the graph being ready "
                                  "(the plant's host calls /sim/start: is it running?)")
            time.sleep(0.05)
        self.plant_started_wall = time.monotonic()

    def _remote_nodes(self, listed: bool) -> list[str]:
        """The other hosts' nodes the graph lists (``listed``) or no longer lists."""
        if self.monitor is None:
            return []
        return remote_nodes(self.node_names, self.local_node_names, self._graph_nodes(), listed)

    def _wait_remote_stopped(self, group: str, timeout_s: float) -> None:
        """STOP_ORDER across hosts: before this host stops its ``group``, until the other hosts'
        nodes of the groups stopped before it have left the graph (the robots answer the plant's
        last samples, the recorder has everyone's last messages), or ``timeout_s``."""
        earlier = STOP_ORDER[:STOP_ORDER.index(group)]

        def remaining() -> list[str]:
            return [n for n in self._remote_nodes(listed=True) if node_group(n) in earlier]

        end = time.monotonic() + timeout_s
        left = remaining()
        while left and time.monotonic() < end:
            time.sleep(0.2)
            left = remaining()
        if left:
            self.warnings.append(f"[hosts] {len(left)} nodes of other hosts still up {timeout_s:.0f} s after the end "
                                 f"(e.g. {', '.join(left[:3])}): this host's {group} stopped without waiting for them")

    # -- follow -------------------------------------------------------------------------------
    def request_stop(self, why: str = "a stop request") -> None:
        if not self.interrupted:
            self.stop_requested = why
        self.interrupted = True
        self._stop.set()

    def wait_done(self, timeout_s: float | None = None, stall_s: float = 60.0, progress: Progress | None = None) -> bool:
        """Until sim time reaches the duration (True), a stop request or the timeout (False).
        Raises TeamError if a process fails, sim time stalls for ``stall_s`` or the watchdog finds
        the structure too far from its reference."""
        watchdog = TrackingWatchdog(self.plan.scenario.trajectory(), self.options.max_position_error_m,
                                    self.plan.mission_start_s)
        end = None if timeout_s is None else time.monotonic() + timeout_s
        last_t, last_change = None, time.monotonic()
        next_disk_check = time.monotonic()
        next_remote_check = time.monotonic() + REMOTE_CHECK_S
        while True:
            self._check_children()
            sim_t, truth = self.monitor.latest()
            self.faults.tick(sim_t, self.processes, lambda: self.monitor.latest()[0])
            if sim_t != last_t:
                last_t, last_change = sim_t, time.monotonic()
            if truth is not None:
                reason = watchdog.check(truth[0], truth[1])
                if reason is not None:
                    raise self._abort(reason)
            if time.monotonic() >= next_disk_check:  # a statvfs: cheap, but once a second is enough
                next_disk_check += DISK_CHECK_S
                disk = low_space_reason(self.run_dir)
                if disk is not None:
                    raise self._abort(f"{disk} ({self._sim_time_text()})")
            if self.hosts.parts is not None and time.monotonic() >= next_remote_check:
                next_remote_check += REMOTE_CHECK_S
                gone = self._remote_nodes(listed=False)
                if left_early(gone, sim_t, self.plan.duration_s, REMOTE_END_GRACE_S):
                    raise self._abort(f"{len(gone)} nodes of other hosts left the graph {self._sim_time_text()} "
                                      f"(e.g. {', '.join(gone[:3])}): their host stopped or lost the network")
            done = sim_t is not None and sim_t >= self.plan.duration_s - 1e-6
            if progress is not None:
                progress.update(sim_t, watchdog.last_error_m, force=done)  # the last line: the end, its rtf
            if done:
                self.ended_wall = time.monotonic()
                return True
            if self._stop.is_set() or (end is not None and time.monotonic() > end):
                why = f"interrupted by {self.stop_requested}" if self._stop.is_set() else f"timeout of {timeout_s:g} s"
                self._abort(f"{why} {self._sim_time_text()}")
                return False
            if time.monotonic() - last_change > stall_s:
                raise self._abort(f"simulated time stalled at {sim_t} s for {stall_s:.0f} s")
            time.sleep(0.05)

    # -- stop ---------------------------------------------------------------------------------
    def stop(self) -> dict[str, int]:
        """Stop every process: plant, robots, recorder (SIGINT -> SIGTERM -> SIGKILL). Safe twice."""
        self.rss.sample()  # the last CPU times, while everyone still runs
        self.warnings += self.faults.stop()  # the rogue publishers first
        if self.reserve is not None:  # the room the recorder's close and the report need, on a full disk too
            self.reserve.release()
        if (not self.plan.with_plant and self.hosts.starts_run and self.monitor is not None
                and self.plant_started_wall is not None):
            # --plant none: the drivers stop publishing first, as the plant is stopped first (a robot
            # process that still receives sensors while it tears DDS down can hang there)
            ok, message = self.monitor.stop_drivers(DRIVER_STOP_TIMEOUT_S)
            if not ok:
                self.warnings.append(f"[drivers] /sim/stop: {message} (docs/drivers.md)")
        codes: dict[str, int] = {}
        for group in STOP_ORDER:
            started = time.monotonic()
            mine = any(process_group(p.name) == group for p in self.processes)
            # across hosts, in STOP_ORDER; a host interrupted by its user stops its robots at once
            if self.hosts.parts is not None and mine and (group == "recorder" or not self.interrupted):
                self._wait_remote_stopped(group, REMOTE_STOP_WAIT_S if self.plant_started_wall is not None else 5.0)
            codes.update(stop_all([p for p in self.processes if process_group(p.name) == group],
                                  self._stop_timeouts(group)))
            self.stop_s_by_group.setdefault(group, round(time.monotonic() - started, 2))  # the first stop's
        self.rss.stop()
        if self.monitor is not None:
            self.sim_s_seen = self.monitor.latest()[0]  # run_stats' sim_s_seen, before the monitor goes
            self.monitor.close()
            self.monitor = None
        self._remove_shm_leftovers()  # those of the processes that exited without their DDS teardown
        if self.lease is not None:
            self.lease.release()
        return codes

    def _remove_shm_leftovers(self) -> None:
        """Fast DDS's shared-memory files whose owner is gone (roboat_bringup.shm_segments)."""
        removed, freed = remove_leftovers()
        self.shm_removed[0] += removed
        self.shm_removed[1] += freed

    def _stop_timeouts(self, group: str) -> tuple[float, float]:
        """SIGINT's and SIGTERM's allowance for ``group``: the recorder's longer (it drains what is
        queued); the producers' short if the plant never stepped (nothing to flush)."""
        if group == "recorder":
            return RECORDER_STOP_TIMEOUTS_S
        return STOP_TIMEOUTS_S if self.plant_started_wall is not None else EARLY_STOP_TIMEOUTS_S

    def run_to_end(self, on_ready: Callable[["Team"], None] | None = None, ready_timeout_s: float = 90.0,
                   done_timeout_s: float | None = None) -> Summary:
        """The whole life of an API-driven team: start, wait for the graph, ``on_ready`` (e.g.
        probes of the live graph), start the plant, run to the end, finish. A TeamError becomes a
        failure of the summary."""
        try:
            self.start()
            self.wait_ready(timeout_s=ready_timeout_s)
            if on_ready is not None:
                on_ready(self)
            self.start_plant()
            self.wait_done(timeout_s=done_timeout_s)
        except TeamError as err:
            self.failures.append(str(err))
        return self.finish()

    def finish(self) -> Summary:
        """Stop the team, check exit codes, make the bag whole, count drops, write the report."""
        if self._finished is not None:
            return self._finished
        if self.echo is not None:
            self.echo.end_startup()  # a team stopped before it was ready: its held lines too
        if self.ended_wall is None:
            self.ended_wall = time.monotonic()
        self._phase("finalising the bag", "stopping the team; the recorder writes what is queued and closes the bag")
        codes = self.stop()
        by_name = {p.name: p for p in self.processes}
        for name, code in codes.items():
            problem = exit_problem(by_name[name], code, cleanup_exit_code(self.run_dir / "stats", name),
                                   ran=self.plant_started_wall is not None)
            if problem is not None:
                (self.warnings if problem[0] == "warning" else self.failures).append(problem[1])
        metrics: dict[str, Any] = {}
        if self.owns_run_dir:  # a team refused before its start wrote nothing, and writes nothing now
            metrics = self._write_results(codes)
        self._finished = Summary(self.run_dir, codes, list(self.failures), self.interrupted, metrics,
                                 list(self.warnings))
        return self._finished

    def _write_results(self, codes: dict[str, int]) -> dict[str, Any]:
        """run_stats.json, the bag made whole, metrics.json and the figures. Each step on its own:
        one that fails (a full disk: OSError) is a failure of the run, the others still run, and
        the JSON files are written whole or not at all."""
        try:
            write_json_atomic(self.run_dir / "run_stats.json", self._run_stats(codes))
        except OSError as err:
            self.failures.append(f"[run_stats] cannot write {self.run_dir / 'run_stats.json'}: {err}")
        if not (self.options.record and (self.run_dir / "bag").exists()):
            return {}
        bag_dir = self.run_dir / "bag"
        try:
            mcaps = list(bag_dir.glob("*.mcap"))
            if mcaps and not is_complete(mcaps[0]):
                repair_bag(bag_dir)
                self.failures.append("[recorder] bag was incomplete and has been repaired")
        except OSError as err:
            self.failures.append(f"[recorder] the bag could not be repaired: {err}")
        try:
            from roboat_bringup.report import make_report  # the bag reader: only when it reports

            self._phase("report", "metrics.json" + ("" if self.interrupted else " and the figures"))
            metrics = make_report(self.run_dir, figures_too=not self.interrupted)
            if self.interrupted:  # stopped by the user: the figures would double the stop's time
                self.warnings.append(f"[report] interrupted: no figures drawn; ./scripts/roboat report {self.run_dir} "
                                     "draws them")
            return metrics
        except Exception as err:  # noqa: BLE001 - a report failure must not hide the run
            self.failures.append(f"[report] {type(err).__name__}: {err}")
            return {}

    def _run_stats(self, codes: dict[str, int]) -> dict[str, Any]:
        from roboat_bringup.drops import count_drops

        start = self.plant_started_wall or self.started_wall or time.monotonic()
        wall = max(1e-9, (self.ended_wall or time.monotonic()) - start)
        sim_t = self.monitor.latest()[0] if self.monitor is not None else self.sim_s_seen
        dropped, detail = count_drops(self.run_dir / "stats") if self.options.record else (None, {})
        if self.hosts.parts is not None and dropped is not None:
            # the other hosts' published counts are in their run directories
            self.warnings.append(f"[hosts] messages_dropped needs every host's counts: ./scripts/roboat drops "
                                 f"{self.run_dir} OTHER_HOST_RUN_DIR... (docs/deployment.md)")
            dropped, detail = None, {}
        ready = None if self.ready_wall is None else round(self.ready_wall - self.command_started, 2)
        return {
            "wall_s": wall,
            "ready_s": ready,
            "sim_s_seen": sim_t,
            "peak_rss_mb": round(self.rss.peak_total_mb, 1),
            "cpu_s_by_process": {p.name: round(self.rss.cpu_s_by_pid.get(p.pid, 0.0), 2) for p in self.processes},
            "exit_codes": codes,
            "messages_dropped": dropped,
            "drops_by_topic": detail,
            "interrupted": self.interrupted,
            "abort_reason": self.abort_reason,
            "faults": self.faults.outcomes,  # what the orchestrator's faults did (kill, respawn)
            "stop_s_by_group": dict(self.stop_s_by_group),
            "shm_leftovers_removed": self.shm_removed[0],  # before and after the run, any run's
            "shm_leftovers_freed_mb": round(self.shm_removed[1] / 2**20, 1),
            "hosts": describe(self.hosts),  # this host's share of a team over several hosts
        }


def run(options: RunOptions, argv: list[str] | None = None, echo: IO[str] = sys.stdout, quiet: bool = False) -> int:
    """``./scripts/roboat run``: 0 on success, 1 on a failed run (a crashed child, a stalled clock,
    the tracking watchdog), 2 on a bad configuration,
    130 when interrupted (the bag and report are still finalised)."""
    try:
        team = Team(options, echo=None if quiet else echo, argv=argv, status=echo,
                    started=process_started_monotonic())
        check_out_dir(team.run_dir)  # again in start(); here before the run says anything
        check_domain_id(options.domain_id)
    except ConfigError as err:
        print(f"roboat run: configuration error: {err}", file=sys.stderr)
        return 2
    previous = {sig: signal.getsignal(sig) for sig in (signal.SIGINT, signal.SIGTERM)}

    def on_signal(signum: int, _frame: object) -> None:
        if not team.interrupted:
            print(f"\nroboat run: {signal.Signals(signum).name}: stopping the team ...", file=sys.stderr, flush=True)
        team.request_stop(signal.Signals(signum).name)

    for sig in previous:
        signal.signal(sig, on_signal)
    progress = team.progress
    assert progress is not None  # status=echo
    try:
        reference = f" (reference {options.trajectory_file})" if options.trajectory_file else ""
        print(f"roboat run: {team.plan.scenario.name}{reference}, {team.plan.layout.robots} robots "
              f"({'x'.join(map(str, (team.plan.layout.l, team.plan.layout.w)))}), seed {options.seed}, "
              f"{options.mode}, noise {options.noise} -> {team.run_dir}", file=echo, flush=True)
        if team.hosts.parts is not None:
            print(f"roboat run: this host runs {team.hosts.parts.describe()} of the team "
                  f"({team.hosts.network.address if team.hosts.network else ''}, hosts "
                  f"{', '.join(team.hosts.network.peers) if team.hosts.network else ''})", file=echo, flush=True)
        for note in team.plan.notes:
            print(f"roboat run: note: {note}", file=echo, flush=True)
        if team.plan.mission_start_s > 0.0:
            print(f"roboat run: identification manoeuvre first; the mission starts at t = "
                  f"{team.plan.mission_start_s:.1f} s", file=echo, flush=True)
        team.start()
        print(f"roboat run: ROS_DOMAIN_ID={team.domain_id}, {len(team.processes)} processes; waiting for the graph",
              file=echo, flush=True)
        team.wait_ready()
        team.start_plant()
        progress.restart()
        team.wait_done(progress=progress)
    except TeamError as err:
        team.failures.append(str(err))
    except ConfigError as err:
        print(f"roboat run: configuration error: {err}", file=sys.stderr)
        team.stop()
        return 2
    finally:
        progress.finish()
        summary = team.finish()
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    print_summary(summary, echo)
    if summary.interrupted:
        return 130
    return 0 if summary.ok else 1


def print_summary(summary: Summary, echo: IO[str]) -> None:
    for failure in summary.failures:
        print(f"roboat run: FAILED {failure}", file=sys.stderr)
    for warning in summary.warnings:
        print(f"roboat run: WARNING {warning}", file=sys.stderr)
    m = summary.metrics
    if m:
        keys = ("position_rms_m", "heading_rms_deg", "max_position_error_m", "consensus_force_rel_error",
                "consensus_torque_rel_error", "min_wall_clearance_m", "rtf", "messages_recorded", "messages_dropped")
        print("roboat run: " + ", ".join(f"{k} {m.get(k)}" for k in keys), file=echo)
    print(f"roboat run: results in {summary.run_dir}", file=echo)

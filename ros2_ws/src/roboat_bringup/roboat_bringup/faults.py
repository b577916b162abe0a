"""``run --fault SPEC`` (repeatable) and ``--respawn``: the faults a run injects, parsed and checked
against the team plan before anything starts (pure).

  kill:ROBOT@T                 the robot's process is SIGKILLed at simulated time T (orchestrator)
  thruster:ROBOT:NAME@T        that thruster produces no force from T (plant; roboat_sim.plant_faults)
  dropout:ROBOT:imu|odom@T1-T2 the plant publishes none of those samples in [T1, T2) (plant)
  nan:ROBOT@T                  the robot's commands are NaN for 1 s from T (its command hook;
                               roboat_runtime.command_faults)
  delay:ROBOT:MS               the robot's commands are published MS ms late, the whole run (its hook)
  rogue:ROBOT@T1-T2            a foreign process publishes NaN and 1e6 N commands on the robot's
                               command topic, stamped with the current /clock (roboat_testbed.rogue_node)

ROBOT is the robot's index (``2`` or ``r2``; 1 = r1, the leader); times are the run's simulated
seconds (the plant's clock from 0, the identification manoeuvre included). A bad spec is a
ConfigError naming it: ``roboat run`` prints the one line and exits 2.

Why a kill needs a process of its own: the fault is a computer's death (SIGKILL, nothing cleaned
up); where robots share a process (``--robots-per-process``, large teams) that would kill its
neighbours too, so the spec is refused rather than turned into a softer in-process stop.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from roboat_model.errors import ConfigError
from roboat_model.layout import robot_namespace
from roboat_runtime.command_faults import (ENV as COMMAND_FAULTS_ENV, DelayedCommands, FaultSpecError, NanCommands,
                                           parse_delay, parse_nan, parse_robot, parse_time, parse_window, split_at)
from roboat_sim.plant_faults import SensorDropout, ThrusterFault, parse_dropout, parse_thruster_fault

KINDS = ("kill", "thruster", "dropout", "nan", "delay", "rogue")
FIELD = "fault"


@dataclass(frozen=True)
class Kill:
    robot: int
    t_s: float

    @property
    def spec(self) -> str:
        return f"kill:{self.robot}@{self.t_s:g}"


@dataclass(frozen=True)
class Rogue:
    robot: int
    t0_s: float
    t1_s: float

    @property
    def spec(self) -> str:
        return f"rogue:{self.robot}@{self.t0_s:g}-{self.t1_s:g}"


Fault = Kill | ThrusterFault | SensorDropout | NanCommands | DelayedCommands | Rogue


def _parse_kill(rest: str) -> Kill:
    parts, when = split_at(rest, "ROBOT@T")
    if len(parts) != 1:
        raise FaultSpecError(f"expected ROBOT@T, got {rest!r}")
    return Kill(parse_robot(parts[0]), parse_time(when))


def _parse_rogue(rest: str) -> Rogue:
    parts, when = split_at(rest, "ROBOT@T1-T2")
    if len(parts) != 1:
        raise FaultSpecError(f"expected ROBOT@T1-T2, got {rest!r}")
    t0, t1 = parse_window(when)
    return Rogue(parse_robot(parts[0]), t0, t1)


_PARSERS = {"kill": _parse_kill, "thruster": parse_thruster_fault, "dropout": parse_dropout, "nan": parse_nan,
            "delay": parse_delay, "rogue": _parse_rogue}


def parse_fault(spec: str) -> Fault:
    """One ``--fault`` value; ConfigError('fault', ...) naming it if malformed."""
    kind, sep, rest = spec.strip().partition(":")
    if not sep or kind not in _PARSERS:
        raise ConfigError(FIELD, f"{spec!r}: expected KIND:..., KIND one of {', '.join(KINDS)}")
    try:
        return _PARSERS[kind](rest)
    except FaultSpecError as err:
        raise ConfigError(FIELD, f"{spec!r}: {err}") from None


def kind_of(fault: Fault) -> str:
    return fault.spec.partition(":")[0]


@dataclass(frozen=True)
class FaultPlan:
    faults: tuple[Fault, ...] = ()
    respawn: bool = False
    specs: tuple[str, ...] = field(default=(), compare=False)  # as given, for the record

    def of(self, kind: str) -> tuple[Fault, ...]:
        return tuple(f for f in self.faults if kind_of(f) == kind)

    @property
    def kills(self) -> tuple[Kill, ...]:
        return self.of("kill")  # type: ignore[return-value]

    @property
    def rogues(self) -> tuple[Rogue, ...]:
        return self.of("rogue")  # type: ignore[return-value]

    def command_env(self) -> dict[str, str]:
        """The robots' processes' environment: their nan and delay faults (the hook picks its robot's)."""
        specs = [f.spec for f in self.faults if kind_of(f) in ("nan", "delay")]
        return {COMMAND_FAULTS_ENV: ",".join(specs)} if specs else {}


def _times(fault: Fault) -> tuple[float, ...]:
    if isinstance(fault, (SensorDropout, Rogue)):
        return fault.t0_s, fault.t1_s
    return () if isinstance(fault, DelayedCommands) else (fault.t_s,)


def plant_fault_params(specs: tuple[str, ...]) -> dict[str, list[str]]:
    """The plant's ``fault_thrusters`` and ``fault_dropouts`` values for ``--fault`` ``specs``
    (the specs without their kind: the plant parses them with the same functions)."""
    faults = [parse_fault(s) for s in specs]
    return {"fault_thrusters": [f.spec.partition(":")[2] for f in faults if isinstance(f, ThrusterFault)],
            "fault_dropouts": [f.spec.partition(":")[2] for f in faults if isinstance(f, SensorDropout)]}


def plan_faults(specs: tuple[str, ...], respawn: bool, robots: int, duration_s: float,
                robot_groups: tuple[tuple[int, ...], ...], with_plant: bool, lockstep: bool = True) -> FaultPlan:
    """Parse and check every spec against the run: the robot is in the team, every time inside
    the run, a killed robot has a process of its own, a plant-side fault has the simulated plant,
    one kill and one delay per robot, a rogue has the /clock it follows (lockstep), and --respawn
    has a kill to answer."""
    faults = tuple(parse_fault(s) for s in specs)
    shared = {k for group in robot_groups if len(group) > 1 for k in group}
    seen: set[tuple[str, int]] = set()
    for spec, fault in zip(specs, faults):
        kind = kind_of(fault)
        if fault.robot > robots:
            raise ConfigError(FIELD, f"{spec!r}: robot {fault.robot} is not in this team of {robots} (r1..r{robots})")
        times = _times(fault)
        if times and (times[0] >= duration_s or times[-1] > duration_s):
            raise ConfigError(FIELD, f"{spec!r}: not inside the run, which ends at {duration_s:g} s of simulated time")
        if kind == "kill" and fault.robot in shared:
            raise ConfigError(FIELD, f"{spec!r}: {robot_namespace(fault.robot)} shares its process with other "
                              "robots, whose death it would be too (--robots-per-process 1 gives it its own)")
        if kind == "rogue" and not lockstep:
            raise ConfigError(FIELD, f"{spec!r}: the rogue publisher follows /clock, which only --mode lockstep has")
        if kind in ("thruster", "dropout") and not with_plant:
            raise ConfigError(FIELD, f"{spec!r}: injected by the simulated plant, and this run has --plant none")
        if kind in ("kill", "delay"):
            if (kind, fault.robot) in seen:
                raise ConfigError(FIELD, f"{spec!r}: a second {kind} of {robot_namespace(fault.robot)}")
            seen.add((kind, fault.robot))
    if respawn and not any(isinstance(f, Kill) for f in faults):
        raise ConfigError("respawn", "restarts a killed robot: give a --fault kill:ROBOT@T")
    return FaultPlan(faults, respawn, tuple(specs))

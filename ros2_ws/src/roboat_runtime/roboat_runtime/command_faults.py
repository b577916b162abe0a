"""The faults a robot injects into its own thrust commands (``run --fault nan:...`` and
``delay:...``), and the grammar's atoms every fault spec shares (pure).

  nan    ``ROBOT@T``     robot ROBOT publishes NaN efforts for the commands stamped in [T, T + 1 s)
  delay  ``ROBOT:MS``    robot ROBOT publishes every command MS ms (wall clock) after it was made

ROBOT is the robot's index (``2`` or ``r2``; 1 = r1, the leader); T is the run's simulated time
[s]. The orchestrator hands a robot's process the specs of its robots in the environment variable
``ROBOAT_COMMAND_FAULTS`` (comma-separated, the command line's own text): the commands are made
faulty where the robot publishes them (roboat_runtime.ros.command_fault_hook), so the plant's
rejection of NaN and its lockstep wait and staleness check meet them as they would a real bug.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

ENV = "ROBOAT_COMMAND_FAULTS"
NAN_DURATION_S = 1.0
MAX_DELAY_MS = 10_000.0  # beyond the plant's lockstep wait and watchdog many times over: a typo
NS_PER_S = 1_000_000_000


class FaultSpecError(ValueError):
    """A malformed fault spec; ``str()`` is one line (roboat_bringup turns it into a ConfigError)."""


def parse_robot(text: str) -> int:
    """``2`` or ``r2`` -> 2 (the robot's index; r1 is the leader)."""
    raw = text.strip()
    digits = raw[1:] if raw[:1] in ("r", "R") else raw
    if not digits.isdigit() or int(digits) < 1:
        raise FaultSpecError(f"robot must be an index >= 1 (1 = r1, the leader), got {text!r}")
    return int(digits)


def parse_time(text: str) -> float:
    try:
        value = float(text)
    except ValueError:
        raise FaultSpecError(f"time must be a number of seconds, got {text!r}") from None
    if not math.isfinite(value) or value < 0.0:
        raise FaultSpecError(f"time must be finite and >= 0 s, got {text!r}")
    return value


def parse_window(text: str) -> tuple[float, float]:
    """``T1-T2`` -> (T1, T2) with T1 < T2."""
    head, sep, tail = text.partition("-")
    if not sep:
        raise FaultSpecError(f"expected a window T1-T2 [s], got {text!r}")
    t0, t1 = parse_time(head), parse_time(tail)
    if not t1 > t0:
        raise FaultSpecError(f"the window must end after it starts, got {text!r}")
    return t0, t1


def split_at(rest: str, shape: str) -> tuple[list[str], str]:
    """``A:B@WHEN`` -> ([A, B], WHEN)."""
    head, sep, when = rest.partition("@")
    if not sep or not when or not head:
        raise FaultSpecError(f"expected {shape}, got {rest!r}")
    return head.split(":"), when


@dataclass(frozen=True)
class NanCommands:
    robot: int
    t_s: float
    duration_s: float = NAN_DURATION_S

    @property
    def spec(self) -> str:
        return f"nan:{self.robot}@{self.t_s:g}"

    def covers(self, t_s: float) -> bool:
        return self.t_s - 1e-9 <= t_s < self.t_s + self.duration_s - 1e-9


@dataclass(frozen=True)
class DelayedCommands:
    robot: int
    delay_ms: float

    @property
    def spec(self) -> str:
        return f"delay:{self.robot}:{self.delay_ms:g}"


def parse_nan(rest: str) -> NanCommands:
    """``ROBOT@T``."""
    parts, when = split_at(rest, "ROBOT@T")
    if len(parts) != 1:
        raise FaultSpecError(f"expected ROBOT@T, got {rest!r}")
    return NanCommands(parse_robot(parts[0]), parse_time(when))


def parse_delay(rest: str) -> DelayedCommands:
    """``ROBOT:MS``."""
    robot, sep, ms = rest.partition(":")
    if not sep:
        raise FaultSpecError(f"expected ROBOT:MS, got {rest!r}")
    try:
        delay = float(ms)
    except ValueError:
        raise FaultSpecError(f"delay must be a number of milliseconds, got {ms!r}") from None
    if not (math.isfinite(delay) and 0.0 < delay <= MAX_DELAY_MS):
        raise FaultSpecError(f"delay must be in (0, {MAX_DELAY_MS:g}] ms, got {ms!r}")
    return DelayedCommands(parse_robot(robot), delay)


CommandFault = NanCommands | DelayedCommands


def parse_command_fault(spec: str) -> CommandFault:
    kind, _, rest = spec.strip().partition(":")
    if kind == "nan":
        return parse_nan(rest)
    if kind == "delay":
        return parse_delay(rest)
    raise FaultSpecError(f"not a command fault (nan, delay): {spec!r}")


def faults_for(env_value: str, robot: int) -> tuple[CommandFault, ...]:
    """The command faults of robot ``robot`` among ``ROBOAT_COMMAND_FAULTS``'s specs."""
    faults = (parse_command_fault(s) for s in env_value.split(",") if s.strip())
    return tuple(f for f in faults if f.robot == robot)


class CommandFaultSchedule:
    """Which of one robot's commands are NaN and how late each is published."""

    def __init__(self, faults: tuple[CommandFault, ...]) -> None:
        self.nans = tuple(f for f in faults if isinstance(f, NanCommands))
        delays = [f.delay_ms for f in faults if isinstance(f, DelayedCommands)]
        self.delay_s = max(delays, default=0.0) / 1e3
        self.nan_sent = {f.spec: 0 for f in self.nans}

    @property
    def any(self) -> bool:
        return bool(self.nans) or self.delay_s > 0.0

    def nan_fault(self, stamp_ns: int, origin_ns: int = 0) -> NanCommands | None:
        """The nan fault covering the command stamped ``stamp_ns`` (run time from ``origin_ns``)."""
        t_s = (stamp_ns - origin_ns) / NS_PER_S
        return next((f for f in self.nans if f.covers(t_s)), None)

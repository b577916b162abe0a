"""Per-period bookkeeping of every robot's thrust commands, and the command watchdog.

Lockstep (docs/interfaces.md, "The clock and the control cycle"): a command is for the period that
starts at its header stamp. The period starting at ``t_k`` uses the command stamped exactly
``t_k``, and only that stamp is accepted while the plant waits to integrate it: a command stamped
before is stale, one stamped after is "future" (no controller can have seen that period's
samples yet: a replay or a foreign publisher); both are counted and dropped. A robot without a command for ``t_k`` keeps its last valid command until
that command is older than ``timeout_ns`` in simulated time; then the watchdog zeroes it. The plant
does not wait for a robot whose watchdog has tripped (it is silent, not slow), so one dead robot
costs one lockstep timeout per period only until its watchdog trips.

Realtime: the newest valid command holds; the watchdog compares its receipt time with now. Each
step's end is when the plant publishes samples (``stepped``); a command stamped t answers the
samples of the first step ending at or after t (its estimate's boundary closed with them), and is
due before the next step. It is late if it came after that step had started: the plant then
integrated a period without it. A command stamped before that robot's last accepted one is out of
order, one stamped more than a period after the plant's now is future; both are rejected.

Every rejection has its reason, counted per robot (:data:`REJECT_REASONS`): the node's own
(malformed, unauthenticated) through :meth:`CommandBuffer.reject`, the stamp rules here.

A robot that never sent a command counts from the start time, so at the start it is waited for
like any other robot, and its thrusters stay at zero.

A robot whose watchdog has tripped and that commands again (a restarted process, ``run --fault
kill --respawn``) is not waited for, so its first commands come after the plant stepped: stale.
A stale command still says the robot is back, so the plant waits for it again from the next
period on; its next command is on time and the watchdog takes it back. (Without this the rejoined
robot's every command would be stale and its thrusters zeroed for the rest of the run.)
"""

from __future__ import annotations

import bisect
from dataclasses import dataclass

import numpy as np

from roboat_runtime.contract import THRUSTER_NAMES

N_THRUSTERS = len(THRUSTER_NAMES)
REALTIME_STEPS_KEPT = 100  # step ends remembered to match a command's stamp (10 s at 10 Hz)


REJECT_REASONS = ("malformed", "unauthenticated", "stale", "future", "out_of_order")


@dataclass
class RobotCommandStats:
    accepted: int = 0
    malformed: int = 0  # not a well-formed command (roboat_sim.thrust_command, the CDR reader)
    unauthenticated: int = 0  # without the run's tag, or a wrong one (roboat_runtime.command_auth)
    stale: int = 0  # lockstep: stamped before the period the plant waits to integrate
    future: int = 0  # stamped after it (lockstep), or more than a period after now (realtime)
    out_of_order: int = 0  # realtime: stamped before the robot's last accepted command
    late: int = 0  # realtime: received after the step it was due for had started
    held: int = 0  # periods run on the last valid command because the period's command was missing
    watchdog_trips: int = 0
    zeroed: bool = False  # the watchdog holds this robot's thrusters at zero now

    @property
    def rejected(self) -> int:
        return sum(getattr(self, reason) for reason in REJECT_REASONS)


class CommandBuffer:
    def __init__(self, robots: int, timeout_ns: int, period_ns: int) -> None:
        self.robots = robots
        self.timeout_ns = timeout_ns
        self.period_ns = period_ns
        self._pending: list[dict[int, np.ndarray]] = [{} for _ in range(robots)]
        self._last = np.zeros((robots, N_THRUSTERS))
        self._last_ns: list[int | None] = [None] * robots
        self._heard_ns: list[int | None] = [None] * robots  # lockstep: newest stamp of a stale command
        self._answered_ns: list[int | None] = [None] * robots  # realtime: newest step end a command answered
        self._steps: list[int] = []  # realtime: the latest step ends (sample stamps), ascending
        self._stamp_ns: list[int | None] = [None] * robots  # realtime: the last accepted command's stamp
        self._start_ns = 0
        self._due_ns = 0  # lockstep: the start of the period the plant waits to integrate
        self.stats = [RobotCommandStats() for _ in range(robots)]

    def start(self, start_ns: int) -> None:
        self._start_ns = start_ns
        self._due_ns = start_ns

    def reject(self, robot: int, reason: str) -> None:
        """Count a command the caller rejected (one of :data:`REJECT_REASONS`)."""
        if reason not in REJECT_REASONS:
            raise ValueError(f"unknown reason {reason!r}")
        setattr(self.stats[robot], reason, getattr(self.stats[robot], reason) + 1)

    @property
    def rejected_commands(self) -> int:
        return sum(s.rejected for s in self.stats)

    def rejected_by_reason(self) -> dict[str, int]:
        return {reason: sum(getattr(s, reason) for s in self.stats) for reason in REJECT_REASONS}

    # -- lockstep ---------------------------------------------------------------------------------
    @property
    def due_ns(self) -> int:
        """Lockstep: the only stamp accepted now (the start of the period the plant waits for)."""
        return self._due_ns

    def offer_stamped(self, robot: int, stamp_ns: int, thrusts: np.ndarray) -> str | None:
        """Keep a valid command for the period starting at ``stamp_ns``: None if accepted, else
        the reason it is not ("stale" or "future", counted)."""
        if stamp_ns != self._due_ns:
            reason = "stale" if stamp_ns < self._due_ns else "future"
            self.reject(robot, reason)
            if reason == "stale":  # a robot back from a tripped watchdog answers late at first
                self._heard_ns[robot] = max(stamp_ns, self._heard_ns[robot] or stamp_ns)
            return reason
        self._pending[robot][stamp_ns] = np.array(thrusts, dtype=float)
        self.stats[robot].accepted += 1
        return None

    def has_command(self, robot: int, t_ns: int) -> bool:
        return t_ns in self._pending[robot]

    def live(self, robot: int, t_ns: int) -> bool:
        """The robot's watchdog has not tripped at ``t_ns`` (it is still expected to command)."""
        ref = self._last_ns[robot]
        return t_ns - (self._start_ns if ref is None else ref) <= self.timeout_ns

    def missing(self, t_ns: int) -> list[int]:
        """Live robots (0-based) that have not yet commanded the period starting at ``t_ns``, and
        tripped ones that sent a (stale) command within the timeout: they are back."""
        return [i for i in range(self.robots) if not self.has_command(i, t_ns) and self._waited_for(i, t_ns)]

    def _waited_for(self, robot: int, t_ns: int) -> bool:
        heard = self._heard_ns[robot]
        return self.live(robot, t_ns) or (heard is not None and t_ns - heard <= self.timeout_ns)

    def take_period(self, t_ns: int) -> np.ndarray:
        """The commands (robots x 4, N) for the period starting at ``t_ns``; from now on only the
        next period's stamp is accepted."""
        out = np.zeros((self.robots, N_THRUSTERS))
        for i in range(self.robots):
            cmd = self._pending[i].pop(t_ns, None)
            if cmd is not None:
                self._last[i] = cmd
                self._last_ns[i] = t_ns
            elif self._last_ns[i] is not None and self.live(i, t_ns):
                self.stats[i].held += 1
            out[i] = self._apply_watchdog(i, t_ns)
            for stamp in [s for s in self._pending[i] if s <= t_ns]:
                del self._pending[i][stamp]
        self._due_ns = t_ns + self.period_ns
        return out

    # -- realtime ---------------------------------------------------------------------------------
    def stepped(self, t_end_ns: int) -> None:
        """Realtime: the plant stepped to ``t_end_ns`` and publishes samples stamped there."""
        self._steps.append(t_end_ns)
        if len(self._steps) > REALTIME_STEPS_KEPT:
            del self._steps[: len(self._steps) - REALTIME_STEPS_KEPT]

    def offer_latest(self, robot: int, receipt_ns: int, thrusts: np.ndarray, stamp_ns: int) -> str | None:
        """Hold the command received at ``receipt_ns``, stamped ``stamp_ns``; count it late if a step
        after the one whose samples it answers has already run. None if accepted, else the reason
        it is not ("out_of_order" or "future", counted)."""
        last_stamp = self._stamp_ns[robot]
        reason = ("out_of_order" if last_stamp is not None and stamp_ns < last_stamp
                  else "future" if stamp_ns > receipt_ns + self.period_ns else None)
        if reason is not None:
            self.reject(robot, reason)
            return reason
        self._stamp_ns[robot] = stamp_ns
        self._last[robot] = np.array(thrusts, dtype=float)
        self._last_ns[robot] = receipt_ns
        self.stats[robot].accepted += 1
        k = bisect.bisect_left(self._steps, stamp_ns)
        answered = self._steps[k] if k < len(self._steps) else stamp_ns  # not yet published: on time
        self._answered_ns[robot] = answered if self._answered_ns[robot] is None else max(answered, self._answered_ns[robot])
        if self._steps and self._steps[-1] > answered:
            self.stats[robot].late += 1
        return None

    def behind(self, t_start_ns: int) -> list[int]:
        """Realtime: the live robots (0-based) that have not answered the samples published at
        ``t_start_ns``, the start of the step about to run (it integrates without their command)."""
        return [i for i in range(self.robots) if self.live(i, t_start_ns)
                and self._last_ns[i] is not None and self._answered_ns[i] < t_start_ns]

    @property
    def commands_received(self) -> int:
        """Valid commands received, late or stale ones included."""
        return sum(s.accepted + s.stale for s in self.stats)

    @property
    def late_commands(self) -> int:
        """Commands that came too late for their period: stale ones in lockstep, late in realtime."""
        return sum(s.stale + s.late for s in self.stats)

    def take_latest(self, now_ns: int) -> np.ndarray:
        return np.array([self._apply_watchdog(i, now_ns) for i in range(self.robots)]).reshape(
            self.robots, N_THRUSTERS
        )

    # -- both -------------------------------------------------------------------------------------
    def age_s(self, robot: int, now_ns: int) -> float | None:
        ref = self._last_ns[robot]
        return None if ref is None else (now_ns - ref) * 1e-9

    def _apply_watchdog(self, robot: int, t_ns: int) -> np.ndarray:
        stats = self.stats[robot]
        ok = self._last_ns[robot] is not None and self.live(robot, t_ns)
        if not ok and not stats.zeroed and self._last_ns[robot] is not None:
            stats.watchdog_trips += 1
        stats.zeroed = not ok and self._last_ns[robot] is not None
        return self._last[robot].copy() if ok else np.zeros(N_THRUSTERS)

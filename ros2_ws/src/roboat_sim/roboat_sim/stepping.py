"""When the plant steps, to what time and with which commands: the stepping policy of both modes.

Lockstep (docs/interfaces.md, "The clock and the control cycle"): the period starting at the
core's time ``t_k`` runs once no live robot is missing its command for ``t_k``
(roboat_sim.command_buffer: a robot whose watchdog has tripped is not waited for). If some live
robot is still missing after ``lockstep_timeout_s`` of wall-clock waiting, the period runs anyway
on the buffer's held commands; that is counted, since such a run no longer depends on its seed
alone, and the step names who was missing.

Realtime: each tick steps the core up to the clock's now with the newest commands. A plant more
than ``max_catch_up_periods`` behind (an overloaded machine) first jumps, state frozen, to one
period before now, and counts the skipped time, instead of falling further behind. A step taken
while a live robot has not answered the previous step's samples counts as a missed period.

The policy takes the commands out of the buffer when it decides to step, so a returned
:class:`Step` is to be run at once. Wall-clock time enters only as the wait the caller measured.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from roboat_sim.command_buffer import CommandBuffer

REALTIME_MAX_CATCH_UP_PERIODS = 5  # a realtime plant further behind skips time (counted) instead


@dataclass(frozen=True)
class Step:
    """Step the core to ``t_end_ns`` holding ``commands`` (robots x 4, N)."""

    t_end_ns: int
    commands: np.ndarray
    skip_to_ns: int | None = None  # realtime: first move the core on to here without integrating
    missing: tuple[int, ...] = ()  # lockstep timeout: the live robots (0-based) that had not commanded

    @property
    def timed_out(self) -> bool:
        return bool(self.missing)


class SteppingPolicy:
    """Decides each step of one plant; counts lockstep timeouts and realtime-skipped time."""

    def __init__(self, commands: CommandBuffer, period_ns: int, lockstep_timeout_s: float,
                 max_catch_up_periods: int = REALTIME_MAX_CATCH_UP_PERIODS) -> None:
        self.commands = commands
        self.period_ns = period_ns
        self.lockstep_timeout_s = lockstep_timeout_s
        self.max_catch_up_periods = max_catch_up_periods
        self.lockstep_timeouts = 0
        self.realtime_skipped_s = 0.0
        self.realtime_missed_steps = 0  # steps while a live robot had missed a control period

    @property
    def missed_periods(self) -> int:
        """Periods the plant ran without some live robot's command for them: lockstep timeouts,
        and realtime steps while a robot had missed a control period (CommandBuffer.behind)."""
        return self.lockstep_timeouts + self.realtime_missed_steps

    # -- lockstep ---------------------------------------------------------------------------------
    def after_command(self, t_ns: int) -> Step | None:
        """A valid command has just arrived: the period starting at ``t_ns`` runs if it completed it."""
        return None if self.commands.missing(t_ns) else self._period(t_ns)

    def lockstep_tick(self, t_ns: int, waited_s: float) -> Step | None:
        """The wall-clock tick, ``waited_s`` after the previous step (or the start): run the period
        if nobody live is missing, or anyway once the wait exceeds the timeout; else keep waiting."""
        missing = self.commands.missing(t_ns)
        if not missing:
            return self._period(t_ns)
        if waited_s > self.lockstep_timeout_s:
            self.lockstep_timeouts += 1
            return self._period(t_ns, tuple(missing))
        return None

    def _period(self, t_ns: int, missing: tuple[int, ...] = ()) -> Step:
        return Step(t_ns + self.period_ns, self.commands.take_period(t_ns), missing=missing)

    # -- realtime ---------------------------------------------------------------------------------
    def realtime_tick(self, t_ns: int, now_ns: int) -> Step | None:
        """Step from the core's ``t_ns`` to ``now_ns`` (None if the core is not behind)."""
        behind = now_ns - t_ns
        if behind <= 0:
            return None
        skip_to = None
        if behind > self.max_catch_up_periods * self.period_ns:
            self.realtime_skipped_s += (behind - self.period_ns) * 1e-9
            skip_to = t_ns = now_ns - self.period_ns
        if self.commands.behind(t_ns):
            self.realtime_missed_steps += 1
        step = Step(now_ns, self.commands.take_latest(t_ns), skip_to_ns=skip_to)
        self.commands.stepped(now_ns)
        return step

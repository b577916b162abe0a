"""The plant's health: one status per concern (the clock, then each robot's commands).

The clock's status is about the simulator (hardware_id ``sim``), each robot's about that robot
(``r<k>``); keys carry their units. The clock's also states the environment preset and the water
current the plant applies (the constant one, or the environment's latest; [0, 0] in calm water),
so a recording says what the team was up against.

Rejected commands (roboat_sim.command_buffer.REJECT_REASONS): the clock's status carries the
total ``rejected_commands_count`` and one ``rejected_<reason>_count`` per reason, each robot's
its own ``rejected_count`` and ``<reason>_count``; ``commands_authenticated`` says whether the
plant checks the run's command tags; ``clock_backward_ignored_count`` the ``/clock`` messages
going back that the plant's time source ignored (only someone else publishes those).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from roboat_model.layout import robot_namespace
from roboat_runtime.diagnostics import OK, WARN, Status

from roboat_sim.command_buffer import REJECT_REASONS, CommandBuffer


@dataclass
class ClockStats:
    mode: str
    started: bool = False
    finished: bool = False
    sim_time_s: float = 0.0
    periods: int = 0
    lockstep_timeouts: int = 0
    lockstep_timeouts_reported: int = 0  # as of the previous report (warn while it grows)
    realtime_skipped_s: float = 0.0
    commands_received: int = 0  # valid commands, late and stale ones included
    late_commands: int = 0  # too late for their period (CommandBuffer.late_commands)
    missed_periods: int = 0  # run without some live robot's command (SteppingPolicy.missed_periods)
    realtime_factor: float = 0.0
    step_ms_mean: float = 0.0
    current_mps: tuple[float, float] = (0.0, 0.0)  # the plant's water current [v_x, v_y] in map
    environment: str = "none"  # the environment preset (roboat_sim.environment)
    rejected_by_reason: dict[str, int] = field(default_factory=lambda: dict.fromkeys(REJECT_REASONS, 0))
    commands_authenticated: bool = False  # the plant checks the run's command tags
    clock_backward_ignored: int = 0  # /clock messages going back (not the plant's), ignored


def clock_status(s: ClockStats) -> Status:
    level = WARN if s.lockstep_timeouts > s.lockstep_timeouts_reported or s.realtime_skipped_s > 0.0 else OK
    if s.finished:
        message = "finished"
    elif not s.started:
        message = "waiting for start"
    else:
        message = "running"
    values = {
        "mode": s.mode,
        "started": s.started,
        "finished": s.finished,
        "sim_time_s": s.sim_time_s,
        "periods_count": s.periods,
        "lockstep_timeouts_count": s.lockstep_timeouts,
        "realtime_skipped_s": s.realtime_skipped_s,
        "commands_received_count": s.commands_received,
        "late_commands_count": s.late_commands,
        "missed_periods_count": s.missed_periods,
        "commands_authenticated": s.commands_authenticated,
        "clock_backward_ignored_count": s.clock_backward_ignored,
        "rejected_commands_count": sum(s.rejected_by_reason.values()),
        **{f"rejected_{reason}_count": s.rejected_by_reason.get(reason, 0) for reason in REJECT_REASONS},
        "realtime_factor": s.realtime_factor,
        "step_ms_mean": s.step_ms_mean,
        "environment": s.environment,
        "current_x_mps": s.current_mps[0],
        "current_y_mps": s.current_mps[1],
    }
    return Status.from_values("clock", level, message, values, hardware_id="sim")


def robot_statuses(commands: CommandBuffer, saturated: list[int], now_ns: int) -> list[Status]:
    out = []
    for i, stats in enumerate(commands.stats):
        ns = robot_namespace(i + 1)
        age = commands.age_s(i, now_ns)
        if stats.zeroed:
            level, message = WARN, "watchdog: thrusters zeroed (commands stopped)"
        elif age is None:
            level, message = OK, "no command yet"
        else:
            level, message = OK, "commanded"
        values = {
            "accepted_count": stats.accepted,
            "rejected_count": stats.rejected,
            **{f"{reason}_count": getattr(stats, reason) for reason in REJECT_REASONS},
            "held_count": stats.held,
            "watchdog_trips_count": stats.watchdog_trips,
            "watchdog_zeroed": stats.zeroed,
            "command_age_s": age,
            "saturated_count": saturated[i],
        }
        out.append(Status.from_values(f"{ns} commands", level, message, values, hardware_id=ns))
    return out

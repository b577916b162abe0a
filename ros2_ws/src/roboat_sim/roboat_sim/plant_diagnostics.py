"""The plant's health report: one entry per concern (the clock, then each robot's commands).

The node turns each :class:`Report` into a ``diagnostic_msgs/DiagnosticStatus`` named
``"<node fqn>: <concern>"``; keys carry their units.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Mapping

from roboat_model.layout import robot_namespace

from roboat_sim.command_buffer import CommandBuffer

OK, WARN, ERROR = "ok", "warn", "error"


@dataclass(frozen=True)
class Report:
    concern: str
    hardware_id: str
    level: str
    message: str
    values: Mapping[str, object] = field(default_factory=dict)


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
    realtime_factor: float = 0.0
    step_ms_mean: float = 0.0


def clock_report(s: ClockStats) -> Report:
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
        "realtime_factor": s.realtime_factor,
        "step_ms_mean": s.step_ms_mean,
    }
    return Report("clock", "sim", level, message, values)


def robot_reports(commands: CommandBuffer, rejected: Mapping[str, int], saturated: list[int], now_ns: int) -> list[Report]:
    reports = []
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
            "rejected_count": rejected.get(ns, 0),
            "stale_count": stats.stale,
            "held_count": stats.held,
            "watchdog_trips_count": stats.watchdog_trips,
            "watchdog_zeroed": stats.zeroed,
            "command_age_s": age,
            "saturated_count": saturated[i],
        }
        reports.append(Report(f"{ns} commands", ns, level, message, values))
    return reports

"""The run's input and fault counters, read from the ``/diagnostics`` in its bag (pure).

Every node's counters are cumulative, so a status's total is the largest value it reported. Each
metric is a sum over the statuses that carry its key (docs/outputs.md lists them):

* ``rejected_commands``: ``rejected_count`` of the plant's per-robot statuses (``"<node>: r<k>
  commands"``): every command the plant refused, whatever the reason. A node that counts a new
  reason adds it to its ``rejected_count`` (the total) and may say it apart in
  ``rejected_<reason>_count``; the total here then includes it;
* ``rejected_measurements``: ``rejected_count`` of the EKFs' sensor statuses (``"/r<k>/ekf:
  odometry"``, ``"... imu"``): measurements refused as malformed, non-finite, gated, too old or
  duplicated;
* ``rejected_by_status``: every status with a non-zero ``rejected_count``, by name (the leader's
  and the followers' rejected estimates and references too);
* ``watchdog_trips``: ``watchdog_trips_count`` of the plant's per-robot statuses (a robot's
  thrusters zeroed because its commands stopped);
* ``solver_failures``: ``failures`` of the leader's ``nmpc`` status.

None where no status carries the key (no plant with ``--plant none``; a run of an older version).
"""

from __future__ import annotations

import re
from typing import Iterable

Diagnostics = Iterable[tuple[float, str, dict[str, str]]]

REJECTED_KEY = "rejected_count"
WATCHDOG_KEY = "watchdog_trips_count"
SOLVER_FAILURES_KEY = "failures"
_ROBOT_COMMANDS = re.compile(r"^r\d+ commands$")
EKF_SENSORS = ("odometry", "imu")


def totals(diagnostics: Diagnostics) -> dict[tuple[str, str], int]:
    """(status name, key) -> the largest integer value it reported."""
    out: dict[tuple[str, str], int] = {}
    for _t, name, values in diagnostics:
        for key, text in values.items():
            try:
                value = int(text)
            except ValueError:
                continue
            if value > out.get((name, key), -1):
                out[(name, key)] = value
    return out


def _split(name: str) -> tuple[str, str]:
    """"<node>: <concern>" -> (node's last name, concern)."""
    node, _, concern = name.partition(": ")
    return node.rstrip("/").rsplit("/", 1)[-1], concern


def _sum(found: dict[tuple[str, str], int], key: str, wanted) -> int | None:  # noqa: ANN001 - a predicate
    values = [v for (name, k), v in found.items() if k == key and wanted(*_split(name))]
    return sum(values) if values else None


def counter_metrics(diagnostics: Diagnostics) -> dict[str, object]:
    found = totals(diagnostics)
    return {
        "rejected_commands": _sum(found, REJECTED_KEY, lambda _node, concern: bool(_ROBOT_COMMANDS.match(concern))),
        "rejected_measurements": _sum(found, REJECTED_KEY,
                                      lambda node, concern: node == "ekf" and concern in EKF_SENSORS),
        "rejected_by_status": {name: v for (name, k), v in sorted(found.items()) if k == REJECTED_KEY and v > 0},
        "watchdog_trips": _sum(found, WATCHDOG_KEY, lambda _node, concern: bool(_ROBOT_COMMANDS.match(concern))),
        "solver_failures": _sum(found, SOLVER_FAILURES_KEY, lambda _node, concern: concern == "nmpc"),
    }

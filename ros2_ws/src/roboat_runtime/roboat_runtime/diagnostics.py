"""One node health report, as plain data: the type every node's health module returns.

A node reports one :class:`Status` per concern (a sensor, the solver, a robot's commands...);
``roboat_runtime.ros.diagnostics`` turns a list of them into a ``diagnostic_msgs/DiagnosticArray``.
Values are key/text pairs in the order the node wrote them, their text made by :func:`value_text`
so that every node writes numbers, flags and arrays the same way (units go in the keys).
"""

from __future__ import annotations

import math
import zlib
from dataclasses import dataclass
from enum import IntEnum
from typing import Mapping

import numpy as np


class Level(IntEnum):
    """The levels of diagnostic_msgs/DiagnosticStatus, with its numeric values."""

    OK = 0
    WARN = 1
    ERROR = 2
    STALE = 3


OK, WARN, ERROR, STALE = Level.OK, Level.WARN, Level.ERROR, Level.STALE

FLOAT_DIGITS = 6  # significant digits of a float's text


@dataclass(frozen=True)
class Status:
    """One concern's health: its level, a one-line message and its values as (key, text) pairs.

    ``hardware_id`` names the hardware the concern is about when that differs from the reporting
    node's own (the plant reports each robot's commands under that robot); empty means the node's.
    """

    concern: str
    level: Level
    message: str
    values: tuple[tuple[str, str], ...] = ()
    hardware_id: str = ""

    @property
    def healthy(self) -> bool:
        return self.level == OK

    def value(self, key: str) -> str:
        """The text of ``key``; KeyError if this status has no such value."""
        for k, text in self.values:
            if k == key:
                return text
        raise KeyError(key)

    def keys(self) -> tuple[str, ...]:
        return tuple(k for k, _ in self.values)

    @classmethod
    def from_values(cls, concern: str, level: Level, message: str, values: Mapping[str, object],
                    hardware_id: str = "") -> Status:
        """A status whose raw ``values`` (numbers, flags, arrays...) are turned into text, in order."""
        return cls(concern, Level(level), message, tuple((k, value_text(v)) for k, v in values.items()), hardware_id)


def value_text(value: object) -> str:
    """A diagnostics value's text: "true"/"false", floats to 6 significant digits ("nan", "inf"),
    arrays as "[a, b]" of their elements' texts, None as "", anything else ``str``."""
    if isinstance(value, (bool, np.bool_)):
        return "true" if value else "false"
    if isinstance(value, (float, np.floating)):
        return "nan" if math.isnan(value) else f"{float(value):.{FLOAT_DIGITS}g}"
    if isinstance(value, np.ndarray):
        return "[" + ", ".join(value_text(v) for v in value.reshape(-1).tolist()) + "]"
    if value is None:
        return ""
    return str(value)


def publish_phase_s(node_name: str, period_s: float) -> float:
    """Where in its period a node publishes its diagnostics, from its name (stable from run to
    run): a team's nodes spread their reports over the period instead of all sending one at the
    same instant, a burst of one message per node (131 at N = 65) that a recorder already behind
    on a loaded machine loses part of."""
    return (zlib.crc32(node_name.encode()) % 1000) / 1000.0 * period_s

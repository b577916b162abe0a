"""A controller's outgoing messages, serialised from fixed layouts (roboat_runtime.ros.cdr)."""

from __future__ import annotations

from typing import Iterable

import numpy as np

from roboat_runtime.contract import THRUSTER_NAMES
from roboat_runtime.ros.cdr import FixedLayout
from roboat_runtime.ros.convert import thrust_command_msg, wrench_msg


class ControlMessages:
    """A controller's ``thrusters/command`` and ``wrench`` for its frame, serialised from fixed
    layouts (roboat_runtime.ros.cdr): the bytes of ``thrust_command_msg`` and ``wrench_msg``,
    without building and converting two messages every period (docs/performance.md)."""

    def __init__(self, frame: str) -> None:
        self._command = FixedLayout(thrust_command_msg(0, frame, [0.0] * len(THRUSTER_NAMES)), ("effort",))
        self._wrench = FixedLayout(wrench_msg(0, frame, [0.0, 0.0, 0.0]),
                                   ("wrench.force.x", "wrench.force.y", "wrench.torque.z"))

    def command_data(self, stamp_ns: int, thrusts_n: Iterable[float]) -> bytes:
        return self._command.serialize(stamp_ns, np.asarray(list(thrusts_n), dtype=float))

    def wrench_data(self, stamp_ns: int, wrench: Iterable[float]) -> bytes:
        return self._wrench.serialize(stamp_ns, *(float(v) for v in wrench))

"""A controller's outgoing messages, serialised from fixed layouts (roboat_runtime.ros.cdr)."""

from __future__ import annotations

from typing import Iterable

import numpy as np

from roboat_runtime import command_auth
from roboat_runtime.contract import THRUSTER_NAMES
from roboat_runtime.ros.cdr import FixedLayout
from roboat_runtime.ros.convert import thrust_command_msg, wrench_msg

FROM_ENV = object()  # the default key: the run's, from command_auth.COMMAND_KEY_ENV


class ControlMessages:
    """A controller's ``thrusters/command`` and ``wrench`` for its frame, serialised from fixed
    layouts (roboat_runtime.ros.cdr): the bytes of ``thrust_command_msg`` and ``wrench_msg``,
    without building and converting two messages every period (docs/performance.md).

    With a command key (by default the run's, from the environment) every command's
    ``header.frame_id`` is ``<frame>#<tag>`` (roboat_runtime.command_auth), the tag over the
    robot namespace (the frame's first part), the stamp and the efforts; the tag has a fixed length,
    so it is written into the fixed layout like the stamp. Without a key the frame is bare."""

    def __init__(self, frame: str, key: bytes | None | object = FROM_ENV) -> None:
        self._key: bytes | None = command_auth.key_from_env() if key is FROM_ENV else key  # type: ignore[assignment]
        self._namespace = frame.split("/", 1)[0]
        command_frame = frame if self._key is None else command_auth.tagged_frame(frame, command_auth.PLACEHOLDER_TAG)
        template = thrust_command_msg(0, command_frame, [0.0] * len(THRUSTER_NAMES))
        self._command = FixedLayout(template, ("effort",))
        self._tag_offset = None
        if self._key is not None:
            blank = self._command.serialize(0, np.zeros(len(THRUSTER_NAMES)))
            needle = command_auth.PLACEHOLDER_TAG.encode()
            self._tag_offset = blank.find(needle)
            if self._tag_offset < 0 or blank.find(needle, self._tag_offset + 1) >= 0:
                raise ValueError("the command's tag placeholder is not found exactly once")
        self._wrench = FixedLayout(wrench_msg(0, frame, [0.0, 0.0, 0.0]),
                                   ("wrench.force.x", "wrench.force.y", "wrench.torque.z"))

    @property
    def authenticated(self) -> bool:
        return self._key is not None

    def command_data(self, stamp_ns: int, thrusts_n: Iterable[float]) -> bytes:
        thrusts = np.asarray(list(thrusts_n), dtype=float)
        data = self._command.serialize(stamp_ns, thrusts)
        if self._key is None:
            return data
        tag = command_auth.tag(self._key, self._namespace, stamp_ns, thrusts.astype("<f8").tobytes())
        buf = bytearray(data)
        buf[self._tag_offset:self._tag_offset + command_auth.TAG_HEX] = tag.encode()
        return bytes(buf)

    def wrench_data(self, stamp_ns: int, wrench: Iterable[float]) -> bytes:
        return self._wrench.serialize(stamp_ns, *(float(v) for v in wrench))

"""Messages of a fixed layout serialised once and patched per sample.

rclpy's ``publish(msg)`` converts the Python message field by field into C and serialises it on
every call: for a ``nav_msgs/Odometry`` that is about two thirds of the publish. A message whose
strings and sequence lengths never change (a robot's frames, the four thruster names) has the
same CDR layout on every sample, so the bytes are made once from a template and only the stamp
and the changing doubles are written into a copy; ``publish(bytes)`` sends them as they are. The
bytes equal what ``serialize_message`` makes of the filled message (tested), so subscribers and
the bag see no difference.

Where each field sits is found, not computed: the template is serialised once with a distinct
sentinel in every patched field, and each sentinel's bytes are looked up (found exactly once, or
the layout is refused).
"""

from __future__ import annotations

import copy
import struct
import sys
from typing import Any, Sequence

import numpy as np
from rclpy.serialization import serialize_message

NS_PER_S = 1_000_000_000
_STAMP = struct.Struct("<iI")  # builtin_interfaces/Time: int32 sec, uint32 nanosec
_SENTINEL_STAMP = (0x5A3C1E27, 0x2B4D6F18)


def _resolve(msg: Any, path: str) -> tuple[Any, str]:
    *parents, leaf = path.split(".")
    for name in parents:
        msg = getattr(msg, name)
    return msg, leaf


def _sentinel(k: int) -> float:
    """Doubles no real field holds and whose 8 bytes differ from each other's."""
    return -7.291e-301 * (k + 1) - 1.3e-307


class FixedLayout:
    """The CDR bytes of ``template`` with ``header.stamp`` and the float64 ``fields`` (dotted
    paths; a field may be a fixed-size float64 array) written per sample by :meth:`serialize`,
    the values in the order of ``fields`` (an array's as one array-like of its length)."""

    def __init__(self, template: Any, fields: Sequence[str], stamp: str | None = "header.stamp") -> None:
        if sys.byteorder != "little":  # the arrays are copied as the machine's doubles
            raise RuntimeError("FixedLayout needs a little-endian machine")
        probe = copy.deepcopy(template)
        sizes = []
        k = 0
        for path in fields:
            owner, leaf = _resolve(probe, path)
            current = getattr(owner, leaf)
            if isinstance(current, float):
                setattr(owner, leaf, _sentinel(k))
                sizes.append(1)
                k += 1
            else:
                n = len(current)
                setattr(owner, leaf, np.array([_sentinel(k + i) for i in range(n)], dtype=np.float64))
                sizes.append(n)
                k += n
        if stamp is not None:
            owner, leaf = _resolve(probe, stamp)
            time_msg = getattr(owner, leaf)
            time_msg.sec, time_msg.nanosec = _SENTINEL_STAMP
        data = serialize_message(probe)
        self._stamp_offset = self._find(data, _STAMP.pack(*_SENTINEL_STAMP), stamp) if stamp is not None else None
        self._fields: list[tuple[int, struct.Struct | None, int]] = []  # offset, scalar struct or None, length
        k = 0
        for path, n in zip(fields, sizes):
            offset = self._find(data, struct.pack(f"<{n}d", *(_sentinel(k + i) for i in range(n))), path)
            self._fields.append((offset, struct.Struct("<d") if n == 1 else None, n))
            k += n
        self._bytes = serialize_message(template)
        if len(self._bytes) != len(data):
            raise ValueError("the template's layout depends on the values")

    @staticmethod
    def _find(data: bytes, needle: bytes, what: str | None) -> int:
        offset = data.find(needle)
        if offset < 0 or data.find(needle, offset + 1) >= 0:
            raise ValueError(f"field {what!r} not found exactly once in the serialised template")
        return offset

    def serialize(self, stamp_ns: int | None, *values: Any) -> bytes:
        buf = bytearray(self._bytes)
        if self._stamp_offset is not None and stamp_ns is not None:
            _STAMP.pack_into(buf, self._stamp_offset, *divmod(stamp_ns, NS_PER_S))
        for (offset, scalar, n), value in zip(self._fields, values):
            if scalar is not None:
                scalar.pack_into(buf, offset, value)
            else:
                block = np.ascontiguousarray(value, dtype=np.float64)
                if block.size != n:
                    raise ValueError(f"expected {n} values, got {block.size}")
                buf[offset:offset + 8 * n] = block.tobytes()
        return bytes(buf)

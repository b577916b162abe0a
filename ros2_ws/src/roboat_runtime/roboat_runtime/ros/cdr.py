"""Messages of a fixed layout serialised once and patched per sample, and read without rclpy.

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

The reading side, :class:`StampedDoubles`: the contract's sensor and estimate messages (Imu,
Odometry, AccelWithCovarianceStamped) are on the wire a stamp, one or two strings (the frames)
and then only float64 fields. Reading those from the bytes of a raw subscription takes one
``numpy.frombuffer`` instead of rclpy's deserialisation into nested Python objects (the nodes
read a handful of the doubles; docs/performance.md). Anything not little-endian plain CDR is
deserialised by rclpy and read field by field into the same values, so a foreign publisher's
message means the same; bytes that are not a well-formed message raise :class:`MalformedMessage`.
"""

from __future__ import annotations

import copy
import struct
import sys
from typing import Any, Sequence

import numpy as np
from rclpy.serialization import deserialize_message, serialize_message
from rosgraph_msgs.msg import Clock
from sensor_msgs.msg import JointState

from roboat_runtime.ros.convert import NS_PER_S, stamp_to_ns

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


def _fill_sentinels(probe: Any, fields: Sequence[str]) -> list[int]:
    """Write a distinct sentinel into every float64 field of ``probe`` (in order, an array's
    element by element); each field's number of doubles."""
    sizes = []
    k = 0
    for path in fields:
        owner, leaf = _resolve(probe, path)
        current = getattr(owner, leaf)
        if isinstance(current, float):
            setattr(owner, leaf, _sentinel(k))
            sizes.append(1)
        else:
            setattr(owner, leaf, np.array([_sentinel(k + i) for i in range(len(current))], dtype=np.float64))
            sizes.append(len(current))
        k += sizes[-1]
    return sizes


def _message_size(data: bytes, template: Any, at_least: int) -> int:
    """The length of the message in ``data``: ``serialize_message`` may return bytes past its end
    (for a JointState, 8 bytes of whatever its buffer held), which a strict reader refuses. It
    is the shortest prefix that deserialises into the template (a shorter one cannot be read)."""
    for size in range(at_least, len(data) + 1):
        try:
            if deserialize_message(data[:size], type(template)) == template:
                return size
        except Exception:  # noqa: BLE001 - too short: rclpy raises for a truncated buffer
            continue
    raise ValueError("the serialised template does not read back as the template")


class FixedLayout:
    """The CDR bytes of ``template`` with ``header.stamp`` and the float64 ``fields`` (dotted
    paths; a field may be a fixed-size float64 array) written per sample by :meth:`serialize`,
    the values in the order of ``fields`` (an array's as one array-like of its length)."""

    def __init__(self, template: Any, fields: Sequence[str], stamp: str | None = "header.stamp") -> None:
        if sys.byteorder != "little":  # the arrays are copied as the machine's doubles
            raise RuntimeError("FixedLayout needs a little-endian machine")
        probe = copy.deepcopy(template)
        sizes = _fill_sentinels(probe, fields)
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
        last_end = max([offset + 8 * n for offset, _, n in self._fields]
                       + ([self._stamp_offset + _STAMP.size] if self._stamp_offset is not None else []))
        self._bytes = self._bytes[:_message_size(self._bytes, template, last_end)]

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


class MalformedMessage(ValueError):
    """Bytes that are not a well-formed serialised message of the expected type."""


_CDR_LE = b"\x00\x01"  # the encapsulation of little-endian plain CDR (what ROS 2's rmw write)
_ENCAPSULATION = 4  # CDR aligns relative to the end of the encapsulation header
_U32 = struct.Struct("<I")


def _values_of(msg: Any, fields: Sequence[str]) -> np.ndarray:
    parts = []
    for path in fields:
        owner, leaf = _resolve(msg, path)
        parts.append(np.asarray(getattr(owner, leaf), dtype=np.float64).reshape(-1))
    return np.concatenate(parts)


class StampedDoubles:
    """A message type whose wire form is ``header.stamp``, the strings ``strings`` (dotted
    paths, in wire order) and then only the float64 ``fields`` (dotted paths in wire order; a
    field may be a fixed-size array). :meth:`read` gives (stamp [ns], the strings, the doubles
    as one read-only array in the order of ``fields``). The constructor checks the claim on a
    serialised probe, so a wrong field list is refused, not misread."""

    def __init__(self, msg_class: Any, strings: Sequence[str], fields: Sequence[str]) -> None:
        if sys.byteorder != "little":
            raise RuntimeError("StampedDoubles needs a little-endian machine")
        self.msg_class = msg_class
        self.strings = tuple(strings)
        self.fields = tuple(fields)
        probe = msg_class()
        for k, path in enumerate(self.strings):
            owner, leaf = _resolve(probe, path)
            setattr(owner, leaf, "f" * (k + 3))
        self.size = sum(_fill_sentinels(probe, self.fields))
        probe.header.stamp.sec, probe.header.stamp.nanosec = _SENTINEL_STAMP
        expected = (_SENTINEL_STAMP[0] * NS_PER_S + _SENTINEL_STAMP[1],
                    tuple("f" * (k + 3) for k in range(len(self.strings))),
                    [_sentinel(i) for i in range(self.size)])
        try:
            stamp_ns, texts, values = self.read(serialize_message(probe))
            found = (stamp_ns, texts, values.tolist())
        except MalformedMessage:
            found = None
        if found != expected:
            raise ValueError(f"{msg_class.__name__}: the wire form is not the stamp, {self.strings} and {self.fields}")

    def read(self, data: bytes) -> tuple[int, tuple[str, ...], np.ndarray]:
        if data[:2] != _CDR_LE:
            return self._read_any(data)
        name = self.msg_class.__name__
        try:
            sec, nanosec = _STAMP.unpack_from(data, _ENCAPSULATION)
            pos = _ENCAPSULATION + 8
            texts = []
            for _ in self.strings:
                text, pos = _string_at(data, pos, name)
                texts.append(text)
        except (struct.error, IndexError, UnicodeDecodeError) as err:
            raise MalformedMessage(f"malformed {name}: {err}") from None
        pos += -(pos - _ENCAPSULATION) % 8
        end = pos + 8 * self.size
        if len(data) < end:  # bytes past the end are ignored, as rclpy's deserialisation does
            raise MalformedMessage(f"malformed {name}: {len(data)} bytes, expected {end}")
        values = np.frombuffer(data, dtype="<f8", count=self.size, offset=pos)
        return sec * NS_PER_S + nanosec, tuple(texts), values

    def _read_any(self, data: bytes) -> tuple[int, tuple[str, ...], np.ndarray]:
        """Any encapsulation rclpy reads: deserialise, then the same values field by field."""
        return self.values(_deserialize(data, self.msg_class))

    def values(self, msg: Any) -> tuple[int, tuple[str, ...], np.ndarray]:
        """What :meth:`read` gives for the serialised ``msg``, read from the message object."""
        texts = tuple(getattr(*_resolve(msg, path)) for path in self.strings)
        return stamp_to_ns(msg.header.stamp), texts, _values_of(msg, self.fields)


def _deserialize(data: bytes, msg_class: Any) -> Any:
    """rclpy's deserialisation (any encapsulation it reads); bad bytes raise MalformedMessage."""
    try:
        return deserialize_message(data, msg_class)
    except Exception as err:  # noqa: BLE001 - rclpy raises several kinds for bad bytes
        raise MalformedMessage(f"malformed {msg_class.__name__}: {err}") from None


def _string_at(data: bytes, pos: int, what: str) -> tuple[str, int]:
    """The CDR string at ``pos`` (aligned to 4 first) and the position after it."""
    pos += -(pos - _ENCAPSULATION) % 4
    (length,) = _U32.unpack_from(data, pos)
    pos += 4
    if length < 1 or data[pos + length - 1] != 0:
        raise MalformedMessage(f"malformed {what}: a string without its terminating NUL")
    return data[pos:pos + length - 1].decode("utf-8"), pos + length


def _doubles_at(data: bytes, pos: int) -> tuple[np.ndarray, int]:
    """The CDR sequence of float64 at ``pos`` and the position after it."""
    pos += -(pos - _ENCAPSULATION) % 4
    (count,) = _U32.unpack_from(data, pos)
    pos += 4
    if count:
        pos += -(pos - _ENCAPSULATION) % 8
    if pos + 8 * count > len(data):
        raise MalformedMessage(f"malformed JointState: a sequence of {count} doubles past the end")
    return np.frombuffer(data, dtype="<f8", count=count, offset=pos), pos + 8 * count


def read_joint_state(data: bytes) -> tuple[int, str, list[str], np.ndarray]:
    """(stamp [ns], frame, names, efforts) of a serialised sensor_msgs/JointState (the contract's
    thruster commands), without building the message; other encapsulations through rclpy. Bytes
    past the message's end are ignored, as rclpy's deserialisation does (its serialize_message
    returns some for a JointState)."""
    if data[:2] != _CDR_LE:
        msg = _deserialize(data, JointState)
        return stamp_to_ns(msg.header.stamp), msg.header.frame_id, list(msg.name), np.asarray(msg.effort, dtype=np.float64)
    try:
        sec, nanosec = _STAMP.unpack_from(data, _ENCAPSULATION)
        frame, pos = _string_at(data, _ENCAPSULATION + 8, "JointState")
        pos += -(pos - _ENCAPSULATION) % 4
        (count,) = _U32.unpack_from(data, pos)
        pos += 4
        if count > len(data):
            raise MalformedMessage(f"malformed JointState: {count} names in {len(data)} bytes")
        names = []
        for _ in range(count):
            name, pos = _string_at(data, pos, "JointState")
            names.append(name)
        _position, pos = _doubles_at(data, pos)
        _velocity, pos = _doubles_at(data, pos)
        effort, pos = _doubles_at(data, pos)
    except (struct.error, IndexError, UnicodeDecodeError) as err:
        raise MalformedMessage(f"malformed JointState: {err}") from None
    return sec * NS_PER_S + nanosec, frame, names, effort


def clock_ns(data: bytes) -> int:
    """The time [ns] of a serialised rosgraph_msgs/Clock (a builtin_interfaces/Time)."""
    if data[:2] != _CDR_LE:
        return stamp_to_ns(_deserialize(data, Clock).clock)
    try:
        sec, nanosec = _STAMP.unpack_from(data, _ENCAPSULATION)
    except struct.error as err:
        raise MalformedMessage(f"malformed Clock: {err}") from None
    return sec * NS_PER_S + nanosec

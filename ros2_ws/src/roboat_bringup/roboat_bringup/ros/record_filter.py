"""What the recorder keeps out of the run's topics: non-finite values and unauthenticated commands.

A rejected input is counted by the node that rejects it; the bag must not carry it either, or a
reader of the run sees values no node used (issue 21, "the record stays true").

Non-finite values, cheaply: the message types of the run's busy topics are read from their
bytes (roboat_runtime.ros.cdr): a type whose wire form is a stamped header, strings and then only
float64 fields (Imu, Odometry, AccelWithCovarianceStamped, WrenchStamped, AccelStamped; found
from the type itself) through :class:`StampedDoubles`, JointState and PoseArray by their
sequences; then one dot product of the doubles with zeros (NaN exactly when one of them is NaN
or infinite; a fifth of ``numpy.isfinite``'s cost on these short arrays). Any other type with a
float field is deserialised and checked field by field; a type without one is not looked at.

Commands: with the run's key (roboat_runtime.command_auth) a ``/r<k>/thrusters/command`` is
recorded only if its tag verifies for robot r<k> (a malformed one cannot: rejected as well).
A message of a float type that rclpy cannot deserialise is rejected as malformed.
"""

from __future__ import annotations

import math
import re
import struct
import warnings
from collections import Counter
from functools import lru_cache
from typing import Any, Callable

import numpy as np

from roboat_runtime import command_auth
from roboat_runtime.ros.cdr import MalformedMessage, StampedDoubles
from roboat_sim.ros.command_reader import read_command, verify_command
from roboat_sim.thrust_command import BadCommand

_CDR_LE = b"\x00\x01"
_ENCAPSULATION = 4
_U32 = struct.Struct("<I")
_COMMAND = re.compile(r"^/(r\d+)/thrusters/command$")
_FLOAT64 = {"double", "float64"}
_FLOAT32 = {"float", "float32"}
REASONS = ("non_finite", "unauthenticated", "malformed")
_DESERIALIZE = object()


# NaN * 0 in the dot product is the point, not a mistake to warn about (the warning is numpy's)
warnings.filterwarnings("ignore", message="invalid value encountered in dot", category=RuntimeWarning)


@lru_cache(maxsize=64)
def _zeros(n: int) -> np.ndarray:
    return np.zeros(n)


def doubles_finite(values: np.ndarray) -> bool:
    """Every double finite: x * 0 is 0 for a finite x and NaN for NaN and +-inf, so the dot product
    with zeros is NaN exactly when one is not (no overflow, unlike a sum)."""
    return math.isfinite(values.dot(_zeros(len(values))))


def all_finite(msg: Any) -> bool:
    """Every float field of a deserialised ROS message (nested, in sequences and arrays) is finite."""
    if isinstance(msg, float):
        return math.isfinite(msg)
    if isinstance(msg, np.ndarray):
        return msg.dtype.kind != "f" or bool(np.all(np.isfinite(msg)))
    if isinstance(msg, (list, tuple)):
        return all(all_finite(v) for v in msg)
    if hasattr(msg, "get_fields_and_field_types"):
        return all(all_finite(getattr(msg, name)) for name in msg.get_fields_and_field_types())
    if hasattr(msg, "typecode"):  # array.array of a sequence field
        return msg.typecode not in "fd" or all(math.isfinite(v) for v in msg)
    return True


def _base(field_type: str) -> tuple[str, bool]:
    """(element type, is a sequence or array) of a field type."""
    base = re.sub(r"^sequence<([^,>]+)(,\s*\d+)?>$", r"\1", field_type)
    many = base != field_type or bool(re.search(r"\[\d*\]$", base))
    return re.sub(r"\[\d*\]$", "", base), many


def _message(type_name: str) -> Any:
    pkg, name = type_name.split("/", 1)
    return getattr(__import__(f"{pkg}.msg", fromlist=[name]), name)


def flat_fields(msg_class: Any, prefix: str = "") -> list[tuple[str, str, bool]]:
    """(dotted path, element type, is a sequence or array) of every leaf field, in wire order."""
    out = []
    for name, field_type in msg_class.get_fields_and_field_types().items():
        base, many = _base(field_type)
        if "/" in base and not many:
            out.extend(flat_fields(_message(base), f"{prefix}{name}."))
        else:
            out.append((f"{prefix}{name}", base, many))
    return out


def float_kinds(msg_class: Any) -> set[str]:
    """The float kinds ("float64", "float32") anywhere in a message type."""
    kinds: set[str] = set()
    for _path, base, _many in flat_fields(msg_class):
        if base in _FLOAT64:
            kinds.add("float64")
        elif base in _FLOAT32:
            kinds.add("float32")
        elif "/" in base:
            kinds |= float_kinds(_message(base))
    return kinds


def stamped_doubles(msg_class: Any) -> StampedDoubles | None:
    """A reader of a type whose wire form is header (stamp, frame_id), strings and then only
    float64 fields (arrays of a fixed size included); None for any other type."""
    fields = flat_fields(msg_class)
    head = [path for path, _b, _m in fields[:3]]
    if head != ["header.stamp.sec", "header.stamp.nanosec", "header.frame_id"]:
        return None
    rest = fields[3:]
    strings = ["header.frame_id"]
    while rest and rest[0][1] == "string" and not rest[0][2]:
        strings.append(rest.pop(0)[0])
    if not rest or any(base not in _FLOAT64 for _p, base, _m in rest):
        return None
    if any(many and "[" not in msg_class_field_type(msg_class, path) for path, _b, many in rest):
        return None  # a sequence of doubles has no fixed size
    try:
        return StampedDoubles(msg_class, strings, [path for path, _b, _m in rest])
    except ValueError:
        return None


def msg_class_field_type(msg_class: Any, path: str) -> str:
    *parents, leaf = path.split(".")
    cls = msg_class
    for name in parents:
        cls = _message(cls.get_fields_and_field_types()[name])
    return cls.get_fields_and_field_types()[leaf]


def _string_end(data: bytes, pos: int) -> int:
    pos += -(pos - _ENCAPSULATION) % 4
    (length,) = _U32.unpack_from(data, pos)
    return pos + 4 + length


def pose_array_doubles(data: bytes) -> np.ndarray:
    """The doubles of a serialised geometry_msgs/PoseArray (7 per pose)."""
    pos = _string_end(data, _ENCAPSULATION + 8)
    pos += -(pos - _ENCAPSULATION) % 4
    (count,) = _U32.unpack_from(data, pos)
    pos += 4
    pos += -(pos - _ENCAPSULATION) % 8
    if pos + 56 * count > len(data):
        raise MalformedMessage("malformed PoseArray: poses past the end")
    return np.frombuffer(data, dtype="<f8", count=7 * count, offset=pos)


def joint_state_doubles(data: bytes) -> np.ndarray:
    """position, velocity and effort of a serialised sensor_msgs/JointState, concatenated."""
    pos = _string_end(data, _ENCAPSULATION + 8)
    pos += -(pos - _ENCAPSULATION) % 4
    (count,) = _U32.unpack_from(data, pos)
    pos += 4
    if count > len(data):
        raise MalformedMessage("malformed JointState: too many names")
    for _ in range(count):
        pos = _string_end(data, pos)
    parts = []
    for _ in range(3):
        pos += -(pos - _ENCAPSULATION) % 4
        (n,) = _U32.unpack_from(data, pos)
        pos += 4
        if n:
            pos += -(pos - _ENCAPSULATION) % 8
        if pos + 8 * n > len(data):
            raise MalformedMessage("malformed JointState: doubles past the end")
        parts.append(np.frombuffer(data, dtype="<f8", count=n, offset=pos))
        pos += 8 * n
    return np.concatenate(parts)


_READERS: dict[str, Callable[[bytes], np.ndarray]] = {
    "PoseArray": pose_array_doubles, "JointState": joint_state_doubles,
}


class RecordFilter:
    """``reject(topic, msg_class, data)``: the reason not to record a message, or None; counted
    per reason and topic in ``counts``."""

    def __init__(self, key: bytes | None, deserialize: Callable[[bytes, Any], Any]) -> None:
        self.key = key
        self._deserialize = deserialize
        self._plans: dict[Any, Any] = {}
        self.counts: dict[str, Counter[str]] = {reason: Counter() for reason in REASONS}

    def reject(self, topic: str, msg_class: Any, data: bytes) -> str | None:
        # values first, as the plant checks them: a NaN command is non-finite whoever sent it
        reason = self._finite_reason(msg_class, data) or self._command_reason(topic, data)
        if reason is not None:
            self.counts[reason][topic] += 1
        return reason

    def _command_reason(self, topic: str, data: bytes) -> str | None:
        match = _COMMAND.match(topic)
        if self.key is None or match is None:
            return None
        try:  # the plant's own reading and check (roboat_sim.thrust_command)
            t, frame, thrusts = read_command(data)
            verify_command(self.key, match.group(1), t, frame, thrusts)
        except (BadCommand, command_auth.UnauthenticatedCommand):
            return "unauthenticated"
        return None

    def _finite_reason(self, msg_class: Any, data: bytes) -> str | None:
        if msg_class not in self._plans:
            self._plans[msg_class] = self._plan(msg_class)
        plan = self._plans[msg_class]
        if plan is None:
            return None
        if data[:2] == _CDR_LE and plan is not _DESERIALIZE:
            try:
                values = plan(data)
            except (MalformedMessage, struct.error, IndexError, ValueError):
                return "malformed"
            return None if doubles_finite(values) else "non_finite"
        try:
            msg = self._deserialize(data, msg_class)
        except Exception:  # noqa: BLE001 - rclpy raises several kinds for bad bytes
            return "malformed"
        return None if all_finite(msg) else "non_finite"

    @staticmethod
    def _plan(msg_class: Any) -> Any:
        """How to check a type: None (no float field), a reader of its doubles, or _DESERIALIZE."""
        kinds = float_kinds(msg_class)
        if not kinds:
            return None
        if kinds == {"float64"}:
            reader = stamped_doubles(msg_class)
            if reader is not None:
                return lambda data: reader.read(data)[2]
            if msg_class.__name__ in _READERS and msg_class.__module__.split(".")[0] in ("geometry_msgs", "sensor_msgs"):
                return _READERS[msg_class.__name__]
        return _DESERIALIZE

    @property
    def total(self) -> int:
        return sum(sum(c.values()) for c in self.counts.values())

    def summary(self) -> dict[str, dict[str, int]]:
        return {reason: dict(sorted(c.items())) for reason, c in self.counts.items()}

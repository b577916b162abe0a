"""The bag's ``/tf`` records, from the truth and estimate messages the recorder keeps (pure).

tf2_msgs has no Python wheel, so no node of the run can publish a ``tf2_msgs/msg/TFMessage``;
the recorder derives the records from bytes it already receives and writes them into the bag
(docs/design.md, "A bag a viewer can place"). The frames (REP-105, roboat_runtime.contract):

* ``map -> r<k>/base_link``: the plant's truth, ``/sim/modules/poses`` (``poses[k-1]`` is r<k>);
* ``map -> structure``: the structure's centre of mass, ``/sim/structure/odom``;
* ``map -> r<k>/ekf/base_link``: robot r<k>'s own estimate, ``/r<k>/ekf/odom``. A frame of its
  own because a tf frame has one parent and the truth and the estimate are two poses of one body;
  named after the topic it comes from, under the robot's namespace.

Entry points: :func:`read_pose_array` and :func:`read_odometry_pose` (message bytes -> stamp,
frames, poses), :func:`encode_tf_message` (transforms -> TFMessage bytes). The little-endian plain
CDR that ROS 2's rmw write is read by offset (the header, the strings, then the pose's seven
float64 in wire order x y z qx qy qz qw, which is also a Transform's); any other encapsulation
goes through rosbags' deserialiser. TFMessage is written as little-endian plain CDR; rosbags
reads it back equal (tests/unit/test_bag_tf.py). Bytes that are not a well-formed message raise
:class:`BadTransform`, and so does a pose whose quaternion is not a rotation.
"""

from __future__ import annotations

import math
import struct
from functools import lru_cache
from typing import Any, NamedTuple, Sequence

from roboat_model.layout import robot_namespace

TF_TOPIC = "/tf"
TF_TYPE = "tf2_msgs/msg/TFMessage"
POSE_ARRAY_TYPE = "geometry_msgs/msg/PoseArray"
ODOMETRY_TYPE = "nav_msgs/msg/Odometry"
NS_PER_S = 1_000_000_000
# |q| this far from 1 is not a rotation: tf2 refuses it, a viewer would draw nonsense
QUATERNION_NORM_TOLERANCE = 1e-3

_CDR_LE = b"\x00\x01"
_HEADER_LE = b"\x00\x01\x00\x00"
_ENCAPSULATION = 4  # CDR aligns relative to the end of the encapsulation header
_STAMP = struct.Struct("<iI")
_U32 = struct.Struct("<I")
_POSE = struct.Struct("<7d")


class BadTransform(ValueError):
    """Bytes that give no transform: not a well-formed message, or not a rotation."""


Pose7 = tuple[float, ...]  # x y z [m], qx qy qz qw: a Pose's wire order, and a Transform's


class Transform(NamedTuple):
    stamp_ns: int
    parent: str  # header.frame_id
    child: str  # child_frame_id
    pose: Pose7


def estimate_frame(robot_index: int) -> str:
    """The frame of robot r<k>'s own estimate, ``r<k>/ekf/base_link``."""
    return f"{robot_namespace(robot_index)}/ekf/base_link"


# -- reading ---------------------------------------------------------------------------------
def _aligned(pos: int, size: int) -> int:
    return pos + (-(pos - _ENCAPSULATION) % size)


def _string(data: bytes, pos: int) -> tuple[str, int]:
    pos = _aligned(pos, 4)
    (length,) = _U32.unpack_from(data, pos)
    end = pos + 4 + length
    if length < 1 or end > len(data) or data[end - 1] != 0:
        raise BadTransform(f"a string of {length} bytes at {pos} does not fit or is not terminated")
    return data[pos + 4:end - 1].decode(), end


def _header(data: bytes) -> tuple[int, str, int]:
    sec, nanosec = _STAMP.unpack_from(data, _ENCAPSULATION)
    frame, pos = _string(data, _ENCAPSULATION + _STAMP.size)
    return sec * NS_PER_S + nanosec, frame, pos


def read_pose_array(data: bytes) -> tuple[int, str, list[Pose7]]:
    """(stamp [ns], header.frame_id, the poses) of a ``geometry_msgs/msg/PoseArray``."""
    if bytes(data[:2]) != _CDR_LE:
        msg = _deserialize(bytes(data), POSE_ARRAY_TYPE)
        return _stamp_ns(msg.header.stamp), msg.header.frame_id, [_pose_values(p) for p in msg.poses]
    try:
        stamp_ns, frame, pos = _header(data)
        pos = _aligned(pos, 4)
        (count,) = _U32.unpack_from(data, pos)
        pos = _aligned(pos + 4, 8)
        if pos + count * _POSE.size > len(data):
            raise BadTransform(f"PoseArray of {count} poses in {len(data)} bytes")
        poses = list(_POSE.iter_unpack(data[pos:pos + count * _POSE.size]))
    except (struct.error, UnicodeDecodeError, ValueError) as err:
        raise BadTransform(f"malformed PoseArray: {err}") from None
    return stamp_ns, frame, poses


def read_odometry_pose(data: bytes) -> tuple[int, str, str, Pose7]:
    """(stamp [ns], header.frame_id, child_frame_id, pose.pose) of a ``nav_msgs/msg/Odometry``."""
    if bytes(data[:2]) != _CDR_LE:
        msg = _deserialize(bytes(data), ODOMETRY_TYPE)
        return _stamp_ns(msg.header.stamp), msg.header.frame_id, msg.child_frame_id, _pose_values(msg.pose.pose)
    try:
        stamp_ns, frame, pos = _header(data)
        child, pos = _string(data, pos)
        pos = _aligned(pos, 8)
        if pos + _POSE.size > len(data):
            raise BadTransform(f"Odometry of {len(data)} bytes has no pose")
        pose = _POSE.unpack_from(data, pos)
    except (struct.error, UnicodeDecodeError, ValueError) as err:
        raise BadTransform(f"malformed Odometry: {err}") from None
    return stamp_ns, frame, child, pose


def _stamp_ns(stamp: Any) -> int:
    return int(stamp.sec) * NS_PER_S + int(stamp.nanosec)


def _pose_values(pose: Any) -> Pose7:
    p, q = pose.position, pose.orientation
    return tuple(float(v) for v in (p.x, p.y, p.z, q.x, q.y, q.z, q.w))


@lru_cache(maxsize=1)
def typestore() -> Any:
    """rosbags' type store of ROS 2 Jazzy (knows tf2_msgs, which no wheel here provides)."""
    from rosbags.typesys import Stores, get_typestore

    return get_typestore(Stores.ROS2_JAZZY)


def _deserialize(data: bytes, msg_type: str) -> Any:
    try:
        return typestore().deserialize_cdr(data, msg_type)
    except Exception as err:  # noqa: BLE001 - rosbags raises several kinds for bad bytes
        raise BadTransform(f"malformed {msg_type}: {err}") from None


# -- transforms ------------------------------------------------------------------------------
def checked(stamp_ns: int, parent: str, child: str, pose: Pose7) -> Transform:
    """The transform ``parent -> child``, refused if it has no parent frame, a position that is not
    finite or no rotation (a NaN fails both comparisons)."""
    x, y, z, qx, qy, qz, qw = pose
    if not parent:
        raise BadTransform(f"{child}: no header.frame_id to attach it to")
    if not math.isfinite(x + y + z):
        raise BadTransform(f"{child}: non-finite position")
    norm2 = qx * qx + qy * qy + qz * qz + qw * qw
    if not abs(norm2 - 1.0) <= 2 * QUATERNION_NORM_TOLERANCE:  # |q|^2 - 1 = 2 (|q| - 1) near 1
        raise BadTransform(f"{child}: quaternion of norm {math.sqrt(norm2):.6g} is not a rotation")
    return Transform(stamp_ns, parent, child, pose)


def truth_transforms(data: bytes, frames: Sequence[str]) -> tuple[list[Transform], int]:
    """``map -> frames[k]`` for every pose of a PoseArray (poses[k] is the frame's body), and how
    many poses gave none (not a rotation, or more poses than frames)."""
    stamp_ns, parent, poses = read_pose_array(data)
    out, bad = [], 0
    for k, pose in enumerate(poses):
        if k >= len(frames):
            bad += len(poses) - k
            break
        try:
            out.append(checked(stamp_ns, parent, frames[k], pose))
        except BadTransform:
            bad += 1
    return out, bad


def odometry_transform(data: bytes, child: str) -> Transform:
    """``header.frame_id -> child`` from an Odometry's pose (the child is the caller's: a frame
    named by the topic, not by what the sender wrote)."""
    stamp_ns, parent, _child, pose = read_odometry_pose(data)
    return checked(stamp_ns, parent, child, pose)


# -- writing ---------------------------------------------------------------------------------
@lru_cache(maxsize=4096)
def _string_bytes(text: str) -> bytes:
    raw = text.encode()
    return _U32.pack(len(raw) + 1) + raw + b"\x00"


def _pad(buf: bytearray, size: int) -> None:
    buf += b"\x00" * (-(len(buf) - _ENCAPSULATION) % size)


def encode_tf_message(transforms: Sequence[Transform]) -> bytes:
    """The CDR bytes (little-endian, plain) of a ``tf2_msgs/msg/TFMessage`` holding ``transforms``."""
    buf = bytearray(_HEADER_LE)
    buf += _U32.pack(len(transforms))
    for stamp_ns, parent, child, pose in transforms:
        _pad(buf, 4)
        buf += _STAMP.pack(*divmod(stamp_ns, NS_PER_S))
        buf += _string_bytes(parent)
        _pad(buf, 4)
        buf += _string_bytes(child)
        _pad(buf, 8)
        buf += _POSE.pack(*pose)
    return bytes(buf)

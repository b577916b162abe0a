"""Authenticated thruster commands: who may command a boat (docs/security.md).

rclpy gives a subscriber no publisher identity (Jazzy's MessageInfo carries timestamps and
sequence numbers only), so a command proves its origin itself. The orchestrator makes one secret
key per run (``os.urandom(32)``) and hands it, hex, in the environment variable
:data:`COMMAND_KEY_ENV` to the plant, the controllers and the recorder only. A controller tags each
``thrusters/command`` with a truncated HMAC-SHA256 over (robot namespace, header stamp [ns], the
four efforts in the contract's thruster order as little-endian float64), carried in
``header.frame_id`` after the frame: ``r2/base_link#<32 hex digits>``. The tag has a fixed
length, so the command's fixed CDR layout holds. Tagging the namespace makes r1's command useless
on r2's topic; tagging the stamp makes an old command useless in another period.

A plant or driver given the key accepts only commands whose tag verifies; without a key (a node
started by hand) it accepts every well-formed command and says once that it does not check.
Pure: no rclpy (a driver author can use it, ``--plant none``).
"""

from __future__ import annotations

import hmac
import os
import struct
from typing import Mapping, Sequence

COMMAND_KEY_ENV = "ROBOAT_COMMAND_KEY"
KEY_BYTES = 32
TAG_BYTES = 16  # truncated HMAC-SHA256 (128 bits)
TAG_HEX = 2 * TAG_BYTES
SEPARATOR = "#"
PLACEHOLDER_TAG = "Z" * TAG_HEX  # not hex: the fixed layout finds it once and writes each tag over it
_STAMP = struct.Struct("<q")


class UnauthenticatedCommand(ValueError):
    """A command without a valid tag; ``str(err)`` says why."""


def new_key() -> bytes:
    return os.urandom(KEY_BYTES)


def parse_key(text: str) -> bytes:
    """A run key from its text form, 64 hex digits; ValueError saying what is wrong otherwise."""
    try:
        key = bytes.fromhex(text)
    except ValueError:
        raise ValueError("not hex") from None
    if len(key) != KEY_BYTES:
        raise ValueError(f"{len(key)} bytes, expected {KEY_BYTES}")
    return key


def key_from_env(env: Mapping[str, str] = os.environ) -> bytes | None:
    """The run's key from :data:`COMMAND_KEY_ENV` (None when unset or empty); ValueError if it is
    not 64 hex digits."""
    text = env.get(COMMAND_KEY_ENV, "")
    if not text:
        return None
    try:
        return parse_key(text)
    except ValueError as err:
        raise ValueError(f"{COMMAND_KEY_ENV}: {err}") from None


def tag(key: bytes, namespace: str, stamp_ns: int, thrusts_le: bytes) -> str:
    """The hex tag of robot ``namespace``'s command stamped ``stamp_ns``; ``thrusts_le``: the four
    efforts (left, right, anterior, rear) as little-endian float64 bytes."""
    return hmac.digest(key, namespace.encode() + b"\0" + _STAMP.pack(stamp_ns) + thrusts_le, "sha256")[:TAG_BYTES].hex()


def thrust_bytes(thrusts_n: Sequence[float]) -> bytes:
    return struct.pack(f"<{len(thrusts_n)}d", *thrusts_n)


def tagged_frame(frame: str, tag_hex: str) -> str:
    return f"{frame}{SEPARATOR}{tag_hex}"


def split_frame(frame_id: str) -> tuple[str, str | None]:
    """(frame, tag or None) of a command's ``header.frame_id``."""
    frame, sep, tag_hex = frame_id.rpartition(SEPARATOR)
    return (frame, tag_hex) if sep else (frame_id, None)


def verify(key: bytes, namespace: str, stamp_ns: int, thrusts_le: bytes, frame_id: str) -> None:
    """Raise :class:`UnauthenticatedCommand` unless ``frame_id`` carries the right tag."""
    _frame, tag_hex = split_frame(frame_id)
    if tag_hex is None:
        raise UnauthenticatedCommand("no tag in header.frame_id")
    if not hmac.compare_digest(tag_hex.encode("utf-8"), tag(key, namespace, stamp_ns, thrusts_le).encode()):
        raise UnauthenticatedCommand("wrong tag")

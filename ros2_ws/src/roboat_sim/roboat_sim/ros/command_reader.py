"""A thrust command read from its bytes and its tag checked: the plant's reading, which the
recorder's filter (roboat_bringup.ros.record_filter) shares, so both judge a command alike."""

from __future__ import annotations

import numpy as np

from roboat_runtime import command_auth
from roboat_runtime.ros.cdr import MalformedMessage, read_joint_state

from roboat_sim.thrust_command import BadCommand, parse_thrusts


def read_command(data: bytes) -> tuple[int, str, np.ndarray]:
    """A serialised command's stamp [ns], frame_id and ordered efforts [N]; raises
    :class:`BadCommand` (the CDR reader's MalformedMessage included) for a malformed one."""
    try:
        t, frame, names, efforts = read_joint_state(data)
    except MalformedMessage as err:
        raise BadCommand(str(err)) from None
    return t, frame, parse_thrusts(names, efforts)


def verify_command(key: bytes, namespace: str, t: int, frame: str, thrusts: np.ndarray) -> None:
    """The tag check of a command read by :func:`read_command` for robot ``namespace``: raises
    command_auth.UnauthenticatedCommand (docs/security.md)."""
    command_auth.verify(key, namespace, t, thrusts.tobytes(), frame)

"""Authenticated thruster commands: the tag (sign, verify, what it binds) and the controllers' bytes."""

from __future__ import annotations

import numpy as np
import pytest
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState

from roboat_runtime import command_auth as auth
from roboat_runtime.ros.cdr import read_joint_state
from roboat_runtime.ros.control_messages import ControlMessages

KEY = bytes(range(32))
OTHER_KEY = bytes(range(1, 33))
STAMP = 12_300_000_000
THRUSTS = [1.5, -2.25, 0.0, 6.0]


def signed(key: bytes = KEY, namespace: str = "r2", stamp: int = STAMP, thrusts=THRUSTS) -> str:
    return auth.tagged_frame(f"{namespace}/base_link", auth.tag(key, namespace, stamp, auth.thrust_bytes(thrusts)))


def check(frame_id: str, key: bytes = KEY, namespace: str = "r2", stamp: int = STAMP, thrusts=THRUSTS) -> None:
    auth.verify(key, namespace, stamp, auth.thrust_bytes(thrusts), frame_id)


def test_a_tagged_command_verifies_and_its_tag_has_a_fixed_length():
    frame = signed()
    check(frame)
    base, tag = auth.split_frame(frame)
    assert base == "r2/base_link" and len(tag) == auth.TAG_HEX == 32
    assert len(signed(thrusts=[1e6, -1e6, 3.0, 4.0])) == len(frame)


@pytest.mark.parametrize("change", [
    {"key": OTHER_KEY},  # a process without the run's key
    {"namespace": "r3"},  # r2's command replayed on r3's topic
    {"stamp": STAMP + 100_000_000},  # replayed in another period
    {"thrusts": [1.5, -2.25, 0.0, 6.000000000000001]},  # one effort changed in its last bit
    {"thrusts": [-2.25, 1.5, 0.0, 6.0]},  # the names permuted: the efforts go to other thrusters
])
def test_the_tag_binds_the_key_robot_stamp_and_efforts(change):
    with pytest.raises(auth.UnauthenticatedCommand, match="wrong tag"):
        check(signed(), **change)


def test_a_flipped_bit_of_the_tag_and_a_missing_or_foreign_tag_are_refused():
    frame = signed()
    flipped = frame[:-1] + ("0" if frame[-1] != "0" else "1")
    with pytest.raises(auth.UnauthenticatedCommand, match="wrong tag"):
        check(flipped)
    with pytest.raises(auth.UnauthenticatedCommand, match="no tag"):
        check("r2/base_link")
    with pytest.raises(auth.UnauthenticatedCommand, match="wrong tag"):
        check("r2/base_link#" + "é" * 32)


def test_the_key_comes_from_the_environment_as_hex():
    assert auth.key_from_env({}) is None and auth.key_from_env({auth.COMMAND_KEY_ENV: ""}) is None
    assert auth.key_from_env({auth.COMMAND_KEY_ENV: KEY.hex()}) == KEY
    with pytest.raises(ValueError, match="not hex"):
        auth.key_from_env({auth.COMMAND_KEY_ENV: "xyz"})
    with pytest.raises(ValueError, match="16 bytes"):
        auth.key_from_env({auth.COMMAND_KEY_ENV: "ab" * 16})
    assert len(auth.new_key()) == 32 and auth.new_key() != auth.new_key()


def test_a_controllers_command_carries_the_tag_the_plant_verifies():
    messages = ControlMessages("r2/base_link", key=KEY)
    assert messages.authenticated
    rng = np.random.default_rng(4)
    for stamp in (0, STAMP, 2**40 + 7):
        thrusts = rng.uniform(-6.0, 6.0, 4)
        data = messages.command_data(stamp, thrusts)
        t, frame, names, efforts = read_joint_state(data)
        assert t == stamp and names == ["left", "right", "anterior", "rear"]
        assert efforts.tolist() == thrusts.tolist()
        auth.verify(KEY, "r2", t, efforts.tobytes(), frame)
        msg = deserialize_message(data, JointState)  # rclpy reads the tagged bytes as a JointState
        assert msg.header.frame_id == frame and frame.startswith("r2/base_link#")
        with pytest.raises(auth.UnauthenticatedCommand):
            auth.verify(KEY, "r1", t, efforts.tobytes(), frame)


def test_without_a_key_the_frame_is_bare():
    messages = ControlMessages("r1/base_link", key=None)
    _t, frame, _names, _efforts = read_joint_state(messages.command_data(5, THRUSTS))
    assert frame == "r1/base_link" and not messages.authenticated

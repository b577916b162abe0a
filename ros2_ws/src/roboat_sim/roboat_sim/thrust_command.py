"""Checking one thrust command (the contract's ``thrusters/command``: JointState, efforts in N).

A command names each of the four thrusters exactly once, in any order, with one finite effort per
name. Anything else is rejected with a reason; nothing of a rejected command is used.
"""

from __future__ import annotations

import math
from typing import Sequence

import numpy as np

from roboat_runtime.contract import THRUSTER_NAMES

_INDEX = {name: k for k, name in enumerate(THRUSTER_NAMES)}


class BadCommand(ValueError):
    """A malformed thrust command; ``str(err)`` says why."""


def parse_thrusts(names: Sequence[str], efforts: Sequence[float]) -> np.ndarray:
    """Efforts ordered (left, right, anterior, rear) [N]; raises :class:`BadCommand`."""
    if len(names) != len(THRUSTER_NAMES):
        raise BadCommand(f"expected {len(THRUSTER_NAMES)} names ({', '.join(THRUSTER_NAMES)}), got {len(names)}")
    if len(efforts) != len(names):
        raise BadCommand(f"effort has {len(efforts)} values for {len(names)} names")
    thrusts = np.empty(len(THRUSTER_NAMES))
    seen: set[str] = set()
    for name, effort in zip(names, efforts):
        if name not in _INDEX:
            raise BadCommand(f"unknown thruster name {name!r} (expected {', '.join(THRUSTER_NAMES)})")
        if name in seen:
            raise BadCommand(f"thruster {name!r} named twice")
        seen.add(name)
        effort = float(effort)
        if not math.isfinite(effort):
            raise BadCommand(f"effort of {name!r} is not finite ({effort})")
        thrusts[_INDEX[name]] = effort
    return thrusts

"""Fixtures shared by every tier. Tier markers come from the directory (tests/unit, node, integration, multihost)."""

from __future__ import annotations

import os
from pathlib import Path

import numpy as np
import pytest

from roboat_runtime.domain import lease_domain
from roboat_model.params import ModuleParams, load_module_params

REPO = Path(__file__).resolve().parents[1]

# DDS stays on this machine, in a domain of our own, even when pytest is run without scripts/test.
os.environ["ROS_AUTOMATIC_DISCOVERY_RANGE"] = "LOCALHOST"
os.environ.setdefault("RMW_IMPLEMENTATION", "rmw_fastrtps_cpp")
if not os.environ.get("ROS_DOMAIN_ID"):
    _LEASE = lease_domain()
    os.environ["ROS_DOMAIN_ID"] = str(_LEASE.domain_id)


def pytest_collection_modifyitems(config, items):
    for item in items:
        tier = Path(str(item.fspath)).relative_to(REPO / "tests").parts[0]
        if tier in ("unit", "node", "integration", "multihost"):
            item.add_marker(getattr(pytest.mark, tier))


@pytest.fixture(scope="session")
def module() -> ModuleParams:
    return load_module_params()


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20260101)


@pytest.fixture(scope="session")
def repo() -> Path:
    return REPO

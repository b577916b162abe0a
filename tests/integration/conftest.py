"""Integration tier: whole teams started through the orchestrator (its Python API, or the
``./scripts/roboat`` command itself), each in its own leased ROS_DOMAIN_ID, checked over real
topics and in the bag they leave, shut down with every exit code checked."""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).resolve().parent))  # teamkit, graph_probe, fake_boats

from teamkit import FinishedRun, run_team  # noqa: E402


@pytest.fixture
def run_dir(tmp_path: Path) -> Path:
    return tmp_path / "run"


@pytest.fixture(scope="session")
def parallel3_run(tmp_path_factory: pytest.TempPathFactory) -> FinishedRun:
    """The paper's parallel experiment, the default scenario, run once for the session through the
    orchestrator's API; probes record the live ROS graph before the plant starts."""
    from graph_probe import graph_snapshot

    run_dir = tmp_path_factory.mktemp("parallel3") / "run"
    return run_team(run_dir, probes={"graph": graph_snapshot}, scenario="parallel3", seed=1)

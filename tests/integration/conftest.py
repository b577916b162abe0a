"""Integration tier: whole teams started through the orchestrator's API, each in its own
ROS_DOMAIN_ID (leased per team), checked over real topics, shut down with exit codes checked."""

from __future__ import annotations

import contextlib
from pathlib import Path
from typing import Iterator

import pytest

from roboat_bringup.orchestrator import Summary, Team
from roboat_bringup.run_config import RunOptions


@contextlib.contextmanager
def running_team(run_dir: Path, **options: object) -> Iterator[Team]:
    """Start a team, wait until the graph is ready and the plant runs; always stop it."""
    team = Team(RunOptions(**options), run_dir=run_dir, echo=None)
    try:
        team.start()
        team.wait_ready(timeout_s=90.0)
        team.start_plant()
        yield team
    finally:
        team.finish()


def assert_clean_exit(summary: Summary) -> None:
    assert summary.failures == [], summary.failures
    bad = {name: code for name, code in summary.exit_codes.items() if code != 0}
    assert not bad, f"processes ended badly: {bad}"


@pytest.fixture
def run_dir(tmp_path: Path) -> Path:
    return tmp_path / "run"

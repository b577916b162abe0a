"""Helpers of the integration tier (imported by its conftest and tests)."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

import psutil

from roboat_bringup.orchestrator import Summary, Team
from roboat_bringup.team_plan import RunOptions
from roboat_runtime import command_auth

REPO = Path(__file__).resolve().parents[2]


@dataclass
class FinishedRun:
    """What a test can look at after a team ran: the summary, metrics, and what the live-team
    probes saw while it ran."""

    summary: Summary
    metrics: dict[str, Any]
    probes: dict[str, Any] = field(default_factory=dict)

    @property
    def run_dir(self) -> Path:
        return self.summary.run_dir


def run_team(run_dir: Path, probes: dict[str, Callable[[Team], Any]] | None = None, **options: Any) -> FinishedRun:
    """Start a team through the API, run ``probes`` on the live team once its graph is ready,
    run the scenario to its end and finish (stop, bag, report)."""
    seen: dict[str, Any] = {}

    def run_probes(team: Team) -> None:
        for name, probe in (probes or {}).items():
            seen[name] = probe(team)

    summary = Team(RunOptions(**options), run_dir=run_dir, echo=None).run_to_end(run_probes, done_timeout_s=600.0)
    metrics = json.loads((run_dir / "metrics.json").read_text()) if (run_dir / "metrics.json").exists() else {}
    return FinishedRun(summary, metrics, seen)


def start_beside(team: Team, argv: list[str], with_key: bool = True, **popen: Any) -> subprocess.Popen:
    """A process of its own (a driver, a rogue) on the team's domain, discovery on localhost only,
    text output piped; ``with_key=False``: without the run's command key, as a stranger would be."""
    env = dict(os.environ, ROS_DOMAIN_ID=str(team.domain_id), ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    if not with_key:
        env.pop(command_auth.COMMAND_KEY_ENV, None)
    popen.setdefault("stderr", subprocess.STDOUT)
    return subprocess.Popen([sys.executable, *argv], env=env, stdout=subprocess.PIPE, text=True, **popen)


def assert_clean_exit(summary: Summary) -> None:
    """No failure, and every process exited 0, except one the orchestrator killed after its
    clean-up had finished (in DDS teardown, a warning: its data is complete, as docs/usage.md
    says)."""
    assert summary.failures == [], summary.failures
    in_teardown = {name for name in summary.exit_codes
                   if any(w.startswith(f"[{name}] ") and "in DDS teardown" in w for w in summary.warnings)}
    bad = {name: code for name, code in summary.exit_codes.items() if code != 0 and name not in in_teardown}
    assert not bad, f"processes ended badly: {bad}"


def roboat_command(*args: str, timeout_s: float = 600.0) -> subprocess.CompletedProcess:
    """``./scripts/roboat ARGS`` as a user runs it (in this test session's environment)."""
    return subprocess.run([str(REPO / "scripts" / "roboat"), *args], capture_output=True, text=True,
                          timeout=timeout_s, cwd=REPO, env=dict(os.environ))


@dataclass
class InterruptedRun:
    returncode: int
    stdout: str
    stderr: str
    children: list[int]  # the orchestrator's descendants just before the signal
    stop_s: float  # signal to exit


def interrupt_run(out: Path, sig: signal.Signals, after_s: float, *args: str) -> InterruptedRun:
    """``./scripts/roboat run --duration 600 --out OUT --quiet ARGS``, sent ``sig`` ``after_s``
    once the run is under way (its plant has started: on a loaded machine the start-up takes
    longer than ``after_s``), and waited for (30 s at most)."""
    proc = subprocess.Popen([str(REPO / "scripts" / "roboat"), "run", "--duration", "600", "--out", str(out),
                             "--quiet", *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            cwd=REPO, env=dict(os.environ))
    deadline = time.monotonic() + 120
    plant_log = out / "logs" / "plant.log"
    while time.monotonic() < deadline and not (plant_log.exists() and "plant: started" in plant_log.read_text()):
        time.sleep(0.2)
    time.sleep(after_s)
    try:
        children = [p.pid for p in psutil.Process(proc.pid).children(recursive=True)]
    except psutil.NoSuchProcess:
        children = []
    proc.send_signal(sig)
    started = time.monotonic()
    stdout, stderr = proc.communicate(timeout=30)
    return InterruptedRun(proc.returncode, stdout, stderr, children, time.monotonic() - started)


def orphans(pids: list[int]) -> list[int]:
    """Those of ``pids`` still alive (zombies aside)."""
    return [pid for pid in pids if psutil.pid_exists(pid) and psutil.Process(pid).status() != "zombie"]

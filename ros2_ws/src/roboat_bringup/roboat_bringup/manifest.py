"""The run manifest beside the bag: what ran, from which code, with which parameters and seed."""

from __future__ import annotations

import hashlib
import platform
import subprocess
import sys
import time
from importlib import metadata
from pathlib import Path
from typing import Any

from roboat_bringup.team_plan import TeamPlan
from roboat_runtime.run_stats import write_json_atomic

KEY_PACKAGES = ("ros-jazzy-rclpy", "ros-jazzy-common-interfaces", "casadi", "numpy", "scipy", "filterpy", "mcap")


def git_state(root: Path) -> dict[str, Any]:
    def git(*args: str) -> str:
        try:
            return subprocess.run(["git", "-C", str(root), *args], capture_output=True, text=True, timeout=10).stdout.strip()
        except (OSError, subprocess.TimeoutExpired):
            return ""

    return {"sha": git("rev-parse", "HEAD") or None, "dirty": bool(git("status", "--porcelain", "--untracked-files=no"))}


def package_versions() -> dict[str, str]:
    versions = {}
    for name in KEY_PACKAGES:
        try:
            versions[name] = metadata.version(name)
        except metadata.PackageNotFoundError:
            versions[name] = "missing"
    return versions


def trajectory_source(trajectory_file: str) -> dict[str, str | None]:
    """Where the reference came from: null for the scenario's own, else the file and its hash (a
    file edited after the run no longer matches; reference.csv beside the bag is what ran)."""
    if not trajectory_file:
        return {"trajectory_file": None, "trajectory_sha256": None}
    path = Path(trajectory_file).resolve()
    return {"trajectory_file": str(path), "trajectory_sha256": hashlib.sha256(path.read_bytes()).hexdigest()}


def write_manifest(path: Path, plan: TeamPlan, argv: list[str], domain_id: int, processes: list[dict[str, Any]]) -> dict[str, Any]:
    o = plan.options
    data = {
        "created_unix_s": time.time(),
        "command": argv,
        "git": git_state(Path(__file__).resolve().parents[4]),
        "scenario": plan.scenario.name,
        "layout": {"name": plan.layout.name, "rows": plan.layout.to_text(), "robots": plan.layout.robots},
        "seed": o.seed,
        "mode": o.mode,
        "noise": o.noise,
        "environment": o.environment,  # run --environment (roboat_sim.environment)
        "plant": o.plant,
        "duration_s": plan.duration_s,
        "mission_start_s": plan.mission_start_s,  # the reference's t = 0 (after the identification manoeuvre)
        "notes": list(plan.notes),
        **trajectory_source(o.trajectory_file),
        "max_position_error_m": o.max_position_error_m,
        "faults": list(o.faults), "respawn": o.respawn,  # run --fault, --respawn
        "ros_domain_id": domain_id,
        "module_params": plan.module.as_dict(),
        "team": {"robots": plan.layout.robots, "control_rate_hz": plan.control_rate_hz,
                 "followers": vars(plan.followers), "team_model": plan.team_model},
        "parameters": plan.params,
        "processes": processes,
        "python": sys.version.split()[0],
        "platform": platform.platform(),
        "packages": package_versions(),
    }
    write_json_atomic(path, data, default=str)  # whole or not at all, like the run's other JSON files
    return data

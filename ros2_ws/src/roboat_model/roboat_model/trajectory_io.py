"""Reference trajectories on disk: CSV with a header ``t,x,y,psi,u,v,r`` (SI units: s, m, m, rad,
m/s, m/s, rad/s; pose of the structure's centre of mass in ``map``, velocity in its body frame).
The orchestrator writes the run's reference next to the run (the scenario's, or the user's
``--trajectory`` file); the leader reads it."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from roboat_model.errors import ConfigError
from roboat_model.trajectory import Trajectory

COLUMNS = ("t", "x", "y", "psi", "u", "v", "r")


def save_csv(traj: Trajectory, path: str | Path) -> None:
    data = np.column_stack([traj.t, traj.eta, traj.nu])
    np.savetxt(path, data, delimiter=",", header=",".join(COLUMNS), comments="", fmt="%.9g")


def load_csv(path: str | Path, field: str = "reference_file") -> Trajectory:
    """The trajectory in ``path``; a ConfigError naming ``field`` (the setting that gave the path)
    if it cannot be read or is not a trajectory."""
    path = Path(path)
    try:
        header = path.read_text().splitlines()[0].strip()
    except (OSError, IndexError, UnicodeDecodeError):
        raise ConfigError(field, f"cannot read {path}") from None
    if tuple(h.strip() for h in header.split(",")) != COLUMNS:
        raise ConfigError(field, f"{path}: header must be {','.join(COLUMNS)}, got {header!r}")
    try:
        data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    except ValueError as err:
        raise ConfigError(field, f"{path}: {err}") from None
    if data.shape[1] != len(COLUMNS):
        raise ConfigError(field, f"{path}: expected {len(COLUMNS)} columns")
    try:
        return Trajectory(data[:, 0], data[:, 1:4], data[:, 4:7])
    except ConfigError as err:
        raise ConfigError(field, f"{path}: {err}") from None

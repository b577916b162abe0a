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
# The largest file load_csv parses: an hour at 20 Hz (72 000 rows of about 70 bytes) is 5 MB. The
# size is checked before reading: a 200 MB file would take minutes to parse (and be copied whole
# into the run directory).
MAX_FILE_BYTES = 16 * 1024 * 1024


def save_csv(traj: Trajectory, path: str | Path) -> None:
    data = np.column_stack([traj.t, traj.eta, traj.nu])
    np.savetxt(path, data, delimiter=",", header=",".join(COLUMNS), comments="", fmt="%.9g")


def load_csv(path: str | Path, field: str = "reference_file") -> Trajectory:
    """The trajectory in ``path``; a ConfigError naming ``field`` (the setting that gave the path)
    if it cannot be read or is not a trajectory."""
    path = Path(path)
    try:
        size = path.stat().st_size
        if size > MAX_FILE_BYTES:
            raise ConfigError(field, f"{path}: {size / 1048576:.0f} MB, at most {MAX_FILE_BYTES // 1048576} MB")
        with open(path) as f:
            header = f.readline().strip()
    except (OSError, UnicodeDecodeError):
        raise ConfigError(field, f"cannot read {path}") from None
    if not header:
        raise ConfigError(field, f"cannot read {path}")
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

"""The paper's figures for one run (matplotlib, headless), and the consensus error over time."""

from __future__ import annotations

from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from roboat_bringup.geometry import module_corners  # noqa: E402
from roboat_bringup.metrics import CONSENSUS_FROM_S, per_period_errors, reference_phases  # noqa: E402
from roboat_bringup.run_data import RunData  # noqa: E402

LEADER = dict(color="black", linewidth=2.2, label="leader R1")
FOLLOWER = dict(linewidth=0.7, alpha=0.7)
REFERENCE = dict(color="tab:red", linestyle="--", linewidth=1.4, label="reference")


def _save(fig: plt.Figure, path: Path) -> Path:
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def trajectory(data: RunData, walls: list[np.ndarray], module_size: tuple[float, float], path: Path) -> Path:
    fig, ax = plt.subplots(figsize=(8, 6))
    for w in walls:
        ax.plot(w[:, 0], w[:, 1], color="0.2", linewidth=2.0)
    if data.reference is not None:
        ax.plot(data.reference.eta[:, 0], data.reference.eta[:, 1], **REFERENCE)
    if data.modules_eta.size:
        n = data.modules_eta.shape[1]
        for k in range(1, n):
            ax.plot(data.modules_eta[:, k, 0], data.modules_eta[:, k, 1], **FOLLOWER)
        ax.plot(data.modules_eta[:, 0, 0], data.modules_eta[:, 0, 1], **LEADER)
        for idx in np.linspace(0, len(data.modules_eta) - 1, 6).astype(int):
            for c in module_corners(data.modules_eta[idx], *module_size):
                ax.fill(c[:, 0], c[:, 1], facecolor="tab:blue", alpha=0.15, edgecolor="tab:blue", linewidth=0.3)
    if len(data.truth_t):
        ax.plot(data.truth_eta[:, 0], data.truth_eta[:, 1], color="tab:blue", linewidth=1.2, label="centre of mass")
    ax.set_aspect("equal")
    ax.set_xlabel("x [m] (map, east)")
    ax.set_ylabel("y [m] (map, north)")
    ax.set_title("Trajectory (thin lines: followers)")
    if ax.get_legend_handles_labels()[0]:
        ax.legend(loc="best", fontsize=8)
    return _save(fig, path)


def orientation(data: RunData, path: Path) -> Path:
    fig, ax = plt.subplots(figsize=(8, 3.5))
    if data.reference is not None and len(data.truth_t):
        ref, _, _ = data.reference.sample_many(data.truth_t)
        ax.plot(data.truth_t, np.degrees(ref[:, 2]), **REFERENCE)
    if len(data.truth_t):
        ax.plot(data.truth_t, np.degrees(np.unwrap(data.truth_eta[:, 2])), color="tab:blue", label="structure")
    ax.set_xlabel("t [s]")
    ax.set_ylabel("heading [deg]")
    ax.set_title("Orientation")
    if ax.get_legend_handles_labels()[0]:
        ax.legend(fontsize=8)
    return _save(fig, path)


def velocities(data: RunData, path: Path) -> Path:
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    labels = ("u [m/s]", "v [m/s]", "r [rad/s]")
    for robot, (t, nu) in data.measured_nu.items():
        style = LEADER if robot == 1 else FOLLOWER
        for i, ax in enumerate(axes):
            ax.plot(t, nu[:, i], **({k: v for k, v in style.items() if k != "label"}))
    if data.reference is not None and len(data.truth_t):
        _, ref_nu, _ = data.reference.sample_many(data.truth_t)
        for i, ax in enumerate(axes):
            ax.plot(data.truth_t, ref_nu[:, i], **REFERENCE)
    for ax, label in zip(axes, labels):
        ax.set_ylabel(label)
    axes[0].set_title("Velocities measured by each robot (LiDAR odometry; bold: leader)")
    axes[-1].set_xlabel("t [s]")
    return _save(fig, path)


def forces(data: RunData, path: Path) -> Path:
    fig, axes = plt.subplots(3, 1, figsize=(8, 7), sharex=True)
    labels = ("F_x [N]", "F_y [N]", "torque [N m]")
    for robot, (t, w) in sorted(data.wrench.items(), key=lambda kv: -kv[0]):
        style = LEADER if robot == 1 else FOLLOWER
        for i, ax in enumerate(axes):
            ax.plot(t, w[:, i], **({k: v for k, v in style.items() if k != "label"}))
    for ax, label in zip(axes, labels):
        ax.set_ylabel(label)
    axes[0].set_title("Forces and torques (bold: leader; thin: followers)")
    axes[-1].set_xlabel("t [s]")
    return _save(fig, path)


PHASE_COLOURS = {"turning": "tab:blue", "transition": "tab:orange"}  # cruise: no shading


def consensus(data: RunData, path: Path, ideal: dict[int, tuple[np.ndarray, np.ndarray]] | None = None) -> Path:
    """The consensus errors of metrics.json over time: per control period, the mean over followers
    of ||F_i - F_1|| / (||F_1|| + 1 N) and of the torque's, on the reference's phases; the
    metrics' medians are over t >= CONSENSUS_FROM_S (left of it greyed). ``ideal``: the same
    errors of the ideal run's wrenches (``roboat_bringup.consensus_floor``), drawn in green."""
    fig, axes = plt.subplots(2, 1, figsize=(8, 5.5), sharex=True)
    if 1 in data.wrench and len(data.wrench) > 1:
        t, force, torque = per_period_errors(data.wrench, t_from=float("-inf"))
        phases = reference_phases(t, data.reference) if data.reference is not None and len(t) else None
        counted = t >= CONSENSUS_FROM_S
        floor = per_period_errors(ideal, t_from=float("-inf")) if ideal is not None else None
        for row, (ax, err, name) in enumerate(zip(axes, (force, torque), ("force", "torque"))):
            ax.plot(t, err, color="black", linewidth=0.8)
            if floor is not None:
                floor_t, floor_err = floor[0], floor[1 + row]
                label = "ideal run (exact tracking and sensing)"
                if counted.any():
                    label += f", median {float(np.median(floor_err[floor_t >= CONSENSUS_FROM_S])):.3f}"
                ax.plot(floor_t, floor_err, color="tab:green", linewidth=0.8, label=label)
            if counted.any():
                med = float(np.median(err[counted]))
                ax.axhline(med, color="tab:red", linestyle="--", linewidth=1.0,
                           label=f"median over t >= {CONSENSUS_FROM_S:g} s: {med:.3f}")
            if ax.get_legend_handles_labels()[0]:
                ax.legend(loc="upper right", fontsize=8)
            ax.set_ylim(0.0, min(2.0, 1.05 * float(err.max())) if len(err) else 1.0)
            ax.axvspan(t[0] if len(t) else 0.0, CONSENSUS_FROM_S, color="0.85", zorder=0)
            for phase, colour in PHASE_COLOURS.items() if phases is not None else ():
                for start, end in _runs(t, phases == phase):
                    ax.axvspan(start, end, color=colour, alpha=0.15, zorder=0, linewidth=0)
            ax.set_ylabel(f"{name} error [-]")
    axes[0].set_title("Consensus error per period (blue: turning, orange: ramps and holds, grey: not counted)")
    axes[-1].set_xlabel("t [s]")
    return _save(fig, path)


def _runs(t: np.ndarray, mask: np.ndarray) -> list[tuple[float, float]]:
    """The [start, end] times of each run of True in ``mask``."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], mask.astype(int), [0]])))
    return [(float(t[a]), float(t[b - 1])) for a, b in zip(edges[::2], edges[1::2])]

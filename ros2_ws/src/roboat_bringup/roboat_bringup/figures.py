"""The paper's figures for one run (matplotlib, headless): trajectory, orientation, velocities,
forces and the consensus error over time. Each takes the run's data, its :class:`RunLabel` and a
path stem and writes ``stem.png`` and ``stem.svg`` (``figure_style``: titles, colours, the large
team's bands, the formats); each returns the paths written.

Notation: eta = [x, y, psi] in map (x east, y north), nu = [u, v, r] in the body frame, tau = [X, Y, N].
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.collections import LineCollection, PolyCollection
from matplotlib.patches import Patch

from roboat_bringup.figure_style import (COM_COLOUR, LARGE_TEAM, LEADER, REFERENCE, RunLabel, draw_team,
                                         fit_height, follower_colour, legend_below, new_figure, save)
from roboat_bringup.geometry import module_corners
from roboat_bringup.metrics import CONSENSUS_FROM_S, per_period_errors, reference_phases
from roboat_bringup.run_data import RunData
from roboat_model.vessel import wrap_angle

HULL_SNAPSHOTS = 6  # the structure's footprint drawn at this many instants on the trajectory
PHASE_COLOURS = {"turning": "tab:blue", "transition": "tab:orange"}  # cruise: no shading
PHASE_LABELS = {"turning": "turning", "transition": "ramps and holds"}
# the consensus figure's scale: linear up to its largest value unless that is a spike more than
# SPIKE_RATIO times the 95th percentile; then symlog (linear below SYMLOG_LINEAR_BELOW), so that
# neither the spikes are cut off nor the bulk squashed to the bottom
SPIKE_RATIO = 3.0
SYMLOG_LINEAR_BELOW = 0.01


def trajectory(data: RunData, walls: list[np.ndarray], module_size: tuple[float, float], label: RunLabel,
               stem: Path) -> list[Path]:
    fig, ax = new_figure(label, "Trajectory in the map frame", figsize=(8, 6.5))
    for i, w in enumerate(walls):
        ax.plot(w[:, 0], w[:, 1], color="0.2", linewidth=2.0, label="walls" if i == 0 else None)
    if data.reference is not None:
        ax.plot(data.reference.eta[:, 0], data.reference.eta[:, 1], **REFERENCE, label="reference (centre of mass)")
    if data.modules_eta.size:
        n = data.modules_eta.shape[1]
        if n > LARGE_TEAM:  # one faint collection, not 64 legend entries
            paths = [data.modules_eta[:, k, :2] for k in range(1, n)]
            ax.add_collection(LineCollection(paths, colors="tab:orange", linewidths=0.4, alpha=0.35,
                                             label=f"followers' paths ({n - 1})"))
        else:
            for k in range(1, n):
                ax.plot(data.modules_eta[:, k, 0], data.modules_eta[:, k, 1], color=follower_colour(k + 1),
                        linewidth=0.8, label=f"follower R{k + 1}")
        ax.plot(data.modules_eta[:, 0, 0], data.modules_eta[:, 0, 1], **LEADER, label="leader R1")
        snapshots = np.linspace(0, len(data.modules_eta) - 1, HULL_SNAPSHOTS).astype(int)
        hulls = module_corners(data.modules_eta[snapshots], *module_size).reshape(-1, 4, 2)
        ax.add_collection(PolyCollection(hulls, facecolors=COM_COLOUR, edgecolors=COM_COLOUR, alpha=0.12,
                                         linewidths=0.3, label=f"hulls at {HULL_SNAPSHOTS} instants"))
    if len(data.truth_t):
        ax.plot(data.truth_eta[:, 0], data.truth_eta[:, 1], color=COM_COLOUR, linewidth=1.2, label="centre of mass")
    ax.set_aspect("equal")
    ax.autoscale_view()
    ax.set_xlabel("x [m] (map, east)")
    ax.set_ylabel("y [m] (map, north)")
    legend_below(fig, ax, ncol=4)
    fit_height(fig, ax)
    return save(fig, stem)


def orientation(data: RunData, label: RunLabel, stem: Path) -> list[Path]:
    fig, (ax, err_ax) = new_figure(label, "Orientation of the structure", rows=2, figsize=(8, 5), sharex=True)
    if len(data.truth_t):
        psi = np.unwrap(data.truth_eta[:, 2])
        if data.reference is not None:
            scored = data.truth_t >= data.reference.t[0]  # the mission: before it, no reference to track
            t = data.truth_t[scored]
            ref, _, _ = data.reference.sample_many(t)
            ax.plot(t, np.degrees(np.unwrap(ref[:, 2])), **REFERENCE, label="reference")
            err = wrap_angle(data.truth_eta[scored, 2] - ref[:, 2])
            err_ax.plot(t, np.degrees(err), color="black", linewidth=0.9, label="heading error")
            err_ax.axhline(0.0, color="0.5", linewidth=0.5)
        ax.plot(data.truth_t, np.degrees(psi), color=COM_COLOUR, label="structure (ground truth)")
    ax.set_ylabel("psi [deg]")
    err_ax.set_ylabel("psi - psi_ref [deg]")
    err_ax.set_xlabel("t [s]")
    handles = ax.get_legend_handles_labels()[0] + err_ax.get_legend_handles_labels()[0]
    if handles:
        fig.legend(handles, [h.get_label() for h in handles], loc="outside lower center", ncol=3, fontsize=7,
                   frameon=False)
    return save(fig, stem)


def velocities(data: RunData, label: RunLabel, stem: Path) -> list[Path]:
    """Each robot's velocity as its EKF estimated it (ekf/odom), over the raw LiDAR odometry
    (lidar/odom) it fused, faint; the reference's velocity of the centre of mass."""
    fig, axes = new_figure(label, "Body velocities: each robot's estimate (ekf/odom) over its raw LiDAR odometry",
                           rows=3, figsize=(8, 7.5), sharex=True)
    draw_team(axes, data.measured_nu, "raw LiDAR odometry", raw=True)
    draw_team(axes, data.estimated_nu, "estimate")
    if data.reference is not None and len(data.truth_t):
        t = data.truth_t[data.truth_t >= data.reference.t[0]]
        _, ref_nu, _ = data.reference.sample_many(t)
        for i, ax in enumerate(axes):
            ax.plot(t, ref_nu[:, i], **REFERENCE, label="reference (centre of mass)" if i == 0 else None)
    for ax, text in zip(axes, ("u [m/s]", "v [m/s]", "r [rad/s]")):
        ax.set_ylabel(text)
    axes[-1].set_xlabel("t [s]")
    legend_below(fig, axes[0])
    return save(fig, stem)


def forces(data: RunData, label: RunLabel, stem: Path) -> list[Path]:
    fig, axes = new_figure(label, "Forces and torque each robot asked for (wrench, body frame)", rows=3,
                           figsize=(8, 7.5), sharex=True)
    draw_team(axes, data.wrench, "tau")
    for ax, text in zip(axes, ("X [N]", "Y [N]", "N [N m]")):
        ax.set_ylabel(text)
    axes[-1].set_xlabel("t [s]")
    legend_below(fig, axes[0])
    return save(fig, stem)


def consensus_scale(values: np.ndarray) -> tuple[str, float]:
    """The consensus axes' scale and top for ``values`` (see SPIKE_RATIO): ("linear" | "symlog", top)."""
    v = np.asarray(values, dtype=float)
    v = v[np.isfinite(v)]
    if v.size == 0 or float(v.max()) <= 0.0:
        return "linear", 1.0
    top, p95 = float(v.max()), float(np.percentile(v, 95))
    if top <= SPIKE_RATIO * max(p95, SYMLOG_LINEAR_BELOW):
        return "linear", 1.08 * top
    return "symlog", 1.5 * top


def consensus(data: RunData, label: RunLabel, stem: Path,
              ideal: dict[int, tuple[np.ndarray, np.ndarray]] | None = None,
              counted_from_s: float = CONSENSUS_FROM_S) -> list[Path]:
    """The consensus errors of metrics.json over time: per control period, the mean over followers
    of ||F_i - F_1|| / (||F_1|| + 1 N) and of the torque's, on the reference's phases; the
    metrics' medians are over t >= ``counted_from_s`` (the mission's start + CONSENSUS_FROM_S;
    left of it greyed). ``ideal``: the same errors of the ideal run's wrenches
    (``roboat_bringup.consensus_floor``), drawn in green. Each axis has its own scale
    (``consensus_scale``), named in its label; the legends stand beside the axes, not on the data."""
    fig, axes = new_figure(label, "Consensus error per control period (mean over followers)", rows=2,
                           figsize=(9, 6), sharex=True)
    handles = []
    if 1 in data.wrench and len(data.wrench) > 1:
        t, force, torque = per_period_errors(data.wrench, t_from=float("-inf"))
        phases = reference_phases(t, data.reference) if data.reference is not None and len(t) else None
        counted = t >= counted_from_s
        floor = per_period_errors(ideal, t_from=float("-inf")) if ideal is not None else None
        for row, (ax, err, name) in enumerate(zip(axes, (force, torque), ("force", "torque"))):
            ax.plot(t, err, color="black", linewidth=0.8, label="run")
            shown = [err]
            if floor is not None:
                floor_t, floor_err = floor[0], floor[1 + row]
                text = "ideal run\n(exact tracking, sensing)"
                if counted.any():
                    text += f"\nits median {float(np.median(floor_err[floor_t >= counted_from_s])):.3f}"
                ax.plot(floor_t, floor_err, color="tab:green", linewidth=0.8, label=text)
                shown.append(floor_err)
            if counted.any():
                med = float(np.median(err[counted]))
                ax.axhline(med, color="tab:red", linestyle="--", linewidth=1.0,
                           label=f"run's median over\nt >= {counted_from_s:g} s: {med:.3f}")
            scale, top = consensus_scale(np.concatenate(shown))
            if scale == "symlog":
                ax.set_yscale("symlog", linthresh=SYMLOG_LINEAR_BELOW, linscale=0.5)
            ax.set_ylim(0.0, top)
            ax.set_ylabel(f"{name} error [-]" + (f"\n(symlog, linear below {SYMLOG_LINEAR_BELOW:g})"
                                                 if scale == "symlog" else ""))
            if len(t):
                ax.axvspan(t[0], counted_from_s, color="0.85", zorder=0)
            for phase, colour in PHASE_COLOURS.items() if phases is not None else ():
                for start, end in _runs(t, phases == phase):
                    ax.axvspan(start, end, color=colour, alpha=0.15, zorder=0, linewidth=0)
            ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=7, frameon=False)  # beside its data
        handles.append(Patch(color="0.85", label=f"not counted (t < {counted_from_s:g} s)"))
        if phases is not None:
            handles += [Patch(color=c, alpha=0.15, label=PHASE_LABELS[p]) for p, c in PHASE_COLOURS.items()
                        if np.any(phases == p)]
    else:
        axes[0].text(0.5, 0.5, "no followers' wrenches recorded", transform=axes[0].transAxes, ha="center")
    axes[-1].set_xlabel("t [s]")
    if handles:
        fig.legend(handles, [h.get_label() for h in handles], loc="outside lower center", ncol=3, fontsize=7,
                   frameon=False)
    return save(fig, stem)


def _runs(t: np.ndarray, mask: np.ndarray) -> list[tuple[float, float]]:
    """The [start, end] times of each run of True in ``mask``."""
    edges = np.flatnonzero(np.diff(np.concatenate([[0], mask.astype(int), [0]])))
    return [(float(t[a]), float(t[b - 1])) for a, b in zip(edges[::2], edges[1::2])]

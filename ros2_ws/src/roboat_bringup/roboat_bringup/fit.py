"""Does the team fit the scenario's water? Checked before a run starts (pure numpy).

The rigid structure is swept along its reference: at the reference's start pose and every
FIT_STEP_S after, each module's rectangle (a x b at its offset r_i from the centre of mass,
rotated by psi) must keep FIT_MARGIN_M from every wall and lie inside every closed wall (the pool,
the basin). A tracked structure deviates from its reference by centimetres (position RMS
0.03-0.1 m, the largest error 0.06-0.18 m in docs/results.md's runs), so the margin is about the
largest such error: a layout that touches a wall on its reference, or comes within a tracking error
of it, is refused. ``--robots 24`` (6 x 4 modules, 5.4 x 1.8 m) crosses the pool's wall at its
start pose; ``--robots 12`` (4 x 3) passes within 0.06 m of it in the turn. A larger margin would
refuse teams that have run in the pool: 4x2 keeps 0.18 m (docs/results.md runs it), 3x3 0.27 m.

Exact distances are computed only near a wall (within the margin of the structure's enclosing
circle) and only for the modules with a free side: canal65's check takes about a second.
"""

from __future__ import annotations

import numpy as np

from roboat_bringup.geometry import module_corners, segment_distances
from roboat_model.errors import ConfigError
from roboat_model.trajectory import Trajectory

FIT_MARGIN_M = 0.15  # about the largest tracking error of the pool teams (0.06-0.18 m in docs/results.md)
FIT_STEP_S = 1.0  # at 0.4 m/s the reference moves 0.4 m between two checked poses


def modules_eta(eta: np.ndarray, offsets: np.ndarray) -> np.ndarray:
    """Each module's pose (T x N x 3) for structure poses ``eta`` (T x 3) and offsets r_i (N x 2,
    body axes): p_i = p + R(psi) r_i, psi_i = psi."""
    c, s = np.cos(eta[:, 2]), np.sin(eta[:, 2])
    x = eta[:, None, 0] + c[:, None] * offsets[None, :, 0] - s[:, None] * offsets[None, :, 1]
    y = eta[:, None, 1] + s[:, None] * offsets[None, :, 0] + c[:, None] * offsets[None, :, 1]
    return np.stack([x, y, np.broadcast_to(eta[:, None, 2], x.shape)], axis=-1)


def inside(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Whether each point (P x 2) lies inside the closed ``polygon`` (K x 2, last = first): ray casting."""
    a, b = polygon[:-1], polygon[1:]
    px, py = points[:, None, 0], points[:, None, 1]
    straddles = (a[None, :, 1] > py) != (b[None, :, 1] > py)
    with np.errstate(divide="ignore", invalid="ignore"):
        slope = (b[None, :, 0] - a[None, :, 0]) / (b[None, :, 1] - a[None, :, 1])
        x_cross = a[None, :, 0] + (py - a[None, :, 1]) * slope
    return np.count_nonzero(straddles & (px < x_cross), axis=1) % 2 == 1


def is_closed(wall: np.ndarray) -> bool:
    return len(wall) >= 4 and bool(np.allclose(wall[0], wall[-1]))


def point_segment_distances(point: np.ndarray, q1: np.ndarray, q2: np.ndarray) -> np.ndarray:
    """Distance from one point (2,) to each segment q1[j]-q2[j] (Q x 2)."""
    d = q2 - q1
    t = np.clip(np.sum((point - q1) * d, axis=1) / np.maximum(np.sum(d * d, axis=1), 1e-18), 0.0, 1.0)
    return np.linalg.norm(point - (q1 + t[:, None] * d), axis=1)


def outer_modules(offsets: np.ndarray, length_m: float, width_m: float) -> np.ndarray:
    """Indices of the modules with a free side (a neighbour cell a or b away is empty)."""
    cells = {(round(x / length_m), round(y / width_m)) for x, y in offsets}
    def free_side(x: float, y: float) -> bool:
        i, j = round(x / length_m), round(y / width_m)
        return any(c not in cells for c in ((i + 1, j), (i - 1, j), (i, j + 1), (i, j - 1)))
    return np.array([k for k, (x, y) in enumerate(offsets) if free_side(x, y)], dtype=int)


def sweep_clearance(traj: Trajectory, offsets: np.ndarray, length_m: float, width_m: float,
                    walls: list[np.ndarray], until_s: float | None = None, step_s: float = FIT_STEP_S,
                    near_m: float = FIT_MARGIN_M) -> tuple[float, float, int]:
    """(the smallest distance [m] from a module to a wall along the reference up to ``until_s``
    (default: its end), when [s], which robot (1-based)). 0 when a module crosses a wall or lies
    outside a closed one. Exact where it is below ``near_m``; above, a lower bound (a structure
    far from every wall is not measured module by module: canal65's check takes 0.2 s, not 7)."""
    outer = outer_modules(offsets, length_m, width_m)  # an inner module is never the closest to a wall
    offsets = offsets[outer]
    end = float(traj.t[-1]) if until_s is None else min(float(traj.t[-1]), float(traj.t[0]) + until_s)
    times = np.arange(float(traj.t[0]), end + 1e-9, step_s)
    eta, _, _ = traj.sample_many(times)
    poses = modules_eta(eta, offsets)  # T x N x 3
    segs = [(w[:-1], w[1:]) for w in walls if len(w) >= 2]
    q1 = np.concatenate([a for a, _ in segs])
    q2 = np.concatenate([b for _, b in segs])
    closed = [w for w in walls if is_closed(w)]
    radius = float(np.max(np.linalg.norm(offsets, axis=1))) + 0.5 * float(np.hypot(length_m, width_m))
    best = (np.inf, float(times[0]), 1)
    for k, pose in enumerate(poses):
        from_centre = point_segment_distances(eta[k, :2], q1, q2)
        near = from_centre < radius + near_m
        if not near.any():
            per_module = np.full(len(pose), float(from_centre.min()) - radius)
        else:
            corners = module_corners(pose, length_m, width_m)  # N x 4 x 2
            p1 = corners.reshape(-1, 2)
            p2 = np.roll(corners, -1, axis=1).reshape(-1, 2)
            per_module = segment_distances(p1, p2, q1[near], q2[near]).min(axis=1).reshape(-1, 4).min(axis=1)
        for polygon in closed:
            per_module = np.where(inside(pose[:, :2], polygon), per_module, 0.0)
        robot = int(np.argmin(per_module))
        if per_module[robot] < best[0]:
            best = (float(per_module[robot]), float(times[k]), int(outer[robot]) + 1)
    return best


def check_fit(what: str, traj: Trajectory, offsets: np.ndarray, length_m: float, width_m: float,
              walls: list[np.ndarray], scenario: str, until_s: float | None = None,
              margin_m: float = FIT_MARGIN_M) -> None:
    """ConfigError("layout") when the team ``what`` (e.g. "24 robots (6x4)") comes closer than
    ``margin_m`` to a wall of ``scenario`` along its reference (up to ``until_s`` of it)."""
    if not walls:
        return
    clearance, t, robot = sweep_clearance(traj, offsets, length_m, width_m, walls, until_s, near_m=margin_m)
    if clearance < margin_m:
        where = "touches or crosses a wall" if clearance <= 0.0 else f"comes within {clearance:.2f} m of a wall"
        raise ConfigError("layout", f"{what} does not fit {scenario}'s water: along the reference robot r{robot} "
                          f"{where} at t = {t:.0f} s (a team keeps {margin_m:g} m; a smaller team, another "
                          "scenario such as basin, or --trajectory)")

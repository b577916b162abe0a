"""Distances between the structure's footprint and walls (pure numpy)."""

from __future__ import annotations

import numpy as np


def module_corners(eta: np.ndarray, length_m: float, width_m: float) -> np.ndarray:
    """Corners (..., 4, 2) of module rectangles a x b centred at poses ``eta`` (..., 3)."""
    hx, hy = length_m / 2.0, width_m / 2.0
    local = np.array([[hx, hy], [-hx, hy], [-hx, -hy], [hx, -hy]])
    c, s = np.cos(eta[..., 2]), np.sin(eta[..., 2])
    rot = np.stack([np.stack([c, -s], -1), np.stack([s, c], -1)], -2)  # (..., 2, 2)
    return eta[..., None, :2] + np.einsum("...ij,kj->...ki", rot, local)


def segment_distances(p1: np.ndarray, p2: np.ndarray, q1: np.ndarray, q2: np.ndarray) -> np.ndarray:
    """Pairwise distances between segments p (P x 2) and q (Q x 2): P x Q, 0 where they cross."""
    p1, p2, q1, q2 = (np.asarray(a, dtype=float) for a in (p1, p2, q1, q2))

    def point_seg(pt: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        ab = b - a
        denom = np.maximum(np.sum(ab * ab, -1), 1e-18)
        t = np.clip(np.sum((pt - a) * ab, -1) / denom, 0.0, 1.0)
        return np.linalg.norm(pt - (a + t[..., None] * ab), axis=-1)

    P1, P2 = p1[:, None, :], p2[:, None, :]
    Q1, Q2 = q1[None, :, :], q2[None, :, :]
    d = np.minimum.reduce([point_seg(P1, Q1, Q2), point_seg(P2, Q1, Q2), point_seg(Q1, P1, P2), point_seg(Q2, P1, P2)])

    def cross(o: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
        return (a[..., 0] - o[..., 0]) * (b[..., 1] - o[..., 1]) - (a[..., 1] - o[..., 1]) * (b[..., 0] - o[..., 0])

    d1, d2 = cross(Q1, Q2, P1), cross(Q1, Q2, P2)
    d3, d4 = cross(P1, P2, Q1), cross(P1, P2, Q2)
    crossing = (d1 * d2 < 0) & (d3 * d4 < 0)
    return np.where(crossing, 0.0, d)


def footprint_clearance(modules_eta: np.ndarray, length_m: float, width_m: float, walls: list[np.ndarray]) -> float:
    """Smallest distance from any module's rectangle to any wall segment over all samples
    (``modules_eta``: T x N x 3). 0 means touching or crossing a wall."""
    if not walls or modules_eta.size == 0:
        return float("nan")
    segs = [(w[:-1], w[1:]) for w in (np.asarray(w, dtype=float) for w in walls) if len(w) >= 2]
    q1 = np.concatenate([s[0] for s in segs])
    q2 = np.concatenate([s[1] for s in segs])
    best = np.inf
    for eta in modules_eta:
        corners = module_corners(eta, length_m, width_m)  # N x 4 x 2
        p1 = corners.reshape(-1, 2)
        p2 = np.roll(corners, -1, axis=1).reshape(-1, 2)
        best = min(best, float(np.min(segment_distances(p1, p2, q1, q2))))
    return best

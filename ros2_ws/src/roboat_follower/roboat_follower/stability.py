"""Linear stability of a whole team under the consensus law: the one-period map of the structure
and every follower, linearised at rest (Coriolis is second order there; no saturation).

State x[k] = (nu[k], d_f[k-1]): the structure's velocity at t_k and the followers' wrenches of
the period just ended (the leader's wrench is a constant input and drops out). With the plant
M nu_dot + D nu = sum_j H_j^T d_j (eq. NForce; H_j^T d = [X, Y, N + rx Y - ry X]), each follower
measuring nu_i = H_i nu and nu_dot_i = H_i nu_dot (H_i = [[1, 0, -ry], [0, 1, rx], [0, 0, 1]]) and
the share update d_i <- (1 - g) d_i + (g / N) S_i (``roboat_follower.consensus``):

  nu_dot = M^-1 (P d_f[k-1] - D nu[k]),            P = [H_2^T ... H_N^T]
  d_f[k] = (1 - g) d_f[k-1] + (g / N) (G_M nu_dot + G_D nu[k]),   G_M = [M_f H_i]_i, G_D = [D_f H_i]_i
  nu[k+1] = A_d nu[k] + B_d P d_f[k]                (exact zero-order-hold discretisation)

The team is stable iff the spectral radius of this map is below 1. Why it matters: a follower's
local velocity carries omega x r_i, so its force rows answer a rotation, and the moment of those
forces, sum_i r_i x F_i, is a second, positive yaw feedback on top of the torque rows'
(N - 1) / N. With the paper's structure model it nearly doubles the yaw loop gain; the team is
yaw-unstable for every layout we tried, with the paper's or the composite model as the plant.
With the ``modules`` follower model and a rigid-body (composite) plant the local measurements sum
up exactly and the team is stable (``bench.py`` lists the radii).
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np

from roboat_model.layout import Layout
from roboat_model.params import ModuleParams
from roboat_model.structure import composite_structure_model, paper_structure_model
from roboat_model.vessel import Dof3Model, damping_matrix, mass_matrix

from roboat_follower.consensus import follower_structure_model
from roboat_model.consensus_mode import share_gain, share_scale


def plant_structure_model(module: ModuleParams, layout: Layout, kind: str) -> Dof3Model:
    if kind == "paper":
        return paper_structure_model(module, layout.dims(module))
    if kind == "composite":
        return composite_structure_model(module, layout)
    raise ValueError(f"plant model must be 'paper' or 'composite', got {kind!r}")


def offset_map(offset: np.ndarray) -> np.ndarray:
    """H(r): structure velocity -> the velocity at body offset r (``roboat_model.kinematics``)."""
    rx, ry = offset
    return np.array([[1.0, 0.0, -ry], [0.0, 1.0, rx], [0.0, 0.0, 1.0]])


def closed_loop_map(
    module: ModuleParams,
    layout: Layout,
    plant_model: str = "paper",
    follower_model: str = "paper_verbatim",
    law: str = "paper",
    share_gain_per_period: float = 1.0,
    alpha: float = 1.0,
    period_s: float = 0.1,
    layout_moments: bool = False,
    loop_gain: float = 1.0,
) -> np.ndarray:
    """The linear one-period map x[k] -> x[k+1] described in the module docstring.
    ``layout_moments``: the followers know the layout's second moments (else the rectangle's);
    ``loop_gain``: L* of law ``margin`` (its share scale c enters as c x the followers' model)."""
    n = layout.robots
    plant = plant_structure_model(module, layout, plant_model)
    dims = layout.dims(module)
    if layout_moments:
        dims = replace(dims, second_moments_m2=layout.second_moments(module))
    follower = follower_structure_model(module, dims, follower_model, alpha * share_scale(law, n, loop_gain))
    g = share_gain(law, n, period_s, period_s, share_gain_per_period)
    m_p, d_p = mass_matrix(plant), damping_matrix(plant)
    m_inv = np.linalg.inv(m_p)
    decay = np.exp(-np.diag(d_p) / np.diag(m_p) * period_s)
    a_d = np.diag(decay)
    b_d = np.diag((1.0 - decay) / np.diag(d_p))
    hs = [offset_map(r) for r in layout.offsets(module)[1:]]
    p = np.hstack([h.T for h in hs])
    g_m = np.vstack([mass_matrix(follower) @ h for h in hs])
    g_d = np.vstack([damping_matrix(follower) @ h for h in hs])
    k_d = (1.0 - g) * np.eye(3 * (n - 1)) + (g / n) * g_m @ m_inv @ p
    k_nu = (g / n) * (g_d - g_m @ m_inv @ d_p)
    top = np.hstack([a_d + b_d @ p @ k_nu, b_d @ p @ k_d])
    return np.vstack([top, np.hstack([k_nu, k_d])])


def spectral_radius(matrix: np.ndarray) -> float:
    return float(np.max(np.abs(np.linalg.eigvals(matrix))))


def growth_per_second(radius: float, period_s: float = 0.1) -> float:
    """ln(radius) / T: > 0 grows, < 0 decays (1/s)."""
    return math.log(radius) / period_s

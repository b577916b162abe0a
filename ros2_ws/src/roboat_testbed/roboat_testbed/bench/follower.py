"""``./scripts/roboat bench --only follower``: the follower law's figures, side by side.

Keys (N in 3, 9, 25, 65; laws ``paper``, ``fixed_gain`` (g = 1) and ``fixed_gain_g0.3``):

* ``follower.<law>.n<N>.convergence_s`` - documented 5 % time from the law's poles (alpha = 1);
* ``follower.<law>.n<N>.closed_loop_convergence_s`` - measured on the structure (paper model as
  plant and as the followers' model, heading locked: the translation consensus; see below);
* ``follower.<law>.n<N>.noise_std_n`` / ``noise_std_n_ekf_like`` - std of a follower's surge force
  [N] under the paper's measurement noise (std 0.1 on velocity, 0.03 on acceleration) and under a tenth
  of it (an EKF's outputs are much smoother), same setting;
* ``follower.rigid.<law>.n<N>...`` - the same on the full 3-DOF rigid body (composite plant,
  ``modules`` followers: the stable pairing), symmetric layouts with the leader at the centre;
* ``follower.alpha.n<N>.a<alpha>.steady_fraction`` (analysis) and ``..._closed_loop`` (measured);
* ``follower.stability.<layout>.<plant>_plant.<followers>_followers.<law>.spectral_radius`` -
  the team's linearised one-period map (> 1: unstable; ``roboat_follower.stability``);
* ``follower.fir_search.n<N>.best_radius`` - the fastest finite-memory law (3 taps) that stays
  stable with and without one extra period of latency, against ``one_minus_1_over_n``;
* ``follower.command_us`` - median CPU time of one follower's command (law + allocation).

Layouts: series3, 3x3, 5x5 and canal65 (the paper's) for the translation figures; the rigid-body
figures use 13x5 for N = 65, since canal65's leader sits 4 m ahead of the centre of mass and its
heading about the leader is nearly neutral for a constant leader wrench (no heading control here).
"""

from __future__ import annotations

import time
from dataclasses import replace
from typing import Any

import numpy as np
from scipy.optimize import minimize

from roboat_model import paper_noise
from roboat_model.layout import parse_layout
from roboat_model.params import load_module_params

from roboat_testbed.follower_loop import LoopSetup, constant, simulate
from roboat_follower.consensus import convergence_periods
from roboat_model.consensus_mode import share_gain, steady_fraction
from roboat_follower.controller import FollowerController
from roboat_follower.follower_config import follower_config
from roboat_follower.stability import closed_loop_map, spectral_radius

T = 0.1
LAWS = {"paper": ("paper", 1.0), "fixed_gain": ("fixed_gain", 1.0), "fixed_gain_g0.3": ("fixed_gain", 0.3)}
TRANSLATION_LAYOUTS = {3: "series3", 9: "3x3", 25: "5x5", 65: "canal65"}
RIGID_LAYOUTS = {3: "series3", 9: "3x3", 25: "5x5", 65: "13x5"}
SURGE = (4.0, 0.0, 0.0)  # [N]: a constant leader push that needs no rotation


def run(quick: bool = False) -> dict[str, Any]:
    module = load_module_params()
    sizes = (3, 9) if quick else (3, 9, 25, 65)
    out: dict[str, Any] = {}
    for name, (law, gain) in LAWS.items():
        for n in sizes:
            out.update(_law_figures(module, name, law, gain, n, TRANSLATION_LAYOUTS[n], quick, rigid=False))
            if not quick:
                out.update(_law_figures(module, name, law, gain, n, RIGID_LAYOUTS[n], quick, rigid=True))
    out.update(_alpha_figures(module, quick))
    out.update(_stability_figures(module, quick))
    if not quick:
        out.update(fir_latency_search((9, 65)))
    out["follower.command_us"] = _command_cost_us(module)
    return out


def _law_figures(module, name: str, law: str, gain: float, n: int, layout_name: str, quick: bool,
                 rigid: bool) -> dict[str, Any]:
    layout = parse_layout(layout_name)
    pairing = dict(model="modules", plant_model="composite") if rigid else dict(yaw_locked=True)
    prefix = f"follower.rigid.{name}.n{n}" if rigid else f"follower.{name}.n{n}"
    documented = convergence_periods(share_gain(law, n, T, T, gain), n) * T
    base = LoopSetup(layout, law=law, share_gain=gain, **pairing)
    result = simulate(replace(base, duration_s=documented + 5.0, leader_wrench=constant(SURGE)), module)
    figures = {
        f"{prefix}.layout": layout_name,
        f"{prefix}.convergence_s": round(documented, 3),
        f"{prefix}.closed_loop_convergence_s": round(result.convergence_time_s(0.05), 3),
    }
    # Noise about rest: the law is linear, so the leader's wrench would only shift the mean.
    noise_s = 10.0 if quick else 30.0
    for suffix, scale in (("noise_std_n", 1.0), ("noise_std_n_ekf_like", 0.1)):
        noisy = simulate(replace(base, duration_s=noise_s + 5.0, leader_wrench=constant((0.0, 0.0, 0.0)),
                               velocity_noise_std=scale * paper_noise.VELOCITY_STD,
                               accel_noise_std=scale * paper_noise.ACCEL_STD_MPS2, seed=7), module)
        surge = noisy.followers[noisy.t_s >= 5.0, :, 0]
        figures[f"{prefix}.{suffix}"] = round(float(np.sqrt(np.mean(np.var(surge, axis=0)))), 4)
    return figures


def _alpha_figures(module, quick: bool) -> dict[str, Any]:
    out: dict[str, Any] = {}
    for n, layout_name in ((3, "series3"), (65, "canal65")):
        if quick and n == 65:
            continue
        for alpha in (0.95, 0.99, 1.01, 1.02):
            key = f"follower.alpha.n{n}.a{alpha:g}"
            stable = alpha < n / (n - 1)
            out[f"{key}.steady_fraction"] = round(steady_fraction(n, alpha), 4) if stable else "diverges"
            lam = 1.0 - share_gain("paper", n, T, T, 1.0) * (n - alpha * (n - 1)) / n
            settle_s = min(120.0, T * np.log(1e-3) / np.log(lam)) if stable else 30.0
            res = simulate(LoopSetup(parse_layout(layout_name), duration_s=settle_s, leader_wrench=constant(SURGE),
                                    model_scale=alpha, yaw_locked=True), module)
            out[f"{key}.steady_fraction_closed_loop"] = round(float(np.mean(res.followers[-1, :, 0]) / SURGE[0]), 4)
    return out


def _stability_figures(module, quick: bool) -> dict[str, Any]:
    out: dict[str, Any] = {}
    layouts = ("series3", "parallel3", "3x3") if quick else ("series3", "parallel3", "3x3", "5x5", "13x5", "canal65")
    for layout_name in layouts:
        layout = parse_layout(layout_name)
        for plant, followers in (("paper", "paper"), ("composite", "paper"), ("paper", "modules"),
                                 ("composite", "modules")):
            for law in ("paper", "fixed_gain"):
                key = f"follower.stability.{layout_name}.{plant}_plant.{followers}_followers.{law}.spectral_radius"
                out[key] = round(spectral_radius(closed_loop_map(module, layout, plant, followers, law)), 5)
    return out


def fir_latency_search(sizes: tuple[int, ...], taps: int = 3, starts: int = 6, seed: int = 3) -> dict[str, Any]:
    """Finite-memory laws d_i[k] = (1/N) sum_j h_j S_i[k-j] (sum h = 1: consensus at alpha = 1;
    followers agree after ``taps`` periods). With the measurement one period late (S[k] = sum d[k-1])
    or two (one extra period of latency), the common mode has z^(n+m) - rho sum_j h_j z^(n-1-j) as
    characteristic polynomial, rho = (N-1)/N. The search minimises the worse spectral radius."""
    rng = np.random.default_rng(seed)
    out: dict[str, Any] = {}
    for n in sizes:
        rho = (n - 1) / n

        def worst(x: np.ndarray) -> float:
            h = np.append(x, 1.0 - np.sum(x))
            radii = []
            for latency in (0, 1):
                poly = np.zeros(taps + latency + 1)
                poly[0] = 1.0
                poly[1 + latency:] -= rho * h
                radii.append(np.max(np.abs(np.roots(poly))))
            return float(max(radii))

        best = min((minimize(worst, rng.normal(0.0, 0.5, taps - 1), method="Nelder-Mead",
                             options={"maxiter": 3000, "xatol": 1e-7, "fatol": 1e-9}).fun for _ in range(starts)))
        out[f"follower.fir_search.n{n}.best_radius"] = round(best, 5)
        out[f"follower.fir_search.n{n}.one_minus_1_over_n"] = round(1.0 - 1.0 / n, 5)
    return out


def _command_cost_us(module) -> float:
    layout = parse_layout("canal65")
    dims = layout.dims(module)
    config = follower_config({"robots": layout.robots, "structure_length_m": dims.length_m,
                              "structure_width_m": dims.width_m})
    controller = FollowerController(config, module)
    rng = np.random.default_rng(1)
    samples = []
    for k in range(2000):
        nu, rate = rng.normal(0.0, 0.1, 3), rng.normal(0.0, 0.05, 3)
        started = time.perf_counter()
        controller.command(k * 100_000_000, nu, rate)
        samples.append(time.perf_counter() - started)
    return round(float(np.median(samples)) * 1e6, 1)

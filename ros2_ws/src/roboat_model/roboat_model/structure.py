"""Models of the floating structure of N rigidly connected modules (paper section
"Modeling of Floating Modular Structure").

  M_g nu_dot + C_g(nu) nu + D_g nu = tau_g                           eq. NRobotDynamics
  tau_g = sum_i tau_i + [0, 0, sum_i r_i x F_i]                      eq. NForce

Two models of the same form (:class:`~roboat_model.vessel.Dof3Model`):

* :func:`paper_structure_model` - the paper's scaling laws, built only from what every robot
  knows (Assumption 1: N, l*a, w*b). It is the model of the controllers, and the plant's default.
* :func:`composite_structure_model` - the rigid-body sum of the modules at their offsets (mass,
  parallel-axis inertia, each module's drag at its own velocity). It needs the layout, so only the
  plant can build it; it is the alternative "truth" that shows what the paper's model leaves out.

Both reduce exactly to the module model for N = 1.
"""

from __future__ import annotations

import numpy as np

from roboat_model.layout import Layout, StructureDims
from roboat_model.params import ModuleParams
from roboat_model.vessel import Dof3Model, module_model


def paper_structure_model(module: ModuleParams, dims: StructureDims) -> Dof3Model:
    """M_g, C_g, D_g of eqs. Nmassmatrix, NCoriolis, Ndrag, with two documented deviations.

    * eq. Nmassmatrix: M_g33 = m33 (l^2 a^2 + w^2 b^2) / 12 multiplies an inertia (kg m^2) by a
      squared length, and is not m33 for l = w = 1. It is the solid-cuboid law I = m (L^2 + W^2)/12
      with m33 standing where a mass belongs. We keep the cuboid law and its scaling with the
      structure's size, with the structure's mass N m in place of m and calibrated on the module:
          M_g33 = N m33 (l^2 a^2 + w^2 b^2) / (a^2 + b^2),
      which is m33 for N = l = w = 1 and, when m33 is the rigid box inertia m (a^2 + b^2)/12,
      exactly the cuboid inertia N m (l^2 a^2 + w^2 b^2)/12 of the whole structure.
    * eq. Ndrag: D_g33 = l^3 N_omega / 4 is N_omega / 4 for l = 1. We keep the l^3 law and drop
      the 1/4, so D_g33 = l^3 N_omega. D_g11 = l X_u and D_g22 = w Y_v are the paper's.
    * eq. NCoriolis: C_g = N C(nu), i.e. C built from N m11 and N m22 - the paper's, and the
      form C(nu) takes for the diagonal M_g (M_g11 = N m11, M_g22 = N m22).

    l = length_m / a and w = width_m / b (Assumption 1 gives the lengths).
    """
    a, b = module.length_a_m, module.width_b_m
    n = float(dims.robots)
    l = dims.length_m / a  # noqa: E741 - the paper's symbol
    w = dims.width_m / b
    return Dof3Model(
        m11=n * module.m11_kg,
        m22=n * module.m22_kg,
        m33=n * module.m33_kgm2 * (dims.length_m**2 + dims.width_m**2) / (a**2 + b**2),
        d11=l * module.x_u_ns_per_m,
        d22=w * module.y_v_ns_per_m,
        d33=l**3 * module.n_r_nms_per_rad,
    )


def composite_structure_model(module: ModuleParams, layout: Layout) -> Dof3Model:
    """Rigid-body sum of the modules about the structure's centre of mass.

    A module at offset r = (rx, ry) moves with nu_i = H(r) nu, H = [[1, 0, -ry], [0, 1, rx], [0, 0, 1]];
    kinetic energy and drag power add up to M = sum H^T M_1 H and D = sum H^T D_1 H. The off-diagonal
    terms are proportional to sum r_i = 0 and vanish, leaving the parallel-axis terms:
        M33 = N m33 + m11 sum ry^2 + m22 sum rx^2,   D33 = N N_omega + X_u sum ry^2 + Y_v sum rx^2.
    """
    return rigid_body_model(module, layout.robots, layout.second_moments(module))


def rigid_body_model(module: ModuleParams, robots: int, second_moments_m2: tuple[float, float]) -> Dof3Model:
    """``composite_structure_model`` from N and (sum rx^2, sum ry^2) alone: all it depends on."""
    one = module_model(module)
    n = float(robots)
    sx2, sy2 = second_moments_m2
    return Dof3Model(
        m11=n * one.m11,
        m22=n * one.m22,
        m33=n * one.m33 + one.m11 * sy2 + one.m22 * sx2,
        d11=n * one.d11,
        d22=n * one.d22,
        d33=n * one.d33 + one.d11 * sy2 + one.d22 * sx2,
    )


STRUCTURE_MODELS = ("paper", "composite")


def structure_model_from_dims(kind: str, module: ModuleParams, dims: StructureDims) -> Dof3Model:
    """What a controller that knows only ``dims`` (Assumption 1, and the second moments when given)
    can build of either structure model: ``paper`` (eqs. Nmassmatrix, NCoriolis, Ndrag) or
    ``composite`` (the rigid-body sum, with ``layout_second_moments``)."""
    if kind == "paper":
        return paper_structure_model(module, dims)
    if kind == "composite":
        return rigid_body_model(module, dims.robots, layout_second_moments(module, dims))
    raise ValueError(f"unknown structure model {kind!r} (use one of {', '.join(STRUCTURE_MODELS)})")


def structure_wrench(offsets: np.ndarray, module_wrenches: np.ndarray) -> np.ndarray:
    """eq. NForce: tau_g = sum tau_i + [0, 0, sum r_i x F_i].

    ``offsets`` is N x 2 (body axes), ``module_wrenches`` N x 3 ([X, Y, N] of each module in the
    shared body axes - headings are aligned). The paper writes ||sum r_i x F_i||; in the plane the
    cross product is the signed scalar rx Fy - ry Fx, and taking its norm would drop the sign, so
    we keep the signed value.
    """
    offsets = np.asarray(offsets, dtype=float)
    w = np.asarray(module_wrenches, dtype=float)
    total = w.sum(axis=0)
    total[2] += float(np.sum(offsets[:, 0] * w[:, 1] - offsets[:, 1] * w[:, 0]))
    return total


# Smallest yaw inertia / damping the correction below may leave, as a fraction of the original: a
# layout far from a full rectangle could otherwise drive the corrected terms through zero.
MOMENT_CORRECTION_FLOOR = 0.02


def layout_second_moments(module: ModuleParams, dims: StructureDims) -> tuple[float, float]:
    """(sum rx^2, sum ry^2): those ``dims`` gives, else a full l x w rectangle's, from Assumption 1
    alone: N (L^2 - a^2) / 12 and N (W^2 - b^2) / 12 (the variance of l equally spaced cells)."""
    if dims.second_moments_m2 is not None:
        return dims.second_moments_m2
    n = float(dims.robots)
    a, b = module.length_a_m, module.width_b_m
    return n * max(dims.length_m**2 - a * a, 0.0) / 12.0, n * max(dims.width_m**2 - b * b, 0.0) / 12.0


def rotation_answer_gains(model: Dof3Model, module: ModuleParams, dims: StructureDims) -> tuple[float, float]:
    """(kappa_m, kappa_d): the moment of the followers' answers to a rotation is kappa_m r_dot +
    kappa_d r once their law has settled (``moment_corrected_model`` says why)."""
    sx2, sy2 = layout_second_moments(module, dims)
    n = float(dims.robots)
    return (model.m11 * sy2 + model.m22 * sx2) / n, (model.d11 * sy2 + model.d22 * sx2) / n


def moment_corrected_model(model: Dof3Model, module: ModuleParams, dims: StructureDims) -> Dof3Model:
    """The structure model with its yaw row corrected for what local sensing adds to it.

    A follower at r_i senses nu_i = nu + omega x r_i (eq. DistributedControlLawWithLocalMeasurement),
    so its force rows answer a rotation with dF_i = (M_g (r_dot x r_i) + D_g (r x r_i)) / N. Under
    Assumption 2 these cancel in the sum of forces, as the paper's analysis shows, but not in their
    moment: sum_i r_i x dF_i = kappa_m r_dot + kappa_d r, with
        kappa_m = (M_g11 sum ry^2 + M_g22 sum rx^2) / N,  kappa_d = (D_g11 sum ry^2 + D_g22 sum rx^2) / N.
    That moment is a yaw feedback the paper leaves out; the followers' torque rows then read it as
    the team's torque and amplify it, and the team's yaw is unstable for every layout (see
    roboat_follower.stability). Subtracting it - M_g33 -> M_g33 - kappa_m, D_g33 -> D_g33 - kappa_d -
    gives the followers the team's true torque again, and the leader the yaw dynamics the team
    then has. The second moments come from Assumption 1 (``layout_second_moments``): no robot
    needs its position.
    """
    kappa_m, kappa_d = rotation_answer_gains(model, module, dims)
    return Dof3Model(
        model.m11, model.m22, max(model.m33 - kappa_m, MOMENT_CORRECTION_FLOOR * model.m33),
        model.d11, model.d22, max(model.d33 - kappa_d, MOMENT_CORRECTION_FLOOR * model.d33),
    )

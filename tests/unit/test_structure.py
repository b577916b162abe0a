from dataclasses import replace

import numpy as np
import pytest

from roboat_model.errors import ConfigError
from roboat_model.layout import PRESETS, StructureDims, parse_layout, second_moments_param
from roboat_model.params import module_params_from_mapping
from roboat_model.structure import (
    composite_structure_model, layout_second_moments, moment_corrected_model, paper_structure_model, structure_wrench,
)
from roboat_model.vessel import module_model


def test_structure_models_equal_the_module_model_for_one_robot(module):
    single = PRESETS["single"]()
    one = module_model(module)
    for model in (paper_structure_model(module, single.dims(module)), composite_structure_model(module, single)):
        for name in ("m11", "m22", "m33", "d11", "d22", "d33"):
            assert getattr(model, name) == pytest.approx(getattr(one, name), rel=1e-12), name


def test_paper_scaling_laws(module):
    series = paper_structure_model(module, parse_layout("series3").dims(module))
    parallel = paper_structure_model(module, parse_layout("parallel3").dims(module))
    a, b = module.length_a_m, module.width_b_m
    assert series.m11 == pytest.approx(3 * module.m11_kg) and series.m22 == pytest.approx(3 * module.m22_kg)
    assert series.d11 == pytest.approx(3 * module.x_u_ns_per_m)  # l X_u, l = 3
    assert series.d22 == pytest.approx(module.y_v_ns_per_m)  # w Y_v, w = 1
    assert series.d33 == pytest.approx(27 * module.n_r_nms_per_rad)  # l^3 N_omega
    assert parallel.d11 == pytest.approx(module.x_u_ns_per_m) and parallel.d22 == pytest.approx(3 * module.y_v_ns_per_m)
    assert parallel.d33 == pytest.approx(module.n_r_nms_per_rad)
    assert series.m33 == pytest.approx(3 * module.m33_kgm2 * (9 * a * a + b * b) / (a * a + b * b))


def test_paper_inertia_is_the_cuboid_law_and_matches_the_composite_body(module):
    """With m33 the rigid box inertia and no added mass, M_g33 equals the composite body's
    parallel-axis inertia: both are N m (l^2 a^2 + w^2 b^2) / 12."""
    m, a, b = module.mass_kg, module.length_a_m, module.width_b_m
    rigid = module_params_from_mapping(
        module.as_dict() | {"m11_kg": m, "m22_kg": m, "m33_kgm2": m * (a * a + b * b) / 12}
    )
    for spec in ("4x4", "3x2", "series3", "parallel3"):
        lay = parse_layout(spec)
        paper = paper_structure_model(rigid, lay.dims(rigid))
        comp = composite_structure_model(rigid, lay)
        cuboid = lay.robots * m * ((lay.l * a) ** 2 + (lay.w * b) ** 2) / 12
        assert paper.m33 == pytest.approx(cuboid, rel=1e-12)
        assert comp.m33 == pytest.approx(cuboid, rel=1e-12)


def test_composite_drag_adds_each_modules_drag_at_its_offset(module):
    lay = parse_layout("series3")
    comp = composite_structure_model(module, lay)
    assert comp.d11 == pytest.approx(3 * module.x_u_ns_per_m)
    # modules at x = +-a: their sway drag resists yaw with arm a
    expected = 3 * module.n_r_nms_per_rad + 2 * module.y_v_ns_per_m * module.length_a_m**2
    assert comp.d33 == pytest.approx(expected)


def test_structure_wrench_adds_the_moment_of_offset_forces():
    offsets = np.array([[0.0, 0.45], [0.0, -0.45]])
    # the port module pushes forward, the starboard one back: a clockwise couple about z up
    w = structure_wrench(offsets, np.array([[2.0, 0.0, 0.0], [-2.0, 0.0, 0.0]]))
    np.testing.assert_allclose(w, [0.0, 0.0, -2 * 2.0 * 0.45])
    w = structure_wrench(offsets, np.array([[2.0, 1.0, 0.1], [2.0, 1.0, 0.1]]))
    np.testing.assert_allclose(w, [4.0, 2.0, 0.2])
    bow = structure_wrench(np.array([[0.9, 0.0]]), np.array([[0.0, 1.0, 0.0]]))
    assert bow[2] == pytest.approx(0.9)


def test_dims_validation():
    with pytest.raises(Exception, match="team.robots"):
        StructureDims(0, 1.0, 1.0)
    with pytest.raises(Exception, match="team.width_m"):
        StructureDims(3, 1.0, -1.0)


def test_second_moments_from_assumption_1_match_rectangular_layouts(module):
    from roboat_model.structure import layout_second_moments

    for spec in ("series3", "parallel3", "4x3", "1x1"):
        lay = parse_layout(spec)
        r = lay.offsets(module)
        sx2, sy2 = layout_second_moments(module, lay.dims(module))
        assert sx2 == pytest.approx(float(np.sum(r[:, 0] ** 2)), abs=1e-12)
        assert sy2 == pytest.approx(float(np.sum(r[:, 1] ** 2)), abs=1e-12)


def test_moment_correction_subtracts_the_moment_of_rotation_induced_forces(module):
    """The moment of the followers' answers to a rotation, summed exactly over a layout, is what
    the corrected yaw row removes."""
    from roboat_model.structure import moment_corrected_model

    lay = parse_layout("3x3")
    dims = lay.dims(module)
    model = paper_structure_model(module, dims)
    corrected = moment_corrected_model(model, module, dims)
    r_rate, r_dot = 0.2, 0.05
    moment = 0.0
    for rx, ry in lay.offsets(module):
        # the force a follower adds because it senses omega x r_i instead of the centre's velocity
        dfx = (model.m11 * (-r_dot * ry) + model.d11 * (-r_rate * ry)) / lay.robots
        dfy = (model.m22 * (r_dot * rx) + model.d22 * (r_rate * rx)) / lay.robots
        moment += rx * dfy - ry * dfx
    removed = (model.m33 - corrected.m33) * r_dot + (model.d33 - corrected.d33) * r_rate
    assert removed == pytest.approx(moment, rel=1e-12)
    assert (corrected.m11, corrected.d22) == (model.m11, model.d22)
    single = paper_structure_model(module, parse_layout("single").dims(module))
    assert moment_corrected_model(single, module, parse_layout("single").dims(module)) == single


@pytest.mark.parametrize("name", ["parallel3", "series3", "3x3", "2x4"])
def test_a_full_rectangles_second_moments_are_what_assumption_1_implies(module, name):
    lay = parse_layout(name)
    assert lay.second_moments(module) == pytest.approx(layout_second_moments(module, lay.dims(module)), abs=1e-12)


def test_given_second_moments_replace_the_rectangles(module):
    lay = parse_layout("canal65")
    dims = lay.dims(module)
    exact = lay.second_moments(module)
    assert exact[0] < 0.9 * layout_second_moments(module, dims)[0]  # 8 x 8 + 1 is no 9 x 8 rectangle
    told = replace(dims, second_moments_m2=exact)
    assert layout_second_moments(module, told) == exact
    model = paper_structure_model(module, dims)
    kappa_m = (model.m11 * exact[1] + model.m22 * exact[0]) / 65
    assert moment_corrected_model(model, module, told).m33 == pytest.approx(model.m33 - kappa_m)


@pytest.mark.parametrize("bad", [(1.0,), (1.0, -0.1), (float("nan"), 1.0), (1.0, 2.0, 3.0)])
def test_bad_second_moments_are_refused_naming_the_field(bad):
    with pytest.raises(ConfigError, match="structure_second_moments_m2"):
        StructureDims(3, 2.7, 0.45, bad)
    with pytest.raises(ConfigError, match="follower.structure_second_moments_m2"):
        second_moments_param(bad, "follower")
    assert second_moments_param([], "follower") is None

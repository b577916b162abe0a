import numpy as np
import pytest

from roboat_model.allocation import ThrustAllocator
from roboat_model.errors import ConfigError
from roboat_model.vessel import thrust_matrix


@pytest.fixture
def alloc(module):
    return ThrustAllocator(module)


def test_papers_limits(alloc):
    assert alloc.max_force_n(np.pi / 4) == pytest.approx(16.97, abs=0.005)
    assert alloc.max_torque_nm() == pytest.approx(8.10, abs=1e-9)
    assert alloc.max_force_n(0.0) == pytest.approx(12.0)
    assert alloc.max_force_n(np.pi / 2) == pytest.approx(12.0)


def test_limit_wrenches_are_reached_exactly(alloc):
    f = alloc.allocate(np.array([12.0, 12.0, 0.0]))
    assert not f.saturated
    np.testing.assert_allclose(np.hypot(*f.wrench[:2]), 16.97, atol=0.005)
    t = alloc.allocate(np.array([0.0, 0.0, 8.10]))
    assert not t.saturated and t.wrench[2] == pytest.approx(8.10)
    np.testing.assert_allclose(np.abs(t.thrusts_n), 6.0)


def test_round_trip_of_feasible_wrenches(alloc, rng):
    for _ in range(200):
        w = rng.uniform([-8, -8, -3], [8, 8, 3])
        if not alloc.is_reachable(w):
            continue
        out = alloc.allocate(w)
        assert not out.saturated
        np.testing.assert_allclose(alloc.B @ out.thrusts_n, w, atol=1e-9)
        assert np.all(np.abs(out.thrusts_n) <= 6.0 + 1e-12)


def test_small_wrenches_get_the_minimum_norm_solution(alloc):
    w = np.array([2.0, -1.0, 0.3])
    np.testing.assert_allclose(alloc.allocate(w).thrusts_n, np.linalg.pinv(alloc.B) @ w, atol=1e-12)


def test_thruster_geometry_signs(module):
    """Left thruster forward turns clockwise seen from above (negative yaw about z up); the
    anterior thruster pushing to port turns counter-clockwise."""
    B = thrust_matrix(module)
    assert B[:, 0] @ [1, 0, 0] == 1 and B[2, 0] == pytest.approx(-0.45)
    assert B[2, 1] == pytest.approx(0.45)
    assert B[1, 2] == 1 and B[2, 2] == pytest.approx(0.225)
    assert B[2, 3] == pytest.approx(-0.225)


def test_scale_priority_keeps_the_direction(alloc):
    w = np.array([30.0, 10.0, 4.0])
    out = alloc.allocate(w)
    assert out.saturated
    ratio = out.wrench / w
    np.testing.assert_allclose(ratio, ratio[0], rtol=1e-9)
    assert ratio[0] == pytest.approx(alloc.max_scale(w), rel=1e-9)
    assert np.max(np.abs(out.thrusts_n)) == pytest.approx(6.0)


def test_torque_priority_keeps_the_torque(module):
    alloc = ThrustAllocator(module, "torque")
    out = alloc.allocate(np.array([20.0, 0.0, 3.0]))
    assert out.saturated
    assert out.wrench[2] == pytest.approx(3.0, abs=1e-9)
    assert 0.0 < out.wrench[0] < 12.0
    assert abs(out.wrench[1]) < 1e-9


def test_force_priority_keeps_the_force(module):
    alloc = ThrustAllocator(module, "force")
    out = alloc.allocate(np.array([10.0, 0.0, 8.0]))
    assert out.wrench[0] == pytest.approx(10.0, abs=1e-9)
    assert 0.0 < out.wrench[2] < 8.0


def test_bad_input_is_rejected(module, alloc):
    with pytest.raises(ValueError):
        alloc.allocate(np.array([np.nan, 0.0, 0.0]))
    with pytest.raises(ConfigError, match="^allocation_priority: must be one of"):
        ThrustAllocator(module, "biggest")

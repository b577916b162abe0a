"""Fixed-step integrators the nodes share.

* :func:`gauss_legendre2_step` - the 2-stage Gauss-Legendre collocation method (implicit, A-stable,
  order 4), the paper's plant integrator ("Simulations"). Stages solved by simplified Newton with
  the Jacobian at the step's start (analytic if given, else forward differences).
* :func:`rk4_step` - classical Runge-Kutta, order 4 (explicit).
* :func:`linear_decay_step` - the exact solution over dt of x' = g - k x with g held constant.
  Used where an explicit method would be unstable: the follower law (k = N, time constant 1/N is
  shorter than the control period once N > 10 at 10 Hz) and first-order thruster lag.
"""

from __future__ import annotations

import math
from typing import Callable

import numpy as np

Rhs = Callable[[float, np.ndarray], np.ndarray]

_SQ3 = math.sqrt(3.0)
GL2_C = np.array([0.5 - _SQ3 / 6.0, 0.5 + _SQ3 / 6.0])
GL2_A = np.array([[0.25, 0.25 - _SQ3 / 6.0], [0.25 + _SQ3 / 6.0, 0.25]])
GL2_B = np.array([0.5, 0.5])


class ConvergenceError(RuntimeError):
    pass


def numerical_jacobian(f: Rhs, t: float, y: np.ndarray, eps: float = 1e-7) -> np.ndarray:
    f0 = f(t, y)
    jac = np.empty((y.size, y.size))
    for k in range(y.size):
        h = eps * max(1.0, abs(y[k]))
        yk = y.copy()
        yk[k] += h
        jac[:, k] = (f(t, yk) - f0) / h
    return jac


def gauss_legendre2_step(
    f: Rhs,
    t: float,
    y: np.ndarray,
    h: float,
    jac: Callable[[float, np.ndarray], np.ndarray] | None = None,
    tol: float = 1e-12,
    max_iter: int = 50,
) -> np.ndarray:
    """One step of the 2-stage Gauss-Legendre method: y(t) -> y(t + h)."""
    y = np.asarray(y, dtype=float)
    n = y.size
    J = jac(t, y) if jac is not None else numerical_jacobian(f, t, y)
    # Newton matrix of the stage equations G(K) = K - f(t + c h, y + h A K) = 0, J frozen:
    # I - h kron(A, J), built block by block (np.kron costs more than the rest of a plant step)
    newton = np.eye(2 * n)
    for i in range(2):
        for j in range(2):
            newton[i * n:(i + 1) * n, j * n:(j + 1) * n] -= h * (GL2_A[i, j] * J)
    lu = np.linalg.inv(newton)  # 12 x 12 for the plant: an explicit inverse is cheapest here
    k0 = f(t, y)
    K = np.concatenate([k0, k0])
    scale = 1.0 + np.abs(K).max()
    t1, t2 = t + GL2_C[0] * h, t + GL2_C[1] * h
    G = np.empty(2 * n)
    for _ in range(max_iter):
        K1, K2 = K[:n], K[n:]
        y1 = y + h * (GL2_A[0, 0] * K1 + GL2_A[0, 1] * K2)
        y2 = y + h * (GL2_A[1, 0] * K1 + GL2_A[1, 1] * K2)
        G[:n] = K1 - f(t1, y1)
        G[n:] = K2 - f(t2, y2)
        dK = lu @ G
        K = K - dK
        if np.abs(dK).max() <= tol * scale:
            break
    else:
        raise ConvergenceError(f"Gauss-Legendre stages did not converge in {max_iter} iterations (h={h:g})")
    return y + h * (GL2_B[0] * K[:n] + GL2_B[1] * K[n:])


def rk4_step(f: Rhs, t: float, y: np.ndarray, h: float) -> np.ndarray:
    k1 = f(t, y)
    k2 = f(t + h / 2, y + h / 2 * k1)
    k3 = f(t + h / 2, y + h / 2 * k2)
    k4 = f(t + h, y + h * k3)
    return y + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)


def linear_decay_step(x: np.ndarray, forcing: np.ndarray, rate: float, dt: float) -> np.ndarray:
    """Exact x(t + dt) for x' = forcing - rate * x with forcing constant over the step."""
    if rate <= 0.0:
        return x + dt * forcing
    decay = math.exp(-rate * dt)
    return decay * x + (1.0 - decay) / rate * forcing

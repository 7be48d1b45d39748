"""Shared helpers of the kernel tests: random admissible states and Taylor tests."""
import numpy as np

# [kappa, chi0, Mr, gamma, A] (kernels.constants) — sample-4-like, dimensionless
PARAMS = np.array([150.0, 1.6, 0.3, 0.05, 1e-2])
KINDS = (0, 1, 2)
KIND_IDS = ("beam", "air_ext", "air_paper")


def random_F(rng, scale=0.25):
    """A random F with det F > 0.3 (large rotations included)."""
    while True:
        th = rng.uniform(-np.pi, np.pi)
        Q = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
        F = Q @ (np.eye(2) + scale * rng.standard_normal((2, 2)))
        if np.linalg.det(F) > 0.3:
            return F


def random_cell(rng, size=0.3):
    """A random counter-clockwise triangle and mild random u (affine + noise), random ψ."""
    while True:
        xe = size * (np.array([[0.0, 0.0], [1.0, 0.1], [0.2, 0.9]]) + 0.15 * rng.standard_normal((3, 2)))
        xe += rng.uniform(-1, 1, 2)
        e1, e2 = xe[1] - xe[0], xe[2] - xe[0]
        if e1[0] * e2[1] - e1[1] * e2[0] > 0.2 * size ** 2:
            break
    D = random_F(rng) - np.eye(2)
    ue = (xe @ D.T + 0.1 * rng.standard_normal(2)).reshape(6) + 0.01 * size * rng.standard_normal(6)
    pe = size * rng.standard_normal(6)
    return xe, ue, pe


def taylor_orders(f, x, d, eps0=1e-3, n=5):
    """Observed orders of |f(x + ε d) - model(ε)| for ε = eps0 / 2^k.

    ``f(x, eps) -> remainder`` must return the Taylor remainder at x + eps d.
    """
    eps = eps0 / 2.0 ** np.arange(n)
    r = np.array([f(x, e) for e in eps])
    assert np.all(r > 0), r
    return np.log(r[:-1] / r[1:]) / np.log(2.0), r


def assert_second_order(orders, r, floor=1e-13):
    assert r[-1] > floor, f"remainder at round-off level, pick larger eps: {r}"
    assert np.min(orders) >= 1.9, f"observed orders {orders}, remainders {r}"


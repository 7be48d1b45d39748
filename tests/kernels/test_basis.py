"""Quadrature rules and P1/P2 basis functions on the reference triangle."""
from math import factorial

import numpy as np
import pytest

from kernels.basis import P2_NODES, p1_grads, p1_values, p2_grads, p2_values
from kernels.quadrature import DEFAULT_DEGREE, triangle_rule


def _exact_monomial(i, j):
    return factorial(i) * factorial(j) / factorial(i + j + 2)


@pytest.mark.parametrize("degree", [1, 2, 4])
def test_rule_exact_to_its_degree(degree):
    pts, w = triangle_rule(degree)
    assert pts.shape == (w.size, 2)
    assert abs(w.sum() - 0.5) < 1e-15
    for i in range(degree + 1):
        for j in range(degree + 1 - i):
            q = np.sum(w * pts[:, 0] ** i * pts[:, 1] ** j)
            assert abs(q - _exact_monomial(i, j)) < 1e-15, (i, j)
    # and not exact one degree higher (the stated degree is sharp)
    k = degree + 1
    errs = [abs(np.sum(w * pts[:, 0] ** i * pts[:, 1] ** (k - i)) - _exact_monomial(i, k - i))
            for i in range(k + 1)]
    assert max(errs) > 1e-6


def test_default_rule_is_degree_2_with_3_points():
    assert DEFAULT_DEGREE == 2
    assert triangle_rule()[0].shape == (3, 2)


def test_lagrange_property_and_partition_of_unity(rng):
    assert np.allclose(p2_values(P2_NODES), np.eye(6), atol=1e-15)
    assert np.allclose(p1_values(P2_NODES[:3]), np.eye(3), atol=1e-15)
    pts = rng.uniform(0, 0.5, (7, 2))
    assert np.allclose(p2_values(pts).sum(1), 1.0)
    assert np.allclose(p2_grads(pts).sum(2), 0.0)
    assert np.allclose(p1_grads(pts).sum(2), 0.0)


def test_gradients_match_finite_differences(rng):
    pts = rng.uniform(0.05, 0.45, (5, 2))
    h = 1e-6
    for vals, grads in ((p1_values, p1_grads), (p2_values, p2_grads)):
        g = grads(pts)
        for k in range(2):
            dp = np.zeros(2)
            dp[k] = h
            fd = (vals(pts + dp) - vals(pts - dp)) / (2 * h)
            assert np.allclose(g[:, k, :], fd, atol=1e-8)

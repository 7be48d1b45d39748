"""Quadrature rules on the reference triangle (0,0), (1,0), (0,1).

``triangle_rule(degree)`` returns ``(points, weights)`` with ``points`` of shape
(nq, 2) and ``weights`` of shape (nq,) summing to 1/2 (the reference area). The rule
integrates every polynomial of total degree <= ``degree`` exactly:

- degree 1: centroid, 1 point;
- degree 2: 3 interior points (1/6, 1/6), (2/3, 1/6), (1/6, 2/3), weights 1/6 — the
  default (``DEFAULT_DEGREE``). On affine triangles with P1 displacement and P2
  potential, F is constant per cell and ∇ψ is linear, and the energy density is
  quadratic in ∇ψ, so this rule integrates the whole cell energy exactly;
- degree 4: 6 points (Strang–Fix / Dunavant), used to check the degree-2 results.

>>> pts, w = triangle_rule(2)
>>> pts.shape, float(w.sum())
((3, 2), 0.5)
"""
import numpy as np

DEFAULT_DEGREE = 2

# Dunavant (1985) degree-4 rule, 6 points in two orbits of the form (a, a, 1 - 2a).
_D4_A = (0.445948490915964886318329253883, 0.091576213509770743459571463402)
_D4_W = (0.223381589678011465944827886580, 0.109951743655321867388505446753)


def triangle_rule(degree=DEFAULT_DEGREE):
    """Points (nq, 2) and weights (nq,) of a rule exact up to total degree ``degree``.

    Args:
        degree: required polynomial degree (1, 2, 3 or 4; 3 uses the degree-4 rule).

    Returns:
        (points, weights) as float64 arrays; ``weights.sum() == 0.5``.
    """
    if degree <= 1:
        return np.array([[1.0 / 3.0, 1.0 / 3.0]]), np.array([0.5])
    if degree == 2:
        pts = np.array([[1.0 / 6.0, 1.0 / 6.0], [2.0 / 3.0, 1.0 / 6.0], [1.0 / 6.0, 2.0 / 3.0]])
        return pts, np.full(3, 1.0 / 6.0)
    if degree <= 4:
        pts, wts = [], []
        for a, w in zip(_D4_A, _D4_W):
            b = 1.0 - 2.0 * a
            pts += [[a, a], [b, a], [a, b]]
            wts += [0.5 * w] * 3
        return np.array(pts), np.array(wts)
    raise ValueError(f"triangle_rule: degree={degree!r} not available (max 4)")

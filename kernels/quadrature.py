"""Quadrature rules on the reference triangle (0,0), (1,0), (0,1).

``triangle_rule(degree)`` returns ``(points, weights)`` with ``points`` of shape
(nq, 2) and ``weights`` of shape (nq,) summing to 1/2 (the reference area). The rule
integrates every polynomial of total degree <= ``degree`` exactly:

- degree 1: centroid, 1 point;
- degree 2: 3 interior points (1/6, 1/6), (2/3, 1/6), (1/6, 2/3), weights 1/6 — the
  default (``DEFAULT_DEGREE``). On affine triangles with P1 displacement and P2
  potential, F is constant per cell and ∇ψ is linear, and the energy density is
  quadratic in ∇ψ, so this rule integrates the whole cell energy exactly;
- degree 4: 6 points (Strang–Fix / Dunavant), used to check the degree-2 results, and
  the default of the P2-displacement kernels (``kernels.element_p2``);
- degree 6: 12 points (Dunavant 1985: two orbits (a, a, 1 - 2a) and one orbit of six
  permutations of (a, b, 1 - a - b)); used to measure the quadrature error of the
  non-polynomial P2 integrands. Degree 5 uses it too.

>>> pts, w = triangle_rule(2)
>>> pts.shape, float(w.sum())
((3, 2), 0.5)
"""
import numpy as np

DEFAULT_DEGREE = 2

# Dunavant (1985) degree-4 rule, 6 points in two orbits of the form (a, a, 1 - 2a).
_D4_A = (0.445948490915964886318329253883, 0.091576213509770743459571463402)
_D4_W = (0.223381589678011465944827886580, 0.109951743655321867388505446753)
# Dunavant (1985) degree-6 rule, 12 points (weights sum to 1 here, halved below). The
# moment equations were re-solved by Gauss–Newton in double precision (all monomials of
# degree <= 6 exact to 3e-17); the values agree with the published ones to 1e-14.
_D6_A = (0.063089014491502228340331602870819, 0.249286745170910421291638553107019)
_D6_W = (0.050844906370206816920936809106869, 0.116786275726379366030690538687529)
_D6_AB = (0.053145049844816947353249671631398, 0.310352451033784405416607733956552)
_D6_WAB = 0.082851075618373575193553456420442


def triangle_rule(degree=DEFAULT_DEGREE):
    """Points (nq, 2) and weights (nq,) of a rule exact up to total degree ``degree``.

    Args:
        degree: required polynomial degree (1 to 6; 3 uses the degree-4 rule, 5 the
            degree-6 rule).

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
    if degree <= 6:
        pts, wts = [], []
        for a, w in zip(_D6_A, _D6_W):
            b = 1.0 - 2.0 * a
            pts += [[a, a], [b, a], [a, b]]
            wts += [0.5 * w] * 3
        a, b = _D6_AB
        c = 1.0 - a - b
        pts += [[a, b], [b, a], [a, c], [c, a], [b, c], [c, b]]
        wts += [0.5 * _D6_WAB] * 6
        return np.array(pts), np.array(wts)
    raise ValueError(f"triangle_rule: degree={degree!r} not available (max 6)")


def composite_triangle_rule(degree, n):
    """The rule of ``degree`` on each of the n² congruent sub-triangles of the reference
    triangle (uniform refinement): (points (n² nq, 2), weights summing to 1/2). For
    reference values of non-polynomial integrands."""
    pts, w = triangle_rule(degree)
    h = 1.0 / n
    P, W = [], []
    for i in range(n):
        for j in range(n - i):
            o = np.array([i * h, j * h])
            P.append(o + h * pts)                                   # upright
            W.append(h * h * w)
            if i + j < n - 1:
                P.append(o + h * (np.array([1.0, 1.0]) - pts))      # inverted
                W.append(h * h * w)
    return np.concatenate(P), np.concatenate(W)


# ---------------------------------------------------------------- tetrahedra -------
# Reference tet (0,0,0), (1,0,0), (0,1,0), (0,0,1), volume 1/6; points given by barycentric
# orbits. Degree 2: the 4-point rule a = (5 - sqrt 5)/20 (Keast 1986, rule 2). Degree 5:
# the 14-point rule with positive weights of Walkington ("Quadrature on simplices of
# arbitrary dimension", 2000) / Keast 1986: two orbits (a, a, a, 1 - 3a) and the orbit of the
# six permutations of (b, b, 1/2 - b, 1/2 - b); the values below re-solve its six symmetric
# moment equations by Newton in double precision (all monomials of degree <= 5 exact to 3e-17).
_T5_A = (0.0927352503108908, 0.31088591926330156)
_T5_W = (0.012248840519393565, 0.018781320953002528)
_T5_B = 0.04550370412565183
_T5_WB = 0.007091003462847039
TET_DEGREES = (1, 2, 5)


def tet_rule(degree=2):
    """Points (nq, 3) and weights (nq,) on the reference tet, exact up to total degree
    ``degree`` (1: centroid; 2: 4 points; 3 to 5: the 14-point degree-5 rule);
    ``weights.sum() == 1/6``."""
    if degree <= 1:
        return np.full((1, 3), 0.25), np.array([1.0 / 6.0])
    if degree == 2:
        a = (5.0 - np.sqrt(5.0)) / 20.0
        bary = [_orbit4(a)]
        return _tet_points(np.concatenate(bary)), np.full(4, 1.0 / 24.0)
    if degree <= 5:
        bary = [_orbit4(_T5_A[0]), _orbit4(_T5_A[1]), _orbit6(_T5_B)]
        w = [_T5_W[0]] * 4 + [_T5_W[1]] * 4 + [_T5_WB] * 6
        return _tet_points(np.concatenate(bary)), np.array(w)
    raise ValueError(f"tet_rule: degree={degree!r} not available (max 5)")


def _orbit4(a):
    L = np.full((4, 4), a)
    L[np.arange(4), np.arange(4)] = 1.0 - 3.0 * a
    return L


def _orbit6(b):
    rows = []
    for i in range(4):
        for j in range(i + 1, 4):
            r = np.full(4, 0.5 - b)
            r[[i, j]] = b
            rows.append(r)
    return np.array(rows)


def _tet_points(bary):
    """Cartesian reference points (barycentric L1, L2, L3 are x, y, z)."""
    return np.ascontiguousarray(bary[:, 1:4])


def _split_tet(v):
    """The 8 children of a tet (4, 3) by edge midpoints: 4 corner tets and the inner octahedron
    cut along its diagonal (m02, m13)."""
    m = {(i, j): 0.5 * (v[i] + v[j]) for i in range(4) for j in range(i + 1, 4)}
    kids = [[v[0], m[0, 1], m[0, 2], m[0, 3]], [m[0, 1], v[1], m[1, 2], m[1, 3]],
            [m[0, 2], m[1, 2], v[2], m[2, 3]], [m[0, 3], m[1, 3], m[2, 3], v[3]]]
    ring = [m[0, 1], m[0, 3], m[2, 3], m[1, 2]]
    for k in range(4):
        kids.append([m[0, 2], m[1, 3], ring[k], ring[(k + 1) % 4]])
    return [np.array(t) for t in kids]


def composite_tet_rule(degree, levels):
    """The tet rule of ``degree`` on each of the 8^levels children of the reference tet
    (recursive midpoint subdivision): (points, weights summing to 1/6), for reference values
    of non-polynomial integrands."""
    pts, w = tet_rule(degree)
    tets = [np.vstack([np.zeros(3), np.eye(3)])]
    for _ in range(int(levels)):
        tets = [k for t in tets for k in _split_tet(t)]
    P, W = [], []
    for t in tets:
        Jm = (t[1:] - t[0]).T
        P.append(t[0] + pts @ Jm.T)
        W.append(abs(np.linalg.det(Jm)) * w)
    return np.concatenate(P), np.concatenate(W)

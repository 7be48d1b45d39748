"""Saturating soft-magnetic laws as an energy density of |H| (dimensionless, exact derivatives).

The soft filler's part of the beam's magnetic energy is ``-J2 Φ(|H|)`` with Φ(h) = ∫_0^h M(s) ds
(the linear law Φ = ½ χ0 h² is the ``-½ χ0 J2 |H|²`` inside ``-½ (1 + χ0) J2 |H|²``), so
M = Φ'(|H|) H/|H| and the Newton tangent is exact. χ0 is the initial susceptibility, Ms the
saturation magnetisation (both dimensionless, H in the unit of ``maepetsc.model.units``):

* Froehlich: M(h) = χ0 h / (1 + χ0 h / Ms),  Φ = Ms h - Ms²/χ0 ln(1 + χ0 h / Ms);
* Langevin:  M(h) = Ms L(3 χ0 h / Ms),  L(y) = coth y - 1/y,  Φ = Ms²/(3 χ0) ln(sinh y / y).

``law_of_s`` gives Φ and its first two derivatives in s = |H|² (the jets' variable); both laws
have dΦ/ds -> χ0/2 at s = 0 and, for Froehlich, d²Φ/ds² ~ s^(-1/2): the product with
∇s ∇sᵀ = O(s) stays bounded, and at s = 0 exactly it is taken as its limit 0.
"""
import math

import numpy as np
from numba import njit

from .basis import p2_grads
from .constants import BAD_GEOMETRY, NONPOSITIVE_J2, NOT_FINITE, OK
from .constitutive import field_jets
from .element import add_point, deformation_gradient, geometry, p1_gradients, point_operator
from .element_p2 import N_DOF, add_point_p2, mirror_upper, physical_grads, point_fields
from .jets import jfun, jmul, jscale
from .quadrature import triangle_rule
from .scatter import check_cell, loop_result, scatter_add, zero_outputs

LINEAR, FROEHLICH, LANGEVIN = 0, 1, 2


@njit(cache=True)
def magnetisation(law, chi0, Ms, h):
    """M(h) (the magnitude along H) of a law."""
    if law == LINEAR or chi0 == 0.0:
        return chi0 * h
    if law == FROEHLICH:
        return chi0 * h / (1.0 + chi0 * h / Ms)
    y = 3.0 * chi0 * h / Ms
    if y < 0.05:
        return Ms * y * (1.0 / 3.0 - y * y / 45.0 + 2.0 * y ** 4 / 945.0 - y ** 6 / 4725.0)
    return Ms * (1.0 / math.tanh(y) - 1.0 / y)


@njit(cache=True)
def law_of_s(law, chi0, Ms, s):
    """(Φ, dΦ/ds, d²Φ/ds²) at s = |H|² >= 0."""
    if law == LINEAR or chi0 == 0.0:
        return 0.5 * chi0 * s, 0.5 * chi0, 0.0
    h = math.sqrt(s)
    if law == FROEHLICH:
        t = chi0 * h / Ms
        f0 = Ms * h - Ms * Ms / chi0 * math.log1p(t)
        f1 = 0.5 * chi0 / (1.0 + t)
        f2 = 0.0 if h == 0.0 else -0.25 * chi0 * chi0 / (Ms * h * (1.0 + t) ** 2)
        return f0, f1, f2
    k = 3.0 * chi0 / Ms
    y = k * h
    c = Ms * Ms / (3.0 * chi0)
    if y < 0.05:
        y2 = y * y
        f0 = c * y2 * (1.0 / 6.0 - y2 / 180.0 + y2 * y2 / 2835.0)
        Ly = 1.0 / 3.0 - y2 / 45.0 + 2.0 * y2 * y2 / 945.0 - y2 ** 3 / 4725.0          # L(y)/y
        dLy = -2.0 / 45.0 + 8.0 * y2 / 945.0 - 6.0 * y2 * y2 / 4725.0                   # (L/y)'/y
    else:
        lsh = y + math.log1p(-math.exp(-2.0 * y)) - math.log(2.0)                       # ln sinh y
        f0 = c * (lsh - math.log(y))
        L = 1.0 / math.tanh(y) - 1.0 / y
        dL = 1.0 / (y * y) - 1.0 / math.sinh(y) ** 2 if y < 300.0 else 1.0 / (y * y)
        Ly = L / y
        dLy = (dL * y - L) / (y * y * y)
    # dΦ/ds = M/(2h) = (3 χ0 / 2) L(y)/y;  d²Φ/ds² = (3 χ0 / 2) (L/y)' dy/ds, dy/ds = k²/(2y)
    return f0, 1.5 * chi0 * Ly, 0.75 * chi0 * k * k * dLy


@njit(cache=True)
def saturation_point(x, g, H0, law, chi0, Ms, order, grad, hess):
    """-J2 Φ(|H|), H = H0 - F^(-T) g, with gradient (6,) and Hessian (6, 6) over
    (F11, F12, F21, F22, g1, g2). The caller guarantees det F > 0."""
    n = 6
    V = np.empty(24)
    G = np.empty((24, n))
    H = np.empty((24, n, n))
    field_jets(x, g, H0, order, V, G, H)
    f0, f1, f2 = law_of_s(law, chi0, Ms, V[13])
    jfun(V, G, H, 13, 14, n, order, f0, f1, f2)               # Φ(|H|)
    jmul(V, G, H, 6, 14, 15, n, order)                        # J2 Φ
    jscale(V, G, H, 15, -1.0, 0.0, 15, n, order)
    for i in range(n):
        grad[i] = G[15, i]
        if order >= 2:
            for j in range(n):
                hess[i, j] = H[15, i, j]
    return V[15]


def saturation_energy(F, g, H0, law, chi0, Ms):
    """Python wrapper of ``saturation_point``: (e, grad (6,), hess (6, 6))."""
    grad = np.zeros(6)
    hess = np.zeros((6, 6))
    e = saturation_point(np.ascontiguousarray(F, dtype=np.float64).reshape(4), np.asarray(g, dtype=np.float64),
                         np.asarray(H0, dtype=np.float64), int(law), float(chi0), float(Ms), 2, grad, hess)
    return e, grad, hess


@njit(cache=True)
def saturation_cell(xe, ue, pe, law, chi0, Ms, H0, pts_w, dN2ref, want_jac, re, Ke):
    """∫_T -J2 Φ(|H|) of one P1-displacement cell (12 dofs, element order of ``kernels.element``)
    by the quadrature rule ``pts_w`` (nq,) with P2 reference gradients ``dN2ref`` (nq, 2, 6);
    residual re (12,), Jacobian Ke (12, 12). Returns (energy, status)."""
    det, G00, G01, G10, G11 = geometry(xe)
    if not (det > 0.0 and math.isfinite(det)):
        return np.nan, BAD_GEOMETRY
    dN = np.empty((3, 2))
    p1_gradients(G00, G01, G10, G11, dN)
    x = np.empty(4)
    deformation_gradient(ue, dN, x)
    if x[0] * x[3] - x[1] * x[2] <= 0.0:
        return np.nan, NONPOSITIVE_J2
    zero_outputs(re, Ke, want_jac)
    Bm = np.empty((6, 12))
    HB = np.empty((6, 12))
    g = np.empty(2)
    grad = np.empty(6)
    hess = np.empty((6, 6))
    energy = 0.0
    order = 2 if want_jac else 1
    for q in range(pts_w.shape[0]):
        point_operator(dN, G00, G01, G10, G11, dN2ref, q, Bm)
        for k in range(2):
            v = 0.0
            for a in range(6):
                v += Bm[4 + k, 6 + a] * pe[a]
            g[k] = v
        e = saturation_point(x, g, H0, law, chi0, Ms, order, grad, hess)
        if not math.isfinite(e):
            return np.nan, NOT_FINITE
        w = pts_w[q] * det
        energy += w * e
        add_point(Bm, w, grad, hess, want_jac, HB, re, Ke)
    return energy, OK


@njit(cache=True)
def saturation_cell_p2(xe, ue, pe, law, chi0, Ms, H0, pts_w, dN2ref, want_jac, re, Ke):
    """``saturation_cell`` of a P2-displacement cell (18 dofs, element order of
    ``kernels.element_p2``; F varies in the cell): re (18,), Ke (18, 18). Returns (energy, status),
    NONPOSITIVE_J2 if det F <= 0 at a point."""
    det, G00, G01, G10, G11 = geometry(xe)
    if not (det > 0.0 and math.isfinite(det)):
        return np.nan, BAD_GEOMETRY
    dN = np.empty((6, 2))
    x = np.empty(4)
    g = np.empty(2)
    grad = np.empty(6)
    hess = np.empty((6, 6))
    T = np.empty((6, N_DOF))
    zero_outputs(re, Ke, want_jac)
    energy = 0.0
    order = 2 if want_jac else 1
    for q in range(pts_w.shape[0]):
        physical_grads(G00, G01, G10, G11, dN2ref, q, dN)
        point_fields(ue, pe, dN, x, g)
        if not (x[0] * x[3] - x[1] * x[2] > 0.0):
            return np.nan, NONPOSITIVE_J2
        e = saturation_point(x, g, H0, law, chi0, Ms, order, grad, hess)
        if not math.isfinite(e):
            return np.nan, NOT_FINITE
        w = pts_w[q] * det
        energy += w * e
        for f in range(6):
            grad[f] *= w
            if want_jac:
                for h in range(6):
                    hess[f, h] *= w
        add_point_p2(dN, grad, hess, T, want_jac, re, Ke)
    if want_jac:
        mirror_upper(Ke)
    return energy, OK


@njit(cache=True)
def assemble_saturation_cells(xe, ue, pe, law, chi0, Ms, H0, pts_w, dN2ref, rpos, jpos, res, jac, want_jac):
    """Saturation cells added into res / jac at rpos (ne, nd) / jpos (ne, nd, nd) (-1 drops), P1
    displacement if ue has 6 columns (nd = 12), P2 if 12 (nd = 18); returns (energy, n_bad,
    first_bad)."""
    nd = ue.shape[1] + 6
    re = np.empty(nd)
    Ke = np.empty((nd, nd))
    energy = 0.0
    n_bad = 0
    first_bad = -1
    for e in range(xe.shape[0]):
        if nd == 12:
            ee, st = saturation_cell(xe[e], ue[e], pe[e], law, chi0, Ms, H0, pts_w, dN2ref, want_jac, re, Ke)
        else:
            ee, st = saturation_cell_p2(xe[e], ue[e], pe[e], law, chi0, Ms, H0, pts_w, dN2ref, want_jac, re, Ke)
        good, n_bad, first_bad = check_cell(e, st, re, n_bad, first_bad)
        if not good:
            continue
        energy += ee
        scatter_add(e, re, Ke, rpos, jpos, res, jac, want_jac)
    return loop_result(energy, n_bad, first_bad)


def saturation_element(xe, ue, pe, law, chi0, Ms, H0, want_jac=True, degree=4):
    """Python wrapper of ``saturation_cell`` (ue (6,)) or ``saturation_cell_p2`` (ue (12,)):
    (energy, residual, Jacobian, status)."""
    w, dN2 = quadrature(degree)
    ue = np.asarray(ue, dtype=np.float64)
    nd = ue.size + 6
    re = np.zeros(nd)
    Ke = np.zeros((nd, nd))
    cell = saturation_cell if nd == 12 else saturation_cell_p2
    e, st = cell(np.asarray(xe, dtype=np.float64), ue, np.asarray(pe, dtype=np.float64), int(law), float(chi0),
                 float(Ms), np.asarray(H0, dtype=np.float64), w, dN2, bool(want_jac), re, Ke)
    return e, re, Ke, st


def quadrature(degree=4):
    """(weights (nq,), P2 reference gradients (nq, 2, 6)) of the triangle rule of ``degree``."""
    pts, w = triangle_rule(degree)
    return np.ascontiguousarray(w), np.ascontiguousarray(p2_grads(pts))

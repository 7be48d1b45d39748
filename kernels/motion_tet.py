"""Hyperelastic mesh motion of the extension air on tetrahedra (``motion_model = "neo-hookean"``, 3D).

The 3D twin of ``kernels.motion``. The linear 3D motion (``kernels.element_tet.motion_cell_tet``)
is the small-strain energy λ/2 (tr ε)² + μ ε:ε: it charges a rigid rotation as strain (a 90°
rotation about y has ε = diag(-1, 0, -1)), so air cells that turn with a curling beam are sheared
and squeezed. This model is the compressible neo-Hookean energy with the same Lamé constants
(``MOTION_MU``, ``MOTION_LAMBDA``) and the same stiffening,

    W(F) = μ/2 (F:F - 3 - 2 ln J) + λ/2 (ln J)²,   J = det F,

frame-invariant (rotations cost nothing), with a barrier at J -> 0, and equal to the linear operator
to first order: its Hessian at u = 0 is ``motion_cell_tet``'s element matrix (the Hessian of W at
F = I is μ (δ_ik δ_JL + δ_iL δ_Jk) + λ δ_iJ δ_kL, the small-strain tensor). Cell energy
|T|^(-p) ∫_T W(F) dX: P1 F is constant, |T|^(1-p) W; P2 the 14-point degree-5 rule of the P2
energy cells (``QUAD_DEGREE_TET_P2``), so that the barrier acts at every point where those cells
require det F > 0 (the Hessian at u = 0 is quadratic in the points and integrated exactly, as by
``motion_cell_tet``'s degree-2 rule). The motion rows are the gradient of this energy and their
Jacobian its Hessian (exact; Taylor tests in tests/kernels/test_motion_tet.py).

Point kernel, F flattened row-major (F[3i+J] = F_iJ), m = F^(-T) (m[3i+J] = F^(-1)_Ji):
P = μ (F - m) + λ ln J m,
∂P_iJ/∂F_kL = μ δ_ik δ_JL + (μ - λ ln J) F^(-1)_Jk F^(-1)_Li + λ m_iJ m_kL.

Element vector order: that of ``kernels.element_tet`` (u interleaved per node, gmsh node order):
12 u dofs (P1) or 30 (P2). Status (``kernels.constants``): BAD_GEOMETRY for a non-positively
oriented or degenerate reference tet, NOT_FINITE for non-finite dofs or results, NONPOSITIVE_J2
for det F <= 0 at any point.
"""
import math

import numpy as np
from numba import njit

from .constants import BAD_GEOMETRY, NONPOSITIVE_J2, NOT_FINITE, OK
from .constitutive3d import inverse3
from .element import MOTION_LAMBDA, MOTION_MU
from .element_tet import QT5_DN, QT5_W, deformation_tet, geometry_tet, p1_grads_tet, p2_grads_tet
from .scatter import scatter_add, zero_outputs


@njit(cache=True)
def neo_hookean_point3(x, want_hess, P, A, K):
    """W(F) at x = F flattened (9,); P (9,) = dW/dF, A (9, 9) = d²W/dF² if ``want_hess``;
    K (3, 3) scratch (F^(-1)). Returns (W, status): NONPOSITIVE_J2 if det F <= 0."""
    J = inverse3(x, K)
    if not (J > 0.0 and math.isfinite(J)):
        return np.nan, NONPOSITIVE_J2
    lnJ = math.log(J)
    ff = 0.0
    for f in range(9):
        ff += x[f] * x[f]
    W = 0.5 * MOTION_MU * (ff - 3.0 - 2.0 * lnJ) + 0.5 * MOTION_LAMBDA * lnJ * lnJ
    for i in range(3):
        for Jc in range(3):
            # m_iJ = F^(-T)_iJ = F^(-1)_Ji
            P[3 * i + Jc] = MOTION_MU * x[3 * i + Jc] + (MOTION_LAMBDA * lnJ - MOTION_MU) * K[Jc, i]
    if want_hess:
        c = MOTION_MU - MOTION_LAMBDA * lnJ
        for i in range(3):
            for Jc in range(3):
                f = 3 * i + Jc
                for k in range(3):
                    for L in range(3):
                        h = 3 * k + L
                        v = c * K[Jc, k] * K[L, i] + MOTION_LAMBDA * K[Jc, i] * K[L, k]
                        if f == h:
                            v += MOTION_MU
                        A[f, h] = v
    return W, OK


@njit(cache=True)
def _add_point3(w, dN, nn, P, A, want_jac, re, Ke, T):
    """re += w Dᵀ P, Ke += w Dᵀ A D over nn nodes (∂F_iJ/∂u_{3a+i} = dN[a, J]); T (9, 30) scratch:
    T = A D first (9 x 3nn), so the cost is O(nn²) per point, not O(nn² 9²)."""
    for a in range(nn):
        for i in range(3):
            re[3 * a + i] += w * (P[3 * i] * dN[a, 0] + P[3 * i + 1] * dN[a, 1] + P[3 * i + 2] * dN[a, 2])
    if not want_jac:
        return
    n = 3 * nn
    for f in range(9):
        for b in range(nn):
            for k in range(3):
                T[f, 3 * b + k] = w * (A[f, 3 * k] * dN[b, 0] + A[f, 3 * k + 1] * dN[b, 1]
                                       + A[f, 3 * k + 2] * dN[b, 2])
    for a in range(nn):
        n0 = dN[a, 0]
        n1 = dN[a, 1]
        n2 = dN[a, 2]
        for i in range(3):
            r = 3 * a + i
            for c in range(n):
                Ke[r, c] += n0 * T[3 * i, c] + n1 * T[3 * i + 1, c] + n2 * T[3 * i + 2, c]


@njit(cache=True)
def make_scratch_nh_tet():
    """Work arrays of ``motion_cell_nh_tet`` (allocate once per batched call), as a tuple:
    G (3, 3), dN (10, 3), x (9,), P (9,), A (9, 9), K (3, 3), T (9, 30)."""
    return (np.empty((3, 3)), np.empty((10, 3)), np.empty(9), np.empty(9), np.empty((9, 9)),
            np.empty((3, 3)), np.empty((9, 30)))


@njit(cache=True)
def motion_cell_nh_tet(xe, ue, p_exp, p2u, want_jac, re, Ke, scratch):
    """Neo-Hookean motion tet: re = dE/du, Ke = d²E/du² (if ``want_jac``), E = |T|^(-p) ∫_T W(F).

    Args:
        xe (4, 3) reference vertices (positively oriented); ue (12,) P1 or (30,) P2;
        p_exp: stiffening exponent p; p2u: bool; re (12,)/(30,), Ke (12, 12)/(30, 30) outputs
        (overwritten); scratch: ``make_scratch_nh_tet()``.

    Returns:
        (E, status); on a bad status the outputs are undefined.
    """
    G, dN, x, P, A, K, T = scratch
    det = geometry_tet(xe, G)
    if not (det > 0.0 and math.isfinite(det)):
        return np.nan, BAD_GEOMETRY
    for r in range(ue.shape[0]):
        if not math.isfinite(ue[r]):
            return np.nan, NOT_FINITE
    vol = det / 6.0
    nn = 10 if p2u else 4
    zero_outputs(re, Ke, want_jac)
    E = 0.0
    if p2u:
        fac = vol ** (-p_exp) * det          # the rule's weights sum to 1/6, the reference volume
        for q in range(QT5_W.shape[0]):
            p2_grads_tet(G, QT5_DN, q, dN)
            deformation_tet(ue, dN, nn, x)
            W, st = neo_hookean_point3(x, want_jac, P, A, K)
            if st != OK:
                return np.nan, st
            w = fac * QT5_W[q]
            E += w * W
            _add_point3(w, dN, nn, P, A, want_jac, re, Ke, T)
    else:
        p1_grads_tet(G, dN)
        deformation_tet(ue, dN, nn, x)
        W, st = neo_hookean_point3(x, want_jac, P, A, K)
        if st != OK:
            return np.nan, st
        w = vol ** (1.0 - p_exp)
        E = w * W
        _add_point3(w, dN, nn, P, A, want_jac, re, Ke, T)
    for r in range(3 * nn):
        if not math.isfinite(re[r]):
            return np.nan, NOT_FINITE
    return E, OK


@njit(cache=True)
def assemble_motion_cells_nh_tet(xe, ue, p_exp, rpos, jpos, res, jac, want_jac):
    """Neo-Hookean mesh-motion rows of tets (P1 if ue has 12 columns, P2 if 30), added at rpos
    (ne, nu) / jpos (ne, nu, nu) like ``kernels.loops_tet.assemble_motion_cells_tet`` (the same
    signature, so the assembler swaps one for the other). Returns n_bad (bad cells add nothing)."""
    nu = ue.shape[1]
    p2u = nu == 30
    re = np.empty(nu)
    Ke = np.empty((nu, nu))
    scratch = make_scratch_nh_tet()
    n_bad = 0
    for e in range(xe.shape[0]):
        _, st = motion_cell_nh_tet(xe[e], ue[e], p_exp, p2u, want_jac, re, Ke, scratch)
        if st != OK:
            n_bad += 1
            continue
        scatter_add(e, re, Ke, rpos, jpos, res, jac, want_jac)
    return n_bad


def motion_element_nh_tet(xe, ue, p_exp=1.0, want_jac=True):
    """Python wrapper: (energy, residual (nu,), Jacobian (nu, nu), status), nu = len(ue) (12 or 30)."""
    ue = np.ascontiguousarray(ue, dtype=np.float64)
    nu = ue.size
    if nu not in (12, 30):
        raise ValueError(f"motion_element_nh_tet: ue has {nu} entries (12 or 30)")
    re = np.zeros(nu)
    Ke = np.zeros((nu, nu))
    e, st = motion_cell_nh_tet(np.ascontiguousarray(xe, dtype=np.float64), ue, float(p_exp), nu == 30,
                               bool(want_jac), re, Ke, make_scratch_nh_tet())
    return e, re, Ke, st

"""Hyperelastic mesh motion of the extension air (``motion_model = "neo-hookean"``), dimensionless.

The linear mesh motion (``kernels.element.motion_cell``) is the small-strain energy
λ/2 (tr ε)² + μ ε:ε: it charges a rigid rotation as strain (a 90° rotation is ε = -I), so when the
beam curls up the cells that follow it are sheared and the air between the beam and the holder
folds (docs/saturation.md, high fields). This model is the compressible neo-Hookean energy with the
same Lamé constants (``MOTION_MU``, ``MOTION_LAMBDA``) and the same stiffening,

    W(F) = μ/2 (F:F - 2 - 2 ln J) + λ/2 (ln J)²,   J = det F,

frame-invariant (rotations cost nothing), with a barrier at J -> 0, and equal to the linear
operator to first order: its Hessian at u = 0 is the linear element matrix. Cell energy
|T|^(-p) ∫_T W(F) dX (P1: F constant, |T|^(1-p) W; P2: the degree-4 rule of the P2 energy
cells). The motion rows are the gradient of this energy, their Jacobian its
Hessian (exact; Taylor tests in tests/kernels/test_motion.py).

Point kernel, with F flattened as (F11, F12, F21, F22) and F^(-T) = cof(F)/J:
P = μ (F - F^(-T)) + λ ln J F^(-T),
∂P_iJ/∂F_kL = μ δ_ik δ_JL + (μ - λ ln J) F^(-1)_Jk F^(-1)_Li + λ F^(-T)_iJ F^(-T)_kL.
"""
import math

import numpy as np
from numba import njit

from .constants import BAD_GEOMETRY, NONPOSITIVE_J2, NOT_FINITE, OK
from .element import MOTION_LAMBDA, MOTION_MU, deformation_gradient, geometry, p1_gradients
from .element_p2 import Q4_DN, Q4_W, physical_grads, point_fields
from .scatter import check_cell, scatter_add, zero_outputs



@njit(cache=True)
def neo_hookean_point(x, want_hess, P, A):
    """W(F) at x = F flattened; P (4,) = dW/dF, A (4, 4) = d²W/dF² if ``want_hess``.
    Returns (W, status): NONPOSITIVE_J2 if det F <= 0."""
    J = x[0] * x[3] - x[1] * x[2]
    if not (J > 0.0):
        return np.nan, NONPOSITIVE_J2
    lnJ = math.log(J)
    # F^(-T) flattened: cof(F)/J; F^(-1)[J, k] = F^(-T)[k, J]
    m = (x[3] / J, -x[2] / J, -x[1] / J, x[0] / J)
    W = 0.5 * MOTION_MU * (x[0] * x[0] + x[1] * x[1] + x[2] * x[2] + x[3] * x[3] - 2.0 - 2.0 * lnJ) \
        + 0.5 * MOTION_LAMBDA * lnJ * lnJ
    for f in range(4):
        P[f] = MOTION_MU * (x[f] - m[f]) + MOTION_LAMBDA * lnJ * m[f]
    if want_hess:
        c = MOTION_MU - MOTION_LAMBDA * lnJ
        for i in range(2):
            for Jc in range(2):
                f = 2 * i + Jc
                for k in range(2):
                    for L in range(2):
                        h = 2 * k + L
                        # F^(-1)_Jk F^(-1)_Li = F^(-T)_kJ F^(-T)_iL
                        v = c * m[2 * k + Jc] * m[2 * i + L] + MOTION_LAMBDA * m[f] * m[h]
                        if f == h:
                            v += MOTION_MU
                        A[f, h] = v
    return W, OK


@njit(cache=True)
def _add_point(w, dN, nn, P, A, want_jac, re, Ke):
    """re += w Dᵀ P, Ke += w Dᵀ A D over nn nodes (∂F_iJ/∂u_{2a+i} = dN[a, J])."""
    for a in range(nn):
        for i in range(2):
            re[2 * a + i] += w * (P[2 * i] * dN[a, 0] + P[2 * i + 1] * dN[a, 1])
    if want_jac:
        for a in range(nn):
            for i in range(2):
                for b in range(nn):
                    for k in range(2):
                        v = 0.0
                        for J in range(2):
                            for L in range(2):
                                v += dN[a, J] * A[2 * i + J, 2 * k + L] * dN[b, L]
                        Ke[2 * a + i, 2 * b + k] += w * v


@njit(cache=True)
def motion_cell_nh(xe, ue, p_exp, want_jac, re, Ke, dN):
    """P1 neo-Hookean motion element (6 u-dofs): re = dE/du, Ke = d²E/du², E = |T|^(1-p) W(F).
    Returns (E, status)."""
    det, G00, G01, G10, G11 = geometry(xe)
    if not (det > 0.0 and math.isfinite(det)):
        return np.nan, BAD_GEOMETRY
    p1_gradients(G00, G01, G10, G11, dN)
    x = np.empty(4)
    deformation_gradient(ue, dN, x)
    P = np.empty(4)
    A = np.empty((4, 4))
    W, st = neo_hookean_point(x, want_jac, P, A)
    if st != OK:
        return np.nan, st
    zero_outputs(re, Ke, want_jac)
    w = (0.5 * det) ** (1.0 - p_exp)
    _add_point(w, dN, 3, P, A, want_jac, re, Ke)
    for r in range(6):
        if not math.isfinite(re[r]):
            return np.nan, NOT_FINITE
    return w * W, OK


@njit(cache=True)
def motion_cell_nh_p2(xe, ue, p_exp, want_jac, re, Ke, dN):
    """P2 neo-Hookean motion element (12 u-dofs, node order of ``kernels.basis``):
    E = |T|^(-p) ∫_T W(F) by the degree-4 rule of the energy cells (``QUAD_DEGREE_P2``), so that
    the barrier acts at every point where their det F > 0 is required. Returns (E, status)."""
    det, G00, G01, G10, G11 = geometry(xe)
    if not (det > 0.0 and math.isfinite(det)):
        return np.nan, BAD_GEOMETRY
    x = np.empty(4)
    P = np.empty(4)
    A = np.empty((4, 4))
    zero_outputs(re, Ke, want_jac)
    g = np.empty(2)
    pe = np.zeros(6)
    fac = (0.5 * det) ** (-p_exp) * det
    E = 0.0
    for q in range(Q4_W.shape[0]):
        physical_grads(G00, G01, G10, G11, Q4_DN, q, dN)
        point_fields(ue, pe, dN, x, g)
        W, st = neo_hookean_point(x, want_jac, P, A)
        if st != OK:
            return np.nan, st
        w = fac * Q4_W[q]
        E += w * W
        _add_point(w, dN, 6, P, A, want_jac, re, Ke)
    for r in range(12):
        if not math.isfinite(re[r]):
            return np.nan, NOT_FINITE
    return E, OK


@njit(cache=True)
def assemble_motion_cells_nh(xe, ue, p_exp, rpos, jpos, res, jac, want_jac):
    """Neo-Hookean mesh-motion rows (P1 if ue has 6 columns, P2 if 12), added at rpos (ne, nu) /
    jpos (ne, nu, nu) like the families' ``motion`` loops (``kernels.families``). Returns n_bad."""
    nu = ue.shape[1]
    re = np.empty(nu)
    Ke = np.empty((nu, nu))
    dN = np.empty((nu // 2, 2))
    n_bad = 0
    first_bad = -1
    for e in range(xe.shape[0]):
        if nu == 6:
            _, st = motion_cell_nh(xe[e], ue[e], p_exp, want_jac, re, Ke, dN)
        else:
            _, st = motion_cell_nh_p2(xe[e], ue[e], p_exp, want_jac, re, Ke, dN)
        good, n_bad, first_bad = check_cell(e, st, re, n_bad, first_bad)
        if good:
            scatter_add(e, re, Ke, rpos, jpos, res, jac, want_jac)
    return n_bad


def motion_element_nh(xe, ue, p_exp=1.0, want_jac=True):
    """Python wrapper: (energy, residual (nu,), Jacobian (nu, nu), status), nu = len(ue) (6 or 12)."""
    ue = np.asarray(ue, dtype=np.float64)
    nu = ue.size
    re = np.zeros(nu)
    Ke = np.zeros((nu, nu))
    cell = motion_cell_nh if nu == 6 else motion_cell_nh_p2
    e, st = cell(np.asarray(xe, dtype=np.float64), ue, float(p_exp), bool(want_jac), re, Ke, np.empty((nu // 2, 2)))
    return e, re, Ke, st

"""Saturating soft-magnetic laws on tetrahedra (3D): the energy ``-J Φ(|H|)`` of
``kernels.saturation`` (same laws, ``law_of_s``), H = H0 - F^(-T) ∇ψ, on the beam cells of the
families "tet-P1" and "tet-P2" (element vectors of ``kernels.element_tet``: u interleaved per
node, then the 10 ψ dofs; 22 or 40 dofs).

Point kernel by the chain rule on two exact functions of (F, g) (12 variables as
``kernels.constitutive3d``): J = det F and f = J s, s = |H|² (f is the magnetic energy of the 3D
point kernel with c = -2, no remanence, no elastic part: ``point_assemble`` and ``point_ff``).
With Φ, Φ', Φ'' the derivatives in s and ∂s = (∂f - s ∂J) / J::

    e   = -J Φ(s)
    ∂e  = -(Φ - s Φ') ∂J - Φ' ∂f
    ∂²e = -(Φ - s Φ') ∂²J - Φ' ∂²f - J Φ'' ∂s ∂sᵀ

(the linear law Φ = ½ χ0 s gives -½ χ0 f, the susceptibility term of the linear kernels).
Cells: the 14-point degree-5 rule (``QUAD_DEGREE_SAT_TET``), F and ∇ψ at every point (P1 u:
F constant).
"""
import math

import numpy as np
from numba import njit

from .constants import BAD_GEOMETRY, N_PARAMS, NOT_FINITE, OK
from .constitutive3d import f_state, make_ff_scratch, make_state, point_assemble, point_ff
from .element_tet import (N_DOF_TET, N_DOF_TET_P2, N_U_TET_P2, _all_finite, deformation_tet, geometry_tet,
                          p1_grads_tet, p2_grads_tet, rule_tet)
from .saturation import law_of_s
from .scatter import check_cell, loop_result, scatter_add

QUAD_DEGREE_SAT_TET = 5


@njit(cache=True)
def make_scratch_sat_tet():
    """Work arrays of ``saturation_point3d`` / ``saturation_cell_tet``, as a tuple."""
    return (make_state(), make_ff_scratch(), np.zeros(3), np.empty(12), np.empty((12, 12)), np.empty(12),
            np.empty((12, 12)), np.empty(12), np.empty((3, 3)), np.empty(9), np.empty(3), np.empty((10, 3)),
            np.empty((10, 3)), np.empty((12, N_DOF_TET_P2)), np.zeros(N_PARAMS))


@njit(cache=True)
def saturation_point3d(x, g, H0, law, chi0, Ms, order, SS, grad, hess):
    """-J Φ(|H|) at F (x flattened row-major) and g, gradient (12,) and, if order >= 2, Hessian
    (12, 12). Returns (e, status): NONPOSITIVE_J2 / NOT_FINITE from ``f_state``."""
    S, SF, m0, df, d2f, dJ, _, ds = SS[0], SS[1], SS[2], SS[3], SS[4], SS[5], SS[6], SS[7]
    # no elastic part (sW = 0): the parameter row is not read, a zero row stands in
    st, J, _W = f_state(x, SS[14], 0.0, m0, False, order, S)
    if st != OK:
        return np.nan, st
    f = point_assemble(g, H0, -2.0, 0.0, J, 0.0, False, order, S, df, d2f)
    if order >= 2:
        point_ff(g, H0, -2.0, 0.0, J, False, S, SF, d2f)
    K = S[0]
    s = f / J
    if s < 0.0:
        s = 0.0
    p0, p1, p2 = law_of_s(law, chi0, Ms, s)
    for k in range(3):
        for L in range(3):
            dJ[3 * k + L] = J * K[L, k]
    for j in range(9, 12):
        dJ[j] = 0.0
    c0 = p0 - s * p1
    for i in range(12):
        ds[i] = (df[i] - s * dJ[i]) / J
        grad[i] = -c0 * dJ[i] - p1 * df[i]
    if order >= 2:
        for i in range(12):
            for j in range(12):
                hess[i, j] = -p1 * d2f[i, j] - J * p2 * ds[i] * ds[j]
        for k in range(3):
            for L in range(3):
                a = 3 * k + L
                for m in range(3):
                    for N in range(3):
                        hess[a, 3 * m + N] -= c0 * J * (K[L, k] * K[N, m] - K[L, m] * K[N, k])
    return -J * p0, OK


def saturation_energy3d(F, g, H0, law, chi0, Ms):
    """Python wrapper of ``saturation_point3d``: (e, grad (12,), hess (12, 12), status)."""
    grad = np.zeros(12)
    hess = np.zeros((12, 12))
    e, st = saturation_point3d(np.ascontiguousarray(F, dtype=np.float64).reshape(9),
                               np.ascontiguousarray(g, dtype=np.float64), np.ascontiguousarray(H0, dtype=np.float64),
                               int(law), float(chi0), float(Ms), 2, make_scratch_sat_tet(), grad, hess)
    return e, grad, hess, st


@njit(cache=True)
def saturation_cell_tet(xe, ue, pe, law, chi0, Ms, H0, qw, qdN, want_jac, re, Ke, SS):
    """∫_T -J Φ(|H|) of one tet, P1 u (ue (12,), re (22,), Ke (22, 22)) or P2 u (ue (30,), re (40,),
    Ke (40, 40)), by the rule qw (nq,), qdN (nq, 3, 10) (``kernels.element_tet.rule_tet``).
    Returns (energy, status)."""
    grad, hess, G, x, g, dNu, dNp, T = SS[3], SS[4], SS[8], SS[9], SS[10], SS[11], SS[12], SS[13]
    det = geometry_tet(xe, G)
    if not (det > 0.0 and math.isfinite(det)):
        return np.nan, BAD_GEOMETRY
    if not (_all_finite(ue) and _all_finite(pe)):
        return np.nan, NOT_FINITE
    p2u = ue.shape[0] == N_U_TET_P2
    nu = 10 if p2u else 4
    nuu = 3 * nu
    ndof = nuu + 10
    for r in range(ndof):
        re[r] = 0.0
        if want_jac:
            for c in range(ndof):
                Ke[r, c] = 0.0
    if not p2u:
        p1_grads_tet(G, dNu)
        deformation_tet(ue, dNu, nu, x)
    order = 2 if want_jac else 1
    energy = 0.0
    for q in range(qw.shape[0]):
        p2_grads_tet(G, qdN, q, dNp)
        if p2u:
            for a in range(10):
                for k in range(3):
                    dNu[a, k] = dNp[a, k]
            deformation_tet(ue, dNu, nu, x)
        for k in range(3):
            v = 0.0
            for b in range(10):
                v += pe[b] * dNp[b, k]
            g[k] = v
        e, st = saturation_point3d(x, g, H0, law, chi0, Ms, order, SS, grad, hess)
        if st != OK:
            return np.nan, st
        w = qw[q] * det
        energy += w * e
        # rows: u dof 3a+i <- Σ_J dNu[a, J] (3i+J), ψ dof b <- Σ_J dNp[b, J] (9+J)
        for a in range(nu):
            for i in range(3):
                re[3 * a + i] += w * (dNu[a, 0] * grad[3 * i] + dNu[a, 1] * grad[3 * i + 1]
                                      + dNu[a, 2] * grad[3 * i + 2])
        for b in range(10):
            re[nuu + b] += w * (dNp[b, 0] * grad[9] + dNp[b, 1] * grad[10] + dNp[b, 2] * grad[11])
        if not want_jac:
            continue
        for f in range(12):                      # T = w hess B (12, ndof)
            for a in range(nu):
                for i in range(3):
                    T[f, 3 * a + i] = w * (hess[f, 3 * i] * dNu[a, 0] + hess[f, 3 * i + 1] * dNu[a, 1]
                                           + hess[f, 3 * i + 2] * dNu[a, 2])
            for b in range(10):
                T[f, nuu + b] = w * (hess[f, 9] * dNp[b, 0] + hess[f, 10] * dNp[b, 1] + hess[f, 11] * dNp[b, 2])
        for a in range(nu):                      # Ke += Bᵀ T
            for i in range(3):
                r = 3 * a + i
                for d in range(ndof):
                    Ke[r, d] += dNu[a, 0] * T[3 * i, d] + dNu[a, 1] * T[3 * i + 1, d] + dNu[a, 2] * T[3 * i + 2, d]
        for b in range(10):
            r = nuu + b
            for d in range(ndof):
                Ke[r, d] += dNp[b, 0] * T[9, d] + dNp[b, 1] * T[10, d] + dNp[b, 2] * T[11, d]
    if not math.isfinite(energy):
        return energy, NOT_FINITE
    return energy, OK


@njit(cache=True)
def assemble_saturation_cells_tet(xe, ue, pe, law, chi0, Ms, H0, qw, qdN, rpos, jpos, res, jac, want_jac):
    """Saturation cells added into res / jac at rpos (ne, nd) / jpos (ne, nd, nd) (-1 drops), P1
    u if ue has 12 columns (nd = 22), P2 if 30 (nd = 40); returns (energy, n_bad, first_bad)."""
    nd = N_DOF_TET_P2 if ue.shape[1] == N_U_TET_P2 else N_DOF_TET
    re = np.empty(nd)
    Ke = np.empty((nd, nd))
    SS = make_scratch_sat_tet()
    energy = 0.0
    n_bad = 0
    first_bad = -1
    for e in range(xe.shape[0]):
        ee, st = saturation_cell_tet(xe[e], ue[e], pe[e], law, chi0, Ms, H0, qw, qdN, want_jac, re, Ke, SS)
        good, n_bad, first_bad = check_cell(e, st, re, n_bad, first_bad)
        if not good:
            continue
        energy += ee
        scatter_add(e, re, Ke, rpos, jpos, res, jac, want_jac)
    return loop_result(energy, n_bad, first_bad)


def quadrature_tet(degree=QUAD_DEGREE_SAT_TET):
    """(weights (nq,), P2 reference gradients (nq, 3, 10)) of the tet rule of ``degree``."""
    return rule_tet(degree)


def saturation_element_tet(xe, ue, pe, law, chi0, Ms, H0, want_jac=True, degree=QUAD_DEGREE_SAT_TET):
    """Python wrapper of ``saturation_cell_tet``: (energy, residual, Jacobian, status)."""
    ue = np.ascontiguousarray(ue, dtype=np.float64)
    nd = ue.size + 10
    re = np.zeros(nd)
    Ke = np.zeros((nd, nd))
    qw, qdN = quadrature_tet(degree)
    e, st = saturation_cell_tet(np.ascontiguousarray(xe, dtype=np.float64), ue,
                                np.ascontiguousarray(pe, dtype=np.float64), int(law), float(chi0), float(Ms),
                                np.ascontiguousarray(H0, dtype=np.float64), qw, qdN, bool(want_jac), re, Ke,
                                make_scratch_sat_tet())
    return e, re, Ke, st

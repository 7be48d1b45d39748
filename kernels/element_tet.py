"""Element kernels: affine tetrahedra, P1 or P2 displacement, P2 potential (dimensionless, 3D).

Element vector order (``kernels.loops_tet``): u interleaved per node (ux0, uy0, uz0, ux1, …)
in the gmsh node order of ``kernels.basis_tet``, then the 10 ψ dofs: 12 + 10 = 22 dofs (P1 u)
or 30 + 10 = 40 (P2 u). The residual is the gradient of the cell energy ∫_T e(F, ∇ψ) dX
(+ γ ∫ u_z in the beam) and the Jacobian its Hessian (for the extension air the motion rows
come from ``motion_cell_tet`` instead), with the point kernel of ``kernels.constitutive3d``
at the points of a tet rule (``kernels.quadrature.tet_rule``):

- P1 u: F is constant in the cell, ∇ψ linear, and e is a quadratic polynomial in ∇ψ for
  fixed F; the F-state (elastic law, polar rotation and its derivatives) is computed once
  per cell and the 4-point degree-2 rule integrates the cell energy exactly. The F-rows are
  summed over the points and mapped to the u dofs once; the F-F block comes from the summed
  moments Σ w ∇ψ, Σ w ∇ψ ∇ψᵀ (``kernels.constitutive3d.ff_block``).
- P2 u: F is linear in the cell; the F-state is computed at every point. The polynomial
  parts are of degree <= 3 (J |H0|², H0·cof(F)∇ψ, γ u_z), the rest (J^(-2/3), 1/J, R(F))
  is smooth; the default 14-point degree-5 rule (``QUAD_DEGREE_TET_P2``) integrates the
  polynomial parts exactly and the whole cell when F is constant.

Gravity γ ∫_T u_z uses the exact moments ∫ N_a: |T|/4 (P1), -|T|/20 at the vertices and
|T|/5 at the edges (P2).

Status (``kernels.constants``): BAD_GEOMETRY for a non-positively oriented or degenerate
reference tet, NOT_FINITE for non-finite dofs or results, NONPOSITIVE_J2 for det F <= 0 at
any quadrature point (checked before the kind matters), POLAR_NOT_CONVERGED (code 1).

Mesh motion (``motion_cell_tet``): the 2D motion element in 3D, K_e[3a+i, 3b+k] =
|T|^(-p) ∫_T (λ ∂_i N_a ∂_k N_b + μ (∂_k N_a ∂_i N_b + δ_ik ∇N_a·∇N_b)) dX, μ = λ = 1,
|T| the reference volume; the degree-2 rule is exact for P1 and P2.
"""
import math

import numpy as np
from numba import njit

from .basis_tet import TET10_EDGES, tet_p2_grads
from .constants import (BAD_GEOMETRY, BEAM, NONPOSITIVE_J2, NOT_FINITE, OK, P_CHI0, P_GAMMA,
                        P_MR, P_MRZ, checked_row)
from .constitutive import kind_coefficients
from .constitutive3d import (POLAR_NOT_CONVERGED, f_state, ff_block, inverse3, make_ff_scratch, make_state,
                             point_assemble, point_ff, polar3)
from .element import MOTION_LAMBDA, MOTION_MU
from .quadrature import tet_rule

QUAD_DEGREE_TET = 2          # P1 u: exact
QUAD_DEGREE_TET_P2 = 5       # P2 u: 14 points
N_U_TET = 12
N_DOF_TET = 22
N_U_TET_P2 = 30
N_DOF_TET_P2 = 40
TET_EDGES = np.array(TET10_EDGES, dtype=np.int64)
_DL = np.array([[-1.0, 1.0, 0.0, 0.0], [-1.0, 0.0, 1.0, 0.0], [-1.0, 0.0, 0.0, 1.0]])  # [k, i]


def _rule_tables(degree):
    pts, w = tet_rule(degree)
    return np.ascontiguousarray(w), np.ascontiguousarray(tet_p2_grads(pts))


# weights (nq,) and reference P2 gradients (nq, 3, 10) of the rules
QT1_W, QT1_DN = _rule_tables(1)
QT2_W, QT2_DN = _rule_tables(2)
QT5_W, QT5_DN = _rule_tables(5)


def rule_tet(degree):
    """(weights (nq,), reference P2 gradients (nq, 3, 10)) of a degree (Python)."""
    if degree <= 1:
        return QT1_W, QT1_DN
    if degree <= 2:
        return QT2_W, QT2_DN
    if degree <= 5:
        return QT5_W, QT5_DN
    raise ValueError(f"rule_tet: degree={degree!r} not available (1, 2 or 5)")


@njit(cache=True)
def select_rule_tet(degree):
    """Compiled ``rule_tet`` (degree 5 above 2)."""
    if degree <= 1:
        return QT1_W, QT1_DN
    if degree <= 2:
        return QT2_W, QT2_DN
    return QT5_W, QT5_DN


@njit(cache=True)
def geometry_tet(xe, G):
    """det of the affine map's Jacobian Jm = [x1-x0, x2-x0, x3-x0]; G (3, 3) = Jm^(-1), so that
    ∂_k N = Σ_i G[i, k] ∂̂_i N. G is undefined if det is 0."""
    jm = np.empty(9)
    for i in range(3):
        for j in range(3):
            jm[3 * i + j] = xe[j + 1, i] - xe[0, i]
    return inverse3(jm, G)


@njit(cache=True)
def p1_grads_tet(G, dN):
    """dN (4, 3) physical P1 gradients."""
    for a in range(4):
        for k in range(3):
            dN[a, k] = _DL[0, a] * G[0, k] + _DL[1, a] * G[1, k] + _DL[2, a] * G[2, k]


@njit(cache=True)
def p2_grads_tet(G, qdN, q, dN):
    """dN (10, 3) physical P2 gradients at point q of the reference table qdN (nq, 3, 10)."""
    for a in range(10):
        d0 = qdN[q, 0, a]
        d1 = qdN[q, 1, a]
        d2 = qdN[q, 2, a]
        for k in range(3):
            dN[a, k] = d0 * G[0, k] + d1 * G[1, k] + d2 * G[2, k]


@njit(cache=True)
def deformation_tet(ue, dNu, nu, x):
    """x = F flattened row-major, F = I + Σ_a u_a ⊗ ∇N_a over nu nodes."""
    for i in range(3):
        for J in range(3):
            v = 1.0 if i == J else 0.0
            for a in range(nu):
                v += ue[3 * a + i] * dNu[a, J]
            x[3 * i + J] = v


@njit(cache=True)
def _det9(x):
    return (x[0] * (x[4] * x[8] - x[5] * x[7]) + x[1] * (x[5] * x[6] - x[3] * x[8])
            + x[2] * (x[3] * x[7] - x[4] * x[6]))


@njit(cache=True)
def _all_finite(v):
    for i in range(v.shape[0]):
        if not math.isfinite(v[i]):
            return False
    return True


@njit(cache=True)
def make_scratch_tet():
    """Work arrays of ``energy_cell_tet`` (allocate once per batched call), as a tuple."""
    return (make_state(), np.empty((3, 3)), np.empty(9), np.empty(3), np.empty((10, 3)),
            np.empty((10, 3)), np.empty(12), np.empty((12, 12)), np.empty((12, N_DOF_TET_P2)),
            np.empty(3), np.empty(9), np.empty((9, 9)), np.empty((9, 10)), np.empty(3), np.empty((3, 3)),
            make_ff_scratch())


@njit(cache=True, inline="always")
def _map_point_p2(y, hy, w, dNu, dNp, want_jac, re, Ke, T):
    """P2 u: add one point's weighted gradient y (u rows) and Hessian w hy (upper triangle) through
    B: u dof 3a+i <- dNu[a]·(rows 3i..3i+2), ψ dof b <- dNp[b]·(rows 9..11)."""
    nuu = 30
    ndof = 40
    for a in range(10):
        for i in range(3):
            re[3 * a + i] += dNu[a, 0] * y[3 * i] + dNu[a, 1] * y[3 * i + 1] + dNu[a, 2] * y[3 * i + 2]
    if not want_jac:
        return
    # T = (w hy) B (12, ndof), then Ke += Bᵀ T (upper triangle)
    for f in range(12):
        for a in range(10):
            for i in range(3):
                T[f, 3 * a + i] = w * (hy[f, 3 * i] * dNu[a, 0] + hy[f, 3 * i + 1] * dNu[a, 1]
                                       + hy[f, 3 * i + 2] * dNu[a, 2])
        for b in range(10):
            T[f, nuu + b] = w * (hy[f, 9] * dNp[b, 0] + hy[f, 10] * dNp[b, 1] + hy[f, 11] * dNp[b, 2])
    for a in range(10):
        for i in range(3):
            r = 3 * a + i
            n0 = dNu[a, 0]
            n1 = dNu[a, 1]
            n2 = dNu[a, 2]
            for d in range(r, ndof):
                Ke[r, d] += n0 * T[3 * i, d] + n1 * T[3 * i + 1, d] + n2 * T[3 * i + 2, d]
    _add_psi_psi(hy, w, dNp, nuu, Ke)


@njit(cache=True, inline="always")
def _add_psi_psi(hy, w, dNp, nuu, Ke):
    """Ke[ψb, ψb'] += w dNp[b]·hy[9:, 9:] dNp[b'] (upper triangle)."""
    for b in range(10):
        t0 = w * (hy[9, 9] * dNp[b, 0] + hy[9, 10] * dNp[b, 1] + hy[9, 11] * dNp[b, 2])
        t1 = w * (hy[10, 9] * dNp[b, 0] + hy[10, 10] * dNp[b, 1] + hy[10, 11] * dNp[b, 2])
        t2 = w * (hy[11, 9] * dNp[b, 0] + hy[11, 10] * dNp[b, 1] + hy[11, 11] * dNp[b, 2])
        for d in range(b, 10):
            Ke[nuu + b, nuu + d] += dNp[d, 0] * t0 + dNp[d, 1] * t1 + dNp[d, 2] * t2


@njit(cache=True, inline="always")
def _sum_point_p1(y, hy, w, g, dNp, want_jac, ys, m1, Qm, kfp, Ke):
    """P1 u (F and dNu constant): sum the weighted F-rows and the moments of g over the points (the
    F-F block from them by ``ff_block``, mapped once per cell by ``_map_cell_p1``); the F-ψ
    columns and the ψψ block need this point's dNp."""
    for f in range(9):
        ys[f] += y[f]
    if not want_jac:
        return
    for i in range(3):
        m1[i] += w * g[i]
        for j in range(3):
            Qm[i, j] += w * g[i] * g[j]
    for f in range(9):
        for b in range(10):
            kfp[f, b] += w * (hy[f, 9] * dNp[b, 0] + hy[f, 10] * dNp[b, 1] + hy[f, 11] * dNp[b, 2])
    _add_psi_psi(hy, w, dNp, 12, Ke)


@njit(cache=True, inline="always")
def _map_cell_p1(ys, hs, kfp, dNu, want_jac, re, Ke, T):
    """P1 u: the summed F-rows through the constant B (u rows of re; u-u and u-ψ blocks of Ke,
    upper triangle)."""
    for a in range(4):
        for i in range(3):
            re[3 * a + i] = dNu[a, 0] * ys[3 * i] + dNu[a, 1] * ys[3 * i + 1] + dNu[a, 2] * ys[3 * i + 2]
    if not want_jac:
        return
    for f in range(9):
        for b in range(4):
            for k in range(3):
                T[f, 3 * b + k] = hs[f, 3 * k] * dNu[b, 0] + hs[f, 3 * k + 1] * dNu[b, 1] + hs[f, 3 * k + 2] * dNu[b, 2]
    for a in range(4):
        for i in range(3):
            r = 3 * a + i
            n0 = dNu[a, 0]
            n1 = dNu[a, 1]
            n2 = dNu[a, 2]
            for d in range(r, 12):
                Ke[r, d] = n0 * T[3 * i, d] + n1 * T[3 * i + 1, d] + n2 * T[3 * i + 2, d]
            for b in range(10):
                Ke[r, 12 + b] = n0 * kfp[3 * i, b] + n1 * kfp[3 * i + 1, b] + n2 * kfp[3 * i + 2, b]


@njit(cache=True)
def energy_cell_tet(xe, ue, pe, kind, params, H0, want_jac, qw, qdN, p2u, re, Ke, scratch):
    """Energy, residual and optionally Jacobian of one tet (P1 u if not p2u, else P2 u).

    Args:
        xe (4, 3) reference vertices (positively oriented); ue (12,) or (30,), pe (10,)
        element dofs; kind, params (N_PARAMS,), H0 (3,); want_jac: bool; qw (nq,),
        qdN (nq, 3, 10): the rule (``select_rule_tet``); p2u: bool; re (22,) or (40,),
        Ke (22, 22) or (40, 40) outputs (overwritten); scratch: ``make_scratch_tet()``.

    Returns:
        (energy, status); on a bad status the outputs are undefined.
    """
    S, G, x, g, dNu, dNp, y, hy, T, m0, ys, hs, kfp, m1, Qm, SF = scratch
    det = geometry_tet(xe, G)
    if not (det > 0.0 and math.isfinite(det)):
        return np.nan, BAD_GEOMETRY
    if not (_all_finite(ue) and _all_finite(pe)):
        return np.nan, NOT_FINITE
    nu = 10 if p2u else 4
    nuu = 3 * nu
    ndof = nuu + 10
    nq = qw.shape[0]
    if p2u:
        for q in range(nq):
            p2_grads_tet(G, qdN, q, dNu)
            deformation_tet(ue, dNu, nu, x)
            if _det9(x) <= 0.0:
                return np.nan, NONPOSITIVE_J2
    else:
        p1_grads_tet(G, dNu)
        deformation_tet(ue, dNu, nu, x)
        if _det9(x) <= 0.0:
            return np.nan, NONPOSITIVE_J2
    order = 2 if want_jac else 1
    c, m0x, m0z, sW = kind_coefficients(kind, params)
    m0[0] = m0x
    m0[1] = 0.0
    m0[2] = m0z
    has_rem = m0x != 0.0 or m0z != 0.0
    for r in range(ndof):
        re[r] = 0.0
    if want_jac:
        for r in range(ndof):
            for cc in range(ndof):
                Ke[r, cc] = 0.0
    energy = 0.0
    J = 0.0
    W = 0.0
    if not p2u:
        ys[:] = 0.0
        if want_jac:
            m1[:] = 0.0
            Qm[:, :] = 0.0
            kfp[:, :] = 0.0
        st, J, W = f_state(x, params, sW, m0, has_rem, order, S)
        if st != OK:
            return np.nan, st
    for q in range(nq):
        p2_grads_tet(G, qdN, q, dNp)
        if p2u:
            for a in range(10):
                for k in range(3):
                    dNu[a, k] = dNp[a, k]
            deformation_tet(ue, dNu, nu, x)
            st, J, W = f_state(x, params, sW, m0, has_rem, order, S)
            if st != OK:
                return np.nan, st
        for k in range(3):
            v = 0.0
            for b in range(10):
                v += pe[b] * dNp[b, k]
            g[k] = v
        e = point_assemble(g, H0, c, sW, J, W, has_rem, order, S, y, hy)
        if p2u and want_jac:
            point_ff(g, H0, c, sW, J, has_rem, S, SF, hy)
        w = qw[q] * det
        energy += w * e
        for r in range(12):
            y[r] *= w
        for b in range(10):
            re[nuu + b] += dNp[b, 0] * y[9] + dNp[b, 1] * y[10] + dNp[b, 2] * y[11]
        if p2u:
            _map_point_p2(y, hy, w, dNu, dNp, want_jac, re, Ke, T)
        else:
            _sum_point_p1(y, hy, w, g, dNp, want_jac, ys, m1, Qm, kfp, Ke)
    if not p2u:
        if want_jac:
            ff_block(det / 6.0, m1, Qm, H0, c, sW, J, has_rem, S, SF, hs)
        _map_cell_p1(ys, hs, kfp, dNu, want_jac, re, Ke, T)
    if want_jac:
        for r in range(ndof):
            for d in range(r + 1, ndof):
                Ke[d, r] = Ke[r, d]
    gamma = params[P_GAMMA] if kind == BEAM else 0.0
    if gamma != 0.0:
        vol = det / 6.0
        if p2u:
            for a in range(10):
                gz = gamma * vol * (-0.05 if a < 4 else 0.2)
                energy += gz * ue[3 * a + 2]
                re[3 * a + 2] += gz
        else:
            gz = 0.25 * gamma * vol
            for a in range(4):
                energy += gz * ue[3 * a + 2]
                re[3 * a + 2] += gz
    if not math.isfinite(energy):
        return energy, NOT_FINITE
    for r in range(ndof):
        if not math.isfinite(re[r]):
            return energy, NOT_FINITE
    return energy, OK


def element_energy_tet(xe, ue, pe, kind, params, H0, want_jac=True, degree=None, rule=None):
    """Python wrapper: (energy, residual, Jacobian, status); P1 or P2 u from len(ue)
    (12 or 30); ``degree`` defaults to 2 (P1) or 5 (P2); ``rule`` (points (nq, 3), weights)
    overrides it (e.g. a composite rule for reference values)."""
    ue = np.ascontiguousarray(ue, dtype=np.float64)
    p2u = ue.shape[0] == N_U_TET_P2
    if not p2u and ue.shape[0] != N_U_TET:
        raise ValueError(f"element_energy_tet: ue has {ue.shape[0]} entries (12 or 30)")
    if degree is None:
        degree = QUAD_DEGREE_TET_P2 if p2u else QUAD_DEGREE_TET
    if rule is None:
        qw, qdN = rule_tet(degree)
    else:
        qw = np.ascontiguousarray(rule[1], dtype=np.float64)
        qdN = np.ascontiguousarray(tet_p2_grads(rule[0]))
    n = N_DOF_TET_P2 if p2u else N_DOF_TET
    re = np.zeros(n)
    Ke = np.zeros((n, n))
    e, st = energy_cell_tet(np.ascontiguousarray(xe, dtype=np.float64), ue,
                            np.ascontiguousarray(pe, dtype=np.float64), int(kind), checked_row(params),
                            np.ascontiguousarray(H0, dtype=np.float64), bool(want_jac), qw, qdN, p2u,
                            re, Ke, make_scratch_tet())
    return e, re, Ke, st


# ---------------------------------------------------------------- P2 folding / det F -
@njit(cache=True)
def fold_midside_rows_tet(re, Ke, fold_e, w, want_jac):
    """Add ``w`` times the rows of the midside node 4 + k to the rows of local vertex fold_e[k]
    (for every edge k with fold_e[k] >= 0): re (40,), Ke (40, 40) in place (u rows only)."""
    for k in range(6):
        c = fold_e[k]
        if c >= 0:
            m = 4 + k
            for i in range(3):
                re[3 * c + i] += w * re[3 * m + i]
                if want_jac:
                    for j in range(N_DOF_TET_P2):
                        Ke[3 * c + i, j] += w * Ke[3 * m + i, j]


@njit(cache=True)
def min_J_cell_tet(xe, ue, G, dN, x):
    """det F of a P1-u cell (dN (4, 3) or larger scratch); NaN for an inverted/degenerate
    reference tet."""
    det = geometry_tet(xe, G)
    if not (det > 0.0 and math.isfinite(det)):
        return np.nan
    p1_grads_tet(G, dN)
    deformation_tet(ue, dN, 4, x)
    return _det9(x)


@njit(cache=True)
def min_J_cell_tet_p2(xe, ue, qdN, G, dN, x):
    """Smallest det F of a P2-u cell over the points of qdN; NaN for an inverted/degenerate
    reference tet or non-finite dofs."""
    det = geometry_tet(xe, G)
    if not (det > 0.0 and math.isfinite(det)):
        return np.nan
    m = np.inf
    for q in range(qdN.shape[0]):
        p2_grads_tet(G, qdN, q, dN)
        deformation_tet(ue, dN, 10, x)
        J = _det9(x)
        if not math.isfinite(J):
            return np.nan
        m = min(m, J)
    return m


# ---------------------------------------------------------------- mesh motion ------
@njit(cache=True)
def motion_cell_tet(xe, ue, p_exp, p2u, re, Ke, G, dN):
    """Mesh-motion element: re = K_e u_e, Ke = K_e ((12, 12) P1 or (30, 30) P2, always filled).

    Returns:
        status (OK, BAD_GEOMETRY or NOT_FINITE).
    """
    det = geometry_tet(xe, G)
    if not (det > 0.0 and math.isfinite(det)):
        return BAD_GEOMETRY
    vol = det / 6.0
    nu = 10 if p2u else 4
    n = 3 * nu
    for r in range(n):
        for cc in range(n):
            Ke[r, cc] = 0.0
    nq = QT2_W.shape[0] if p2u else 1
    fac = vol ** (-p_exp) * det
    for q in range(nq):
        if p2u:
            p2_grads_tet(G, QT2_DN, q, dN)
            w = fac * QT2_W[q]
        else:
            p1_grads_tet(G, dN)
            w = fac / 6.0
        for a in range(nu):
            for b in range(nu):
                dot = w * MOTION_MU * (dN[a, 0] * dN[b, 0] + dN[a, 1] * dN[b, 1] + dN[a, 2] * dN[b, 2])
                for i in range(3):
                    for k in range(3):
                        v = w * (MOTION_LAMBDA * dN[a, i] * dN[b, k] + MOTION_MU * dN[a, k] * dN[b, i])
                        if i == k:
                            v += dot
                        Ke[3 * a + i, 3 * b + k] += v
    for r in range(n):
        v = 0.0
        for cc in range(n):
            v += Ke[r, cc] * ue[cc]
        re[r] = v
        if not math.isfinite(v):
            return NOT_FINITE
    return OK


def motion_element_tet(xe, ue, p_exp=1.0):
    """Python wrapper: (residual, Jacobian, status); P1 or P2 from len(ue) (12 or 30)."""
    ue = np.ascontiguousarray(ue, dtype=np.float64)
    n = ue.shape[0]
    re = np.zeros(n)
    Ke = np.zeros((n, n))
    st = motion_cell_tet(np.ascontiguousarray(xe, dtype=np.float64), ue, float(p_exp), n == N_U_TET_P2,
                         re, Ke, np.empty((3, 3)), np.empty((10, 3)))
    return re, Ke, st


# ---------------------------------------------------------------- post-processing --
@njit(cache=True)
def fields_cell_tet(xe, ue, pe, kind, params, H0, p2u, Fo, Eo, Ho, Bo):
    """Centroid fields of one tet: Fo (3, 3) = F, Eo (3, 3) = ½(FᵀF - I), Ho (3,) = H0 - F^-T ∇ψ,
    Bo (3,) = B̄ = H̄ + M̄, M = χ0 H + R m0 / J in the beam (then ∂e/∂∇ψ = J F^-1 B̄), 0 in air.
    Returns (J, status)."""
    G = np.empty((3, 3))
    det = geometry_tet(xe, G)
    if not (det > 0.0 and math.isfinite(det)):
        return np.nan, BAD_GEOMETRY
    dNp = np.empty((10, 3))
    p2_grads_tet(G, QT1_DN, 0, dNp)
    dNu = np.empty((10, 3))
    nu = 10 if p2u else 4
    if p2u:
        dNu[:, :] = dNp
    else:
        p1_grads_tet(G, dNu)
    x = np.empty(9)
    deformation_tet(ue, dNu, nu, x)
    for i in range(3):
        for J in range(3):
            Fo[i, J] = x[3 * i + J]
    for I in range(3):
        for J in range(3):
            Eo[I, J] = 0.5 * (x[I] * x[J] + x[3 + I] * x[3 + J] + x[6 + I] * x[6 + J]
                              - (1.0 if I == J else 0.0))
    K = np.empty((3, 3))
    Jd = inverse3(x, K)
    if not (math.isfinite(Jd) and _all_finite(pe)):
        return Jd, NOT_FINITE
    if Jd <= 0.0:
        return Jd, NONPOSITIVE_J2
    g = np.zeros(3)
    for k in range(3):
        for b in range(10):
            g[k] += pe[b] * dNp[b, k]
    for i in range(3):
        Ho[i] = H0[i] - (K[0, i] * g[0] + K[1, i] * g[1] + K[2, i] * g[2])
        Bo[i] = Ho[i]
    st = OK
    if kind == BEAM:
        R = np.empty((3, 3))
        if polar3(x, R) < 0:
            return Jd, POLAR_NOT_CONVERGED
        chi0 = params[P_CHI0]
        for i in range(3):
            Bo[i] = (1.0 + chi0) * Ho[i] + (R[i, 0] * params[P_MR] + R[i, 2] * params[P_MRZ]) / Jd
    if not (_all_finite(Ho) and _all_finite(Bo)):
        st = NOT_FINITE
    return Jd, st

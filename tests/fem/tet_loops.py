"""A stand-in for the element families "tet-P1" and "tet-P2" with the same contract
(``kernels.families``; tests of the 3D fem layer): ``family(u_degree)``, passed to the assembler
as ``family=``.

Energy per cell, linear in the unknowns (a validation problem, not the model):
- psi: the rigid magnetostatic energy at F = I, ``-1/2 (1 + chi0) |H|^2 - m0.H`` with
  ``H = H0 - grad psi`` (beam cells: chi0 = params[P_CHI0], m0 = (P_MR, 0, P_MRZ); air: chi0 = 0,
  m0 = 0); psi is P2 on straight tetrahedra; exact 4-point quadrature;
- u (beam cells only): ``1/2 sum_c |grad u_c|^2 + gamma u_z`` (a vector Laplacian with a body
  load, P1 or P2 like the model's displacement).
Motion cells: ``|T|^-p`` times the vector Laplacian. The Jacobian is exact (the energy is quadratic).
"""
import dataclasses

import numba
import numpy as np

from kernels import families
from kernels.constants import P_CHI0, P_GAMMA, P_MR, P_MRZ

EDGES = ((0, 1), (1, 2), (2, 0), (3, 0), (3, 2), (3, 1))
_A = (5.0 - np.sqrt(5.0)) / 20.0
_BARY = np.full((4, 4), _A)
_BARY[np.arange(4), np.arange(4)] = 1.0 - 3.0 * _A
_W = np.full(4, 1.0 / 24.0)
_DL = np.array([[-1.0, 1.0, 0.0, 0.0], [-1.0, 0.0, 1.0, 0.0], [-1.0, 0.0, 0.0, 1.0]])


def _p2_ref_grads():
    g = np.zeros((4, 3, 10))
    for q in range(4):
        L = _BARY[q]
        for k in range(3):
            for i in range(4):
                g[q, k, i] = (4.0 * L[i] - 1.0) * _DL[k, i]
            for e, (a, b) in enumerate(EDGES):
                g[q, k, 4 + e] = 4.0 * (L[a] * _DL[k, b] + L[b] * _DL[k, a])
    return g


G2 = _p2_ref_grads()                                     # (4, 3, 10) reference P2 gradients
G1 = np.broadcast_to(_DL, (4, 3, 4)).copy()             # (4, 3, 4) reference P1 gradients
INT_P1 = np.full(4, 0.25)                                # int N / |T|
INT_P2 = np.array([-0.05] * 4 + [0.2] * 6)


@numba.njit(cache=True)
def _jac(x):
    """J^-T (columns of J: x_k - x_0) and det J (no LAPACK: explicit 3 x 3 cofactors)."""
    J = np.empty((3, 3))
    for k in range(3):
        for c in range(3):
            J[c, k] = x[k + 1, c] - x[0, c]
    cof = np.empty((3, 3))
    for i in range(3):
        for j in range(3):
            i1, i2, j1, j2 = (i + 1) % 3, (i + 2) % 3, (j + 1) % 3, (j + 2) % 3
            cof[i, j] = J[i1, j1] * J[i2, j2] - J[i1, j2] * J[i2, j1]
    det = J[0, 0] * cof[0, 0] + J[0, 1] * cof[0, 1] + J[0, 2] * cof[0, 2]
    return cof / det, det                                 # inv(J).T = cof / det


@numba.njit(cache=True)
def _grad(Ginv, Gq):
    n = Gq.shape[1]
    g = np.zeros((3, n))
    for i in range(3):
        for k in range(3):
            for a in range(n):
                g[i, a] += Ginv[i, k] * Gq[k, a]
    return g


@numba.njit(cache=True)
def _laplace(Ginv, det, Gref):
    """∫ grad N_a . grad N_b over the cell; Gref (4, 3, n) reference gradients."""
    n = Gref.shape[2]
    K = np.zeros((n, n))
    for q in range(4):
        g = _grad(Ginv, Gref[q])                          # (3, n) physical gradients
        w = det / 24.0
        for a in range(n):
            for b in range(n):
                K[a, b] += w * (g[0, a] * g[0, b] + g[1, a] * g[1, b] + g[2, a] * g[2, b])
    return K


@numba.njit(cache=True)
def _cell(x, kind, p, H0, G2, Gu, intu):
    """Element matrix and vector of the quadratic energy: E = 1/2 z.K z + f.z + c."""
    nn = Gu.shape[2]
    nu = 3 * nn
    nd = nu + 10
    Ginv, det = _jac(x)
    K = np.zeros((nd, nd))
    f = np.zeros(nd)
    if det <= 0.0:
        return K, f, 0.0, det
    chi = p[P_CHI0] if kind == 0 else 0.0
    m0 = np.zeros(3)
    if kind == 0:
        m0[0], m0[2] = p[P_MR], p[P_MRZ]
    mu = 1.0 + chi
    Kp = _laplace(Ginv, det, G2)
    vol = det / 6.0
    # psi: -1/2 mu |H0 - g|^2 - m0.(H0 - g) = -1/2 mu g.g + (mu H0 + m0).g + const
    for q in range(4):
        g = _grad(Ginv, G2[q])
        w = det / 24.0
        for a in range(10):
            f[nu + a] += w * ((mu * H0[0] + m0[0]) * g[0, a] + (mu * H0[1] + m0[1]) * g[1, a]
                              + (mu * H0[2] + m0[2]) * g[2, a])
    for a in range(10):
        for b in range(10):
            K[nu + a, nu + b] = -mu * Kp[a, b]
    c = vol * (-0.5 * mu * (H0[0] ** 2 + H0[1] ** 2 + H0[2] ** 2) - (m0[0] * H0[0] + m0[1] * H0[1] + m0[2] * H0[2]))
    if kind == 0:
        Ku = _laplace(Ginv, det, Gu)
        for a in range(nn):
            for b in range(nn):
                for cc in range(3):
                    K[3 * a + cc, 3 * b + cc] = Ku[a, b]
            f[3 * a + 2] += p[P_GAMMA] * vol * intu[a]
    return K, f, c, det


@numba.njit(cache=True)
def _assemble(xe, ue, pe, kind, prow, params, H0, rpos, jpos, res, jac, want_jac, G2, Gu, intu):
    energy = 0.0
    n_bad = 0
    first = -1
    nu = ue.shape[1]
    nd = nu + 10
    z = np.empty(nd)
    for e in range(xe.shape[0]):
        K, f, c, det = _cell(xe[e], kind[e], params[prow[e]], H0, G2, Gu, intu)
        if det <= 0.0:
            n_bad += 1
            if first < 0:
                first = e
            continue
        z[:nu] = ue[e]
        z[nu:] = pe[e]
        r = f.copy()
        for i in range(nd):
            for j in range(nd):
                r[i] += K[i, j] * z[j]
        energy += c
        for i in range(nd):
            energy += 0.5 * (r[i] + f[i]) * z[i]
        for i in range(nd):
            if rpos[e, i] >= 0:
                res[rpos[e, i]] += r[i]
                if want_jac:
                    for j in range(nd):
                        if jpos[e, i, j] >= 0:
                            jac[jpos[e, i, j]] += K[i, j]
    if n_bad:
        energy = np.inf
    return energy, n_bad, first


@numba.njit(cache=True)
def _motion(xe, ue, p_exp, rpos, jpos, res, jac, want_jac, Gu):
    n_bad = 0
    nn = Gu.shape[2]
    for e in range(xe.shape[0]):
        Ginv, det = _jac(xe[e])
        if det <= 0.0:
            n_bad += 1
            continue
        Ku = _laplace(Ginv, det, Gu) * (det / 6.0) ** (-p_exp)
        for a in range(nn):
            for cc in range(3):
                i = 3 * a + cc
                if rpos[e, i] < 0:
                    continue
                ri = 0.0
                for b in range(nn):
                    j = 3 * b + cc
                    ri += Ku[a, b] * ue[e, j]
                    if want_jac and jpos[e, i, j] >= 0:
                        jac[jpos[e, i, j]] += Ku[a, b]
                res[rpos[e, i]] += ri
    return n_bad


def _assemble_p1(xe, ue, pe, kind, prow, params, H0, rpos, jpos, res, jac, want_jac, degree=2, fold=None,
                 fold_weight=0.5):
    return _assemble(xe, ue, pe, kind, prow, params, H0, rpos, jpos, res, jac, want_jac, G2, G1, INT_P1)


def _assemble_p2(xe, ue, pe, kind, prow, params, H0, rpos, jpos, res, jac, want_jac, degree=5, fold=None,
                 fold_weight=0.5):
    return _assemble(xe, ue, pe, kind, prow, params, H0, rpos, jpos, res, jac, want_jac, G2, G2, INT_P2)


def _energy_p1(xe, ue, pe, kind, prow, params, H0, degree=2):
    n = xe.shape[0]
    return _assemble(xe, ue, pe, kind, prow, params, H0, np.full((n, 22), -1, np.int64),
                     np.full((n, 22, 22), -1, np.int64), np.zeros(0), np.zeros(0), False, G2, G1, INT_P1)


def _energy_p2(xe, ue, pe, kind, prow, params, H0, degree=5):
    n = xe.shape[0]
    return _assemble(xe, ue, pe, kind, prow, params, H0, np.full((n, 40), -1, np.int64),
                     np.full((n, 40, 40), -1, np.int64), np.zeros(0), np.zeros(0), False, G2, G2, INT_P2)


def _motion_p1(xe, ue, p_exp, rpos, jpos, res, jac, want_jac):
    return _motion(xe, ue, p_exp, rpos, jpos, res, jac, want_jac, G1)


def _motion_p2(xe, ue, p_exp, rpos, jpos, res, jac, want_jac):
    return _motion(xe, ue, p_exp, rpos, jpos, res, jac, want_jac, G2)


# mass and det F: the real families' (geometry only); no fields loop
_FAMILIES = {d: dataclasses.replace(families.family(3, d), name=f"stand-in tet-P{d}", assemble=a, energy=en, motion=m,
                                    fields=None)
             for d, a, en, m in ((1, _assemble_p1, _energy_p1, _motion_p1), (2, _assemble_p2, _energy_p2, _motion_p2))}


def family(u_degree):
    """The stand-in family of a displacement degree (1 or 2)."""
    return _FAMILIES[u_degree]


def cell_H(xe, pe, H0):
    """H = H0 - grad psi at each cell's centroid, (n, 3) (P2 psi on straight tets)."""
    L = np.full(4, 0.25)
    g = np.zeros((3, 10))
    for k in range(3):
        for i in range(4):
            g[k, i] = (4.0 * L[i] - 1.0) * _DL[k, i]
        for e, (a, b) in enumerate(EDGES):
            g[k, 4 + e] = 4.0 * (L[a] * _DL[k, b] + L[b] * _DL[k, a])
    D = np.swapaxes(xe[:, 1:] - xe[:, :1], 1, 2)
    Ginv = np.swapaxes(np.linalg.inv(D), 1, 2)            # J^-T
    grad = np.einsum("nij,jk,nk->ni", Ginv, g, pe)
    return np.asarray(H0)[None] - grad


def solve_linear(asm, PETSc, params, H0):
    """The stationary point of the (quadratic) energy from X = 0 by one Newton step with MUMPS;
    returns the solution Vec."""
    asm.set_load(params, H0)
    X = asm.create_vec()
    F = asm.create_vec()
    A = asm.create_mat()
    asm.residual(X, F, with_jacobian=True)
    A.assemble()
    ksp = PETSc.KSP().create(comm=asm.comm)
    ksp.setOperators(A)
    ksp.setType("preonly")
    pc = ksp.getPC()
    pc.setType("lu")
    pc.setFactorSolverType("mumps")
    dx = asm.create_vec()
    ksp.solve(F, dx)
    X.axpy(-1.0, dx)
    ksp.destroy()
    return X


def raw_solution(asm, X):
    """The raw dof vector (fixed dofs 0) of the global solution X, on every rank."""
    full = np.concatenate(asm.comm.tompi4py().allgather(X.getArray(readonly=True).copy()))
    raw = np.zeros(asm.spaces.n_raw)
    raw[asm.num.raw_of_global] = full
    return raw

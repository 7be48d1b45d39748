"""A simple stand-in for the element family "tri-P1" with the same contract (``kernels.families``;
tests of the parallel layer): ``FAMILY``, passed to the assembler as ``family=``.

Energy per cell: 0.5*|grad u|^2 + 0.5*|grad psi_lin|^2 (P1 part of psi only, plus a small
mass term on all psi dofs) - params[prow, 3] * mean(u_z) * area: linear, SPD, easy to check.
Mass and det F are the real family's (geometry only); no fields loop.
"""
import dataclasses

import numba
import numpy as np

from kernels.families import family


@numba.njit(cache=True)
def _grads(x):
    d1x, d1y = x[1, 0] - x[0, 0], x[1, 1] - x[0, 1]
    d2x, d2y = x[2, 0] - x[0, 0], x[2, 1] - x[0, 1]
    det = d1x * d2y - d1y * d2x
    g = np.empty((3, 2))
    g[1, 0], g[1, 1] = d2y / det, -d2x / det
    g[2, 0], g[2, 1] = -d1y / det, d1x / det
    g[0, 0], g[0, 1] = -g[1, 0] - g[2, 0], -g[1, 1] - g[2, 1]
    return g, 0.5 * det


@numba.njit(cache=True)
def _element(x, params):
    g, area = _grads(x)
    K = np.zeros((12, 12))
    f = np.zeros(12)
    for a in range(3):
        for b in range(3):
            k = area * (g[a, 0] * g[b, 0] + g[a, 1] * g[b, 1])
            K[2 * a, 2 * b] += k
            K[2 * a + 1, 2 * b + 1] += k
            K[6 + a, 6 + b] += k
    for i in range(6, 12):
        K[i, i] += 0.1 * area
    for a in range(3):
        f[2 * a + 1] = -params[3] * area / 3.0
    return K, f, area


@numba.njit(cache=True)
def _assemble(xe, ue, pe, kind, prow, params, H0, rpos, jpos, res, jac, want_jac):
    energy = 0.0
    x = np.empty(12)
    for e in range(xe.shape[0]):
        K, f, area = _element(xe[e], params[prow[e]])
        x[:6] = ue[e]
        x[6:] = pe[e]
        r = f.copy()
        for i in range(12):
            for j in range(12):
                r[i] += K[i, j] * x[j]
        for i in range(12):
            energy += 0.5 * (r[i] + f[i]) * x[i]
        for i in range(12):
            if rpos[e, i] >= 0:
                res[rpos[e, i]] += r[i]
                if want_jac:
                    for j in range(12):
                        if jpos[e, i, j] >= 0:
                            jac[jpos[e, i, j]] += K[i, j]
    return energy, 0, -1


@numba.njit(cache=True)
def _motion(xe, ue, p_exp, rpos, jpos, res, jac, want_jac):
    for e in range(xe.shape[0]):
        K, f, area = _element(xe[e], np.zeros(5))
        s = area ** (-p_exp)
        for i in range(6):
            if rpos[e, i] >= 0:
                ri = 0.0
                for j in range(6):
                    ri += s * K[i, j] * ue[e, j]
                    if want_jac and jpos[e, i, j] >= 0:
                        jac[jpos[e, i, j]] += s * K[i, j]
                res[rpos[e, i]] += ri
    return 0


def _assemble_family(xe, ue, pe, kind, prow, params, H0, rpos, jpos, res, jac, want_jac, degree=2, fold=None,
                     fold_weight=0.5):
    return _assemble(xe, ue, pe, kind, prow, params, H0, rpos, jpos, res, jac, want_jac)


def _energy(xe, ue, pe, kind, prow, params, H0, degree=2):
    n = xe.shape[0]
    return _assemble(xe, ue, pe, kind, prow, params, H0, np.full((n, 12), -1, np.int64),
                     np.full((n, 12, 12), -1, np.int64), np.zeros(0), np.zeros(0), False)


FAMILY = dataclasses.replace(family(2, 1), name="mock tri-P1", assemble=_assemble_family, energy=_energy,
                             motion=_motion, motion_nh=None, fields=None, saturation=None)

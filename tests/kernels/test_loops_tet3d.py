"""Batched 3D tet loops equal the per-cell kernels; positions, bad cells, fold, fields."""
import numpy as np
import pytest
from tests.kernels.helpers import PARAMS, param_table
from tests.kernels.helpers3d import polar_ref, random_tet

from kernels.constants import BAD_GEOMETRY, BEAM, NONPOSITIVE_J2, OK, P_CHI0, P_MR, P_MRZ
from kernels.constitutive3d import point_energy3d
from kernels.element_tet import element_energy_tet, motion_element_tet
from kernels.loops_tet import (assemble_energy_cells_tet, assemble_energy_cells_tet_p2,
                               assemble_mass_cells_tet, assemble_motion_cells_tet,
                               assemble_motion_cells_tet_p2, cell_fields_tet, cell_fields_tet_p2,
                               energy_cells_tet, energy_cells_tet_p2, min_J_tet_p2)
from kernels.mass_tet import element_mass_tet, mass_reference_tet

H0 = np.array([0.05, -0.02, 0.3])


def batch(rng, ne, u_degree):
    xe = np.array([random_tet(rng) for _ in range(ne)])
    nu = 12 if u_degree == 1 else 30
    ue = (0.03 if u_degree == 1 else 0.005) * rng.standard_normal((ne, nu))
    pe = 0.3 * rng.standard_normal((ne, 10))
    kind = (np.arange(ne) % 3).astype(np.int32)
    prow, table = param_table(rng, ne)
    return xe, ue, pe, kind, prow, table


def scatter_ref(out, pos, vals):
    """out[pos] += vals where pos >= 0 (repeated positions accumulate)."""
    keep = pos >= 0
    np.add.at(out, pos[keep], vals[keep])


def positions(rng, ne, n, drop=0.1):
    """Random scattered positions (several cells share entries), some dropped (-1)."""
    rpos = rng.integers(0, 5 * n, (ne, n))
    jpos = rng.integers(0, 5 * n * n, (ne, n, n))
    rpos[rng.random((ne, n)) < drop] = -1
    jpos[rng.random((ne, n, n)) < drop] = -1
    return rpos, jpos


@pytest.mark.parametrize("u_degree", (1, 2))
def test_loop_equals_cells(rng, u_degree):
    ne = 12
    xe, ue, pe, kind, prow, table = batch(rng, ne, u_degree)
    # two bad cells: inverted reference tet, det F <= 0
    xe[3] = xe[3][[1, 0, 2, 3]]
    X = xe[7] if u_degree == 1 else None
    if u_degree == 1:
        ue[7] = (X @ (np.diag([1.0, 1.0, -1.5]) - np.eye(3)).T).ravel()
    else:
        ue[7] *= 0.0
        ue[7, 2::3] = -5.0 * np.r_[0, 0, 0, 1, 0, 0, 0, 0.5, 0.5, 0.5]   # uz of node 3 and its edges
    n = ue.shape[1] + 10
    rpos, jpos = positions(rng, ne, n)
    res = np.zeros(5 * n)
    jac = np.zeros(5 * n * n)
    if u_degree == 1:
        E, nb, fb = assemble_energy_cells_tet(xe, ue, pe, kind, prow, table, H0, rpos, jpos, res, jac, True)
        E2 = energy_cells_tet(xe, ue, pe, kind, prow, table, H0)
    else:
        E, nb, fb = assemble_energy_cells_tet_p2(xe, ue, pe, kind, prow, table, H0, rpos, jpos, res, jac, True)
        E2 = energy_cells_tet_p2(xe, ue, pe, kind, prow, table, H0)
    assert (nb, fb) == (2, 3) and E == np.inf and E2[1:] == (2, 3)
    ref_r = np.zeros_like(res)
    ref_j = np.zeros_like(jac)
    tot = 0.0
    for e in range(ne):
        ee, r, K, st = element_energy_tet(xe[e], ue[e], pe[e], kind[e], table[prow[e]], H0)
        if e == 3:
            assert st == BAD_GEOMETRY
            continue
        if e == 7:
            assert st == NONPOSITIVE_J2
            continue
        assert st == OK
        tot += ee
        scatter_ref(ref_r, rpos[e], r)
        scatter_ref(ref_j, jpos[e], K)
    assert np.allclose(res, ref_r, rtol=1e-13, atol=1e-14 * np.abs(ref_r).max())
    assert np.allclose(jac, ref_j, rtol=1e-13, atol=1e-14 * np.abs(ref_j).max())
    # without the bad cells: the energies agree
    good = np.array([e for e in range(ne) if e not in (3, 7)])
    fn = energy_cells_tet if u_degree == 1 else energy_cells_tet_p2
    Eg = fn(xe[good], ue[good], pe[good], kind[good], prow[good], table, H0)
    assert Eg[1:] == (0, -1) and abs(Eg[0] - tot) < 1e-13 * abs(tot)
    # residual only: the Jacobian is not touched
    jac2 = np.full(5 * n * n, 7.0)
    res2 = np.zeros(5 * n)
    asm = assemble_energy_cells_tet if u_degree == 1 else assemble_energy_cells_tet_p2
    asm(xe, ue, pe, kind, prow, table, H0, rpos, jpos, res2, jac2, False)
    assert np.array_equal(res2, res) and (jac2 == 7.0).all()


def test_fold_p2(rng):
    ne = 4
    xe, ue, pe, kind, prow, table = batch(rng, ne, 2)
    n = 40
    rpos = np.arange(ne * n).reshape(ne, n)
    jpos = np.arange(ne * n * n).reshape(ne, n, n)
    fold = np.full((ne, 6), -1, dtype=np.int64)
    fold[1, 0] = 1     # edge (0, 1) folds to vertex 1
    fold[2, 4] = 2     # edge (3, 2) folds to vertex 2
    res = np.zeros(ne * n)
    jac = np.zeros(ne * n * n)
    assemble_energy_cells_tet_p2(xe, ue, pe, kind, prow, table, H0, rpos, jpos, res, jac, True, 5, fold, 0.5)
    for e in range(ne):
        _, r, K, _ = element_energy_tet(xe[e], ue[e], pe[e], kind[e], table[prow[e]], H0)
        for k in range(6):
            c = fold[e, k]
            if c >= 0:
                r[3 * c:3 * c + 3] += 0.5 * r[3 * (4 + k):3 * (4 + k) + 3]
                K[3 * c:3 * c + 3] += 0.5 * K[3 * (4 + k):3 * (4 + k) + 3]
        assert np.allclose(res[rpos[e]], r, rtol=1e-14, atol=1e-15) and np.allclose(jac[jpos[e]], K, rtol=1e-14,
                                                                                    atol=1e-15)


@pytest.mark.parametrize("u_degree", (1, 2))
def test_motion_and_mass_loops(rng, u_degree):
    ne = 6
    xe, ue, *_ = batch(rng, ne, u_degree)
    xe[2] = xe[2][[0, 2, 1, 3]]
    n = ue.shape[1]
    rpos, jpos = positions(rng, ne, n)
    res = np.zeros(5 * n)
    jac = np.zeros(5 * n * n)
    fn = assemble_motion_cells_tet if u_degree == 1 else assemble_motion_cells_tet_p2
    assert fn(xe, ue, 1.0, rpos, jpos, res, jac, True) == 1
    ref_r, ref_j = np.zeros_like(res), np.zeros_like(jac)
    for e in range(ne):
        if e == 2:
            continue
        r, K, st = motion_element_tet(xe[e], ue[e], 1.0)
        assert st == OK
        scatter_ref(ref_r, rpos[e], r)
        scatter_ref(ref_j, jpos[e], K)
    assert np.allclose(res, ref_r, rtol=1e-13, atol=1e-14 * np.abs(ref_r).max())
    assert np.allclose(jac, ref_j, rtol=1e-13, atol=1e-14 * np.abs(ref_j).max())
    jac = np.zeros(5 * n * n)
    rho = np.r_[1.0, 0.0, 2.0, 1.0, 1.0, 3.0]
    assert assemble_mass_cells_tet(xe, rho, mass_reference_tet(u_degree), jpos, jac) == 1
    ref = np.zeros_like(jac)
    for e in (0, 3, 4, 5):
        scatter_ref(ref, jpos[e], element_mass_tet(xe[e], u_degree, rho[e]))
    assert np.allclose(jac, ref, rtol=1e-14, atol=1e-16)


@pytest.mark.parametrize("u_degree", (1, 2))
def test_cell_fields(rng, u_degree):
    """Centroid fields: F and H of the cell, and B̄ with J F^-1 B̄ = ∂e/∂g (point kernel)."""
    ne = 6
    xe, ue, pe, kind, prow, table = batch(rng, ne, u_degree)
    fn = cell_fields_tet if u_degree == 1 else cell_fields_tet_p2
    F, J, lam, E, Hf, B, st = fn(xe, ue, pe, kind, prow, table, H0)
    assert (st == OK).all() and np.array_equal(lam, np.ones(ne))
    for e in range(ne):
        assert abs(J[e] - np.linalg.det(F[e])) < 1e-14
        assert np.allclose(E[e], 0.5 * (F[e].T @ F[e] - np.eye(3)), atol=1e-15)
        g = F[e].T @ (H0 - Hf[e])          # H = H0 - F^-T g
        _, gr, _, _ = point_energy3d(F[e], g, H0, table[prow[e]], kind[e])
        assert np.allclose(J[e] * np.linalg.solve(F[e], B[e]), gr[9:], atol=1e-12)
        if kind[e] == BEAM:
            p = table[prow[e]]
            m0 = np.array([p[P_MR], 0.0, p[P_MRZ]])
            assert np.allclose(B[e], (1 + p[P_CHI0]) * Hf[e] + polar_ref(F[e]) @ m0 / J[e], atol=1e-13)
    if u_degree == 2:
        mj = min_J_tet_p2(xe, ue)
        assert (mj > 0).all() and (mj <= 1.2).all()
        xe[0] = xe[0][[1, 0, 2, 3]]
        assert np.isnan(min_J_tet_p2(xe, ue)[0])


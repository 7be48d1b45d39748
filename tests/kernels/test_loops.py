"""Batched loops: scatter contract, residual-only calls, bad cells, plain reference."""
import numpy as np
import pytest
from tests.kernels.helpers import param_table, random_cell

from kernels.constants import NONPOSITIVE_J2, NOT_FINITE, OK, N_PARAMS, P_MR, P_MRZ, PARAM_NAMES
from kernels.element import element_energy, element_energy_quadrature, motion_element
from kernels.loops import (assemble_energy_cells, assemble_motion_cells, cell_fields,
                           energy_cells)

H0 = np.array([0.1, 0.4])


def _batch(rng, ne=30):
    cells = [random_cell(rng) for _ in range(ne)]
    xe = np.array([c[0] for c in cells])
    ue = np.array([c[1] for c in cells])
    pe = np.array([c[2] for c in cells])
    kind = (np.arange(ne) % 3).astype(np.int32)
    prow, table = param_table(rng, ne)
    return xe, ue, pe, kind, prow, table


def _shared_positions(rng, ne, nrow=12, n=40, drop=0.1):
    """Random global positions with collisions (shared dofs) and dropped rows (-1)."""
    rows = rng.integers(0, n, (ne, nrow))
    rows[rng.random((ne, nrow)) < drop] = -1
    jpos = np.where((rows[:, :, None] >= 0) & (rows[:, None, :] >= 0),
                    rows[:, :, None] * n + rows[:, None, :], -1).astype(np.int64)
    return rows.astype(np.int64), jpos, n


def test_param_order_documented():
    assert N_PARAMS == 7 and PARAM_NAMES == ("kappa", "chi0", "Mr", "gamma", "A", "Mr_z", "G_ratio")


def test_assembly_matches_element_kernels(rng):
    """Per-cell rows of the parameter table (material, remanence vector) reach each cell."""
    xe, ue, pe, kind, prow, table = _batch(rng)
    assert len(set(prow[kind == 0])) == 3
    ne = len(kind)
    rpos, jpos, n = _shared_positions(rng, ne)
    res = np.zeros(n)
    jac = np.zeros(n * n)
    energy, n_bad, first_bad = assemble_energy_cells(xe, ue, pe, kind, prow, table, H0, rpos, jpos,
                                                     res, jac, True)
    assert n_bad == 0 and first_bad == -1
    res_ref = np.zeros(n)
    jac_ref = np.zeros((n, n))
    e_ref = 0.0
    for e in range(ne):
        ee, r, K, st = element_energy(xe[e], ue[e], pe[e], kind[e], table[prow[e]], H0)
        e_ref += ee
        for i in range(12):
            if rpos[e, i] >= 0:
                res_ref[rpos[e, i]] += r[i]
                for j in range(12):
                    if rpos[e, j] >= 0:
                        jac_ref[rpos[e, i], rpos[e, j]] += K[i, j]
    assert np.isclose(energy, e_ref, rtol=1e-14, atol=0)
    assert np.allclose(res, res_ref, rtol=0, atol=1e-13 * np.abs(res_ref).max())
    assert np.allclose(jac.reshape(n, n), jac_ref, rtol=0, atol=1e-13 * np.abs(jac_ref).max())
    # contributions are ADDED
    assemble_energy_cells(xe, ue, pe, kind, prow, table, H0, rpos, jpos, res, jac, True)
    assert np.allclose(res, 2 * res_ref, rtol=0, atol=1e-12 * np.abs(res_ref).max())


def test_residual_only_does_not_touch_jacobian(rng):
    xe, ue, pe, kind, prow, table = _batch(rng)
    rpos, jpos, n = _shared_positions(rng, len(kind))
    res1, jac1 = np.zeros(n), np.zeros(n * n)
    res2, jac2 = np.zeros(n), np.full(n * n, 7.0)
    e1, *_ = assemble_energy_cells(xe, ue, pe, kind, prow, table, H0, rpos, jpos, res1, jac1, True)
    e2, *_ = assemble_energy_cells(xe, ue, pe, kind, prow, table, H0, rpos, jpos, res2, jac2, False)
    assert e1 == e2 and np.array_equal(res1, res2) and np.all(jac2 == 7.0)
    e3, nb, fb = energy_cells(xe, ue, pe, kind, prow, table, H0)
    assert e3 == e1 and nb == 0 and fb == -1


def test_loop_equals_plain_quadrature_reference(rng):
    """Optimized batched loop vs the straightforward point-kernel quadrature, 1e-12."""
    from maepetsc.bench.kernels_p1 import random_cells
    xe, ue, pe, kind, prow, params, H0b = random_cells(300, seed=3)
    prow, params = param_table(np.random.default_rng(3), len(kind))
    ne = len(kind)
    rpos = np.arange(12 * ne, dtype=np.int64).reshape(ne, 12)
    jpos = np.arange(144 * ne, dtype=np.int64).reshape(ne, 12, 12)
    res, jac = np.zeros(12 * ne), np.zeros(144 * ne)
    energy, n_bad, _ = assemble_energy_cells(xe, ue, pe, kind, prow, params, H0b, rpos, jpos, res, jac, True)
    assert n_bad == 0
    res, jac = res.reshape(ne, 12), jac.reshape(ne, 12, 12)
    e_tot = 0.0
    for e in range(ne):
        ee, r, K, st = element_energy_quadrature(xe[e], ue[e], pe[e], kind[e], params[prow[e]], H0b)
        assert st == OK
        e_tot += ee
        assert np.abs(res[e] - r).max() <= 1e-12 * np.abs(r).max()
        assert np.abs(jac[e] - K).max() <= 1e-12 * np.abs(K).max()
    assert abs(energy - e_tot) <= 1e-12 * abs(e_tot)


def test_bad_cells_are_counted_and_skipped(rng):
    xe, ue, pe, kind, prow, table = _batch(rng, 12)
    ne = len(kind)
    rpos = np.arange(12 * ne, dtype=np.int64).reshape(ne, 12)
    jpos = np.arange(144 * ne, dtype=np.int64).reshape(ne, 12, 12)
    # cell 4 inverted, cell 7 NaN
    ue[4] = 0.0
    ue[4, 4:6] = 2 * ((xe[4, 0] + xe[4, 1]) / 2 - xe[4, 2])
    pe[7, 2] = np.nan
    res, jac = np.zeros(12 * ne), np.zeros(144 * ne)
    energy, n_bad, first_bad = assemble_energy_cells(xe, ue, pe, kind, prow, table, H0, rpos, jpos, res, jac, True)
    assert n_bad == 2 and first_bad == 4 and energy == np.inf
    assert np.all(res[48:60] == 0) and np.all(res[84:96] == 0) and np.all(np.isfinite(res))
    assert np.all(np.isfinite(jac))
    assert energy_cells(xe, ue, pe, kind, prow, table, H0)[1:] == (2, 4)
    F, J2, lam, E, Hf, B, status = cell_fields(xe, ue, pe, kind, prow, table, H0)
    assert status[4] == NONPOSITIVE_J2 and status[7] == NOT_FINITE
    assert np.sum(status != OK) == 2


def test_motion_loop(rng):
    xe, ue = _batch(rng, 10)[:2]
    ne = len(xe)
    rows = rng.integers(0, 20, (ne, 6)).astype(np.int64)
    rows[0, 2] = -1
    jpos = np.where((rows[:, :, None] >= 0) & (rows[:, None, :] >= 0),
                    rows[:, :, None] * 20 + rows[:, None, :], -1).astype(np.int64)
    res, jac = np.zeros(20), np.zeros(400)
    assert assemble_motion_cells(xe, ue, 1.0, rows, jpos, res, jac, True) == 0
    rr, jj = np.zeros(20), np.zeros((20, 20))
    for e in range(ne):
        r, K, st = motion_element(xe[e], ue[e], 1.0)
        for i in range(6):
            if rows[e, i] >= 0:
                rr[rows[e, i]] += r[i]
                for j in range(6):
                    if rows[e, j] >= 0:
                        jj[rows[e, i], rows[e, j]] += K[i, j]
    assert np.allclose(res, rr, atol=1e-12 * np.abs(rr).max(), rtol=0)
    assert np.allclose(jac.reshape(20, 20), jj, atol=1e-12 * np.abs(jj).max(), rtol=0)
    jac2 = np.zeros(400)
    assemble_motion_cells(xe, ue, 1.0, rows, jpos, np.zeros(20), jac2, False)
    assert np.all(jac2 == 0)
    xe[3] = xe[3, ::-1]
    assert assemble_motion_cells(xe, ue, 1.0, rows, jpos, res, jac, True) == 1


def test_cell_fields(rng):
    xe, ue, pe, kind, prow, table = _batch(rng, 9)
    F, J2, lam, E, Hf, B, status = cell_fields(xe, ue, pe, kind, prow, table, H0)
    assert F.shape == (9, 2, 2) and E.shape == (9, 2, 2) and Hf.shape == (9, 2) and B.shape == (9, 2)
    assert np.all(status == OK)
    assert np.allclose(J2, np.linalg.det(F))
    for e in range(9):
        chi0, m0 = table[prow[e], 1], table[prow[e], [P_MR, P_MRZ]]
        if kind[e] == 0:
            a, b = F[e, 0, 0] + F[e, 1, 1], F[e, 1, 0] - F[e, 0, 1]
            Rm0 = np.array([[a, -b], [b, a]]) @ m0 / np.hypot(a, b)
            assert np.allclose(B[e], (1 + chi0) * Hf[e] + Rm0 / J2[e], atol=1e-13)
        else:
            assert np.array_equal(B[e], Hf[e])


@pytest.mark.slow
def test_bench_smoke():
    from maepetsc.bench.kernels_p1 import bench_kernels
    r = bench_kernels(n_elements=3000, repeats=1)
    for k in ("elements_per_second", "residual_only_elements_per_second", "compile_s",
              "n_elements", "quadrature_points"):
        assert k in r
    assert r["quadrature_points"] == 3 and r["elements_per_second"] > 0

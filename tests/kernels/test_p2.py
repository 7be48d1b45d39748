"""P2-displacement / P2-potential kernels: Taylor tests, symmetry, consistency with the
P1 kernels, objectivity, bad states, quadrature, batched loops."""
from math import factorial

import numpy as np
import pytest
from tests.kernels.helpers import (KIND_IDS, KINDS, P_FULL, P_U, PARAMS, F_g_at, jac_map, p2_nodes,
                                   assert_second_order, param_table, random_cell, random_cell_p2, taylor_orders)
from tests.kernels.helpers import point_ref

from kernels.basis import p2_grads
from kernels.constants import (AIR_PAPER, BAD_GEOMETRY, BEAM, NONPOSITIVE_J2, NOT_FINITE, OK,
                               P_GAMMA, P_KAPPA, P_MR, P_MRZ)
from kernels.element import element_energy, motion_element
from kernels.element_p2 import (MOTION_LAMBDA, MOTION_MU, QUAD_DEGREE_P2, element_energy_p2,
                                motion_element_p2)
from kernels.loops_p2 import (assemble_energy_cells_p2, assemble_motion_cells_p2, cell_fields_p2,
                              energy_cells_p2, min_J2_p2)
from kernels.quadrature import composite_triangle_rule, triangle_rule

H0 = np.array([0.3, -0.7])

def _rel(a, b):
    return np.abs(np.asarray(a) - np.asarray(b)).max() / max(np.abs(b).max(), 1e-300)


# ------------------------------------------------------------------ quadrature
def test_degree6_rule_exact_and_sharp():
    pts, w = triangle_rule(6)
    assert pts.shape == (12, 2) and abs(w.sum() - 0.5) < 1e-15
    assert pts.min() > 0 and (1 - pts.sum(axis=1)).min() > 0 and w.min() > 0
    ex = lambda i, j: factorial(i) * factorial(j) / factorial(i + j + 2)
    for i in range(7):
        for j in range(7 - i):
            assert abs(np.sum(w * pts[:, 0] ** i * pts[:, 1] ** j) - ex(i, j)) < 1e-16, (i, j)
    errs = [abs(np.sum(w * pts[:, 0] ** i * pts[:, 1] ** (7 - i)) - ex(i, 7 - i)) for i in range(8)]
    assert max(errs) > 1e-7
    # composite rule: exact to the same degree, area preserved
    P, W = composite_triangle_rule(6, 3)
    assert len(W) == 9 * 12 and abs(W.sum() - 0.5) < 1e-15
    assert abs(np.sum(W * P[:, 0] ** 3 * P[:, 1] ** 3) - ex(3, 3)) < 1e-16


def test_default_degree_and_points():
    assert QUAD_DEGREE_P2 == 4 and triangle_rule(QUAD_DEGREE_P2)[0].shape == (6, 2)


def test_quadrature_degree_effect():
    """Beam energy of a strongly curved P2 state (pure bending, radius 3 and 1 in units
    of 2a): degree-4 error against a composite reference, falling like h^6; the degree-6
    rule is far closer. Measured: rho=3: 1.4e-7 (h=0.25), 2.2e-9 (h=0.125); rho=1:
    9.5e-6, 1.7e-7; P2 discretisation changes of the same energy are ~300x larger."""
    from maepetsc.bench.kernels_p2 import quadrature_sensitivity
    rows = quadrature_sensitivity(h_values=(0.25, 0.125), radii=(3.0, 1.0), n_sub=3)
    by = {(r["rho"], r["h"]): r for r in rows}
    for rho, bound in ((3.0, 5e-7), (1.0, 3e-5)):
        a, b = by[rho, 0.25], by[rho, 0.125]
        assert a["rel_err_deg4"] < bound
        assert a["rel_err_deg6"] < 1e-2 * a["rel_err_deg4"]
        order = np.log2(a["rel_err_deg4"] / b["rel_err_deg4"])
        assert 5.0 < order < 7.0, order
    # the P2 discretisation error of the same energy is far larger than the quadrature error
    for rho in (3.0, 1.0):
        d = abs(by[rho, 0.25]["energy_ref"] - by[rho, 0.125]["energy_ref"]) / abs(by[rho, 0.125]["energy_ref"])
        assert d > 10 * by[rho, 0.25]["rel_err_deg4"]


# ------------------------------------------------------------------ consistency with P1
@pytest.mark.parametrize("kind", KINDS, ids=KIND_IDS)
def test_linear_p2_equals_p1(rng, kind):
    """A linear P2 displacement (midpoints = averages): energy, Pᵀ r and Pᵀ K P equal
    the tested P1 kernel's, for both rules (F constant: the integrand is quadratic)."""
    for _ in range(3):
        xe, ue, pe = random_cell(rng)
        e1, r1, K1, st1 = element_energy(xe, ue, pe, kind, PARAMS, H0)
        assert st1 == OK
        for degree in (4, 6):
            e2, r2, K2, st2 = element_energy_p2(xe, P_U @ ue, pe, kind, PARAMS, H0, True, degree)
            assert st2 == OK
            assert abs(e2 - e1) <= 1e-12 * max(1.0, abs(e1))
            assert _rel(P_FULL.T @ r2, r1) < 1e-12
            assert _rel(P_FULL.T @ K2 @ P_FULL, K1) < 1e-12


def test_linear_p2_motion_equals_p1(rng):
    for p_exp in (0.0, 1.0):
        xe, ue, _ = random_cell(rng)
        r1, K1, _ = motion_element(xe, ue, p_exp)
        r2, K2, st = motion_element_p2(xe, P_U @ ue, p_exp)
        assert st == OK
        assert _rel(P_U.T @ K2 @ P_U, K1) < 1e-13 and _rel(P_U.T @ r2, r1) < 1e-13


@pytest.mark.parametrize("kind", KINDS, ids=KIND_IDS)
def test_curved_energy_against_numpy_formula(rng, kind):
    """Curved P2 state: kernel energy (degree 6) = Σ w det e_ref(F_q, g_q) + gravity, with
    the model.md formula written out in numpy (independent of the kernels' jets)."""
    pts, w = triangle_rule(6)
    xe, ue, pe = random_cell_p2(rng)
    _, det, _ = jac_map(xe)
    F, g = F_g_at(xe, ue, pe, pts)
    ref = sum(w[q] * det * point_ref(F[q], g[q], H0, PARAMS, kind) for q in range(len(w)))
    if kind == BEAM:
        ref += PARAMS[P_GAMMA] * 0.5 * det / 3 * ue[7::2].sum()
    e = element_energy_p2(xe, ue, pe, kind, PARAMS, H0, degree=6)[0]
    assert abs(e - ref) <= 1e-12 * max(1.0, abs(ref))


# ------------------------------------------------------------------ derivatives
@pytest.mark.parametrize("kind", KINDS, ids=KIND_IDS)
def test_taylor_p2(rng, kind):
    for _ in range(2):
        xe, ue, pe = random_cell_p2(rng)
        x = np.r_[ue, pe]
        d = np.r_[0.1 * rng.standard_normal(12), 0.3 * rng.standard_normal(6)]
        e0, r0, K0, st = element_energy_p2(xe, ue, pe, kind, PARAMS, H0, True)
        assert st == OK
        e1, r1, _, _ = element_energy_p2(xe, ue, pe, kind, PARAMS, H0, False)
        assert e1 == e0 and np.array_equal(r1, r0)        # residual-only path identical

        def ev(y):
            return element_energy_p2(xe, y[:12], y[12:], kind, PARAMS, H0, True)

        assert_second_order(*taylor_orders(lambda x, eps: abs(ev(x + eps * d)[0] - e0 - eps * r0 @ d), x, d))
        assert_second_order(*taylor_orders(
            lambda x, eps: np.linalg.norm(ev(x + eps * d)[1] - r0 - eps * K0 @ d), x, d))


def test_taylor_detects_wrong_jacobian(rng):
    """The Taylor check can fail: a perturbed Jacobian gives order 1."""
    xe, ue, pe = random_cell_p2(rng)
    x = np.r_[ue, pe]
    d = np.r_[0.1 * rng.standard_normal(12), 0.3 * rng.standard_normal(6)]
    e0, r0, K0, _ = element_energy_p2(xe, ue, pe, BEAM, PARAMS, H0)
    K0 = K0.copy()
    K0[3, 14] += 1e-3 * np.abs(K0).max()
    orders, r = taylor_orders(lambda x, eps: np.linalg.norm(
        element_energy_p2(xe, x[:12] + eps * d[:12], x[12:] + eps * d[12:], BEAM, PARAMS, H0)[1]
        - r0 - eps * K0 @ d), x, d)
    assert orders.min() < 1.5


@pytest.mark.parametrize("kind", KINDS, ids=KIND_IDS)
def test_jacobian_symmetric_p2(rng, kind):
    for _ in range(2):
        xe, ue, pe = random_cell_p2(rng)
        K = element_energy_p2(xe, ue, pe, kind, PARAMS, H0)[2]
        assert np.abs(K - K.T).max() <= 1e-14 * np.abs(K).max()


def test_gravity_load_p2(rng):
    """u = 0, ψ = 0, H0 = 0, Mr = 0: only gravity, on the edge u_z dofs by γ|T|/3."""
    p = PARAMS.copy()
    p[P_MR] = p[P_MRZ] = 0.0
    xe, _, _ = random_cell(rng)
    area = 0.5 * jac_map(xe)[1]
    for kind in KINDS:
        e, r, _, st = element_energy_p2(xe, np.zeros(12), np.zeros(6), kind, p, np.zeros(2))
        expect = np.zeros(18)
        if kind == BEAM:
            expect[[7, 9, 11]] = p[P_GAMMA] * area / 3
        assert st == OK and abs(e) < 1e-15 and np.abs(r - expect).max() < 1e-15


def test_objectivity_p2(rng):
    """Rigid rotation of a curved P2 state (x -> Q x at every node): the elastic energy
    is unchanged; with H0 = 0 and no gravity the whole beam energy too (H and R m0 rotate
    with the body)."""
    p = PARAMS.copy()
    p[P_GAMMA] = 0.0
    for _ in range(3):
        xe, ue, pe = random_cell_p2(rng)
        X = p2_nodes(xe)
        th = rng.uniform(-np.pi, np.pi)
        Q = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
        uq = ((X + ue.reshape(6, 2)) @ Q.T - X).ravel()
        for kind, psi in ((AIR_PAPER, np.zeros(6)), (BEAM, pe)):
            e0 = element_energy_p2(xe, ue, psi, kind, p, np.zeros(2))[0]
            e1 = element_energy_p2(xe, uq, psi, kind, p, np.zeros(2))[0]
            assert abs(e1 - e0) <= 1e-12 * abs(e0)
        # ... and a real check: the (non-objective) applied field does see the rotation
        e0 = element_energy_p2(xe, ue, pe, BEAM, p, H0)[0]
        e1 = element_energy_p2(xe, uq, pe, BEAM, p, H0)[0]
        assert abs(e1 - e0) > 1e-6 * abs(e0)


# ------------------------------------------------------------------ bad states
def test_bad_states_p2(rng):
    xe, ue, pe = random_cell_p2(rng)
    # fold the cell near edge (1, 2) through its midpoint only: vertices untouched
    m = 0.5 * (xe[1] + xe[2])
    u_bad = ue.copy()
    u_bad[8:10] = 2.0 * (xe.mean(axis=0) - m) * 1.5
    mj = min_J2_p2(xe[None], u_bad[None])[0]
    assert mj <= 0.0
    for kind in KINDS:
        assert element_energy_p2(xe, u_bad, pe, kind, PARAMS, H0)[3] == NONPOSITIVE_J2
        u_nan = ue.copy()
        u_nan[10] = np.nan
        assert element_energy_p2(xe, u_nan, pe, kind, PARAMS, H0)[3] == NOT_FINITE
        p_inf = pe.copy()
        p_inf[4] = np.inf
        assert element_energy_p2(xe, ue, p_inf, kind, PARAMS, H0)[3] == NOT_FINITE
        assert element_energy_p2(xe[::-1], ue, pe, kind, PARAMS, H0)[3] == BAD_GEOMETRY
        bad_p = PARAMS.copy()
        bad_p[P_KAPPA] = np.nan      # λ solve refuses a non-finite κ (elastic kinds)
        st = element_energy_p2(xe, ue, pe, kind, bad_p, H0)[3]
        assert st == (OK if kind == 1 else NOT_FINITE)
        assert element_energy_p2(xe, ue, pe, kind, PARAMS, np.array([np.nan, 0.0]))[3] == NOT_FINITE
    # P1 equivalence of the flags: an inverted linear state is flagged like P1
    x1, u1, p1 = random_cell(rng)
    u1b = np.zeros(6)
    u1b[4:6] = 2 * ((x1[0] + x1[1]) / 2 - x1[2])
    assert element_energy(x1, u1b, p1, BEAM, PARAMS, H0)[3] == NONPOSITIVE_J2
    assert element_energy_p2(x1, P_U @ u1b, p1, BEAM, PARAMS, H0)[3] == NONPOSITIVE_J2


def test_min_J2_p2(rng):
    cells = [random_cell_p2(rng) for _ in range(5)]
    xe = np.array([c[0] for c in cells])
    ue = np.array([c[1] for c in cells])
    for degree in (4, 6):
        pts = triangle_rule(degree)[0]
        ref = [np.linalg.det(F_g_at(x, u, np.zeros(6), pts)[0]).min() for x, u in zip(xe, ue)]
        assert np.allclose(min_J2_p2(xe, ue, degree), ref, rtol=1e-13, atol=0)
    assert np.allclose(min_J2_p2(xe, ue), min_J2_p2(xe, ue, 4))
    xb = xe.copy()
    xb[1] = xb[1, ::-1]
    assert np.isnan(min_J2_p2(xb, ue)[1])


# ------------------------------------------------------------------ mesh motion
@pytest.mark.parametrize("p_exp", [0.0, 1.0, 2.0])
def test_motion_element_p2(rng, p_exp):
    xe, ue, _ = random_cell_p2(rng)
    X = p2_nodes(xe)
    r, K, st = motion_element_p2(xe, ue, p_exp)
    assert st == OK
    assert np.allclose(r, K @ ue, rtol=0, atol=1e-13 * np.abs(r).max())
    assert np.abs(K - K.T).max() < 1e-13 * np.abs(K).max()
    ev = np.linalg.eigvalsh(K)
    assert np.sum(np.abs(ev) < 1e-10 * ev.max()) == 3 and ev.min() > -1e-10 * ev.max()
    for mode in (np.tile([1.0, 0.0], 6), np.tile([0.0, 1.0], 6), np.column_stack([-X[:, 1], X[:, 0]]).ravel()):
        assert np.abs(K @ mode).max() < 1e-12 * np.abs(K).max()
    area = 0.5 * jac_map(xe)[1]
    K0 = motion_element_p2(xe, ue, 0.0)[1]
    assert np.abs(K - K0 * area ** (-p_exp)).max() <= 1e-13 * np.abs(K).max()
    # energy of a quadratic field against a fine quadrature of the small-strain density
    u_fn = lambda P: np.stack([0.02 * P[:, 0] ** 2 - 0.01 * P[:, 1], 0.03 * P[:, 0] * P[:, 1]], 1)
    uq = u_fn(X).ravel()
    pts, w = triangle_rule(4)
    Jm, det, Ginv = jac_map(xe)
    dN = np.einsum("ki,qka->qai", Ginv, p2_grads(pts))
    gu = np.einsum("ai,qaj->qij", uq.reshape(6, 2), dN)
    eps = 0.5 * (gu + gu.transpose(0, 2, 1))
    dens = 0.5 * MOTION_LAMBDA * np.trace(eps, axis1=1, axis2=2) ** 2 + MOTION_MU * np.sum(eps * eps, (1, 2))
    assert np.isclose(0.5 * uq @ K0 @ uq, det * np.sum(w * dens), rtol=1e-12)
    d = rng.standard_normal(12)
    E = lambda u: 0.5 * u @ motion_element_p2(xe, u, p_exp)[0]
    assert_second_order(*taylor_orders(lambda x, e: abs(E(x + e * d) - E(x) - e * r @ d), ue, d, eps0=1e-2),
                        floor=1e-20)
    assert motion_element_p2(xe[::-1], ue)[2] == BAD_GEOMETRY
    un = ue.copy()
    un[3] = np.nan
    assert motion_element_p2(xe, un)[2] == NOT_FINITE


# ------------------------------------------------------------------ batched loops
def _batch(rng, ne=12):
    cells = [random_cell_p2(rng) for _ in range(ne)]
    xe = np.array([c[0] for c in cells])
    ue = np.array([c[1] for c in cells])
    pe = np.array([c[2] for c in cells])
    kind = (np.arange(ne) % 3).astype(np.int32)
    prow, table = param_table(rng, ne)
    return xe, ue, pe, kind, prow, table


def _positions(rng, ne, nrow, n=60, drop=0.1):
    rows = rng.integers(0, n, (ne, nrow))
    rows[rng.random((ne, nrow)) < drop] = -1
    jpos = np.where((rows[:, :, None] >= 0) & (rows[:, None, :] >= 0),
                    rows[:, :, None] * n + rows[:, None, :], -1).astype(np.int64)
    return rows.astype(np.int64), jpos, n


def test_energy_loop_equals_elements(rng):
    """Per-cell rows of the parameter table (material, remanence vector) reach each cell."""
    xe, ue, pe, kind, prow, table = _batch(rng)
    assert len(set(prow[kind == 0])) == 3
    ne = len(kind)
    rpos, jpos, n = _positions(rng, ne, 18)
    for degree in (4, 6):
        res = np.zeros(n)
        jac = np.zeros(n * n)
        args = (xe, ue, pe, kind, prow, table, H0, rpos, jpos, res, jac, True)
        e, n_bad, first = assemble_energy_cells_p2(*args) if degree == 4 else assemble_energy_cells_p2(*args, 6)
        assert n_bad == 0 and first == -1
        res_ref = np.zeros(n)
        jac_ref = np.zeros((n, n))
        e_ref = 0.0
        for c in range(ne):
            ee, r, K, st = element_energy_p2(xe[c], ue[c], pe[c], kind[c], table[prow[c]], H0, True, degree)
            e_ref += ee
            keep = rpos[c] >= 0
            np.add.at(res_ref, rpos[c][keep], r[keep])
            np.add.at(jac_ref, (rpos[c][keep][:, None], rpos[c][keep][None, :]), K[np.ix_(keep, keep)])
        assert abs(e - e_ref) <= 1e-13 * abs(e_ref)
        assert np.allclose(res, res_ref, rtol=1e-13, atol=1e-15)
        assert np.allclose(jac.reshape(n, n), jac_ref, rtol=1e-13, atol=1e-15)
        assert energy_cells_p2(xe, ue, pe, kind, prow, table, H0, degree)[0] == pytest.approx(e_ref, rel=1e-13)
    # residual only: the Jacobian is not touched; residual identical
    res2 = np.zeros(n)
    jac2 = np.zeros(n * n)
    assemble_energy_cells_p2(xe, ue, pe, kind, prow, table, H0, rpos, jpos, res2, jac2, False)
    res1 = np.zeros(n)
    assemble_energy_cells_p2(xe, ue, pe, kind, prow, table, H0, rpos, jpos, res1, np.zeros(n * n), True)
    assert np.all(jac2 == 0) and np.array_equal(res1, res2)
    # all -1: nothing is written
    res3 = np.zeros(n)
    jac3 = np.zeros(n * n)
    assemble_energy_cells_p2(xe, ue, pe, kind, prow, table, H0, np.full_like(rpos, -1), np.full_like(jpos, -1),
                             res3, jac3, True)
    assert np.all(res3 == 0) and np.all(jac3 == 0)


def test_energy_loop_bad_cells(rng):
    xe, ue, pe, kind, prow, table = _batch(rng, 6)
    rpos, jpos, n = _positions(rng, 6, 18, drop=0.0)
    ub = ue.copy()
    ub[2, 8:10] = 3.0 * (xe[2].mean(axis=0) - 0.5 * (xe[2, 1] + xe[2, 2]))
    ub[4, 0] = np.nan
    res = np.zeros(n)
    jac = np.zeros(n * n)
    e, n_bad, first = assemble_energy_cells_p2(xe, ub, pe, kind, prow, table, H0, rpos, jpos, res, jac, True)
    assert e == np.inf and n_bad == 2 and first == 2
    good = np.array([0, 1, 3, 5])
    res_g = np.zeros(n)
    jac_g = np.zeros(n * n)
    assemble_energy_cells_p2(xe[good], ub[good], pe[good], kind[good], prow[good], table, H0, rpos[good], jpos[good],
                             res_g, jac_g, True)
    assert np.array_equal(res, res_g) and np.array_equal(jac, jac_g)
    assert energy_cells_p2(xe, ub, pe, kind, prow, table, H0)[1:] == (2, 2)


def test_motion_loop_p2(rng):
    xe, ue = _batch(rng, 8)[:2]
    rows, jpos, n = _positions(rng, 8, 12)
    res = np.zeros(n)
    jac = np.zeros(n * n)
    assert assemble_motion_cells_p2(xe, ue, 1.0, rows, jpos, res, jac, True) == 0
    res_ref = np.zeros(n)
    jac_ref = np.zeros((n, n))
    for c in range(8):
        r, K, _ = motion_element_p2(xe[c], ue[c], 1.0)
        keep = rows[c] >= 0
        np.add.at(res_ref, rows[c][keep], r[keep])
        np.add.at(jac_ref, (rows[c][keep][:, None], rows[c][keep][None, :]), K[np.ix_(keep, keep)])
    assert np.allclose(res, res_ref, rtol=1e-13, atol=1e-15)
    assert np.allclose(jac.reshape(n, n), jac_ref, rtol=1e-13, atol=1e-15)
    res2 = np.zeros(n)
    jac2 = np.zeros(n * n)
    assemble_motion_cells_p2(xe, ue, 1.0, rows, jpos, res2, jac2, False)
    assert np.array_equal(res2, res) and np.all(jac2 == 0)
    xe[3] = xe[3, ::-1]
    assert assemble_motion_cells_p2(xe, ue, 1.0, rows, jpos, res, jac, True) == 1


def test_cell_fields_p2(rng):
    xe, ue, pe, kind, prow, table = _batch(rng, 6)
    F, J2, lam, E, Hf, B, status = cell_fields_p2(xe, ue, pe, kind, prow, table, H0)
    assert F.shape == (6, 2, 2) and E.shape == (6, 2, 2) and Hf.shape == (6, 2) and B.shape == (6, 2)
    assert lam.shape == (6,) and J2.shape == (6,) and status.dtype == np.int32 and np.all(status == OK)
    c = np.array([[1 / 3, 1 / 3]])
    for e in range(6):
        chi0, m0 = table[prow[e], 1], table[prow[e], [P_MR, P_MRZ]]
        Fr, g = F_g_at(xe[e], ue[e], pe[e], c)
        assert np.allclose(F[e], Fr[0], atol=1e-13) and abs(J2[e] - np.linalg.det(Fr[0])) < 1e-13
        assert np.allclose(E[e], 0.5 * (Fr[0].T @ Fr[0] - np.eye(2)), atol=1e-13)
        Hr = H0 - np.linalg.inv(Fr[0]).T @ g[0]
        assert np.allclose(Hf[e], Hr, atol=1e-12)
        if kind[e] == BEAM:
            a, b = F[e, 0, 0] + F[e, 1, 1], F[e, 1, 0] - F[e, 0, 1]
            Rm0 = np.array([[a, -b], [b, a]]) @ m0 / np.hypot(a, b)
            assert np.allclose(B[e], (1 + chi0) * Hr + Rm0 / J2[e], atol=1e-12)
        else:
            assert np.array_equal(B[e], Hf[e])
    # linear P2 state: the same as the P1 fields
    from kernels.loops import cell_fields
    x1 = np.array([random_cell(rng)[0] for _ in range(3)])
    u1 = np.array([random_cell(rng)[1] * 0.5 for _ in range(3)])
    p1 = rng.standard_normal((3, 6))
    k1 = np.zeros(3, dtype=np.int32)
    a = cell_fields(x1, u1, p1, k1, k1, PARAMS[None], H0)
    b = cell_fields_p2(x1, u1 @ P_U.T, p1, k1, k1, PARAMS[None], H0)
    for u, v in zip(a, b):
        assert np.allclose(u, v, rtol=1e-12, atol=1e-14)


@pytest.mark.slow
def test_bench_p2_smoke():
    from maepetsc.bench.kernels_p2 import bench_kernels_p2
    r = bench_kernels_p2(n_elements=2000, repeats=1)
    for k in ("elements_per_second", "residual_only_elements_per_second", "compile_s",
              "n_elements", "quadrature_points"):
        assert k in r
    assert r["quadrature_points"] == 6 and r["elements_per_second"] > 0

"""Element kernels: exactness against quadrature, Taylor tests, symmetry, motion element."""
import numpy as np
import pytest
from tests.kernels.helpers import KIND_IDS, KINDS, PARAMS, assert_second_order, random_cell, taylor_orders

from kernels.basis import p1_grads, p2_grads
from kernels.constants import (BAD_GEOMETRY, BEAM, NONPOSITIVE_J2, NOT_FINITE, OK, P_GAMMA,
                               P_MR, P_MRZ)
from kernels.constitutive import point_energy
from kernels.element import (MOTION_LAMBDA, MOTION_MU, element_energy, element_energy_quadrature,
                             motion_element)
from kernels.quadrature import triangle_rule
from tests.kernels.helpers import point_ref

H0 = np.array([0.3, -0.7])


def _rel(a, b):
    return np.abs(np.asarray(a) - np.asarray(b)).max() / max(np.abs(b).max(), 1e-300)


@pytest.mark.parametrize("kind", KINDS, ids=KIND_IDS)
def test_moment_kernel_equals_quadrature(rng, kind):
    """The production kernel (exact moments) = the point kernel at the degree-2 and the
    degree-4 quadrature points (both exact here) to round-off."""
    for _ in range(4):
        xe, ue, pe = random_cell(rng)
        e, r, K, st = element_energy(xe, ue, pe, kind, PARAMS, H0)
        assert st == OK
        for degree in (2, 4):
            e2, r2, K2, st2 = element_energy_quadrature(xe, ue, pe, kind, PARAMS, H0, degree)
            assert st2 == OK
            assert abs(e - e2) <= 1e-12 * abs(e)
            assert _rel(r, r2) < 1e-12 and _rel(K, K2) < 1e-12


@pytest.mark.parametrize("kind", KINDS, ids=KIND_IDS)
def test_element_energy_independent_quadrature(rng, kind):
    """Energy against the numpy formula of model.md at degree-4 points (+ gravity)."""
    pts, w = triangle_rule(4)
    for _ in range(3):
        xe, ue, pe = random_cell(rng)
        Jm = np.column_stack([xe[1] - xe[0], xe[2] - xe[0]])
        det = np.linalg.det(Jm)
        Ginv = np.linalg.inv(Jm)
        dN1 = Ginv.T @ p1_grads(pts)[0]                  # (2, 3)
        F = np.eye(2) + ue.reshape(3, 2).T @ dN1.T
        ref = 0.0
        for q in range(len(w)):
            g = Ginv.T @ p2_grads(pts)[q] @ pe
            ref += w[q] * det * point_ref(F, g, H0, PARAMS, kind)
        if kind == BEAM:
            ref += PARAMS[P_GAMMA] * 0.5 * det * ue[1::2].mean()
        e = element_energy(xe, ue, pe, kind, PARAMS, H0)[0]
        assert abs(e - ref) <= 1e-12 * max(1.0, abs(ref))


@pytest.mark.parametrize("kind", KINDS, ids=KIND_IDS)
@pytest.mark.parametrize("want_jac", [True, False])
def test_element_taylor(rng, kind, want_jac):
    for _ in range(3):
        xe, ue, pe = random_cell(rng)
        x = np.r_[ue, pe]
        d = np.r_[0.3 * rng.standard_normal(6) * 0.3, rng.standard_normal(6) * 0.3]
        e0, r0, K0, st = element_energy(xe, ue, pe, kind, PARAMS, H0, True)
        assert st == OK
        e1, r1, _, _ = element_energy(xe, ue, pe, kind, PARAMS, H0, want_jac)
        assert e1 == e0 and np.array_equal(r1, r0)       # residual-only path identical

        def ev(y):
            return element_energy(xe, y[:6], y[6:], kind, PARAMS, H0, want_jac)

        assert_second_order(*taylor_orders(lambda x, eps: abs(ev(x + eps * d)[0] - e0 - eps * r0 @ d), x, d))
        assert_second_order(*taylor_orders(
            lambda x, eps: np.linalg.norm(ev(x + eps * d)[1] - r0 - eps * K0 @ d), x, d))


@pytest.mark.parametrize("kind", KINDS, ids=KIND_IDS)
def test_element_jacobian_symmetric(rng, kind):
    for _ in range(3):
        xe, ue, pe = random_cell(rng)
        K = element_energy(xe, ue, pe, kind, PARAMS, H0)[2]
        assert np.abs(K - K.T).max() <= 1e-14 * np.abs(K).max()


@pytest.mark.parametrize("kind", KINDS, ids=KIND_IDS)
def test_element_residual_vanishes_at_rest(rng, kind):
    """u = 0, ψ = 0, H0 = 0, Mr = 0, gamma = 0: zero energy and residual. With gravity
    only the u_z rows are loaded, by gamma |T| / 3 each."""
    p = PARAMS.copy()
    p[P_MR] = p[P_MRZ] = 0.0
    p[P_GAMMA] = 0.0
    xe, _, _ = random_cell(rng)
    e, r, K, st = element_energy(xe, np.zeros(6), np.zeros(6), kind, p, np.zeros(2))
    assert st == OK and abs(e) < 1e-15 and np.abs(r).max() < 1e-14
    p[P_GAMMA] = 0.05
    e, r, K, st = element_energy(xe, np.zeros(6), np.zeros(6), kind, p, np.zeros(2))
    area = 0.5 * np.linalg.det(np.column_stack([xe[1] - xe[0], xe[2] - xe[0]]))
    expect = np.zeros(12)
    if kind == BEAM:
        expect[[1, 3, 5]] = 0.05 * area / 3
    assert np.abs(r - expect).max() < 1e-14


def test_element_bad_states(rng):
    xe, ue, pe = random_cell(rng)
    # invert the cell: reflect vertex 2 through the midpoint of edge (0, 1)
    u_bad = np.zeros(6)
    u_bad[4:6] = 2 * ((xe[0] + xe[1]) / 2 - xe[2])
    for kind in KINDS:
        assert element_energy(xe, u_bad, pe, kind, PARAMS, H0)[3] == NONPOSITIVE_J2
        u_nan = ue.copy()
        u_nan[2] = np.nan
        assert element_energy(xe, u_nan, pe, kind, PARAMS, H0)[3] == NOT_FINITE
        p_nan = pe.copy()
        p_nan[5] = np.inf
        assert element_energy(xe, ue, p_nan, kind, PARAMS, H0)[3] == NOT_FINITE
        assert element_energy(xe[::-1], ue, pe, kind, PARAMS, H0)[3] == BAD_GEOMETRY


# ------------------------------------------------------------------ mesh motion
@pytest.mark.parametrize("p_exp", [0.0, 1.0, 2.0])
def test_motion_element(rng, p_exp):
    xe, ue, _ = random_cell(rng)
    r, K, st = motion_element(xe, ue, p_exp)
    assert st == OK
    assert np.allclose(r, K @ ue, rtol=0, atol=1e-13 * np.abs(r).max())
    assert np.abs(K - K.T).max() < 1e-13 * np.abs(K).max()
    ev = np.linalg.eigvalsh(K)
    assert np.sum(np.abs(ev) < 1e-10 * ev.max()) == 3 and ev.min() > -1e-10 * ev.max()
    # rigid modes: translations and the infinitesimal rotation
    for mode in (np.tile([1.0, 0.0], 3), np.tile([0.0, 1.0], 3),
                 np.column_stack([-xe[:, 1], xe[:, 0]]).ravel()):
        assert np.abs(K @ mode).max() < 1e-12 * np.abs(K).max()
    # stiffening: K(p) = |T|^-p K(0); K(0) = |T| times the constant-strain stiffness
    area = 0.5 * np.linalg.det(np.column_stack([xe[1] - xe[0], xe[2] - xe[0]]))
    K0 = motion_element(xe, ue, 0.0)[1]
    assert np.allclose(K, K0 * area ** (-p_exp), rtol=1e-13, atol=0)
    # energy of a uniform strain: |T| (λ tr(ε)² / 2 + μ ε:ε) for p = 0
    eps = np.array([[0.01, 0.003], [0.003, -0.02]])
    u_lin = (xe @ eps.T).ravel()
    energy = 0.5 * u_lin @ K0 @ u_lin
    assert np.isclose(energy, area * (0.5 * MOTION_LAMBDA * np.trace(eps) ** 2
                                      + MOTION_MU * np.sum(eps * eps)), rtol=1e-12)
    # Taylor test of E = ½ uᵀ K u with R = K u
    d = rng.standard_normal(6)
    E = lambda u: 0.5 * u @ motion_element(xe, u, p_exp)[0]
    assert_second_order(*taylor_orders(lambda x, e: abs(E(x + e * d) - E(x) - e * r @ d), ue, d, eps0=1e-2),
                        floor=1e-20)


def test_motion_bad_geometry(rng):
    xe, ue, _ = random_cell(rng)
    assert motion_element(xe[::-1], ue)[2] == BAD_GEOMETRY
    u = ue.copy()
    u[0] = np.nan
    assert motion_element(xe, u)[2] == NOT_FINITE


def test_point_energy_gradient_is_piola_B(rng):
    """∂e/∂g = J2 F^-1 B with B = H + χ0 H + R m0 / J2 (stationarity in ψ, model.md)."""
    from kernels.element import fields_cell
    xe, ue, pe = random_cell(rng)
    Fo, Eo, Ho, Bo = np.zeros((2, 2)), np.zeros((2, 2)), np.zeros(2), np.zeros(2)
    lam, J2, st = fields_cell(xe, ue, pe, BEAM, PARAMS, H0, Fo, Eo, Ho, Bo)
    assert st == OK
    Jm = np.column_stack([xe[1] - xe[0], xe[2] - xe[0]])
    g = np.linalg.inv(Jm).T @ p2_grads(np.array([[1 / 3, 1 / 3]]))[0] @ pe
    assert np.allclose(Ho, H0 - np.linalg.inv(Fo).T @ g, atol=1e-13)
    assert np.allclose(Eo, 0.5 * (Fo.T @ Fo - np.eye(2)), atol=1e-14)
    grad = point_energy(Fo, g, H0, PARAMS, BEAM)[1]
    assert np.allclose(grad[4:], J2 * np.linalg.inv(Fo) @ Bo, atol=1e-12)
    assert abs(J2 - np.linalg.det(Fo)) < 1e-14


def test_air_cell_ignores_stale_elastic_scratch(rng):
    """An extension-air cell (no elastic energy) gives the same residual and Jacobian whatever its
    scratch arrays held before: the batched loops reuse one scratch for all cells (NaN control)."""
    from kernels.constants import AIR_EXT
    from kernels.element import checked_row, energy_cell, make_scratch

    xe, ue, pe = random_cell(rng)
    H0 = np.array([0.1, 0.3])
    out = []
    for fill in (0.0, np.nan):
        scratch = make_scratch()
        for a in scratch:
            a.fill(fill)
        re, Ke = np.zeros(12), np.zeros((12, 12))
        e, st = energy_cell(xe, ue, pe, AIR_EXT, checked_row(PARAMS), H0, True, re, Ke, scratch)
        assert st == OK
        out.append((e, re.copy(), Ke.copy()))
    assert np.isfinite(out[1][1]).all() and np.isfinite(out[1][2]).all()
    assert out[0][0] == out[1][0] and np.array_equal(out[0][1], out[1][1]) and np.array_equal(out[0][2], out[1][2])

"""3D point kernels: polar rotation and its derivatives, Taylor tests, objectivity, rest state,
agreement with the 2D plane-stress law."""
import numpy as np
import pytest
from tests.kernels.helpers import KIND_IDS, KINDS, PARAMS, assert_second_order, taylor_orders
from tests.kernels.helpers3d import F_KINDS, point3_ref, polar_ref, random_F3, random_rotation, rotation

from kernels.constants import (AIR_EXT, BEAM, NONPOSITIVE_J2, NOT_FINITE, OK, P_KAPPA, P_MR,
                               P_MRZ, param_row)
from kernels.constitutive import elastic_energy, magnetic_energy
from kernels.constitutive3d import point_energy3d, polar_rotation3d, rotation_derivatives

KAPPA = PARAMS[P_KAPPA]


@pytest.mark.parametrize("fk", F_KINDS)
def test_polar_rotation_matches_svd(rng, fk):
    for _ in range(5):
        F = random_F3(rng, 0.5, fk)
        R, it = polar_rotation3d(F)
        assert 0 < it <= 12
        assert np.abs(R - polar_ref(F)).max() < 1e-14
        U = R.T @ F
        assert np.abs(U - U.T).max() < 1e-13 and np.linalg.eigvalsh(0.5 * (U + U.T)).min() > 0


def test_polar_rotation_strongly_stretched(rng):
    F = random_rotation(rng) @ np.diag([30.0, 1.0, 1.0 / 30.0 / 0.7]) @ random_rotation(rng)
    R, it = polar_rotation3d(F)
    assert it > 0 and np.abs(R - polar_ref(F)).max() < 1e-13


@pytest.mark.parametrize("fk", F_KINDS)
def test_rotation_derivatives_taylor(rng, fk):
    """First and second derivatives of R(F) m0: Taylor remainders of R m0 and of dR m0."""
    for _ in range(3):
        F = random_F3(rng, 0.4, fk)
        m0 = rng.standard_normal(3)
        R, U, dr, d2r, st = rotation_derivatives(F, m0)
        assert st == OK
        d = rng.standard_normal(9)
        r0 = R @ m0
        g0 = dr.T @ d                          # dR[d] m0
        h0 = np.einsum("abi,b->ai", d2r, d)    # d/dF (dR m0) [d]

        def rem1(F, eps):
            return np.linalg.norm(polar_ref(F + eps * d.reshape(3, 3)) @ m0 - r0 - eps * g0)

        def rem2(F, eps):
            return np.linalg.norm(rotation_derivatives(F + eps * d.reshape(3, 3), m0)[2] - dr - eps * h0)

        assert_second_order(*taylor_orders(rem1, F, d))
        assert_second_order(*taylor_orders(rem2, F, d))
        assert np.abs(d2r - d2r.transpose(1, 0, 2)).max() == 0.0


def test_rotation_derivative_at_identity_is_the_skew_part():
    """At F = I, dR[dF] = skew(dF) (A = 2 I): the closed form, independent of the code."""
    rng = np.random.default_rng(3)
    m0 = rng.standard_normal(3)
    _, _, dr, _, st = rotation_derivatives(np.eye(3), m0)
    for a in range(9):
        E = np.zeros(9)
        E[a] = 1.0
        E = E.reshape(3, 3)
        assert np.allclose(dr[a], 0.5 * (E - E.T) @ m0, atol=1e-15)


@pytest.mark.parametrize("kind", KINDS, ids=KIND_IDS)
@pytest.mark.parametrize("fk", F_KINDS)
def test_point_energy3d_taylor(rng, kind, fk):
    for _ in range(2):
        F = random_F3(rng, 0.3, fk)
        g, H0 = rng.standard_normal(3), rng.standard_normal(3)
        x = np.r_[F.ravel(), g]
        d = rng.standard_normal(12)

        def ev(y):
            e, gr, he, st = point_energy3d(y[:9], y[9:], H0, PARAMS, kind)
            assert st == OK
            return e, gr, he

        e0, g0, h0 = ev(x)
        assert_second_order(*taylor_orders(lambda x, eps: abs(ev(x + eps * d)[0] - e0 - eps * g0 @ d), x, d))
        assert_second_order(*taylor_orders(lambda x, eps: np.linalg.norm(ev(x + eps * d)[1] - g0 - eps * h0 @ d),
                                           x, d))
        assert np.array_equal(h0, h0.T)


def test_taylor_detects_a_wrong_hessian(rng):
    F = random_F3(rng)
    x = np.r_[F.ravel(), rng.standard_normal(3)]
    H0, d = rng.standard_normal(3), rng.standard_normal(12)
    _, g0, h0, _ = point_energy3d(x[:9], x[9:], H0, PARAMS, BEAM)
    h_bad = h0.copy()
    h_bad[0, 4] *= 1.001
    h_bad[4, 0] *= 1.001
    orders, _ = taylor_orders(lambda x, eps: np.linalg.norm(
        point_energy3d(x[:9] + eps * d[:9], x[9:] + eps * d[9:], H0, PARAMS, BEAM)[1] - g0 - eps * h_bad @ d), x, d)
    assert np.min(orders) < 1.5


@pytest.mark.parametrize("kind", KINDS, ids=KIND_IDS)
def test_point_energy3d_value_matches_formula(rng, kind):
    for fk in F_KINDS:
        F = random_F3(rng, 0.4, fk)
        g, H0 = rng.standard_normal(3), rng.standard_normal(3)
        e = point_energy3d(F, g, H0, PARAMS, kind)[0]
        assert abs(e - point3_ref(F, g, H0, PARAMS, kind)) <= 2e-13 * max(1.0, abs(e))


@pytest.mark.parametrize("kind", KINDS, ids=KIND_IDS)
def test_objectivity(rng, kind):
    """e(QF, g; Q H0) = e(F, g; H0): rotating the deformed body together with the applied
    (spatial) field changes nothing; m0 is referential and stays. Gradient: ∂e/∂F -> Q ∂e/∂F."""
    for fk in F_KINDS:
        F = random_F3(rng, 0.4, fk)
        g, H0 = rng.standard_normal(3), rng.standard_normal(3)
        Q = random_rotation(rng)
        e1, g1, _, _ = point_energy3d(F, g, H0, PARAMS, kind)
        e2, g2, _, _ = point_energy3d(Q @ F, g, Q @ H0, PARAMS, kind)
        assert abs(e1 - e2) <= 1e-12 * max(1.0, abs(e1))
        assert np.allclose(Q @ g1[:9].reshape(3, 3), g2[:9].reshape(3, 3), rtol=0, atol=1e-11 * np.abs(g1).max())
        assert np.allclose(g1[9:], g2[9:], rtol=0, atol=1e-11 * np.abs(g1).max())
        # negative control: rotating F alone changes the magnetic energy
        if kind == BEAM:
            e3 = point_energy3d(Q @ F, g, H0, PARAMS, kind)[0]
            assert abs(e3 - e1) > 1e-3 * abs(e1)


def test_material_isotropy_about_y(rng):
    """e(F Qᵀ, Q g; H0, Q m0) = e(F, g; H0, m0) for a rotation Q of the reference frame
    (about y, so that m0 stays in the xz-plane of the parameter row)."""
    for fk in F_KINDS:
        F = random_F3(rng, 0.4, fk)
        g, H0 = rng.standard_normal(3), rng.standard_normal(3)
        Q = rotation([0, 1, 0], rng.uniform(-np.pi, np.pi))
        m0 = np.array([PARAMS[P_MR], 0.0, PARAMS[P_MRZ]])
        m1 = Q @ m0
        p1 = PARAMS.copy()
        p1[P_MR], p1[P_MRZ] = m1[0], m1[2]
        e1 = point_energy3d(F, g, H0, PARAMS, BEAM)[0]
        e2 = point_energy3d(F @ Q.T, Q @ g, H0, p1, BEAM)[0]
        assert abs(e1 - e2) <= 1e-12 * max(1.0, abs(e1))


@pytest.mark.parametrize("kind", KINDS, ids=KIND_IDS)
def test_rest_state(kind):
    """F = I, g = 0, H0 = 0, no remanence: zero energy and zero gradient; the elastic tangent
    is the small-strain law 2 G sym + (K - 2G/3) tr, zero on rotations."""
    p = param_row(150.0, 1.6, 0.0, 0.05, 1e-2, Mr_z=0.0, G_ratio=1.3)
    e, gr, he, st = point_energy3d(np.eye(3), np.zeros(3), np.zeros(3), p, kind)
    assert st == OK and abs(e) < 1e-14 and np.abs(gr).max() < 1e-13
    sW = {0: 1.3, 1: 0.0, 2: 1e-2}[kind]
    rng = np.random.default_rng(5)
    B = rng.standard_normal((3, 3))
    eps, om = 0.5 * (B + B.T), 0.5 * (B - B.T)
    C = (2.0 * eps + (150.0 - 2.0 / 3.0) * np.trace(eps) * np.eye(3)) * sW
    assert np.allclose((he[:9, :9] @ eps.ravel()).reshape(3, 3), C, atol=1e-12 * 150)
    assert np.abs(he[:9, :9] @ om.ravel()).max() < 1e-12


def test_elastic_matches_plane_stress_2d(rng):
    """The 3D law at F = F2 ⊕ λ(F2) (y the out-of-plane direction, λ the 2D plane-stress
    stretch) is the 2D condensed energy, with the same in-plane stress and P_yy = 0."""
    p = param_row(150.0, 0.0, 0.0, 0.0, 1.0, G_ratio=1.0)
    from kernels.constants import AIR_PAPER
    for _ in range(5):
        F2 = np.eye(2) + 0.3 * rng.standard_normal((2, 2))
        W2, P2, _, lam, st = elastic_energy(F2, KAPPA)
        F = np.array([[F2[0, 0], 0, F2[0, 1]], [0, lam, 0], [F2[1, 0], 0, F2[1, 1]]])
        e, gr, _, st3 = point_energy3d(F, np.zeros(3), np.zeros(3), p, AIR_PAPER)
        P3 = gr[:9].reshape(3, 3)
        assert st == OK and st3 == OK
        assert abs(e - W2) < 1e-12 * max(1, abs(W2))
        assert abs(P3[1, 1]) < 1e-9 * np.abs(P3).max()
        assert np.allclose(P3[np.ix_([0, 2], [0, 2])], P2, atol=1e-11 * np.abs(P2).max())


def test_magnetic_matches_2d_in_plane_strain(rng):
    """F = F2 ⊕ 1, fields in the xz-plane: the 3D magnetic energy is the 2D one (J = J2,
    R = R2 ⊕ 1), with the same in-plane derivatives."""
    for _ in range(5):
        F2 = np.eye(2) + 0.3 * rng.standard_normal((2, 2))
        g2, H02, m02 = rng.standard_normal(2), rng.standard_normal(2), rng.standard_normal(2)
        e2, gr2, _ = magnetic_energy(F2, g2, H02, 2.6, m02)
        F = np.array([[F2[0, 0], 0, F2[0, 1]], [0, 1, 0], [F2[1, 0], 0, F2[1, 1]]])
        p = param_row(150.0, 1.6, m02[0], 0.0, 1.0, Mr_z=m02[1], G_ratio=0.0)
        e3, gr3, _, st = point_energy3d(F, [g2[0], 0, g2[1]], [H02[0], 0, H02[1]], p, BEAM)
        assert st == OK and abs(e3 - e2) < 1e-12 * max(1, abs(e2))
        idx = [0, 2, 6, 8, 9, 11]     # F11, F13, F31, F33, g1, g3 <-> 2D (F11, F12, F21, F22, g1, g2)
        assert np.allclose(gr3[idx], gr2, atol=1e-12 * np.abs(gr2).max())


def test_bad_states():
    F = np.diag([1.0, 1.0, -0.5])
    assert point_energy3d(F, np.zeros(3), np.zeros(3), PARAMS, BEAM)[3] == NONPOSITIVE_J2
    assert point_energy3d(F, np.zeros(3), np.zeros(3), PARAMS, AIR_EXT)[3] == NONPOSITIVE_J2
    F = np.eye(3)
    F[0, 1] = np.nan
    e, gr, _, st = point_energy3d(F, np.zeros(3), np.zeros(3), PARAMS, BEAM)
    assert st == NOT_FINITE and np.isnan(e) and np.isnan(gr).all()
    assert point_energy3d(np.eye(3), [0, np.inf, 0], np.zeros(3), PARAMS, BEAM)[3] == NOT_FINITE

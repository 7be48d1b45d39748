"""Point kernels: derivatives (Taylor), plane stress, objectivity, analytic checks."""
import math

import numpy as np
import pytest
from tests.kernels.helpers import (KIND_IDS, KINDS, PARAMS, W_el_ref, assert_second_order, e_mag_ref, point_ref, random_F,
                                   taylor_orders)

from kernels.constants import (AIR_EXT, AIR_PAPER, BEAM, NONPOSITIVE_J2, NOT_FINITE, OK,
                               P_A, P_CHI0, P_GR, P_KAPPA, P_MR, P_MRZ)
from kernels.constitutive import (elastic_energy, magnetic_energy, phi_lambda, point_energy,
                                  solve_lambda)

KAPPA = PARAMS[P_KAPPA]


def rot(th):
    return np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])


# ------------------------------------------------------------------ Taylor tests
@pytest.mark.parametrize("kind", KINDS, ids=KIND_IDS)
def test_point_energy_taylor(rng, kind):
    for _ in range(3):
        F = random_F(rng)
        g = rng.standard_normal(2)
        H0 = rng.standard_normal(2)
        x = np.r_[F.ravel(), g]
        d = rng.standard_normal(6)

        def ev(y):
            e, gr, he, st = point_energy(y[:4], y[4:], H0, PARAMS, kind)
            assert st == OK
            return e, gr, he

        e0, g0, h0 = ev(x)

        def rem_energy(x, eps):
            return abs(ev(x + eps * d)[0] - e0 - eps * g0 @ d)

        def rem_grad(x, eps):
            return np.linalg.norm(ev(x + eps * d)[1] - g0 - eps * h0 @ d)

        assert_second_order(*taylor_orders(rem_energy, x, d))
        assert_second_order(*taylor_orders(rem_grad, x, d))
        assert np.allclose(h0, h0.T, rtol=0, atol=1e-12 * np.abs(h0).max())


@pytest.mark.parametrize("kind", KINDS, ids=KIND_IDS)
def test_point_energy_value_matches_model_formula(rng, kind):
    for _ in range(5):
        F = random_F(rng, 0.4)
        g, H0 = rng.standard_normal(2), rng.standard_normal(2)
        e = point_energy(F, g, H0, PARAMS, kind)[0]
        assert abs(e - point_ref(F, g, H0, PARAMS, kind)) <= 1e-13 * max(1.0, abs(e))


def test_taylor_detects_a_wrong_derivative(rng):
    """The Taylor machinery must fail for a gradient that is slightly wrong."""
    F = random_F(rng)
    x = np.r_[F.ravel(), rng.standard_normal(2)]
    H0 = rng.standard_normal(2)
    d = rng.standard_normal(6)
    e0, g0, _, _ = point_energy(x[:4], x[4:], H0, PARAMS, BEAM)
    g_bad = g0 * (1 + 1e-3)
    orders, r = taylor_orders(
        lambda x, eps: abs(point_energy(x[:4] + eps * d[:4], x[4:] + eps * d[4:], H0, PARAMS, BEAM)[0]
                           - e0 - eps * g_bad @ d), x, d, eps0=1e-5)
    assert np.min(orders) < 1.5


def test_elastic_taylor_and_plane_stress(rng):
    for _ in range(5):
        F = random_F(rng, 0.4)
        W, P, T, lam, st = elastic_energy(F, KAPPA)
        assert st == OK
        J2, s = np.linalg.det(F), np.sum(F * F)
        f, df = phi_lambda(J2, s, lam, KAPPA)
        # ∂W_el/∂λ = 0 to round-off, relative to the size of its terms
        scale = KAPPA * J2 * J2 * lam + lam ** (1.0 / 3.0)
        assert abs(f) <= 1e-14 * scale
        assert abs(W - W_el_ref(F, lam, KAPPA)) < 1e-13
        # λ minimises W_el(F, ·)
        for dl in (1e-4, -1e-4):
            assert W_el_ref(F, lam * (1 + dl), KAPPA) > W
        D = rng.standard_normal((2, 2))
        e0, p0 = W, P.ravel()

        def rem_e(x, eps):
            return abs(elastic_energy(F + eps * D, KAPPA)[0] - e0 - eps * p0 @ D.ravel())

        def rem_p(x, eps):
            return np.linalg.norm(elastic_energy(F + eps * D, KAPPA)[1].ravel() - p0 - eps * T @ D.ravel())

        assert_second_order(*taylor_orders(rem_e, F, D))
        assert_second_order(*taylor_orders(rem_p, F, D))
        assert np.allclose(T, T.T, atol=1e-12 * np.abs(T).max())


def test_lambda_solve_robust_over_wide_range(rng):
    """Strong compression/extension still converges; the flag is OK and f(λ) ≈ 0."""
    for J2 in (1e-3, 0.05, 0.5, 1.0, 3.0, 50.0):
        for s_fac in (1.0, 2.0, 30.0):
            s = s_fac * 2.0 * J2          # |F|² >= 2 J2 always
            lam, st = solve_lambda(J2, s, KAPPA)
            assert st == OK and lam > 0
            f, df = phi_lambda(J2, s, lam, KAPPA)
            assert abs(f) <= 1e-12 * (KAPPA * J2 * J2 * lam + lam ** (1 / 3) + s / lam)


# ------------------------------------------------------------------ reference state
@pytest.mark.parametrize("kind", KINDS, ids=KIND_IDS)
def test_stress_free_reference_state(kind):
    """F = I, g = 0, H0 = 0: energy and the whole gradient vanish when Mr = 0."""
    p = PARAMS.copy()
    p[P_MR] = p[P_MRZ] = 0.0
    e, grad, hess, st = point_energy(np.eye(2), np.zeros(2), np.zeros(2), p, kind)
    assert st == OK
    assert abs(e) < 1e-14 and np.abs(grad).max() < 1e-13
    W, P, T, lam, st = elastic_energy(np.eye(2), KAPPA)
    assert abs(lam - 1.0) < 1e-15 and np.abs(P).max() < 1e-13 and abs(W) < 1e-14


def test_remanence_at_reference_state():
    """With Mr != 0, F = I, g = 0, H0 = 0: the F-gradient still vanishes, but
    ∂e/∂g = F^-1 R m0 = m0 (the remanence drives the potential)."""
    e, grad, hess, st = point_energy(np.eye(2), np.zeros(2), np.zeros(2), PARAMS, BEAM)
    assert st == OK and abs(e) < 1e-14
    assert np.abs(grad[:4]).max() < 1e-13
    assert np.allclose(grad[4:], [PARAMS[P_MR], PARAMS[P_MRZ]], atol=1e-14)


# ------------------------------------------------------------------ objectivity
def test_elastic_objectivity(rng):
    for _ in range(5):
        F = random_F(rng, 0.4)
        Q = rot(rng.uniform(-np.pi, np.pi))
        W1, P1, *_ = elastic_energy(F, KAPPA)
        W2, P2, *_ = elastic_energy(Q @ F, KAPPA)
        assert abs(W1 - W2) < 1e-13 * max(1, abs(W1))
        assert np.allclose(P2, Q @ P1, atol=1e-12)          # P(QF) = Q P(F)


def test_magnetic_objectivity(rng):
    """Two exact invariances of the magnetic density e(F, g, H0, m0):

    - spatial rotation (superposed rigid motion; the applied field turns with the
      spatial frame, material quantities do not): e(QF, g, QH0, m0) = e(F, g, H0, m0),
      since H -> QH, J2 -> J2, R -> QR;
    - rotation of the whole problem (reference and spatial frame together, so the
      material remanence direction m0 and the reference gradient g turn too):
      e(QFQᵀ, Qg, QH0, Qm0) = e(F, g, H0, m0), since H -> QH and R -> Q R Qᵀ.
    A wrong polar rotation (e.g. R = I) breaks both; checked as a negative control.
    """
    c = 1.0 + PARAMS[P_CHI0]
    for _ in range(5):
        F = random_F(rng, 0.4)
        g, H0 = rng.standard_normal(2), rng.standard_normal(2)
        m0 = rng.standard_normal(2)
        Q = rot(rng.uniform(-np.pi, np.pi))
        e0 = magnetic_energy(F, g, H0, c, m0)[0]
        e_spatial = magnetic_energy(Q @ F, g, Q @ H0, c, m0)[0]
        e_whole = magnetic_energy(Q @ F @ Q.T, Q @ g, Q @ H0, c, Q @ m0)[0]
        assert abs(e_spatial - e0) < 1e-12 * max(1, abs(e0))
        assert abs(e_whole - e0) < 1e-12 * max(1, abs(e0))
        # negative control: a frame-indifferent-looking but wrong remanence term
        wrong = lambda F, g, H0: (-0.5 * c * np.linalg.det(F) * np.sum((H0 - np.linalg.inv(F).T @ g) ** 2)
                                  - m0 @ (H0 - np.linalg.inv(F).T @ g))
        assert abs(wrong(Q @ F, g, Q @ H0) - wrong(F, g, H0)) > 1e-6


def test_point_energy_beam_uses_material_remanence(rng):
    """point_energy (beam) = magnetic_energy with m0 = (Mr_x, Mr_z) and c = 1 + χ0, plus G_r W."""
    F = random_F(rng)
    g, H0 = rng.standard_normal(2), rng.standard_normal(2)
    e = point_energy(F, g, H0, PARAMS, BEAM)[0]
    em = magnetic_energy(F, g, H0, 1 + PARAMS[P_CHI0], [PARAMS[P_MR], PARAMS[P_MRZ]])[0]
    W = elastic_energy(F, KAPPA)[0]
    assert abs(e - (em + PARAMS[P_GR] * W)) < 1e-13
    e2 = point_energy(F, g, H0, PARAMS, AIR_PAPER)[0]
    assert abs(e2 - (magnetic_energy(F, g, H0, 1.0, [0.0, 0.0])[0] + PARAMS[P_A] * W)) < 1e-13


# ------------------------------------------------------------------ analytic check
def _uniaxial_reference(s, kappa):
    """Plane-stress uniaxial stretch s along x, from W_el alone (plain Python).

    W_el(s, t, λ) with F = diag(s, t): the in-plane lateral stretch t and the
    out-of-plane λ enter symmetrically, so the stress-free lateral state has t = λ
    (W_el is strictly convex in (t, λ)); solve ∂W_el/∂t (s, t, t) = 0 by bisection and
    return (t, P11 = ∂W_el/∂s).
    """
    def dW(s, t, lam):
        J = s * t * lam
        I1 = s * s + t * t + lam * lam
        Jm = J ** (-2.0 / 3.0)
        dWs = 0.5 * (-2.0 / 3.0 * Jm / s * I1 + Jm * 2 * s) + kappa * (J - 1) * t * lam
        dWt = 0.5 * (-2.0 / 3.0 * Jm / t * I1 + Jm * 2 * t) + kappa * (J - 1) * s * lam
        return dWs, dWt

    lo, hi = 1e-3, 10.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if dW(s, mid, mid)[1] > 0:
            hi = mid
        else:
            lo = mid
    t = 0.5 * (lo + hi)
    return t, dW(s, t, t)[0]


@pytest.mark.parametrize("s", [0.7, 0.95, 1.0, 1.1, 1.5, 2.5])
def test_uniaxial_plane_stress_against_1d_solution(s):
    t, P11_ref = _uniaxial_reference(s, KAPPA)
    F = np.diag([s, t])
    W, P, T, lam, st = elastic_energy(F, KAPPA)
    assert st == OK
    assert abs(lam - t) < 1e-12                  # symmetric lateral contraction
    assert abs(P[1, 1]) < 1e-10 * max(1.0, abs(P11_ref))   # lateral stress free
    assert abs(P[0, 1]) < 1e-14 and abs(P[1, 0]) < 1e-14
    assert abs(P[0, 0] - P11_ref) < 1e-10 * max(1.0, abs(P11_ref))


def test_small_strain_young_modulus():
    """The kernel's condensed tangent at F = I, uniaxial in-plane stress (F22 free): E / G =
    9 kappa / (3 kappa + 1), the modulus the beam-theory references take (tests/solve/helpers.py)."""
    _, P, T, lam, st = elastic_energy(np.eye(2), KAPPA)
    assert st == OK and np.abs(P).max() < 1e-14 and abs(lam - 1) < 1e-14
    E = T[0, 0] - T[0, 3] * T[3, 0] / T[3, 3]
    assert abs(E / (9 * KAPPA / (3 * KAPPA + 1)) - 1) < 1e-12, E


# ------------------------------------------------------------------ bad states
@pytest.mark.parametrize("kind", KINDS, ids=KIND_IDS)
def test_bad_states_are_flagged(kind):
    Fneg = np.array([[1.0, 0.0], [0.0, -0.5]])
    e, g, h, st = point_energy(Fneg, np.zeros(2), np.zeros(2), PARAMS, kind)
    assert st == NONPOSITIVE_J2 and np.isnan(e)
    Fnan = np.array([[1.0, np.nan], [0.0, 1.0]])
    e, g, h, st = point_energy(Fnan, np.zeros(2), np.zeros(2), PARAMS, kind)
    assert st == NOT_FINITE
    e, g, h, st = point_energy(np.eye(2), np.array([np.inf, 0.0]), np.zeros(2), PARAMS, kind)
    assert st == NOT_FINITE
    assert solve_lambda(0.0, 2.0, KAPPA)[1] == NONPOSITIVE_J2
    assert solve_lambda(np.nan, 2.0, KAPPA)[1] == NOT_FINITE
    assert elastic_energy(Fneg, KAPPA)[4] == NONPOSITIVE_J2


def test_remanence_direction_rotates_with_the_problem(rng):
    """A remanence m0 at an angle to the beam: e(QFQᵀ, Qg, QH0) with m0 -> Q m0 in the
    parameter row equals e(F, g, H0) (rotation of the whole problem), through point_energy's
    row (Mr_x, Mr_z), for the beam kind; a row that keeps m0 unrotated breaks it."""
    for _ in range(4):
        F = random_F(rng, 0.4)
        g, H0 = rng.standard_normal(2), rng.standard_normal(2)
        Q = rot(rng.uniform(-np.pi, np.pi))
        p = PARAMS.copy()
        q = PARAMS.copy()
        q[P_MR], q[P_MRZ] = Q @ PARAMS[[P_MR, P_MRZ]]
        e0 = point_energy(F, g, H0, p, BEAM)[0]
        e1 = point_energy(Q @ F @ Q.T, Q @ g, Q @ H0, q, BEAM)[0]
        assert abs(e1 - e0) < 1e-12 * max(1, abs(e0))
        e_wrong = point_energy(Q @ F @ Q.T, Q @ g, Q @ H0, p, BEAM)[0]
        assert abs(e_wrong - e0) > 1e-6


def test_short_parameter_row_is_refused():
    with pytest.raises(ValueError, match="expected one row"):
        point_energy(np.eye(2), np.zeros(2), np.zeros(2), PARAMS[:5], BEAM)

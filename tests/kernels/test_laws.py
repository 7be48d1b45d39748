"""The library of elastic laws (kernels.laws, docs/material-laws.md), 2D plane stress and 3D.

For every law: Taylor tests of energy -> stress -> tangent with a negative control, the
small-strain Young's modulus, uniaxial tension against the incompressible closed form, the
plane-stress stretch (unique, a minimum), the 2D law as the 3D law at F2 ⊕ λ, the law reaching
the element kernels through the parameter row; the default law bit-identical to fea5f8b; Gent's
domain and unknown codes flagged, never NaN silently.
"""
import math

import numpy as np
import pytest
from tests.kernels import peng_landel_fea5f8b as old
from tests.kernels.helpers import assert_second_order, p2_nodes, random_F, taylor_orders

from kernels.constants import (AIR_EXT, AIR_PAPER, BEAM, LAMBDA_NOT_CONVERGED, LAW_GENT, LAW_INADMISSIBLE,
                               LAW_MOONEY_RIVLIN, LAW_NAMES, LAW_PARAMS, LAW_PENG_LANDEL, LAW_YEOH, N_PARAMS,
                               N_PARAMS_FULL, OK, P_L1, P_LAW, check_law, law_code, param_row, with_law)
from kernels.constitutive import (elastic_energy, elastic_energy_law, elastic_point, elastic_point_law,
                                  elastic_point_row, phi_derivs_law, phi_lambda_law, point_energy,
                                  solve_lambda, solve_lambda_law, solve_lambda_row)
from kernels.constitutive3d import elastic3d_law, elastic_energy3d_law, inverse3, point_energy3d

KAPPA = 150.0
# (name, dimensionless shape parameters): the four laws, a filled-rubber Yeoh (C20 < 0 < C30:
# not convex in λ, the λ floor applies), a convex Yeoh and the extreme Mooney–Rivlin C10 = 0
CASES = [("peng-landel", ()), ("mooney-rivlin", (0.15,)), ("yeoh", (-0.05, 0.01)), ("gent", (6.0,)),
         ("yeoh", (0.1, 0.02)), ("mooney-rivlin", (0.5,))]
IDS = ["pl", "mr", "yeoh-filled", "gent", "yeoh-convex", "mr-c10-0"]
BASIC = CASES[:4]
BASIC_IDS = IDS[:4]


def rot2(th):
    return np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])


def ev2(F, case, kappa=KAPPA):
    W, P, T, lam, st = elastic_energy_law(F, kappa, *case)
    assert st == OK, (st, F)
    return W, P, T, lam


def ev3(F, case, kappa=KAPPA):
    W, P, T, st = elastic_energy3d_law(F, kappa, *case)
    assert st == OK, (st, F)
    return W, P, T


def states2(rng, case):
    """Moderate (scale 0.25) and large (0.6) random F, and a near-limit stretch (Ī1 - 3 ≈ 4.7,
    80% of Gent's Jm = 6: where Gent and Yeoh stiffen), all admissible for the law."""
    out = []
    for scale in (0.25, 0.25, 0.6, 0.6):
        while True:
            F = random_F(rng, scale)
            if elastic_energy_law(F, KAPPA, *case)[4] == OK:
                out.append(F)
                break
    Q = rot2(rng.uniform(-np.pi, np.pi))
    out.append(Q @ np.diag([2.7, 0.62]) @ rot2(0.3))
    return out


def states3(rng, case):
    out = []
    for scale in (0.25, 0.25, 0.5, 0.5):
        while True:
            Q, _ = np.linalg.qr(rng.standard_normal((3, 3)))
            Q *= np.sign(np.linalg.det(Q))
            F = Q @ (np.eye(3) + scale * rng.standard_normal((3, 3)))
            if np.linalg.det(F) > 0.3 and elastic_energy3d_law(F, KAPPA, *case)[3] == OK:
                out.append(F)
                break
    out.append(np.diag([2.7, 0.61, 0.61]) @ Q)
    return out


def taylor_pair(ev, F, D):
    """Orders of the energy -> stress and stress -> tangent remainders along D, and of the
    stress -> tangent remainder with one tangent entry (and its mirror) perturbed by 1e-3 of
    the largest entry (the negative control)."""
    W0, P0, T0 = ev(F)[:3]
    p0, d = P0.ravel(), D.ravel()

    def rem_e(F, eps):
        return abs(ev(F + eps * D)[0] - W0 - eps * p0 @ d)

    def rem_p(F, eps, T=T0):
        return np.linalg.norm(ev(F + eps * D)[1].ravel() - p0 - eps * T @ d)

    T_bad = T0.copy()
    i, j = 0, T0.shape[0] - 1
    T_bad[i, j] += 1e-3 * np.abs(T0).max()
    T_bad[j, i] = T_bad[i, j]
    return (taylor_orders(rem_e, F, D), taylor_orders(rem_p, F, D),
            taylor_orders(lambda F, eps: rem_p(F, eps, T_bad), F, D, eps0=1e-4))


# ------------------------------------------------------------------ derivatives
@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_taylor_2d(rng, case):
    for F in states2(rng, case):
        D = rng.standard_normal((2, 2))
        e, p, bad = taylor_pair(lambda F: ev2(F, case), F, D)
        assert_second_order(*e)
        assert_second_order(*p)
        assert np.min(bad[0]) < 1.5, bad            # the wrong tangent is caught
        T = ev2(F, case)[2]
        assert np.allclose(T, T.T, rtol=0, atol=1e-12 * np.abs(T).max())


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_taylor_3d(rng, case):
    for F in states3(rng, case):
        D = rng.standard_normal((3, 3))
        e, p, bad = taylor_pair(lambda F: ev3(F, case), F, D)
        assert_second_order(*e)
        assert_second_order(*p)
        assert np.min(bad[0]) < 1.5, bad
        T = ev3(F, case)[2]
        assert np.allclose(T, T.T, rtol=0, atol=1e-12 * np.abs(T).max())


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_laws_differ_from_each_other_at_large_strain(case):
    """The shape parameters act: at a large stretch each law's energy is not Peng–Landel's (a
    dispatch that fell through to code 0 would pass every other test of this file)."""
    F = np.diag([2.0, 0.75])
    W = ev2(F, case)[0]
    W_pl = ev2(F, ("peng-landel", ()))[0]
    assert (abs(W - W_pl) > 1e-3 * W_pl) == (case[0] != "peng-landel")
    F3 = np.diag([2.0, 0.72, 0.72])
    assert (abs(ev3(F3, case)[0] - ev3(F3, ("peng-landel", ()))[0]) > 1e-3 * W_pl) == (case[0] != "peng-landel")


@pytest.mark.parametrize("case", BASIC, ids=BASIC_IDS)
def test_objectivity_and_isotropy_2d(rng, case):
    """W(Q F) = W(F), P(Q F) = Q P(F); W(F Q) = W(F) (isotropy in the plane)."""
    for F in states2(rng, case)[:3]:
        Q = rot2(rng.uniform(-np.pi, np.pi))
        W, P, _, _ = ev2(F, case)
        W1, P1, _, _ = ev2(Q @ F, case)
        W2 = ev2(F @ Q, case)[0]
        assert abs(W1 - W) < 1e-12 * max(1, W) and abs(W2 - W) < 1e-12 * max(1, W)
        assert np.allclose(P1, Q @ P, atol=1e-11 * np.abs(P).max())


# ------------------------------------------------------------------ plane stress
@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_lambda_is_the_unique_minimiser(rng, case):
    """λ(F) is a root of ∂φ/∂λ with ∂²φ/∂λ² > 0, the only sign change of ∂φ/∂λ on a fine
    logarithmic grid of J = λ J2 in (1/4, 1e4) (the λ solve's range for the non-convex laws)."""
    code, (l1, l2, l3) = check_law(*case)
    for F in states2(rng, case):
        J2, s = np.linalg.det(F), np.sum(F * F)
        lam, st = solve_lambda_law(J2, s, KAPPA, code, l1, l2, l3)
        assert st == OK
        st, f, df, _ = phi_lambda_law(J2, s, lam, KAPPA, code, l1, l2, l3)
        assert st == OK and df > 0 and abs(f / df) <= 1e-12 * lam
        grid = np.geomspace(0.25, 1e4, 3000) / J2
        sign = []
        for g in grid:     # outside Gent's domain: the side (-1 left, +1 right) is the sign of ∂φ/∂λ
            st_g, f_g, _, side = phi_lambda_law(J2, s, g, KAPPA, code, l1, l2, l3)
            sign.append(np.sign(f_g) if st_g == OK else side)
        sign = np.array(sign)
        changes = np.nonzero(sign[1:] != sign[:-1])[0]
        assert len(changes) == 1 and grid[changes[0]] <= lam <= grid[changes[0] + 1]
        phi0 = phi_derivs_law(J2, s, lam, KAPPA, code, l1, l2, l3)[1]
        for dl in (1e-4, -1e-4):
            st1, phi1 = phi_derivs_law(J2, s, lam * (1 + dl), KAPPA, code, l1, l2, l3)[:2]
            assert st1 == OK and phi1 > phi0


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_lambda_solve_over_a_wide_range(case):
    """The λ solve of the grid of test_constitutive (J2 1e-3..50, |F|² up to 60 J2), κ = 150:
    OK with λ converged to round-off, except where the law says no: Gent exactly where no λ is
    admissible (3 ((s/(2 J2))^(2/3) - 1) >= Jm), the non-convex laws (docs/material-laws.md)
    where the root would have J <= 1/4 (J2 <= 0.05 here, and for C10 = 0 also J2 = 0.15 at
    |F|² = 60 J2)."""
    code, (l1, l2, l3) = check_law(*case)
    floor = (code == LAW_MOONEY_RIVLIN and l1 > 0) or (code == LAW_YEOH and l1 < 0)
    n_refused = 0
    for J2 in (1e-3, 0.05, 0.15, 0.5, 1.0, 3.0, 50.0):
        for s_fac in (1.0, 2.0, 30.0):
            s = s_fac * 2.0 * J2
            lam, st = solve_lambda_law(J2, s, KAPPA, code, l1, l2, l3)
            if code == LAW_GENT and not 3.0 * ((s / (2 * J2)) ** (2 / 3) - 1) < l1:
                assert st == LAW_INADMISSIBLE and math.isnan(lam)
                continue
            # the floor: refused exactly when ∂φ/∂λ >= 0 already at J = 1/4 (every root has J <= 1/4)
            refused = floor and phi_lambda_law(J2, s, 0.25 / J2, KAPPA, code, l1, l2, l3)[1] >= 0
            assert (st == LAMBDA_NOT_CONVERGED) == refused, (J2, s, st)
            if refused:
                n_refused += 1
                assert math.isnan(lam)
                # and, but for the extreme C10 = 0, only where even Peng–Landel's J is below 1/2
                assert l1 == 0.5 or solve_lambda(J2, s, KAPPA)[0] * J2 < 0.5
                continue
            assert st == OK and lam > 0, (J2, s, st)
            st, f, df, _ = phi_lambda_law(J2, s, lam, KAPPA, code, l1, l2, l3)
            assert st == OK and df > 0
            # λ to round-off: the Newton step left is below 1e-10 λ (|∂φ/∂λ| itself is only small
            # relative to its terms, which Gent's barrier makes large and ill-conditioned near Jm)
            assert abs(f / df) <= 1e-10 * lam, (J2, s, f, df)
    assert (n_refused > 0) == floor              # the grid reaches the floor of every such law


def test_mooney_rivlin_c10_zero_has_three_roots_and_the_floor_picks_the_minimum():
    """Why the floor at J = 1/4: with C10 = 0 and a strongly compressed F, ∂φ/∂λ has three
    roots (J ≈ 0.012 minimum, 0.058 maximum, 0.55 minimum); the solve returns the one on J > 1/4,
    the lower energy here."""
    J2, s = 0.07017, 2 * 0.07017 * 5.853
    lam, st = solve_lambda_law(J2, s, KAPPA, LAW_MOONEY_RIVLIN, 0.5, 0.0, 0.0)
    assert st == OK and 0.5 < lam * J2 < 0.6
    grid = np.geomspace(1e-3, 10.0, 4000) / J2
    f = np.array([phi_lambda_law(J2, s, g, KAPPA, LAW_MOONEY_RIVLIN, 0.5, 0.0, 0.0)[1] for g in grid])
    roots = grid[np.nonzero(np.sign(f[1:]) != np.sign(f[:-1]))[0]]
    assert len(roots) == 3 and roots[1] * J2 < 0.25
    phi = [phi_derivs_law(J2, s, r, KAPPA, LAW_MOONEY_RIVLIN, 0.5, 0.0, 0.0)[1] for r in (roots[0], lam)]
    assert phi[1] < phi[0]


def uniaxial_2d(case, stretch, kappa):
    """In-plane F = diag(stretch, t) with P22 = 0 by a scalar Newton on t (the lateral
    stretch out of the plane, λ, from the kernel's condensation): (P, t, λ)."""
    t = stretch ** -0.5
    for _ in range(60):
        W, P, T, lam = ev2(np.diag([stretch, t]), case, kappa)
        dt = -P[1, 1] / T[3, 3]
        t += dt
        if abs(dt) <= 1e-15 * t:
            break
    W, P, T, lam = ev2(np.diag([stretch, t]), case, kappa)
    return P, t, lam


def uniaxial_3d(case, stretch, kappa):
    """F = diag(stretch, a, a) with P22 = P33 = 0 by a scalar Newton on a: (P, a)."""
    a = stretch ** -0.5
    for _ in range(60):
        W, P, T = ev3(np.diag([stretch, a, a]), case, kappa)
        da = -P[1, 1] / (T[4, 4] + T[4, 8])
        a += da
        if abs(da) <= 1e-15 * a:
            break
    W, P, T = ev3(np.diag([stretch, a, a]), case, kappa)
    return P, a


@pytest.mark.parametrize("kappa", [150.0, 1e4])
@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_small_strain_young_modulus(case, kappa):
    """Uniaxial (σ22 = σ33 = 0) stiffness P11/ε at ε = 1e-6: E = 9 K G / (3 K + G) (G = 1) for
    every law, 2D and 3D (secant error O(ε) ≈ 1e-6)."""
    E = 9 * kappa / (3 * kappa + 1)
    eps = 1e-6
    P, t, lam = uniaxial_2d(case, 1 + eps, kappa)
    assert abs(P[0, 0] / eps / E - 1) < 1e-5
    P3, a = uniaxial_3d(case, 1 + eps, kappa)
    assert abs(P3[0, 0] / eps / E - 1) < 1e-5


def p_incompressible(case, l):
    """Nominal uniaxial stress of the incompressible law at stretch l (units of G)."""
    name, lp = case
    I1 = l * l + 2 / l
    f = l - l ** -2
    if name == "peng-landel":
        return f
    if name == "mooney-rivlin":
        return 2 * f * (0.5 - lp[0] + lp[0] / l)
    if name == "yeoh":
        x = I1 - 3
        return 2 * f * (0.5 + 2 * lp[0] * x + 3 * lp[1] * x * x)
    Jm = lp[0]
    return Jm * f / (Jm - I1 + 3)


@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_uniaxial_tension_nearly_incompressible(case):
    """Stretch 1.5, κ = 1e4, against the incompressible nominal stress P_inc (closed form).

    Tolerance from the finite κ: the deviatoric Cauchy stress depends on the isochoric stretch
    only, σ1 - σ2 = g(λ̄)/J with λ̄ = J^(-1/3) λ and g(λ) = λ P_inc(λ) the incompressible
    Cauchy stress; with σ2 = σ3 = 0, P11 = J σ1 / λ = g(λ̄)/λ exactly, and the pressure is
    κ (J - 1) = σ1 / 3. So J = 1 + δ, δ = σ1/(3κ) (≈ 5e-5 here), and
    P11 / P_inc(λ) - 1 = -(δ/3) λ g'(λ)/g(λ) + O(δ²): we require the computed deviation to match
    this first-order value to 0.1 % (the O(δ²) rest is a few δ ≈ 2.5e-4 of it), i.e.
    |P11/P_inc - 1| <= 1.001 (δ/3) λ g'/g (2.7e-5 .. 1.0e-4 for these laws). The exact identities (P11 = g(λ̄)/λ, κ (J - 1) = σ1/3) are
    checked to round-off, in 2D (λ2 = λ3: the lateral stretches agree) and in 3D.
    """
    kappa, l = 1e4, 1.5
    Pi = p_incompressible(case, l)
    h = 1e-5
    g = l * Pi
    dg = ((l + h) * p_incompressible(case, l + h) - (l - h) * p_incompressible(case, l - h)) / (2 * h)
    delta = g / (3 * kappa)
    pred = -(delta / 3) * l * dg / g
    P, t, lam = uniaxial_2d(case, l, kappa)
    P3, a = uniaxial_3d(case, l, kappa)
    assert abs(t - lam) < 1e-12 and abs(a - t) < 1e-12        # isotropy: equal lateral stretches
    for P11, J in ((P[0, 0], l * t * lam), (P3[0, 0], l * a * a)):
        rel = P11 / Pi - 1
        assert abs(rel - pred) <= 1e-3 * abs(pred), (rel, pred)
        lb = J ** (-1 / 3) * l
        assert abs(P11 - lb * p_incompressible(case, lb) / l) < 1e-10 * P11
        assert abs(kappa * (J - 1) - P11 * l / J / 3) < 1e-8 * P11


# ------------------------------------------------------------------ 2D = 3D at F2 ⊕ λ
@pytest.mark.parametrize("case", CASES, ids=IDS)
def test_plane_stress_is_the_3d_law_at_the_condensed_stretch(rng, case):
    for F2 in states2(rng, case):
        W2, P2, _, lam = ev2(F2, case)
        F = np.array([[F2[0, 0], 0, F2[0, 1]], [0, lam, 0], [F2[1, 0], 0, F2[1, 1]]])
        W3, P3, _ = ev3(F, case)
        assert abs(W3 - W2) < 1e-12 * max(1, W2)
        assert abs(P3[1, 1]) < 1e-9 * np.abs(P3).max()
        assert np.allclose(P3[np.ix_([0, 2], [0, 2])], P2, atol=1e-11 * np.abs(P2).max())


# ------------------------------------------------------------------ the default law: fea5f8b
def _bits(a):
    return np.asarray(a, dtype=np.float64).tobytes()


def _old_states(rng):
    Fs = [np.eye(2), np.diag([1.0 + 1e-6, 1.0]), np.diag([0.05, 0.1]), np.diag([3.0, 0.2])]
    Fs += [random_F(rng, sc) for sc in (0.1, 0.25, 0.25, 0.6, 0.6, 1.0)]
    return Fs


def test_default_law_is_bit_identical_to_fea5f8b(rng):
    """Law code 0 (no law columns, or code 0 in them) gives exactly the bits of the Peng–Landel
    kernels of fea5f8b (tests/kernels/peng_landel_fea5f8b.py) through every entry point: λ,
    W, stress and tangent in 2D, W, stress and tangent in 3D. Negative control: the same old
    kernel with κ one ulp larger gives other bits (the comparison sees a 1e-16 change). Mooney–
    Rivlin with C01 = 0, the same law through the general code, agrees to round-off."""
    row7 = param_row(KAPPA, 0.0, 0.0, 0.0, 1.0)
    row11 = with_law(row7, "peng-landel")
    assert row7.shape == (N_PARAMS,) and row11.shape == (N_PARAMS_FULL,) and row11[P_LAW] == 0
    differs = 0
    kappa_ulp = np.nextafter(KAPPA, np.inf)
    for F in _old_states(rng):
        x = F.ravel().copy()
        J2, s = np.linalg.det(F), np.sum(F * F)
        ref_l = old.solve_lambda(J2, s, KAPPA)
        for lam_st in (solve_lambda(J2, s, KAPPA), solve_lambda_law(J2, s, KAPPA, 0, 0.0, 0.0, 0.0),
                       solve_lambda_row(J2, s, row7), solve_lambda_row(J2, s, row11)):
            assert _bits(lam_st[0]) == _bits(ref_l[0]) and lam_st[1] == ref_l[1]
        for order in (1, 2):
            dW0, d2W0 = np.zeros(4), np.zeros((4, 4))
            ref = old.elastic_point(x, KAPPA, order, dW0, d2W0)
            for fn in (lambda a, b: elastic_point(x, KAPPA, order, a, b),
                       lambda a, b: elastic_point_law(x, 0, KAPPA, 0.0, 0.0, 0.0, order, a, b),
                       lambda a, b: elastic_point_row(x, row7, order, a, b),
                       lambda a, b: elastic_point_row(x, row11, order, a, b)):
                dW, d2W = np.zeros(4), np.zeros((4, 4))
                W, lam, st = fn(dW, d2W)
                assert st == ref[2] == OK
                assert _bits([W, lam]) == _bits(ref[:2]) and _bits(dW) == _bits(dW0)
                assert _bits(d2W) == _bits(d2W0)
        dW, d2W = np.zeros(4), np.zeros((4, 4))
        W, lam, st = elastic_point_law(x, LAW_MOONEY_RIVLIN, KAPPA, 0.0, 0.0, 0.0, 2, dW, d2W)
        assert st == OK and abs(W - ref[0]) <= 1e-12 * max(1, abs(ref[0]))
        assert np.allclose(d2W, d2W0, rtol=0, atol=1e-10 * np.abs(d2W0).max())
        dW1, d2W1 = np.zeros(4), np.zeros((4, 4))
        W1 = old.elastic_point(x, kappa_ulp, 2, dW1, d2W1)[0]
        differs += _bits(np.r_[W1, dW1, d2W1.ravel()]) != _bits(np.r_[ref[0], dW0, d2W0.ravel()])
    assert differs >= len(_old_states(rng)) - 1          # all but F = I (stress free: κ (J-1) = 0)
    for _ in range(6):
        F = np.eye(3) + 0.4 * rng.standard_normal((3, 3))
        if np.linalg.det(F) <= 0.2:
            continue
        x = F.ravel().copy()
        K = np.zeros((3, 3))
        J = inverse3(x, K)
        dW0, d2W0, dW, d2W = np.zeros(9), np.zeros((9, 9)), np.zeros(9), np.zeros((9, 9))
        W0 = old.elastic3d(x, J, K, KAPPA, 2, dW0, d2W0)
        W, st = elastic3d_law(x, J, K, 0, KAPPA, 0.0, 0.0, 0.0, 2, dW, d2W)
        assert st == OK and _bits([W]) == _bits([W0]) and _bits(dW) == _bits(dW0) and _bits(d2W) == _bits(d2W0)


def test_point_energies_take_the_law_from_the_row(rng):
    """point_energy / point_energy3d (beam: G_r W + magnetic): the 7-column row and the full row
    with code 0 give the same bits; a law's row gives G_r W_law + the same magnetic part."""
    base = param_row(KAPPA, 1.6, 0.3, 0.05, 1e-2, Mr_z=-0.25, G_ratio=1.3)
    F2, g2, H2 = random_F(rng, 0.3), rng.standard_normal(2), rng.standard_normal(2)
    F3 = np.eye(3) + 0.2 * rng.standard_normal((3, 3))
    g3, H3 = rng.standard_normal(3), rng.standard_normal(3)
    e7 = point_energy(F2, g2, H2, base, BEAM)
    e11 = point_energy(F2, g2, H2, with_law(base, 0), BEAM)
    assert all(_bits(a) == _bits(b) for a, b in zip(e7[:3], e11[:3]))
    f7 = point_energy3d(F3, g3, H3, base, BEAM)
    f11 = point_energy3d(F3, g3, H3, with_law(base, 0), BEAM)
    assert all(_bits(a) == _bits(b) for a, b in zip(f7[:3], f11[:3]))
    for case in CASES[1:4]:
        row = with_law(base, *case)
        e, gr, he, st = point_energy(F2, g2, H2, row, BEAM)
        W, P, T, lam = ev2(F2, case)
        W0, P0, T0, _ = ev2(F2, ("peng-landel", ()))
        assert st == OK and abs((e - e7[0]) - 1.3 * (W - W0)) < 1e-12 * max(1, abs(e))
        assert np.allclose(gr[:4] - e7[1][:4], 1.3 * (P - P0).ravel(), atol=1e-11 * np.abs(gr).max())
        e, gr, he, st = point_energy3d(F3, g3, H3, row, BEAM)
        W, P, T = ev3(F3, case)
        W0, P0, T0 = ev3(F3, ("peng-landel", ()))
        assert st == OK and abs((e - f7[0]) - 1.3 * (W - W0)) < 1e-12 * max(1, abs(e))
        assert np.allclose(he[:9, :9] - f7[2][:9, :9], 1.3 * (T - T0), atol=1e-10 * np.abs(he).max())


# ------------------------------------------------------------------ elements
@pytest.mark.parametrize("case", CASES[:4], ids=IDS[:4])
def test_the_law_reaches_the_element_kernels(rng, case):
    """A beam cell without field, remanence and gravity under an affine u: the element energy
    is G_r |T| W_law(F) and the residual is the exact gradient, for P1 and P2 triangles (2D,
    plane stress) and P1 and P2 tets (3D); the centroid λ of the 2D fields is the law's."""
    from kernels.basis_tet import TET10_EDGES
    from kernels.element import element_energy
    from kernels.element_p2 import element_energy_p2
    from kernels.element_tet import element_energy_tet
    from kernels.loops import cell_fields
    from kernels.loops_p2 import cell_fields_p2

    row = param_row(KAPPA, 0.0, 0.0, 0.0, 0.0, G_ratio=1.3, law=case[0], law_params=case[1])
    xe = np.array([[0.0, 0.0], [1.0, 0.2], [0.3, 0.8]])
    area = 0.5 * abs(np.linalg.det(np.column_stack([xe[1] - xe[0], xe[2] - xe[0]])))
    F = states2(rng, case)[2]
    W, P, T, lam = ev2(F, case)
    D = F - np.eye(2)
    for nodes, fn in ((xe, element_energy), (p2_nodes(xe), element_energy_p2)):
        ue = (nodes @ D.T).ravel()
        e, re, Ke, st = fn(xe, ue, np.zeros(6), BEAM, row, np.zeros(2))
        assert st == OK and abs(e - 1.3 * area * W) < 1e-12 * abs(e)
    fields = (cell_fields(xe[None], (xe @ D.T).reshape(1, 6), np.zeros((1, 6)), np.array([BEAM], np.int32),
                          np.zeros(1, np.int32), row[None], np.zeros(2)),
              cell_fields_p2(xe[None], (p2_nodes(xe) @ D.T).reshape(1, 12), np.zeros((1, 6)),
                             np.array([BEAM], np.int32), np.zeros(1, np.int32), row[None], np.zeros(2)))
    for out in fields:
        assert out.status[0] == OK and abs(out.lam[0] - lam) < 1e-13 * lam
    xt = np.array([[0.0, 0.0, 0.0], [1.0, 0.1, 0.0], [0.2, 0.9, 0.1], [0.1, 0.2, 1.0]])
    vol = abs(np.linalg.det((xt[1:] - xt[0]).T)) / 6
    F3 = states3(rng, case)[2]
    W3 = ev3(F3, case)[0]
    D3 = F3 - np.eye(3)
    xt10 = np.concatenate([xt, 0.5 * (xt[[a for a, _ in TET10_EDGES]] + xt[[b for _, b in TET10_EDGES]])])
    for nodes in (xt, xt10):
        e, re, Ke, st = element_energy_tet(xt, (nodes @ D3.T).ravel(), np.zeros(10), BEAM, row, np.zeros(3))
        assert st == OK and abs(e - 1.3 * vol * W3) < 1e-12 * abs(e)


def test_a_table_of_mixed_laws_in_the_batched_loop(rng):
    """One batch, one row per law (full rows) next to a 7-column-style code-0 row: each cell
    gets its own row's law (the batch energy is the sum of the cells')."""
    from kernels.element import element_energy
    from kernels.loops import energy_cells

    rows = [with_law(param_row(KAPPA, 0.0, 0.0, 0.0, 0.0), *c) for c in CASES[:4]]
    table = np.array(rows)
    xe = np.array([[[0.0, 0.0], [1.0, 0.2], [0.3, 0.8]]] * 8)
    D = np.array([[0.6, 0.2], [-0.1, -0.25]])
    ue = np.einsum("ij,eaj->eai", D, xe).reshape(8, 6)
    prow = (np.arange(8) % 4).astype(np.int32)
    kind = np.full(8, BEAM, np.int32)
    e, n_bad, _ = energy_cells(xe, ue, np.zeros((8, 6)), kind, prow, table, np.zeros(2))
    ref = sum(element_energy(xe[i], ue[i], np.zeros(6), BEAM, rows[prow[i]], np.zeros(2))[0] for i in range(8))
    assert n_bad == 0 and abs(e - ref) < 1e-13 * abs(ref)
    one = [element_energy(xe[0], ue[0], np.zeros(6), BEAM, r, np.zeros(2))[0] for r in rows]
    assert len(set(np.round(one, 10))) == 4


# ------------------------------------------------------------------ domains and codes
def test_gent_domain_is_flagged_never_nan_silently():
    """Gent, Jm = 6: the plane-stress state exists iff min_λ Ī1 - 3 = 3 ((s/(2 J2))^(2/3) - 1)
    < Jm. Just inside: OK and a large finite energy, growing towards the limit; just outside:
    LAW_INADMISSIBLE with NaN values (2D, point energy, 3D)."""
    Jm = 6.0
    case = ("gent", (Jm,))

    def shear(c):      # F = diag(a, 1/a): J2 = 1, s/2 = cosh(2 ln a); c = min Ī1 - 3 sets a
        r = (c / 3 + 1) ** 1.5
        a = math.sqrt(r + math.sqrt(r * r - 1))
        return np.diag([a, 1 / a])

    Ws = [ev2(shear(f * Jm), case)[0] for f in (0.9, 0.99, 0.9999)]
    assert Ws[0] < Ws[1] < Ws[2] and all(map(math.isfinite, Ws))
    F = shear(1.0001 * Jm)
    W, P, T, lam, st = elastic_energy_law(F, KAPPA, *case)
    assert st == LAW_INADMISSIBLE and math.isnan(W) and math.isnan(lam)
    row = param_row(KAPPA, 0.5, 0.1, 0.0, 1e-2, law="gent", law_params=(Jm,))
    for kind in (BEAM, AIR_PAPER):
        e, gr, he, st = point_energy(F, np.zeros(2), np.zeros(2), row, kind)
        assert st == LAW_INADMISSIBLE and math.isnan(e) and np.isnan(gr).all()
    assert point_energy(F, np.zeros(2), np.zeros(2), row, AIR_EXT)[3] == OK   # no elastic energy
    # 3D: Ī1 - 3 of F itself
    a = 2.9
    F3 = np.diag([a, 1 / math.sqrt(a), 1 / math.sqrt(a)])          # J = 1, Ī1 - 3 = a² + 2/a - 3
    assert a * a + 2 / a - 3 > Jm
    W, P3, T3, st = elastic_energy3d_law(F3, KAPPA, *case)
    assert st == LAW_INADMISSIBLE and math.isnan(W)
    e, gr, he, st = point_energy3d(F3, np.zeros(3), np.zeros(3), row, BEAM)
    assert st == LAW_INADMISSIBLE and math.isnan(e) and np.isnan(gr).all()
    assert ev3(np.diag([2.6, 2.6 ** -0.5, 2.6 ** -0.5]), case)[0] > 0     # 2.6: Ī1 - 3 = 4.5 < Jm


@pytest.mark.parametrize("code", [4.0, 1.5, -1.0, np.nan, 1e30])
def test_an_unknown_law_code_in_a_row_is_flagged(code):
    row = with_law(param_row(KAPPA, 0.5, 0.1, 0.0, 1e-2), "mooney-rivlin", (0.1,))
    row[P_LAW] = code
    F = np.diag([1.1, 0.95])
    assert point_energy(F, np.zeros(2), np.zeros(2), row, BEAM)[3] == LAW_INADMISSIBLE
    assert point_energy3d(np.diag([1.1, 0.95, 1.0]), np.zeros(3), np.zeros(3), row, BEAM)[3] == LAW_INADMISSIBLE
    row[P_LAW] = LAW_MOONEY_RIVLIN                                       # control: the same row is fine
    assert point_energy(F, np.zeros(2), np.zeros(2), row, BEAM)[3] == OK


def test_names_codes_and_parameter_checks():
    assert LAW_NAMES.index("peng-landel") == LAW_PENG_LANDEL == 0
    assert [law_code(n) for n in LAW_NAMES] == [LAW_PENG_LANDEL, LAW_MOONEY_RIVLIN, LAW_YEOH, LAW_GENT]
    assert len(LAW_PARAMS) == len(LAW_NAMES) and max(map(len, LAW_PARAMS)) <= 3
    assert law_code(2) == 2
    for bad in ("neo-hooke", 4, 1.5, -1):
        with pytest.raises(ValueError):
            law_code(bad)
    for law, lp in (("mooney-rivlin", (0.6,)), ("mooney-rivlin", (-0.1,)), ("yeoh", (0.1, -0.01)),
                    ("yeoh", (-0.1, 0.0)), ("yeoh", (-0.2, 0.02)), ("gent", (0.0,)), ("gent", (np.inf,)),
                    ("peng-landel", (1.0,)), ("yeoh", (0.1, 0.1, 0.1))):
        with pytest.raises(ValueError):
            check_law(law, lp)
    with pytest.raises(ValueError, match="unique"):
        check_law("yeoh", (-0.05, 0.01), kappa=10.0)        # fine for κ = 150, not provably for 10
    assert check_law("yeoh", (-0.05, 0.01), kappa=150.0)[0] == LAW_YEOH
    assert param_row(150, 0, 0, 0, 0).shape == (N_PARAMS,)
    r = param_row(150, 0, 0, 0, 0, law="gent", law_params=(6.0,))
    assert r.shape == (N_PARAMS_FULL,) and r[P_LAW] == LAW_GENT and r[P_L1] == 6.0
    t = with_law(np.array([param_row(150, 0, 0, 0, 0)] * 3), "yeoh", (-0.05, 0.01))
    assert t.shape == (3, N_PARAMS_FULL) and np.all(t[:, P_LAW] == LAW_YEOH)
    with pytest.raises(ValueError):
        point_energy(np.eye(2), np.zeros(2), np.zeros(2), r[:9], BEAM)    # neither 7 nor 11

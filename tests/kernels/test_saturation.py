"""Saturating soft-magnetic laws (kernels.saturation): Φ, M, exact derivatives, the cell kernel."""
import numpy as np
import pytest
from tests.kernels.helpers import P_FULL, P_U, assert_second_order, random_cell, random_cell_p2, random_F, taylor_orders

from kernels.constants import OK
from kernels.constitutive import magnetic_energy
from kernels.saturation import (FROEHLICH, LANGEVIN, LINEAR, assemble_saturation_cells, law_of_s,
                                magnetisation, quadrature, saturation_cell, saturation_element, saturation_energy)

CHI0, MS = 3.27, 2.0          # dimensionless (H in units of sqrt(G/mu0))
LAWS = (FROEHLICH, LANGEVIN)
IDS = ("froehlich", "langevin")


@pytest.mark.parametrize("law", LAWS, ids=IDS)
def test_law_derivatives_and_limits(law):
    """dΦ/dh = M(h) (difference quotients, across the series/closed-form switch of Langevin), the
    s-derivatives against difference quotients, M -> chi0 h for small h and -> Ms for large h."""
    for h in (1e-3, 0.01, 0.0305, 0.05, 0.3, 1.0, 5.0, 50.0):
        d = 1e-6 * h
        f = lambda hh: law_of_s(law, CHI0, MS, hh * hh)[0]
        assert (f(h + d) - f(h - d)) / (2 * d) == pytest.approx(magnetisation(law, CHI0, MS, h), rel=1e-6)
        s, ds = h * h, 1e-4 * h * h
        f0, f1, f2 = law_of_s(law, CHI0, MS, s)
        assert (law_of_s(law, CHI0, MS, s + ds)[0] - law_of_s(law, CHI0, MS, s - ds)[0]) / (2 * ds) \
            == pytest.approx(f1, rel=1e-6)
        assert (law_of_s(law, CHI0, MS, s + ds)[1] - law_of_s(law, CHI0, MS, s - ds)[1]) / (2 * ds) \
            == pytest.approx(f2, rel=1e-5)
    assert magnetisation(law, CHI0, MS, 1e-6) == pytest.approx(CHI0 * 1e-6, rel=1e-5)
    assert magnetisation(law, CHI0, MS, 1e6) == pytest.approx(MS, rel=1e-4)
    assert law_of_s(law, CHI0, MS, 0.0)[:2] == (0.0, 0.5 * CHI0)
    assert magnetisation(law, CHI0, MS, 1.0) < CHI0 * 1.0          # saturates: below the linear law


def test_linear_law_is_the_susceptibility_term_of_the_linear_kernel(rng):
    """Φ = ½ chi0 |H|²: -J2 Φ equals the linear kernel's difference between c = 1 + chi0 and c = 1."""
    for _ in range(3):
        F, g, H0 = random_F(rng), rng.standard_normal(2), rng.standard_normal(2)
        e, gr, he = saturation_energy(F, g, H0, LINEAR, CHI0, MS)
        e1, g1, h1 = magnetic_energy(F, g, H0, 1 + CHI0, np.zeros(2))
        e0, g0, h0 = magnetic_energy(F, g, H0, 1.0, np.zeros(2))
        assert e == pytest.approx(e1 - e0, rel=1e-12)
        np.testing.assert_allclose(gr, g1 - g0, atol=1e-12 * np.abs(g1).max())
        np.testing.assert_allclose(he, h1 - h0, atol=1e-12 * np.abs(h1).max())


@pytest.mark.parametrize("law", LAWS, ids=IDS)
def test_point_kernel_taylor(rng, law):
    """Gradient and Hessian of -J2 Φ(|H|) over (F, g): second-order Taylor remainders, at fields
    below, near and beyond the saturation knee (|H| chi0 / Ms from 0.05 to 20)."""
    for scale in (0.03, 0.6, 12.0):
        F = random_F(rng)
        g = scale * rng.standard_normal(2)
        H0 = scale * rng.standard_normal(2)
        xv = np.concatenate([F.ravel(), g])
        e0, g0, h0 = saturation_energy(F, g, H0, law, CHI0, MS)
        d = rng.standard_normal(6) * np.concatenate([np.full(4, 0.1), np.full(2, scale)])

        def rem_e(x, eps):
            y = x + eps * d
            return abs(saturation_energy(y[:4], y[4:], H0, law, CHI0, MS)[0] - e0 - eps * g0 @ d)

        def rem_g(x, eps):
            y = x + eps * d
            return np.abs(saturation_energy(y[:4], y[4:], H0, law, CHI0, MS)[1] - g0 - eps * h0 @ d).max()

        for rem in (rem_e, rem_g):
            o, r = taylor_orders(rem, xv, d, eps0=1e-2)
            assert_second_order(o, r, floor=1e-14)


@pytest.mark.parametrize("law", LAWS, ids=IDS)
def test_cell_kernel_taylor_and_small_field_limit(rng, law):
    w, dN2 = quadrature(4)
    for _ in range(3):
        xe, ue, pe = random_cell(rng)
        H0 = np.array([0.2, -0.5])
        re, Ke = np.zeros(12), np.zeros((12, 12))
        e0, st = saturation_cell(xe, ue, pe, law, CHI0, MS, H0, w, dN2, True, re, Ke)
        assert st == OK
        r0, K0 = re.copy(), Ke.copy()
        d = rng.standard_normal(12) * np.concatenate([np.full(6, 0.01), np.full(6, 0.3)])

        def at(eps):
            r, K = np.zeros(12), np.zeros((12, 12))
            e, _ = saturation_cell(xe, ue + eps * d[:6], pe + eps * d[6:], law, CHI0, MS, H0, w, dN2, True, r, K)
            return e, r

        o, r = taylor_orders(lambda _, eps: abs(at(eps)[0] - e0 - eps * r0 @ d), None, d, eps0=1e-2)
        assert_second_order(o, r)
        o, r = taylor_orders(lambda _, eps: np.abs(at(eps)[1] - r0 - eps * K0 @ d).max(), None, d, eps0=1e-2)
        assert_second_order(o, r)
    # small fields: the saturating cell approaches the linear law (whose point kernel is the linear
    # kernel's susceptibility term, test above); the deviation grows like chi0 |H| / Ms
    xe, ue, pe = random_cell(rng)

    def cell_e(lw, sc):
        return saturation_cell(xe, ue, sc * pe, lw, CHI0, MS, sc * H0, w, dN2, False, np.zeros(12),
                               np.zeros((12, 12)))[0]

    dev = [abs(cell_e(law, sc) / cell_e(LINEAR, sc) - 1) for sc in (1e-6, 1e-2)]
    assert dev[0] < 1e-4 and dev[1] > 1e-3, dev


def test_loop_sums_cells(rng):
    w, dN2 = quadrature(4)
    cells = [random_cell(rng) for _ in range(3)]
    xe = np.array([c[0] for c in cells])
    ue = np.array([c[1] for c in cells])
    pe = np.array([c[2] for c in cells])
    H0 = np.array([0.1, 0.4])
    rpos = np.arange(36, dtype=np.int64).reshape(3, 12)
    res = np.zeros(36)
    E, nb, fb = assemble_saturation_cells(xe, ue, pe, FROEHLICH, CHI0, MS, H0, w, dN2, rpos,
                                          np.full((3, 12, 12), -1, dtype=np.int64), res, np.zeros(1), False)
    assert nb == 0 and fb == -1
    ref = [saturation_cell(xe[i], ue[i], pe[i], FROEHLICH, CHI0, MS, H0, w, dN2, False, np.zeros(12),
                           np.zeros((12, 12)))[0] for i in range(3)]
    assert E == pytest.approx(sum(ref), rel=1e-13)


@pytest.mark.parametrize("law", LAWS, ids=IDS)
def test_p2_cell_taylor(rng, law):
    """P2 displacement (18 dofs, F varying in the cell): energy, residual and Jacobian by Taylor
    remainders of order 2, at fields below and beyond the knee; the Jacobian is symmetric."""
    for scale in (0.1, 3.0):
        xe, ue, pe = random_cell_p2(rng)
        pe = scale * pe
        H0 = scale * np.array([0.2, -0.5])
        e0, r0, K0, st = saturation_element(xe, ue, pe, law, CHI0, MS, H0)
        assert st == OK
        np.testing.assert_allclose(K0, K0.T, atol=1e-13 * np.abs(K0).max())
        d = rng.standard_normal(18) * np.concatenate([np.full(12, 0.01), np.full(6, 0.3 * scale)])

        def at(eps):
            return saturation_element(xe, ue + eps * d[:12], pe + eps * d[12:], law, CHI0, MS, H0)

        o, r = taylor_orders(lambda _, eps: abs(at(eps)[0] - e0 - eps * r0 @ d), None, d, eps0=1e-2)
        assert_second_order(o, r)
        o, r = taylor_orders(lambda _, eps: np.abs(at(eps)[1] - r0 - eps * K0 @ d).max(), None, d, eps0=1e-2)
        assert_second_order(o, r)
    # negative control: a wrong Jacobian entry breaks the order
    Kw = K0.copy()
    Kw[0, 13] += 0.1 * np.abs(K0).max()
    o, _ = taylor_orders(lambda _, eps: np.abs(at(eps)[1] - r0 - eps * Kw @ d).max(), None, d, eps0=1e-2)
    assert max(o) < 1.5, o


@pytest.mark.parametrize("law", LAWS, ids=IDS)
def test_p2_cell_with_linear_displacement_equals_p1(rng, law):
    """A linear P2 displacement (midpoints = averages) gives the P1 cell: energy, Pᵀ r, Pᵀ K P."""
    w, dN2 = quadrature(4)
    for _ in range(3):
        xe, ue, pe = random_cell(rng)
        H0 = np.array([0.4, 1.5])
        re1, K1 = np.zeros(12), np.zeros((12, 12))
        e1, st1 = saturation_cell(xe, ue, pe, law, CHI0, MS, H0, w, dN2, True, re1, K1)
        e2, r2, K2, st2 = saturation_element(xe, P_U @ ue, pe, law, CHI0, MS, H0)
        assert st1 == st2 == OK
        assert e2 == pytest.approx(e1, rel=1e-12)
        np.testing.assert_allclose(P_FULL.T @ r2, re1, atol=1e-12 * np.abs(re1).max())
        np.testing.assert_allclose(P_FULL.T @ K2 @ P_FULL, K1, atol=1e-12 * np.abs(K1).max())


def test_p2_loop_sums_cells_and_flags_bad_ones(rng):
    """The batched loop with 12-column ue runs the P2 cell: the energy is the sum of the cells',
    the residual scattered at rpos; an inverted cell is counted, reported first, adds nothing."""
    cells = [random_cell_p2(rng) for _ in range(3)]
    xe = np.array([c[0] for c in cells])
    ue = np.array([c[1] for c in cells])
    pe = np.array([c[2] for c in cells])
    H0 = np.array([0.1, 0.4])
    w, dN2 = quadrature(4)
    rpos = np.arange(54, dtype=np.int64).reshape(3, 18)
    jpos = np.arange(3 * 18 * 18, dtype=np.int64).reshape(3, 18, 18)
    res, jac = np.zeros(54), np.zeros(3 * 18 * 18)
    E, nb, fb = assemble_saturation_cells(xe, ue, pe, LANGEVIN, CHI0, MS, H0, w, dN2, rpos, jpos, res, jac, True)
    ref = [saturation_element(xe[i], ue[i], pe[i], LANGEVIN, CHI0, MS, H0) for i in range(3)]
    assert nb == 0 and fb == -1
    assert E == pytest.approx(sum(r[0] for r in ref), rel=1e-13)
    np.testing.assert_allclose(res, np.concatenate([r[1] for r in ref]), rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(jac, np.concatenate([r[2].ravel() for r in ref]), rtol=1e-13, atol=1e-15)
    ue[1, 12 - 6:] = 0.0
    ue[1, 2:4] = -ue[1, 2:4] - 2.0 * (xe[1, 1] - xe[1, 0])       # vertex 1 through its opposite edge
    res[:] = 0.0
    E, nb, fb = assemble_saturation_cells(xe, ue, pe, LANGEVIN, CHI0, MS, H0, w, dN2, rpos, jpos, res, jac, False)
    assert (nb, fb) == (1, 1) and E == np.inf
    assert not res[18:36].any()

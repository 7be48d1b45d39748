"""Saturating soft-magnetic laws (kernels.saturation): Φ, M, exact derivatives, the cell kernel."""
import numpy as np
import pytest
from tests.kernels.helpers import assert_second_order, random_cell, random_F, taylor_orders

from kernels.constants import OK
from kernels.constitutive import magnetic_energy
from kernels.saturation import (FROEHLICH, LANGEVIN, LINEAR, assemble_saturation_cells, law_of_s,
                                magnetisation, quadrature, saturation_cell, saturation_energy)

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

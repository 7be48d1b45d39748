"""Saturating soft-magnetic laws on tetrahedra (kernels.saturation_tet): the point kernel
against formulas and the linear kernel, Taylor tests of the point and cell kernels, the small
field limit."""
import numpy as np
import pytest
from tests.kernels.helpers import assert_second_order, taylor_orders
from tests.kernels.helpers3d import random_F3, random_tet

from kernels.constants import BEAM, OK, param_row
from kernels.constitutive3d import point_energy3d
from kernels.element_tet import element_energy_tet
from kernels.saturation import FROEHLICH, LANGEVIN, LINEAR, law_of_s
from kernels.saturation_tet import saturation_element_tet, saturation_energy3d

CHI0, MS = 3.27, 2.0
LAWS = (FROEHLICH, LANGEVIN)
IDS = ("froehlich", "langevin")


def _row(chi0):
    return param_row(150.0, chi0, 0.0, 0.0, 0.0, 0.0, 0.0)     # no elastic part (G_ratio 0), no remanence


@pytest.mark.parametrize("law", LAWS, ids=IDS)
def test_point_value_is_minus_J_Phi(rng, law):
    for _ in range(3):
        F, g, H0 = random_F3(rng), rng.standard_normal(3), rng.standard_normal(3)
        H = H0 - np.linalg.inv(F).T @ g
        e, _, _, st = saturation_energy3d(F, g, H0, law, CHI0, MS)
        assert st == OK
        assert e == pytest.approx(-np.linalg.det(F) * law_of_s(law, CHI0, MS, H @ H)[0], rel=1e-12)


def test_linear_law_is_the_susceptibility_term_of_the_3d_kernel(rng):
    """Φ = ½ chi0 |H|²: -J Φ and its derivatives equal the 3D point kernel's difference between
    chi0 and chi0 = 0 (beam kind, no elastic part, no remanence)."""
    for _ in range(3):
        F, g, H0 = random_F3(rng), rng.standard_normal(3), rng.standard_normal(3)
        e, gr, he, st = saturation_energy3d(F, g, H0, LINEAR, CHI0, MS)
        e1, g1, h1, _ = point_energy3d(F, g, H0, _row(CHI0), BEAM)
        e0, g0, h0, _ = point_energy3d(F, g, H0, _row(0.0), BEAM)
        assert st == OK and e == pytest.approx(e1 - e0, rel=1e-12)
        np.testing.assert_allclose(gr, g1 - g0, atol=1e-12 * np.abs(g1 - g0).max())
        np.testing.assert_allclose(he, h1 - h0, atol=1e-11 * np.abs(h1 - h0).max())


@pytest.mark.parametrize("law", LAWS, ids=IDS)
def test_point_kernel_taylor_3d(rng, law):
    """Gradient and Hessian over (F, g), second-order remainders below, near and beyond the knee."""
    for scale in (0.03, 0.6, 12.0):
        F = random_F3(rng)
        g, H0 = scale * rng.standard_normal(3), scale * rng.standard_normal(3)
        xv = np.concatenate([F.ravel(), g])
        e0, g0, h0, _ = saturation_energy3d(F, g, H0, law, CHI0, MS)
        d = rng.standard_normal(12) * np.concatenate([np.full(9, 0.1), np.full(3, scale)])

        def rem_e(x, eps):
            y = x + eps * d
            return abs(saturation_energy3d(y[:9], y[9:], H0, law, CHI0, MS)[0] - e0 - eps * g0 @ d)

        def rem_g(x, eps):
            y = x + eps * d
            return np.abs(saturation_energy3d(y[:9], y[9:], H0, law, CHI0, MS)[1] - g0 - eps * h0 @ d).max()

        for rem in (rem_e, rem_g):
            o, r = taylor_orders(rem, xv, d, eps0=1e-2)
            assert_second_order(o, r, floor=1e-14)


@pytest.mark.parametrize("law", LAWS, ids=IDS)
@pytest.mark.parametrize("nu", [12, 30])
def test_cell_kernel_taylor_and_small_field_limit_3d(rng, law, nu):
    """Residual and Jacobian of a P1-u or P2-u tet: second order; at a small field the cell is the
    linear law's (the 3D element's chi0 term), the gap shrinking as |H| (Froehlich) or |H|²
    (Langevin)."""
    for _ in range(2):
        xe = random_tet(rng)
        ue, pe = 0.01 * rng.standard_normal(nu), 0.3 * rng.standard_normal(10)
        H0 = np.array([0.2, -0.1, -0.5])
        e0, r0, K0, st = saturation_element_tet(xe, ue, pe, law, CHI0, MS, H0)
        assert st == OK
        np.testing.assert_allclose(K0, K0.T, atol=1e-12 * np.abs(K0).max())
        x0 = np.concatenate([ue, pe])
        d = rng.standard_normal(nu + 10)

        def rem(x, eps):
            y = x + eps * d
            return np.abs(saturation_element_tet(xe, y[:nu], y[nu:], law, CHI0, MS, H0)[1] - r0 - eps * K0 @ d).max()

        def rem_e(x, eps):
            y = x + eps * d
            return abs(saturation_element_tet(xe, y[:nu], y[nu:], law, CHI0, MS, H0)[0] - e0 - eps * r0 @ d)

        for f in (rem, rem_e):
            o, r = taylor_orders(f, x0, d, eps0=1e-2)
            assert_second_order(o, r, floor=1e-14)
    xe = random_tet(rng)
    ue, pe = 0.01 * rng.standard_normal(nu), rng.standard_normal(10)
    gaps = []
    for t in (1e-4, 5e-5):
        H0 = t * np.array([0.2, 0.0, -0.5])
        e_sat, _, _, st = saturation_element_tet(xe, ue, t * pe, law, CHI0, MS, H0)
        e1, _, _, st1 = element_energy_tet(xe, ue, t * pe, BEAM, _row(CHI0), H0)
        e0, _, _, st0 = element_energy_tet(xe, ue, t * pe, BEAM, _row(0.0), H0)
        assert (st, st1, st0) == (OK, OK, OK)
        gaps.append(abs(e_sat / (e1 - e0) - 1))
    # Froehlich: M = chi0 h (1 - chi0 h / Ms + ...), the gap is O(|H|); Langevin: M odd in h, O(|H|²)
    rate = 2.0 if law == FROEHLICH else 4.0
    assert gaps[0] < 1e-2 and gaps[0] / gaps[1] == pytest.approx(rate, rel=0.05), gaps

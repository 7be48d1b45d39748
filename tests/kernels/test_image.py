"""Kelvin image cells (kernels.image): Laplace energy and the circle's linear term."""
import numpy as np
import pytest
from tests.kernels.helpers import PARAMS, assert_second_order, random_cell, taylor_orders

from kernels.basis import p2_values
from kernels.constants import AIR_EXT, BAD_GEOMETRY, OK
from kernels.element import element_energy
from kernels.image import assemble_image_cells, image_cell, image_energy

H0 = np.array([0.3, -0.7])


def flags(edge):
    """on_circle flags of the local edge ``edge`` (-1: none; a tuple: several)."""
    f = np.zeros(3, dtype=np.int8)
    for k in np.atleast_1d(edge):
        if k >= 0:
            f[k] = 1
    return f


def cell(xe, pe, edge, H0, want_jac=True):
    re, Ke, be = np.zeros(6), np.zeros((6, 6)), np.zeros(6)
    e, st = image_cell(np.asarray(xe, float), np.asarray(pe, float), flags(edge), np.asarray(H0, float),
                       want_jac, re, Ke, be)
    return e, re, Ke, st


def test_laplace_part_is_the_air_energy_without_H0_and_u(rng):
    """-1/2 ∫|∇ψ|²: the production air kernel at u = 0, H0 = 0 gives the same energy, ψ residual
    and ψψ Jacobian (its moments are independent of this kernel's assembly of them)."""
    for _ in range(5):
        xe, _, pe = random_cell(rng)
        e, r, K, st = cell(xe, pe, -1, H0)
        ea, ra, Ka, sta = element_energy(xe, np.zeros(6), pe, AIR_EXT, PARAMS, np.zeros(2))
        assert st == OK and sta == OK
        assert e == pytest.approx(ea, rel=1e-12)
        np.testing.assert_allclose(r, ra[6:], rtol=0, atol=1e-12 * np.abs(ra[6:]).max())
        np.testing.assert_allclose(K, Ka[6:, 6:], rtol=0, atol=1e-12 * np.abs(Ka[6:, 6:]).max())
        assert e < 0                                 # -1/2 |∇ψ|² for a non-constant ψ
        # constants are in the null space (the gauge the image centre's psi = 0 fixes)
        assert np.abs(K @ np.ones(6)).max() < 1e-12 * np.abs(K).max()


@pytest.mark.parametrize("edge", [-1, 0, 1, 2, (0, 2)])
def test_image_cell_taylor(rng, edge):
    """Residual = gradient of the energy, Jacobian = gradient of the residual (second-order
    remainders); the circle's linear term enters the energy and the residual alike."""
    for _ in range(3):
        xe, _, pe = random_cell(rng)
        e0, r0, K0, _ = cell(xe, pe, edge, H0)
        d = rng.standard_normal(6)

        def rem_e(p, eps):
            return abs(cell(xe, p + eps * d, edge, H0)[0] - e0 - eps * r0 @ d)

        o, r = taylor_orders(rem_e, pe, d, eps0=1e-1)
        assert_second_order(o, r)
        # the energy is exactly quadratic: the Hessian term leaves round-off only
        eps = 0.1
        third = cell(xe, pe + eps * d, edge, H0)[0] - e0 - eps * r0 @ d - 0.5 * eps ** 2 * d @ K0 @ d
        assert abs(third) < 1e-12 * max(1.0, abs(e0))
        np.testing.assert_allclose(cell(xe, pe + d, edge, H0)[1], r0 + K0 @ d, atol=1e-12 * np.abs(r0).max())


def test_circle_term_is_the_boundary_integral(rng):
    """The linear term = -∫_edge ψ H0·n ds by a 6-point Gauss rule on the edge of the P2 ψ
    (n the outward normal), against the finite difference of the energy in H0 (it is linear in
    H0), and the other edges' terms are absent (negative control)."""
    xg, wg = np.polynomial.legendre.leggauss(6)
    t, w = 0.5 * (xg + 1), 0.5 * wg
    ref_pts = {0: lambda s: np.stack([s, 0 * s], 1), 1: lambda s: np.stack([1 - s, s], 1),
               2: lambda s: np.stack([0 * s, 1 - s], 1)}
    ends = {0: (0, 1), 1: (1, 2), 2: (2, 0)}
    for _ in range(3):
        xe, _, pe = random_cell(rng)
        e_lap = cell(xe, pe, -1, H0)[0]
        for edge in (0, 1, 2):
            a, b = ends[edge]
            tvec = xe[b] - xe[a]
            n_len = np.array([tvec[1], -tvec[0]])           # outward normal times edge length
            centroid = xe.mean(0)
            assert n_len @ (0.5 * (xe[a] + xe[b]) - centroid) > 0
            psi = p2_values(ref_pts[edge](t)) @ pe
            ref = -(w @ psi) * (H0 @ n_len)
            e = cell(xe, pe, edge, H0)[0]
            assert e - e_lap == pytest.approx(ref, rel=1e-12, abs=1e-14)
            # linear in H0: the difference quotient in H0 is the term itself
            h = 1e-3
            dq = (cell(xe, pe, edge, H0 * (1 + h))[0] - e) / h
            assert dq == pytest.approx(ref, rel=1e-9)
            other = (edge + 1) % 3
            a2, b2 = ends[other]
            t2 = xe[b2] - xe[a2]
            ref2 = -(w @ (p2_values(ref_pts[other](t)) @ pe)) * (H0 @ np.array([t2[1], -t2[0]]))
            assert abs(ref2 - ref) > 1e-6 * abs(ref)
            # two edges on the circle: the terms add
            assert cell(xe, pe, (edge, other), H0)[0] - e_lap == pytest.approx(ref + ref2, rel=1e-12, abs=1e-14)


def test_loops_sum_the_cells_and_flag_bad_geometry(rng):
    cells = [random_cell(rng) for _ in range(4)]
    xe = np.array([c[0] for c in cells])
    pe = np.array([c[2] for c in cells])
    edge = np.array([flags(k) for k in (-1, 0, 2, (1, 2))])
    rpos = np.arange(24, dtype=np.int64).reshape(4, 6)
    jpos = np.full((4, 6, 6), -1, dtype=np.int64)
    res = np.zeros(24)
    E, nb, fb = assemble_image_cells(xe, pe, edge, H0, rpos, jpos, res, np.zeros(1), False)
    ref = [cell(xe[i], pe[i], k, H0) for i, k in enumerate((-1, 0, 2, (1, 2)))]
    assert nb == 0 and fb == -1
    assert E == pytest.approx(sum(r[0] for r in ref), rel=1e-13)
    assert image_energy(xe, pe, edge, H0)[0] == pytest.approx(E, rel=1e-13)
    np.testing.assert_allclose(res, np.concatenate([r[1] for r in ref]), rtol=1e-13, atol=1e-15)
    bad = xe.copy()
    bad[2] = bad[2][[0, 2, 1]]                    # clockwise
    E, nb, fb = image_energy(bad, pe, edge, H0)
    assert nb == 1 and fb == 2 and E == np.inf
    assert cell(bad[2], pe[2], 0, H0)[3] == BAD_GEOMETRY


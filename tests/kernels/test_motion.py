"""Neo-Hookean mesh motion (kernels.motion): exact derivatives, the linear operator at u = 0,
frame invariance, the barrier, the batched loop."""
import numpy as np
import pytest
from tests.kernels.helpers import assert_second_order, random_cell, random_cell_p2, random_F, taylor_orders

from kernels.constants import NONPOSITIVE_J2, OK
from kernels.element import motion_element
from kernels.element_p2 import motion_element_p2
from kernels.motion import assemble_motion_cells_nh, motion_element_nh, neo_hookean_point


def _cell(rng, nu):
    xe, ue, _ = random_cell(rng) if nu == 6 else random_cell_p2(rng)
    return xe, ue


def test_point_energy_against_formula(rng):
    """W = μ/2 (F:F - 2 - 2 ln J) + λ/2 (ln J)², μ = λ = 1, written out here; P and A against
    difference quotients of it."""
    for _ in range(4):
        F = random_F(rng, scale=0.4)
        P, A = np.zeros(4), np.zeros((4, 4))
        W, st = neo_hookean_point(F.ravel(), True, P, A)
        J = np.linalg.det(F)
        assert st == OK
        assert W == pytest.approx(0.5 * (np.sum(F * F) - 2 - 2 * np.log(J)) + 0.5 * np.log(J) ** 2, rel=1e-13)
        h = 1e-6
        for f in range(4):
            d = np.zeros(4)
            d[f] = h
            Wp = neo_hookean_point(F.ravel() + d, True, np.zeros(4), np.zeros((4, 4)))[0]
            Wm = neo_hookean_point(F.ravel() - d, True, np.zeros(4), np.zeros((4, 4)))[0]
            assert (Wp - Wm) / (2 * h) == pytest.approx(P[f], rel=1e-7, abs=1e-9)
        np.testing.assert_allclose(A, A.T, atol=1e-14)


@pytest.mark.parametrize("nu", [6, 12], ids=["p1", "p2"])
def test_taylor(rng, nu):
    """Residual = gradient of the cell energy, Jacobian = its Hessian: order-2 remainders at states
    with large rotations; a perturbed Jacobian fails (negative control)."""
    for p_exp in (0.0, 1.0):
        xe, ue = _cell(rng, nu)
        e0, r0, K0, st = motion_element_nh(xe, ue, p_exp)
        assert st == OK
        d = 0.01 * rng.standard_normal(nu)
        at = lambda eps: motion_element_nh(xe, ue + eps * d, p_exp)
        o, r = taylor_orders(lambda _, eps: abs(at(eps)[0] - e0 - eps * r0 @ d), None, d, eps0=1e-1)
        assert_second_order(o, r)
        o, r = taylor_orders(lambda _, eps: np.abs(at(eps)[1] - r0 - eps * K0 @ d).max(), None, d, eps0=1e-1)
        assert_second_order(o, r)
        np.testing.assert_allclose(K0, K0.T, atol=1e-12 * np.abs(K0).max())
    Kw = K0.copy()
    Kw[1, 2] += 0.1 * np.abs(K0).max()
    o, _ = taylor_orders(lambda _, eps: np.abs(at(eps)[1] - r0 - eps * Kw @ d).max(), None, d, eps0=1e-1)
    assert o[-1] < 1.5, o


@pytest.mark.parametrize("nu", [6, 12], ids=["p1", "p2"])
def test_linear_operator_at_rest_and_frame_invariance(rng, nu):
    """At u = 0 the Hessian is the linear motion element (same stiffening); a rigid rotation by
    120 degrees costs no energy and no force, while the linear operator charges it."""
    xe, _ = _cell(rng, nu)
    lin = motion_element if nu == 6 else motion_element_p2
    for p_exp in (0.0, 1.0):
        _, r, K, st = motion_element_nh(xe, np.zeros(nu), p_exp)
        K_lin = lin(xe, np.zeros(nu), p_exp)[1]
        assert st == OK and not r.any()
        np.testing.assert_allclose(K, K_lin, atol=1e-13 * np.abs(K_lin).max())
    th = np.radians(120.0)
    Q = np.array([[np.cos(th), -np.sin(th)], [np.sin(th), np.cos(th)]])
    nodes = np.concatenate([xe, 0.5 * (xe[[0, 1, 2]] + xe[[1, 2, 0]])])[: nu // 2]
    u = (nodes @ Q.T - nodes + np.array([0.3, -0.2])).ravel()
    e, r, _, st = motion_element_nh(xe, u)
    assert st == OK and abs(e) < 1e-13 and np.abs(r).max() < 1e-12
    r_lin = lin(xe, u)[0]
    assert np.abs(r_lin).max() > 1.0


@pytest.mark.parametrize("nu", [6, 12], ids=["p1", "p2"])
def test_inverted_cell_and_loop(rng, nu):
    """An inverted cell is bad (NONPOSITIVE_J2) and adds nothing in the loop; the loop's rows are
    the cells' residuals at rpos."""
    cells = [_cell(rng, nu) for _ in range(3)]
    xe = np.array([c[0] for c in cells])
    ue = np.array([c[1] for c in cells])
    rpos = np.arange(3 * nu, dtype=np.int64).reshape(3, nu)
    jpos = np.arange(3 * nu * nu, dtype=np.int64).reshape(3, nu, nu)
    res, jac = np.zeros(3 * nu), np.zeros(3 * nu * nu)
    assert assemble_motion_cells_nh(xe, ue, 1.0, rpos, jpos, res, jac, True) == 0
    ref = [motion_element_nh(xe[i], ue[i]) for i in range(3)]
    np.testing.assert_allclose(res, np.concatenate([r[1] for r in ref]), rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(jac, np.concatenate([r[2].ravel() for r in ref]), rtol=1e-13, atol=1e-15)
    # mirror cell 1 through its first edge's line: det F < 0 everywhere
    x0, x1 = xe[1, 0], xe[1, 1]
    t = (x1 - x0) / np.linalg.norm(x1 - x0)
    Rm = 2 * np.outer(t, t) - np.eye(2)
    nodes = np.concatenate([xe[1], 0.5 * (xe[1, [0, 1, 2]] + xe[1, [1, 2, 0]])])[: nu // 2]
    ue[1] = ((nodes - x0) @ Rm.T + x0 - nodes).ravel()
    assert motion_element_nh(xe[1], ue[1])[3] == NONPOSITIVE_J2
    res[:] = 0.0
    assert assemble_motion_cells_nh(xe, ue, 1.0, rpos, jpos, res, jac, False) == 1
    assert not res[nu:2 * nu].any() and res[:nu].any()

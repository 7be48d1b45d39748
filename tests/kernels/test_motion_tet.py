"""Neo-Hookean mesh motion of tetrahedra (kernels.motion_tet): the point energy against its
formula, exact derivatives (Taylor, order 2) at large rotations, the linear 3D motion element at
u = 0, frame invariance, the barrier, the batched loop."""
import numpy as np
import pytest
from tests.kernels.helpers import assert_second_order, taylor_orders
from tests.kernels.helpers3d import random_F3, random_tet, rotation

from kernels.basis_tet import TET10_NODES
from kernels.constants import BAD_GEOMETRY, NONPOSITIVE_J2, NOT_FINITE, OK
from kernels.element_tet import motion_element_tet
from kernels.motion_tet import assemble_motion_cells_nh_tet, motion_element_nh_tet, neo_hookean_point3

U_DEGREES = (1, 2)


def nodes_of(xe, u_degree):
    """The P1 (4, 3) or P2 (10, 3) node coordinates of an affine tet (gmsh order)."""
    if u_degree == 1:
        return xe
    return np.array([xe[0] + (xe[1:] - xe[0]).T @ X for X in TET10_NODES])


def random_state(rng, xe, u_degree, scale=0.3):
    """u = (F - I) X + t at the nodes with a random F (large rotation, det F > 0.3), plus noise
    small enough that det F stays positive at every quadrature point."""
    X = nodes_of(xe, u_degree)
    F = random_F3(rng, scale=scale)
    u = X @ (F - np.eye(3)).T + 0.1 * rng.standard_normal(3)
    return (u + 0.005 * rng.standard_normal(X.shape)).ravel()


def point(F, want_hess=True):
    P, A = np.zeros(9), np.zeros((9, 9))
    W, st = neo_hookean_point3(np.ascontiguousarray(F, dtype=float).ravel(), want_hess, P, A, np.empty((3, 3)))
    return W, P, A, st


def test_point_energy_against_formula(rng):
    """W = μ/2 (F:F - 3 - 2 ln J) + λ/2 (ln J)², μ = λ = 1, written out here; P and A against
    central difference quotients of W and P; A symmetric."""
    for kind in ("general", "near_identity", "repeated", "triple"):
        F = random_F3(rng, scale=0.4, kind=kind)
        W, P, A, st = point(F)
        J = np.linalg.det(F)
        assert st == OK
        assert W == pytest.approx(0.5 * (np.sum(F * F) - 3 - 2 * np.log(J)) + 0.5 * np.log(J) ** 2,
                                  rel=1e-13, abs=1e-15)
        h = 1e-6
        for f in range(9):
            d = np.zeros(9)
            d[f] = h
            Wp, Pp, _, _ = point(F.ravel() + d)
            Wm, Pm, _, _ = point(F.ravel() - d)
            assert (Wp - Wm) / (2 * h) == pytest.approx(P[f], rel=1e-7, abs=1e-9)
            np.testing.assert_allclose((Pp - Pm) / (2 * h), A[:, f], rtol=1e-6, atol=1e-8)
        np.testing.assert_allclose(A, A.T, atol=1e-13 * np.abs(A).max())


def test_point_at_identity_is_small_strain():
    """At F = I: W = 0, P = 0 and A = μ (δ_ik δ_JL + δ_iL δ_Jk) + λ δ_iJ δ_kL (the small-strain
    tensor of the linear motion element)."""
    W, P, A, st = point(np.eye(3))
    assert st == OK and W == 0.0 and not P.any()
    d = np.eye(3)
    ref = (np.einsum("ik,JL->iJkL", d, d) + np.einsum("iL,Jk->iJkL", d, d)
           + np.einsum("iJ,kL->iJkL", d, d)).reshape(9, 9)
    np.testing.assert_allclose(A, ref, atol=1e-15)


@pytest.mark.parametrize("u_degree", U_DEGREES)
def test_taylor(rng, u_degree):
    """Residual = gradient of the cell energy, Jacobian = its Hessian: order-2 remainders at
    states with large rotations, p = 0 and 1; a perturbed Jacobian fails (negative control)."""
    for p_exp in (0.0, 1.0):
        xe = random_tet(rng)
        ue = random_state(rng, xe, u_degree)
        e0, r0, K0, st = motion_element_nh_tet(xe, ue, p_exp)
        assert st == OK
        d = 0.01 * rng.standard_normal(ue.size)
        at = lambda eps: motion_element_nh_tet(xe, ue + eps * d, p_exp)
        o, r = taylor_orders(lambda _, eps: abs(at(eps)[0] - e0 - eps * r0 @ d), None, d, eps0=1e-1)
        assert_second_order(o, r)
        o, r = taylor_orders(lambda _, eps: np.abs(at(eps)[1] - r0 - eps * K0 @ d).max(), None, d, eps0=1e-1)
        assert_second_order(o, r)
        np.testing.assert_allclose(K0, K0.T, atol=1e-12 * np.abs(K0).max())
    Kw = K0.copy()
    Kw[1, 2] += 0.1 * np.abs(K0).max()
    o, _ = taylor_orders(lambda _, eps: np.abs(at(eps)[1] - r0 - eps * Kw @ d).max(), None, d, eps0=1e-1)
    assert o[-1] < 1.5, o


@pytest.mark.parametrize("u_degree", U_DEGREES)
def test_linear_operator_at_rest_and_frame_invariance(rng, u_degree):
    """At u = 0 the Hessian is the linear 3D motion element (same stiffening; P2: the degree-5
    rule against its degree-2 rule, both exact for the quadratic integrand); a rigid motion
    (rotation by 120 degrees plus a translation) costs no energy and no force, while the linear
    operator charges it."""
    xe = random_tet(rng)
    n = 12 if u_degree == 1 else 30
    for p_exp in (0.0, 1.0, 2.0):
        e, r, K, st = motion_element_nh_tet(xe, np.zeros(n), p_exp)
        K_lin = motion_element_tet(xe, np.zeros(n), p_exp)[1]
        assert st == OK and e == 0.0 and not r.any()
        np.testing.assert_allclose(K, K_lin, atol=1e-13 * np.abs(K_lin).max())
    Q = rotation(rng.standard_normal(3), np.radians(120.0))
    X = nodes_of(xe, u_degree)
    u = (X @ Q.T - X + np.array([0.3, -0.2, 0.1])).ravel()
    e, r, _, st = motion_element_nh_tet(xe, u)
    assert st == OK and abs(e) < 1e-13 and np.abs(r).max() < 1e-12
    assert np.abs(motion_element_tet(xe, u)[0]).max() > 1.0


@pytest.mark.parametrize("u_degree", U_DEGREES)
def test_uniform_stretch_energy(rng, u_degree):
    """A uniform F = diag(s1, s2, s3): E = |T|^(1-p) W(F) exactly (every point of the rule sees the
    same F), for P1 and P2 interpolation of the same affine field."""
    xe = random_tet(rng)
    s = np.array([1.3, 0.8, 1.1])
    X = nodes_of(xe, u_degree)
    u = (X * (s - 1.0)).ravel()
    vol = np.linalg.det((xe[1:] - xe[0]).T) / 6
    J = s.prod()
    W = 0.5 * (np.sum(s * s) - 3 - 2 * np.log(J)) + 0.5 * np.log(J) ** 2
    for p in (0.0, 1.0):
        e, _, _, st = motion_element_nh_tet(xe, u, p)
        assert st == OK and e == pytest.approx(vol ** (1 - p) * W, rel=1e-12)


@pytest.mark.parametrize("u_degree", U_DEGREES)
def test_bad_cells_and_loop(rng, u_degree):
    """Bad cells (inverted map, det F <= 0 at a point, NaN dofs, a mis-oriented reference tet) are
    flagged and add nothing in the loop; the loop's rows are the cells' residuals and Jacobians at
    rpos/jpos, and without the Jacobian it leaves jac alone."""
    nu = 12 if u_degree == 1 else 30
    xe = np.array([random_tet(rng) for _ in range(3)])
    ue = np.array([random_state(rng, xe[i], u_degree) for i in range(3)])
    rpos = np.arange(3 * nu, dtype=np.int64).reshape(3, nu)
    jpos = np.arange(3 * nu * nu, dtype=np.int64).reshape(3, nu, nu)
    res, jac = np.zeros(3 * nu), np.zeros(3 * nu * nu)
    assert assemble_motion_cells_nh_tet(xe, ue, 1.0, rpos, jpos, res, jac, True) == 0
    ref = [motion_element_nh_tet(xe[i], ue[i]) for i in range(3)]
    np.testing.assert_allclose(res, np.concatenate([r[1] for r in ref]), rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(jac, np.concatenate([r[2].ravel() for r in ref]), rtol=1e-13, atol=1e-15)
    # the mirror image through the plane z = z0 of cell 1: det F = -1 everywhere
    X = nodes_of(xe[1], u_degree)
    mirrored = X.copy()
    mirrored[:, 2] = 2 * X[:, 2].mean() - X[:, 2]
    ue[1] = (mirrored - X).ravel()
    assert motion_element_nh_tet(xe[1], ue[1])[3] == NONPOSITIVE_J2
    res[:] = 0.0
    jac0 = jac.copy()
    assert assemble_motion_cells_nh_tet(xe, ue, 1.0, rpos, jpos, res, jac, False) == 1
    assert not res[nu:2 * nu].any() and res[:nu].any() and (jac == jac0).all()
    u_nan = ue[0].copy()
    u_nan[3] = np.nan
    assert motion_element_nh_tet(xe[0], u_nan)[3] == NOT_FINITE
    assert motion_element_nh_tet(xe[0][[1, 0, 2, 3]], ue[0])[3] == BAD_GEOMETRY


def test_p2_barrier_at_an_interior_point(rng):
    """P2: a midside node pushed across the opposite face makes det F <= 0 at some rule points
    while the vertices do not move (the P1 part is the identity): the cell is flagged."""
    xe = random_tet(rng)
    X = nodes_of(xe, 2)
    u = np.zeros((10, 3))
    # edge node 4 (edge (0, 1)) pushed far along the edge's normal through the tet
    c = xe.mean(axis=0)
    u[4] = 3.0 * (c - X[4]) / np.linalg.norm(c - X[4]) * np.linalg.norm(xe[1] - xe[0])
    assert motion_element_nh_tet(xe, u.ravel())[3] == NONPOSITIVE_J2
    assert motion_element_tet(xe, u.ravel())[2] == OK

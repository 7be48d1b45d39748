"""3D tet kernels: basis, rules, element Taylor tests, uniform states, patch test, rigid-body
modes, mesh motion, mass, bad cells."""
import itertools
import math

import numpy as np
import pytest
from tests.kernels.helpers import KIND_IDS, KINDS, PARAMS, assert_second_order, taylor_orders
from tests.kernels.helpers3d import point3_ref, random_F3, random_tet

from kernels.basis_tet import TET10_EDGES, TET10_NODES, tet_p2_grads, tet_p2_values
from kernels.constants import (AIR_PAPER, BAD_GEOMETRY, BEAM, NONPOSITIVE_J2, NOT_FINITE, OK,
                               P_GAMMA, param_row)
from kernels.constitutive3d import point_energy3d
from kernels.element_tet import element_energy_tet, motion_element_tet
from kernels.mass_tet import element_mass_tet, mass_reference_tet
from kernels.quadrature import composite_tet_rule, tet_rule

H0 = np.array([0.05, -0.02, 0.3])
U_DEGREES = (1, 2)


def nodes_of(xe, u_degree):
    """Reference-to-physical P1 (4, 3) or P2 (10, 3) node coordinates of an affine tet."""
    if u_degree == 1:
        return xe
    return np.array([xe[0] + (xe[1:] - xe[0]).T @ X for X in TET10_NODES])


def affine_state(rng, xe, u_degree, D, t=None):
    """u = D X + t interpolated at the u nodes; ψ = k·X at the P2 nodes: uniform F = I + D, g = k."""
    t = rng.standard_normal(3) * 0.1 if t is None else t
    X = nodes_of(xe, u_degree)
    ue = (X @ D.T + t).ravel()
    k = rng.standard_normal(3)
    pe = nodes_of(xe, 2) @ k
    return ue, pe, k


def random_state(rng, xe, u_degree):
    D = 0.2 * rng.standard_normal((3, 3))
    ue, pe, _ = affine_state(rng, xe, u_degree, D)
    n = ue.size
    return ue + 0.01 * 0.3 * rng.standard_normal(n), pe + 0.05 * rng.standard_normal(10)


# ------------------------------------------------------------------ basis and rules
@pytest.mark.parametrize("composite", (False, True))
def test_tet_rules_exact(composite):
    fact = math.factorial
    for deg in (1, 2, 5):
        pts, w = composite_tet_rule(deg, 1) if composite else tet_rule(deg)
        assert abs(w.sum() - 1 / 6) < 1e-16 and (w > 0).all()
        L = np.c_[1 - pts.sum(1), pts]
        for d in range(deg + 2):
            err = max(abs(w @ np.prod(L ** np.array(al), axis=1)
                          - np.prod([fact(a) for a in al]) / fact(d + 3))
                      for al in itertools.product(range(d + 1), repeat=4) if sum(al) == d)
            if d <= deg:
                assert err < 1e-16, (deg, d, err)
            else:
                assert err > 1e-9, (deg, d, err)    # negative control: the next degree is not exact


def test_tet_p2_basis():
    N = tet_p2_values(TET10_NODES)
    assert np.allclose(N, np.eye(10), atol=1e-15)
    pts = np.random.default_rng(0).uniform(0, 0.3, (7, 3))
    assert np.allclose(tet_p2_values(pts).sum(1), 1.0) and np.allclose(tet_p2_grads(pts).sum(2), 0.0)
    # gradients against central differences of the values
    h = 1e-6
    for k in range(3):
        e = np.zeros(3)
        e[k] = h
        fd = (tet_p2_values(pts + e) - tet_p2_values(pts - e)) / (2 * h)
        assert np.abs(fd - tet_p2_grads(pts)[:, k]).max() < 1e-8
    for m, (a, b) in enumerate(TET10_EDGES):
        assert np.allclose(TET10_NODES[4 + m], 0.5 * (TET10_NODES[a] + TET10_NODES[b]))


# ------------------------------------------------------------------ element Taylor
@pytest.mark.parametrize("kind", KINDS, ids=KIND_IDS)
@pytest.mark.parametrize("u_degree", U_DEGREES)
def test_element_taylor(rng, kind, u_degree):
    for _ in range(2):
        xe = random_tet(rng)
        ue, pe = random_state(rng, xe, u_degree)
        x = np.r_[ue, pe]
        nu = ue.size
        d = rng.standard_normal(x.size)

        def ev(y):
            e, r, K, st = element_energy_tet(xe, y[:nu], y[nu:], kind, PARAMS, H0)
            assert st == OK
            return e, r, K

        e0, r0, K0 = ev(x)
        assert_second_order(*taylor_orders(lambda x, eps: abs(ev(x + eps * d)[0] - e0 - eps * r0 @ d), x, d))
        assert_second_order(*taylor_orders(lambda x, eps: np.linalg.norm(ev(x + eps * d)[1] - r0 - eps * K0 @ d),
                                           x, d))
        assert np.array_equal(K0, K0.T)
        # residual only: same residual
        e1, r1, _, st = element_energy_tet(xe, ue, pe, kind, PARAMS, H0, want_jac=False)
        assert st == OK and e1 == e0 and np.array_equal(r1, r0)


@pytest.mark.parametrize("kind", KINDS, ids=KIND_IDS)
@pytest.mark.parametrize("u_degree", U_DEGREES)
def test_element_energy_matches_numpy_reference(rng, kind, u_degree):
    """Cell energy of a non-uniform state against an independent numpy evaluation of the
    formulas (SVD polar) at the points of the same rule, plus γ Σ_a u_z,a ∫N_a."""
    xe = random_tet(rng)
    ue, pe = random_state(rng, xe, u_degree)
    pts, w = tet_rule(2 if u_degree == 1 else 5)
    Jinv = np.linalg.inv((xe[1:] - xe[0]).T)
    det = np.linalg.det((xe[1:] - xe[0]).T)
    ref = 0.0
    for X, wq in zip(pts, w):
        dNp = tet_p2_grads(X[None])[0].T @ Jinv                    # (10, 3) physical
        dNu = dNp if u_degree == 2 else np.array([[-1, -1, -1], [1, 0, 0], [0, 1, 0], [0, 0, 1.0]]) @ Jinv
        F = np.eye(3) + ue.reshape(-1, 3).T @ dNu
        ref += wq * det * point3_ref(F, pe @ dNp, H0, PARAMS, kind)
    if kind == BEAM:
        intN = np.full(4, 0.25) if u_degree == 1 else np.r_[[-0.05] * 4, [0.2] * 6]
        ref += PARAMS[P_GAMMA] * det / 6 * intN @ ue[2::3]
    e, _, _, st = element_energy_tet(xe, ue, pe, kind, PARAMS, H0)
    assert st == OK and abs(e - ref) < 1e-13 * max(1, abs(ref))


@pytest.mark.parametrize("kind", KINDS, ids=KIND_IDS)
@pytest.mark.parametrize("u_degree", U_DEGREES)
def test_uniform_state_energy_is_volume_times_point(rng, kind, u_degree):
    """Affine u, linear ψ: cell energy = |T| e(F, g) + γ |T| u_z(centroid) (beam), and the
    F-gradient maps to the residual as |T| ∂e/∂F ∇N_a (exact for the rule used)."""
    for fk in ("general", "repeated"):
        xe = random_tet(rng)
        F = random_F3(rng, 0.3, fk)
        ue, pe, k = affine_state(rng, xe, u_degree, F - np.eye(3))
        vol = np.linalg.det((xe[1:] - xe[0]).T) / 6
        e_pt, gr, _, st = point_energy3d(F, k, H0, PARAMS, kind)
        assert st == OK
        e, r, _, st = element_energy_tet(xe, ue, pe, kind, PARAMS, H0)
        uz_c = (nodes_of(xe, 1) @ (F - np.eye(3)).T).mean(0)[2] + (ue[2] - (xe[0] @ (F - np.eye(3)).T)[2])
        grav = PARAMS[P_GAMMA] * vol * uz_c if kind == BEAM else 0.0
        assert st == OK and abs(e - vol * e_pt - grav) < 1e-12 * max(1, abs(e))
        # ψ residual of a uniform state: Σ_b r_ψb = 0 (∫∇N_b sums to zero), and the ψ
        # residual dotted with the nodal values of a linear function ℓ·X is |T| ∂e/∂g·ℓ
        nu = ue.size
        ell = rng.standard_normal(3)
        assert abs(r[nu:] @ (nodes_of(xe, 2) @ ell) - vol * gr[9:] @ ell) < 1e-11 * max(1, np.abs(r).max())
        # u residual against an affine virtual displacement B X: |T| P:B (+ gravity work)
        Bv = rng.standard_normal((3, 3))
        du = (nodes_of(xe, u_degree) @ Bv.T).ravel()
        gwork = PARAMS[P_GAMMA] * vol * (nodes_of(xe, 1) @ Bv.T).mean(0)[2] if kind == BEAM else 0.0
        assert abs(r[:nu] @ du - vol * gr[:9] @ Bv.ravel() - gwork) < 1e-11 * max(1, np.abs(r).max())


@pytest.mark.parametrize("kind", KINDS, ids=KIND_IDS)
def test_linear_p2_equals_p1(rng, kind):
    """A linear P2 displacement (midpoints = edge averages): energy, Pᵀ r and Pᵀ K P of the P2
    cell equal the P1 cell's (F constant: both rules integrate the cell exactly)."""
    P = np.zeros((30, 12))
    for a in range(4):
        P[3 * a:3 * a + 3, 3 * a:3 * a + 3] = np.eye(3)
    for m, (a, b) in enumerate(TET10_EDGES):
        for i in range(3):
            P[3 * (4 + m) + i, [3 * a + i, 3 * b + i]] = 0.5
    T = np.zeros((40, 22))
    T[:30, :12] = P
    T[30:, 12:] = np.eye(10)
    for _ in range(2):
        xe = random_tet(rng)
        u1, pe = random_state(rng, xe, 1)
        e1, r1, K1, st1 = element_energy_tet(xe, u1, pe, kind, PARAMS, H0)
        for degree in (2, 5):
            e2, r2, K2, st2 = element_energy_tet(xe, P @ u1, pe, kind, PARAMS, H0, degree=degree)
            assert st1 == st2 == OK and abs(e2 - e1) < 1e-13 * max(1, abs(e1))
            assert np.allclose(T.T @ r2, r1, atol=1e-12 * np.abs(r1).max())
            assert np.allclose(T.T @ K2 @ T, K1, atol=1e-11 * np.abs(K1).max())


# ------------------------------------------------------------------ patch assembly
def cube_patch(n, jitter, rng):
    """[0, 1]³ split into n³ cubes of 6 tets each (positively oriented); interior vertices
    jittered. Returns (X (nv, 3), tets (ne, 4))."""
    g = np.linspace(0, 1, n + 1)
    X = np.array([[x, y, z] for x in g for y in g for z in g])
    idx = lambda i, j, k: (i * (n + 1) + j) * (n + 1) + k  # noqa: E731
    tets = []
    for i, j, k in itertools.product(range(n), repeat=3):
        c = [idx(i + a, j + b, k + d) for a, b, d in itertools.product((0, 1), repeat=3)]
        # Kuhn split along the diagonal 0-7: paths through the cube corners
        for perm in itertools.permutations(range(3)):
            v = [0]
            cur = [0, 0, 0]
            for ax in perm:
                cur[ax] = 1
                v.append(cur[0] * 4 + cur[1] * 2 + cur[2])
            tets.append([c[m] for m in v])
    tets = np.array(tets)
    inner = np.all((X > 1e-9) & (X < 1 - 1e-9), axis=1)
    X = X + jitter / n * rng.uniform(-1, 1, X.shape) * inner[:, None]
    for t in tets:
        if np.linalg.det((X[t[1:]] - X[t[0]]).T) < 0:
            t[[1, 2]] = t[[2, 1]]
    return X, tets


def p2_numbering(tets, nv):
    """Global P2 node numbers (ne, 10): vertices, then one number per edge."""
    edges = {}
    out = np.empty((len(tets), 10), dtype=np.int64)
    for e, t in enumerate(tets):
        out[e, :4] = t
        for m, (a, b) in enumerate(TET10_EDGES):
            key = (min(t[a], t[b]), max(t[a], t[b]))
            out[e, 4 + m] = edges.setdefault(key, nv + len(edges))
    return out, edges


def patch_nodes(X, tets):
    p2, edges = p2_numbering(tets, len(X))
    Xall = np.concatenate([X, np.array([0.5 * (X[a] + X[b]) for a, b in edges])])
    return p2, Xall


def assemble_patch(X, tets, u_degree, uvals, psivals, kinds, params, H0=H0):
    """Dense global (residual, Jacobian, n_u, P2 nodes, P2 numbering, energy); u interleaved 3 per
    node, then ψ per P2 node; cell e has kind kinds[e % len(kinds)]."""
    p2, Xall = patch_nodes(X, tets)
    nun = len(X) if u_degree == 1 else len(Xall)
    nu = 3 * nun
    n = nu + len(Xall)
    res = np.zeros(n)
    jac = np.zeros((n, n))
    energy = 0.0
    for e, t in enumerate(tets):
        un = t if u_degree == 1 else p2[e]
        dofs = np.r_[(3 * un[:, None] + np.arange(3)).ravel(), nu + p2[e]]
        ee, r, K, st = element_energy_tet(X[t], uvals[un].ravel(), psivals[p2[e]], kinds[e % len(kinds)], params, H0)
        assert st == OK
        energy += ee
        res[dofs] += r
        jac[np.ix_(dofs, dofs)] += K
    return res, jac, nu, Xall, p2, energy


@pytest.mark.parametrize("u_degree", U_DEGREES)
def test_patch_test(rng, u_degree):
    """Affine u and linear ψ on a jittered patch of tets, homogeneous beam material with field
    and remanence, no gravity: the residual vanishes at every interior node (u and ψ), and
    every cell's stress is the point kernel's."""
    X, tets = cube_patch(2, 0.3, rng)
    params = PARAMS.copy()
    params[P_GAMMA] = 0.0
    F = random_F3(rng, 0.25)
    k = rng.standard_normal(3)
    _, Xall = patch_nodes(X, tets)
    un = X if u_degree == 1 else Xall
    res, _, nu, Xall, _, _ = assemble_patch(X, tets, u_degree, un @ (F - np.eye(3)).T, Xall @ k, [BEAM], params)
    interior = lambda P: np.all((P > 1e-9) & (P < 1 - 1e-9), axis=1)  # noqa: E731
    iu = np.flatnonzero(interior(un))
    ip = np.flatnonzero(interior(Xall))
    assert len(iu) >= 1 and len(ip) >= 1
    scale = np.abs(res).max()
    assert np.abs(res[:nu].reshape(-1, 3)[iu]).max() < 1e-12 * scale
    assert np.abs(res[nu:][ip]).max() < 1e-12 * scale
    # negative control: a non-affine displacement leaves interior residuals
    res2, *_ = assemble_patch(X, tets, u_degree, un @ (F - np.eye(3)).T + 0.01 * np.sin(3 * un),
                              Xall @ k, [BEAM], params)
    assert np.abs(res2[:nu].reshape(-1, 3)[iu]).max() > 1e-6 * scale


@pytest.mark.parametrize("u_degree", U_DEGREES)
def test_rigid_body_modes_at_rest(rng, u_degree):
    """Elastic Jacobian (u-u block) of a free patch at rest: 6 zero eigenvalues (3 translations,
    3 rotations), the rest positive; the magnetic block is -∫|∇ψ|², null only on constants."""
    X, tets = cube_patch(1, 0.0, rng)
    params = param_row(150.0, 1.6, 0.0, 0.0, 1.0, G_ratio=1.0)
    _, Xall = patch_nodes(X, tets)
    nun = len(X) if u_degree == 1 else len(Xall)
    res, jac, nu, *_ = assemble_patch(X, tets, u_degree, np.zeros((nun, 3)), np.zeros(len(Xall)), [BEAM],
                                        params, H0=np.zeros(3))
    assert np.abs(res).max() < 1e-13
    ev = np.linalg.eigvalsh(jac[:nu, :nu])
    lmax = ev.max()
    assert np.sum(np.abs(ev) < 1e-10 * lmax) == 6
    assert ev[6] > 1e-4 * lmax and ev[0] > -1e-10 * lmax
    evp = np.linalg.eigvalsh(jac[nu:, nu:])
    assert np.sum(np.abs(evp) < 1e-12) == 1 and evp[-2] < 0
    assert np.abs(jac[:nu, nu:]).max() < 1e-13       # no coupling at rest without a field


@pytest.mark.parametrize("u_degree", U_DEGREES)
def test_assembled_taylor(rng, u_degree):
    """Assembled over a jittered patch with all three kinds mixed: the global residual is the
    gradient of the total energy and the global Jacobian the gradient of the residual."""
    X, tets = cube_patch(1, 0.0, rng)
    X = X + 0.05 * rng.uniform(-1, 1, X.shape)
    _, Xall = patch_nodes(X, tets)
    un = X if u_degree == 1 else Xall
    u = un @ (0.1 * rng.standard_normal((3, 3))).T + 0.003 * rng.standard_normal(un.shape)
    psi = Xall @ rng.standard_normal(3) + 0.02 * rng.standard_normal(len(Xall))
    nu = u.size
    kinds = list(KINDS)

    def ev(y):
        return assemble_patch(X, tets, u_degree, y[:nu].reshape(-1, 3), y[nu:], kinds, PARAMS)

    x = np.r_[u.ravel(), psi]
    r0, K0, *_, e0 = ev(x)
    d = rng.standard_normal(x.size)
    assert_second_order(*taylor_orders(lambda x, eps: abs(ev(x + eps * d)[5] - e0 - eps * r0 @ d), x, d))
    assert_second_order(*taylor_orders(lambda x, eps: np.linalg.norm(ev(x + eps * d)[0] - r0 - eps * K0 @ d), x, d))


# ------------------------------------------------------------------ mesh motion, mass
@pytest.mark.parametrize("u_degree", U_DEGREES)
def test_motion_element(rng, u_degree):
    xe = random_tet(rng)
    X = nodes_of(xe, u_degree)
    ue = 0.1 * rng.standard_normal(X.size)
    r, K, st = motion_element_tet(xe, ue)
    assert st == OK and np.allclose(K, K.T, atol=1e-12 * np.abs(K).max()) and np.allclose(r, K @ ue)
    ev = np.linalg.eigvalsh(0.5 * (K + K.T))
    assert np.sum(np.abs(ev) < 1e-10 * ev.max()) == 6 and ev[6] > 1e-6 * ev.max()
    # the affine strain energy: uᵀ K u = |T|^(1-p) (λ tr(D)² + μ (2 |sym D|²)) for u = D X
    D = rng.standard_normal((3, 3))
    u = (X @ D.T).ravel()
    vol = np.linalg.det((xe[1:] - xe[0]).T) / 6
    for p in (0.0, 1.0):
        _, K, _ = motion_element_tet(xe, u, p)
        S = 0.5 * (D + D.T)
        assert abs(u @ K @ u - vol ** (1 - p) * (np.trace(D) ** 2 + 2 * np.sum(S * S))) < 1e-11 * abs(u @ K @ u)


@pytest.mark.parametrize("u_degree", U_DEGREES)
def test_mass(rng, u_degree):
    xe = random_tet(rng)
    vol = np.linalg.det((xe[1:] - xe[0]).T) / 6
    M = element_mass_tet(xe, u_degree, rho=2.5)
    assert abs(M.sum() - 3 * 2.5 * vol) < 1e-14 and np.allclose(M, M.T)
    assert np.linalg.eigvalsh(M).min() > 0
    mref = mass_reference_tet(u_degree)
    if u_degree == 1:
        assert np.allclose(mref, (1 + np.eye(4)) / 120, atol=1e-17)
    else:      # row sums: ∫N_vertex = -1/20 vol, ∫N_edge = 1/5 vol (reference volume 1/6)
        assert np.allclose(mref.sum(1), np.r_[[-1 / 120] * 4, [1 / 30] * 6], atol=1e-16)
    bad = xe[[1, 0, 2, 3]]
    with pytest.raises(ValueError):
        element_mass_tet(bad, u_degree)


# ------------------------------------------------------------------ bad cells
@pytest.mark.parametrize("u_degree", U_DEGREES)
def test_bad_cells(rng, u_degree):
    xe = random_tet(rng)
    ue, pe = random_state(rng, xe, u_degree)
    assert element_energy_tet(xe[[1, 0, 2, 3]], ue, pe, BEAM, PARAMS, H0)[3] == BAD_GEOMETRY
    assert motion_element_tet(xe[[1, 0, 2, 3]], ue)[2] == BAD_GEOMETRY
    X = nodes_of(xe, u_degree)
    inv = (X @ (np.diag([1.0, 1.0, -1.5]) - np.eye(3)).T).ravel()        # F = diag(1, 1, -0.5)
    for kind in KINDS:
        assert element_energy_tet(xe, inv, pe, kind, PARAMS, H0)[3] == NONPOSITIVE_J2
    u_nan = ue.copy()
    u_nan[4] = np.nan
    assert element_energy_tet(xe, u_nan, pe, AIR_PAPER, PARAMS, H0)[3] == NOT_FINITE
    p_inf = pe.copy()
    p_inf[0] = np.inf
    assert element_energy_tet(xe, ue, p_inf, AIR_PAPER, PARAMS, H0)[3] == NOT_FINITE

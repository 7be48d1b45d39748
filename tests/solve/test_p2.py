"""P2 displacement (``u_degree = 2``): bending accuracy, rank independence, agreement with P1."""
import numpy as np
import pytest

from maepetsc.solve import quantities
from maepetsc.fem.spaces import build_spaces
from maepetsc.solve.problem import Cantilever
from tests.helpers import assert_partitioned
from tests.solve.helpers import SMALL, PETSc, beam_formula_mm, cfg, solved_case, tip_uz_mm

# Richardson extrapolation of P1 at h_beam 0.125, 0.0625, 0.03125 mm (up to 2e6 dofs), model.md's
# box 60 60 90, sample 4 fitted (README "P1 vs P2"; estimated errors 0.005 / 0.006 mm)
P1_EXTRAPOLATED_M40 = -21.524
P1_EXTRAPOLATED_P40 = 7.1006


def test_p2_spaces_layout_and_bcs():
    """Vertex u dofs keep the P1 numbering; clamped/outer edge nodes are fixed; motion rows skip beam edges."""
    c = cfg(**SMALL)
    case = solved_case(c | {"H0": 0.0, "gravity": False})
    m = case.mesh
    s1, s2 = build_spaces(m), build_spaces(m, u_degree=2)
    nv, ne = s2.n_vertices, s2.n_edges
    assert s2.cell_dofs.shape == (m.n_cells, 18) and s2.n_raw == 3 * nv + 3 * ne
    np.testing.assert_array_equal(s2.cell_dofs[:, :6], s1.cell_dofs[:, :6])
    np.testing.assert_array_equal(s2.fixed[:2 * nv], s1.fixed[:2 * nv])
    np.testing.assert_array_equal(s2.motion_row[:2 * nv], s1.motion_row[:2 * nv])
    xm = m.points[s2.edges].mean(axis=1)[:, 0]
    eu = s2.u_edge_dofs(np.arange(ne))
    assert s2.fixed[eu[xm <= 0]].all()
    assert (s2.fixed[eu[:, 0]] == s2.fixed[eu[:, 1]]).all()
    beam_e = np.unique(s2.cell_edges[m.region == 0])
    assert not s2.motion_row[eu[beam_e]].any()
    free_air_e = np.setdiff1d(np.flatnonzero(~s2.fixed[eu[:, 0]]), beam_e)
    assert s2.motion_row[eu[free_air_e]].all()
    po = s2.psi_offset
    np.testing.assert_array_equal(s2.fixed[po:], s1.fixed[2 * nv:])
    case.destroy()


def test_p2_small_sag_much_closer_to_beam_formula():
    """Sag of 6 um at h_beam 1 mm: P1 is 7.3% too stiff (measured), P2 0.56%."""
    errs = {}
    for deg in (1, 2):
        c = cfg(**(SMALL | {"h_beam": 1.0, "u_degree": deg}))
        case = solved_case(c)
        errs[deg] = tip_uz_mm(case) / beam_formula_mm(c) - 1
        top = quantities.state_summary(case, case.X).top_surface_mm
        assert len(top) >= 61
        case.destroy()
    assert abs(errs[2]) < 0.01, errs
    assert abs(errs[2]) < 0.2 * abs(errs[1]), errs


@pytest.mark.mpi
def test_p2_one_and_two_ranks_agree(comm):
    c = cfg(sample=4, params="fitted", H0=-20e3, h_beam=1.25, box=[20.0, 20.0, 30.0], u_degree=2)
    world = solved_case(c)
    assert_partitioned(world.asm.cell_part, comm, beam=world.mesh.region == 0)
    self_ = solved_case(c, comm=PETSc.COMM_SELF, mesh=world.mesh)
    a, b = tip_uz_mm(world), tip_uz_mm(self_)
    assert abs(a / b - 1) < 1e-8, (a, b, comm.size)


@pytest.mark.slow
def test_p2_and_p1_converge_to_the_same_tip():
    """Sample 4 fitted, box 60 60 90, P2 at h_beam 1 and 0.5 mm against P1's Richardson
    extrapolation (-21.524 mm at -40 kA/m, observed order 1.6; 7.1006 mm at +40 kA/m, order
    1.7). Measured P2: -21.4927 / -21.5015 mm (0.14 / 0.10 %), 7.0635 / 7.0805 mm (0.52 / 0.28
    %); P2 at 0.0625 mm (1.06e6 dofs): -21.5183 / 7.0969 mm, P1 at 0.03125 mm (1.98e6 dofs):
    -21.5188 / 7.0980 mm. Without the first air layer's
    traction (spaces.traction_fold) P2 was -21.405 / -21.422 (0.5 %) and 6.910 / 6.996 (1.5 %)."""
    for H0, ref, tol in ((-40e3, P1_EXTRAPOLATED_M40, 0.002), (40e3, P1_EXTRAPOLATED_P40, 0.005)):
        tips = {}
        for h in (1.0, 0.5):
            c = cfg(sample=4, params="fitted", H0=H0, h_beam=h, box=[60.0, 60.0, 90.0], u_degree=2)
            case = solved_case(c)
            tips[h] = tip_uz_mm(case)
            case.destroy()
        assert abs(tips[0.5] / ref - 1) < tol, (H0, tips)
        assert abs(tips[0.5] / ref - 1) <= abs(tips[1.0] / ref - 1), (H0, tips)


def test_p2_interpolation_between_degrees():
    """interpolate_raw between P1 and P2 states keeps the vertex values (linear field exact)."""
    from maepetsc.fem.transfer import interpolate_raw

    c = cfg(**SMALL | {"h_beam": 1.0, "gravity": False})
    case = solved_case(c)
    m = case.mesh
    s1, s2 = build_spaces(m), build_spaces(m, u_degree=2)
    nv = s1.n_vertices
    lin = np.stack([1e-3 * m.points[:, 0], 2e-3 * m.points[:, 1]], axis=1).ravel()
    r1 = np.zeros(s1.fixed.size)
    r1[:2 * nv] = lin
    r2 = interpolate_raw(m, r1, nv, m, s2)
    free = ~s2.fixed[:2 * nv]
    np.testing.assert_allclose(r2[:2 * nv][free], lin[free], atol=1e-12)
    eu = s2.u_edge_dofs(np.arange(s2.n_edges))
    mid = m.points[s2.edges].mean(axis=1)
    exp = np.stack([1e-3 * mid[:, 0], 2e-3 * mid[:, 1]], axis=1)
    ok = ~s2.fixed[eu[:, 0]]
    np.testing.assert_allclose(r2[eu][ok], exp[ok], atol=1e-12)
    back = interpolate_raw(m, r2, nv, m, s1)
    np.testing.assert_allclose(back[:2 * nv][free], lin[free], atol=1e-12)
    case.destroy()


def _residual_raw(case, raw):
    """Assembled residual rows (energy and motion) of ``case`` at the raw state, in raw numbering."""
    asm = case.asm
    own = asm.num.raw_of_global[asm.rstart:asm.rend]
    X = case.X.duplicate()
    X.setArray(raw[own])
    res, n_bad = asm.evaluate(X, False)
    assert n_bad == 0
    out = np.zeros(case.spaces.fixed.size)
    out[own] = res
    X.destroy()
    return out


@pytest.mark.parametrize("fold", [True, False])
def test_p2_beam_equations_equal_p1_on_p1_states(fold):
    """For a displacement and a virtual displacement in P1 (P2 midside values = edge means)
    and the same P2 potential, the P2 beam equations with the first air layer folded in
    (spaces.traction_fold) do the same virtual work as P1's, to round-off; without the fold
    the soft-magnetic traction the first air layer's midside nodes take is missing."""
    c1 = cfg(sample=4, params="fitted", H0=40e3, h_beam=1.0, box=[20.0, 20.0, 30.0])
    p1 = Cantilever(c1, PETSc, comm=PETSc.COMM_SELF)
    p2 = Cantilever(c1 | {"u_degree": 2}, PETSc, comm=PETSc.COMM_SELF, mesh=p1.mesh)
    for case in (p1, p2):
        case.set_load(1.0, 40e3)
    if not fold:
        p2.asm.fold = None
    m, s1, s2 = p1.mesh, p1.spaces, p2.spaces
    nv, ne = s1.n_vertices, s2.n_edges
    X = m.points / p1.scales.ell_m
    rng = np.random.default_rng(3)
    ramp = np.clip(X[:, 0] - 0.2, 0.0, None)            # zero near the clamp (x < 2 mm)
    u = 0.02 * ramp[:, None] * np.stack([np.sin(X[:, 1] + 1.0), np.cos(0.3 * X[:, 0])], axis=1)
    psi = 0.05 * rng.standard_normal(nv + ne)
    r1 = np.zeros(s1.fixed.size)
    r1[:2 * nv] = u.ravel()
    r1[2 * nv:] = psi
    E = s2.edges
    r2 = np.zeros(s2.fixed.size)
    r2[:2 * nv] = u.ravel()
    r2[2 * nv:2 * nv + 2 * ne] = (0.5 * (u[E[:, 0]] + u[E[:, 1]])).ravel()
    r2[s2.psi_offset:] = psi
    for s, r in ((s1, r1), (s2, r2)):
        r[s.fixed] = 0.0
    f1, f2 = _residual_raw(p1, r1), _residual_raw(p2, r2)
    beam_v = np.flatnonzero(s1.beam_vertex)
    w = (rng.standard_normal((nv, 2)) * (ramp > 0)[:, None])
    w[~s1.beam_vertex] = 0.0
    work1 = float(f1[:2 * nv].reshape(-1, 2)[beam_v].ravel() @ w[beam_v].ravel())
    beam_e = np.unique(s2.cell_edges[m.region == 0])
    w_e = 0.5 * (w[E[beam_e, 0]] + w[E[beam_e, 1]])
    work2 = float(f2[:2 * nv].reshape(-1, 2)[beam_v].ravel() @ w[beam_v].ravel()
                  + f2[2 * nv:2 * nv + 2 * ne].reshape(-1, 2)[beam_e].ravel() @ w_e.ravel())
    rel = abs(work2 / work1 - 1)
    if fold:
        assert rel < 1e-10, (work1, work2)
    else:
        assert rel > 1e-4, (work1, work2)
    p2.destroy()
    p1.destroy()

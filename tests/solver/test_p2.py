"""P2 displacement (``u_degree = 2``): bending accuracy, rank independence, agreement with P1."""
import numpy as np
import pytest

from maepetsc import postprocess
from maepetsc.spaces import build_spaces
from tests.solver.helpers import PETSc, cfg, solved_case
from tests.solver.test_solver import SMALL, beam_formula_mm, tip_uz_mm

P1_EXTRAPOLATED_M40 = -21.519   # README convergence table (model.md box 60 60 90), Richardson of P1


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
        top = postprocess.state_summary(case, case.X)["top_surface_mm"]
        assert len(top) >= 61
        case.destroy()
    assert abs(errs[2]) < 0.01, errs
    assert abs(errs[2]) < 0.2 * abs(errs[1]), errs


@pytest.mark.mpi
def test_p2_one_and_two_ranks_agree(comm):
    c = cfg(sample=4, params="fitted", H0=-20e3, h_beam=1.25, box=[20.0, 20.0, 30.0], u_degree=2)
    world = solved_case(c)
    self_ = solved_case(c, comm=PETSc.COMM_SELF, mesh=world.mesh)
    a, b = tip_uz_mm(world), tip_uz_mm(self_)
    assert abs(a / b - 1) < 1e-8, (a, b, comm.size)


@pytest.mark.slow
def test_p2_and_p1_converge_to_the_same_tip():
    """Sample 4 fitted, -40 kA/m, box 60 60 90. Measured P2 tips: h_beam 1.0 -21.4046 mm,
    0.5 -21.4225 mm (P1 at 0.5: -20.9612, 2.6% off); the P1 extrapolation is -21.519."""
    tips = {}
    for h in (1.0, 0.5):
        c = cfg(sample=4, params="fitted", H0=-40e3, h_beam=h, box=[60.0, 60.0, 90.0], u_degree=2)
        case = solved_case(c)
        tips[h] = tip_uz_mm(case)
        case.destroy()
    assert abs(tips[0.5] / P1_EXTRAPOLATED_M40 - 1) < 0.005, tips
    assert abs(tips[0.5] - tips[1.0]) < 0.01 * abs(tips[0.5]), tips


def test_p2_interpolation_between_degrees():
    """interpolate_raw between P1 and P2 states keeps the vertex values (linear field exact)."""
    from maepetsc.transfer import interpolate_raw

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

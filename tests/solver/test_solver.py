"""The solver against analytic limits, rank independence and Newton's quadratic convergence."""
import numpy as np
import pytest

from maepetsc import mesh as meshmod
from maepetsc import postprocess
from tests.solver.helpers import PETSc, cfg, observed_orders, solved_case

L, A = 0.06, 0.005


def tip_uz_mm(case):
    return postprocess.state_summary(case, case.X)["tip_uz_mm"]


def beam_only(mesh):
    """The beam cells alone; psi pinned on the clamped face (no field: Mr = chi0 = H0 = 0)."""
    keep = np.flatnonzero(mesh.region == 0)
    used = np.unique(mesh.cells[keep])
    new = -np.ones(mesh.n_vertices, dtype=np.int64)
    new[used] = np.arange(len(used))
    pts = mesh.points[used]
    cells = new[mesh.cells[keep]]
    # edges on x = 0 play the role of 'outer' (u and psi fixed there; u is clamped anyway)
    e = np.sort(np.concatenate([cells[:, [0, 1]], cells[:, [1, 2]], cells[:, [2, 0]]]), axis=1)
    e = np.unique(e, axis=0)
    on0 = (np.abs(pts[e[:, 0], 0]) < 1e-12) & (np.abs(pts[e[:, 1], 0]) < 1e-12)
    return meshmod.Mesh(pts, cells, np.zeros(len(cells), dtype=np.int8), e[on0])


SMALL = dict(sample=1, Mr=0.0, chi0=0.0, H0=0.0, rho=1.0, h_beam=0.5)


def beam_formula_mm(c):
    """Eq. 1 (Euler-Bernoulli, plane stress, nu = 1/2) with the Timoshenko shear term a^2/(k L^2), k = 5/6."""
    from maepetsc.config import material

    m = material(c)
    eb = m["rho"] * 9.81 * L ** 4 / (2 * m["G"] * A ** 2)
    return -1e3 * eb * (1 + A ** 2 / (5 / 6 * L ** 2))


@pytest.mark.mpi
def test_small_gravity_sag_matches_beam_formula():
    """Sag of 0.06 mm (rho = 1 kg/m^3): geometric nonlinearity ~1e-6, so the error is P1 bending
    discretisation (measured 1.6% at h = 1 mm, 0.5% at 0.5 mm, first order in h^2 ... see note)."""
    c = cfg(**SMALL)
    uz = tip_uz_mm(solved_case(c))
    ref = beam_formula_mm(c)
    assert abs(uz / ref - 1) < 0.01, (uz, ref)


def test_extension_air_adds_no_stiffness():
    c = cfg(**SMALL)
    full = solved_case(c)
    alone = solved_case(c, mesh=beam_only(full.mesh))
    a, b = tip_uz_mm(full), tip_uz_mm(alone)
    assert abs(a / b - 1) < 1e-9, (a, b)
    ref = beam_formula_mm(c)
    assert abs(a / ref - 1) == pytest.approx(abs(b / ref - 1), abs=1e-9)


def test_paper_air_stiffens_the_beam():
    """The paper model's A W air is a real stiffness: the sag shrinks, by more for larger A."""
    base = tip_uz_mm(solved_case(cfg(**SMALL)))
    s4 = tip_uz_mm(solved_case(cfg(**SMALL, air="paper", A=1e-4)))
    s5 = tip_uz_mm(solved_case(cfg(**SMALL, air="paper", A=1e-5)))
    assert abs(s4) < abs(s5) < abs(base)


@pytest.mark.mpi
@pytest.mark.parametrize("H0", [40e3, -40e3])
def test_newton_converges_quadratically_sample4(H0):
    c = cfg(sample=4, params="fitted", H0=H0, h_beam=1.0)
    case = solved_case(c)
    hist = case.solver.history
    assert hist[-1] < 1e-9 * hist[0] or hist[-1] < 1e-10
    orders = [p for p in observed_orders(hist) if np.isfinite(p)]
    # the last orders before the round-off floor: quadratic (2), asserted >= 1.7
    assert max(orders[-2:]) >= 1.7, (hist, orders)


@pytest.mark.mpi
def test_one_and_two_ranks_agree(comm):
    c = cfg(sample=4, params="fitted", H0=-20e3, h_beam=1.0)
    world = solved_case(c)
    self_ = solved_case(c, comm=PETSc.COMM_SELF, mesh=world.mesh)
    a, b = tip_uz_mm(world), tip_uz_mm(self_)
    assert abs(a / b - 1) < 1e-8, (a, b, comm.size)

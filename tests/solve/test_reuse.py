"""Reused factorizations (-newton_refactor_its N): the same solution with fewer factorizations."""
import pytest

from maepetsc.post import perf
from maepetsc.solve.problem import Cantilever
from tests.solve.helpers import PETSc, cfg, tip_uz_mm, user_options

C = dict(sample=4, params="fitted", H0=-20e3, h_beam=1.0)


def path(c, **options):
    """Gravity then H0 with ``options``: (tip uz mm, Newton its, numeric factorizations, Krylov its)."""
    perf.begin(PETSc)
    with user_options(**options):
        case = Cantilever(c, PETSc)
    try:
        n0 = perf.events(PETSc, case.mpi)["numeric_factorization"]["count"]
        its = case.solve_gravity()[1]
        its += case.follow_H0([c["H0"]])[1][1]
        n = perf.events(PETSc, case.mpi)["numeric_factorization"]["count"] - n0
        return tip_uz_mm(case), its, n, case.solver.n_krylov
    finally:
        case.destroy()


@pytest.mark.mpi
@pytest.mark.parametrize("air", ["extension", "paper"])
def test_reused_factorizations_reach_the_same_tip(air, comm):
    """Exact Newton: one factorization per iteration and no Krylov iterations (the control);
    with reuse fewer factorizations than Newton iterations and the tip to the solver's tolerance
    (measured differences below 1e-8 mm)."""
    c = cfg(**C, air=air)
    tip0, its0, n0, k0 = path(c)
    assert n0 == its0 and k0 == 0, (its0, n0, k0)
    tip1, its1, n1, k1 = path(c, newton_refactor_its=3)
    assert abs(tip1 - tip0) < 1e-6, (tip0, tip1)
    assert n1 < its1 and k1 > 0, (its1, n1, k1)


def test_the_tangent_is_solved_to_its_own_tolerance():
    """With a Krylov solve the tangent dX/dt stops at -continuation_tangent_rtol: a tighter one
    costs more Krylov iterations in the tangents, and the tip is the same to the solver's tolerance."""
    c = cfg(**C)
    out = {}
    for rtol in (1e-12, 1e-3):
        with user_options(newton_refactor_its=3, continuation_tangent_rtol=rtol):
            case = Cantilever(c, PETSc)
        try:
            case.solve_gravity()
            case.follow_H0([c["H0"]])
            out[rtol] = (tip_uz_mm(case), case.solver.n_tangent, case.solver.n_tangent_krylov)
        finally:
            case.destroy()
    (t_tight, n_tight, k_tight), (t_loose, n_loose, k_loose) = out[1e-12], out[1e-3]
    assert n_tight > 0 and n_loose > 0
    assert k_tight / n_tight > k_loose / n_loose, out
    assert abs(t_tight - t_loose) < 1e-6, out

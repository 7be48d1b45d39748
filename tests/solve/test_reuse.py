"""Reused factorizations (-newton_refactor_its N; by default along the extension model's load paths
in 2D and for Newton from a guess): the same solution with fewer factorizations."""
import pytest

from maepetsc.solve import perf
from maepetsc.solve import loadpath, modes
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
    tip0, its0, n0, k0 = path(c, newton_refactor_its=0)
    assert n0 == its0 and k0 == 0, (its0, n0, k0)
    tip1, its1, n1, k1 = path(c, newton_refactor_its=3)
    assert abs(tip1 - tip0) < 1e-6, (tip0, tip1)
    assert n1 < its1 and k1 > 0, (its1, n1, k1)


@pytest.mark.mpi
def test_default_along_a_path_per_air_model(comm):
    """The extension model reuses factorizations along its path by default (``REFACTOR_ITS``),
    refactoring at the first Newton iteration of every load step: the same load steps, Newton
    iterations and tip as exact Newton, fewer factorizations (at least one per load step). The
    paper model factors at every Newton iteration."""
    from maepetsc.solve import newton
    assert newton.REFACTOR_ITS == {"extension": 3, "paper": 0}
    c = cfg(**C)
    perf.begin(PETSc)
    case = Cantilever(c, PETSc)
    try:
        assert case.solver.refactor_its == 3
        n0 = perf.events(PETSc, case.mpi)["numeric_factorization"]["count"]
        steps, its = case.solve_gravity()[:2]
        (_, (h_steps, h_its, _)) = case.follow_H0([c["H0"]])
        n = perf.events(PETSc, case.mpi)["numeric_factorization"]["count"] - n0
        tip = tip_uz_mm(case)
    finally:
        case.destroy()
    tip0, its0, n0_exact, _ = path(c, newton_refactor_its=0)
    assert its + h_its == its0, (its + h_its, its0)
    assert abs(tip - tip0) < 1e-6, (tip, tip0)
    assert steps + h_steps <= n < its0, (steps + h_steps, n, its0)
    paper = Cantilever(cfg(**C, air="paper"), PETSc)
    try:
        assert paper.solver.refactor_its == 0 and paper.solver.P is paper.solver.J
    finally:
        paper.destroy()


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


def two_level(c, **options):
    """The two-level solve of ``c`` with ``options``, then its bending frequencies: (tip uz mm, Newton
    its on the real mesh, their numeric factorizations, Krylov its, [f1, f2] Hz)."""
    with user_options(**options):
        case = Cantilever(c, PETSc)
    try:
        states = loadpath.coarse_path_states(c, PETSc, [c["H0"]])
        perf.begin(PETSc)
        n0 = perf.events(PETSc, case.mpi)["numeric_factorization"]["count"]
        res = loadpath.run_branches(case, loadpath.branches_of([c["H0"]]), guesses=states)
        n = perf.events(PETSc, case.mpi)["numeric_factorization"]["count"] - n0
        assert res.fallbacks == 0
        f, _ = modes.bending_frequencies(case)
        return tip_uz_mm(case), res.iterations, n, case.solver.n_krylov, f
    finally:
        case.destroy()


@pytest.mark.mpi
def test_newton_from_a_guess_reuses_the_first_factor(comm):
    """Newton from the coarse path's guess keeps its first factor (``REFACTOR_ITS_FROM_GUESS``): one
    factorization for all its iterations here; exact Newton (``-newton_refactor_its 0``) factors
    at every iteration. The same tip to the solver's tolerance, and the modal analysis that shares
    the solver's factor gives the same frequencies."""
    c = cfg(**dict(C, h_beam=0.5, path_h_beam=1.0))
    assert loadpath.two_level(c)
    tip0, its0, n0, k0, f0 = two_level(c, newton_refactor_its=0)
    tip1, its1, n1, k1, f1 = two_level(c)
    assert n0 == its0 and k0 == 0, (its0, n0, k0)
    assert n1 < its1 and k1 > 0, (its1, n1, k1)
    assert abs(its1 - its0) <= 1, (its0, its1)
    assert abs(tip1 - tip0) < 1e-6, (tip0, tip1)
    assert f0[0] and f1 == pytest.approx(f0, rel=1e-8), (f0, f1)


@pytest.mark.mpi
def test_each_coarse_state_is_interpolated_once(monkeypatch, comm):
    """Along the branches from guesses, each coarse state is interpolated onto the real mesh once
    (the increments reuse the previous field's and the gravity state's), with the same fields as
    interpolating both states of every increment afresh. ``mpi``: also on 2 ranks."""
    c = cfg(**dict(C, h_beam=0.5, path_h_beam=1.0))
    targets = [-20e3, 0.0, 20e3]
    states = loadpath.coarse_path_states(c, PETSc, targets)
    calls = []
    interpolated, correct_at = loadpath._interpolated, loadpath.correct_at

    def counted(case, state):
        calls.append(state)
        return interpolated(case, state)

    def afresh(case, guesses, H0, prev=None, onto=None):
        mine = {}
        try:
            return correct_at(case, guesses, H0, prev, mine)
        finally:
            for v in mine.values():
                v.destroy()

    def tips():
        case = Cantilever(c, PETSc)
        out = {}
        try:
            res = loadpath.run_branches(case, loadpath.branches_of(targets), guesses=states,
                                        on_point=lambda kind, p: out.setdefault(p.H0, tip_uz_mm(case)))
            assert res.fallbacks == 0 and not res.failed
            return out
        finally:
            case.destroy()

    monkeypatch.setattr(loadpath, "_interpolated", counted)
    once = tips()
    assert len(calls) == len(targets), len(calls)
    calls.clear()
    monkeypatch.setattr(loadpath, "correct_at", afresh)
    twice = tips()
    assert len(calls) == 2 * len(targets) - 1, len(calls)      # the gravity state's field has no increment
    # the same to round-off (equal on 1 rank; 2 ranks' parallel factorization and sums differ at 1e-14)
    assert sorted(once) == sorted(targets) and once == pytest.approx(twice, rel=1e-12), (once, twice)

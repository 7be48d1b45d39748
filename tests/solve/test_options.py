"""Each Newton solver's PETSc options prefix: defaults only under it and only while it is set up,
the user's options win, the coarse path tuned apart from the case's own solver."""
import pytest

from maepetsc.solve import mumps, newton
from maepetsc.solve.continuation import ContinuationError
from maepetsc.solve.loadpath import COARSE_PREFIX, coarse_path_states
from maepetsc.solve.problem import Cantilever
from tests.solve.helpers import PETSc, cfg, user_options

# sample 4 fitted, a small two-level case (path mesh 1 mm under a 0.8 mm case mesh)
C = dict(sample=4, params="fitted", H0=-10e3, h_beam=0.8, path_h_beam=1.0)


def factor_icntl(solver, i):
    return solver.snes.getKSP().getPC().getFactorMatrix().getMumpsIcntl(i)


@pytest.mark.mpi
@pytest.mark.parametrize("prefix", ["", COARSE_PREFIX])
def test_defaults_apply_under_the_prefix_and_leave_the_database(prefix, comm):
    case = Cantilever(cfg(**C), PETSc, options_prefix=prefix)
    try:
        snes = case.solver.snes
        assert snes.getOptionsPrefix() == prefix
        rtol, atol, stol, max_it = snes.getTolerances()
        d = newton.DEFAULT_OPTIONS
        assert (rtol, atol, stol, max_it) == (d["snes_rtol"], d["snes_atol"], d["snes_stol"], d["snes_max_it"])
        assert case.solver.fused          # the basic line search's fused residual and Jacobian
        opts = PETSc.Options()
        for p in ("", COARSE_PREFIX):
            assert not any(opts.hasName(p + k) for k in d), p
    finally:
        case.destroy()


@pytest.mark.mpi
def test_the_users_option_wins_and_stays(comm):
    with user_options(snes_rtol=1e-6, coarse_snes_max_it=3):
        main = Cantilever(cfg(**C), PETSc)
        coarse = Cantilever(cfg(**C), PETSc, options_prefix=COARSE_PREFIX)
        try:
            assert main.solver.snes.getTolerances()[0] == 1e-6
            assert main.solver.snes.getTolerances()[3] == newton.DEFAULT_OPTIONS["snes_max_it"]
            assert coarse.solver.snes.getTolerances()[0] == newton.DEFAULT_OPTIONS["snes_rtol"]
            assert coarse.solver.snes.getTolerances()[3] == 3
            assert PETSc.Options().getReal("snes_rtol") == 1e-6
        finally:
            main.destroy()
            coarse.destroy()


@pytest.mark.mpi
def test_a_coarse_option_stops_only_the_coarse_path(comm):
    """-coarse_snes_max_it 0 stops the coarse path, not the case's solver; -snes_max_it 0 the
    reverse (negative control of both)."""
    c = cfg(**C)
    targets = [c["H0"]]
    with user_options(coarse_snes_max_it=0):
        with pytest.raises(ContinuationError):
            coarse_path_states(c, PETSc, targets)
        case = Cantilever(c, PETSc)
        try:
            case.solve_gravity()
            assert case.gravity_factor == 1.0
        finally:
            case.destroy()
    with user_options(snes_max_it=0):
        states = coarse_path_states(c, PETSc, targets)
        assert c["H0"] in states
        case = Cantilever(c, PETSc)
        try:
            with pytest.raises(ContinuationError):
                case.solve_gravity()
        finally:
            case.destroy()


@pytest.mark.mpi
def test_mumps_icntls_on_the_factor_per_prefix(comm):
    """ICNTL(8) = 0 (no scaling) and, in 2D, ICNTL(7) = ORDERING (AMF) on the factor on any
    number of ranks; a prefixed user option changes only its solver's factor."""
    c = cfg(**C)
    with user_options(coarse_mat_mumps_icntl_8=77):
        main = Cantilever(c, PETSc)
        coarse = Cantilever(c, PETSc, options_prefix=COARSE_PREFIX)
        try:
            for case in (main, coarse):
                case.set_load(0.25, 0.0)
                ok, _, reason = case.solver.solve(case.X)
                assert ok, reason
            assert factor_icntl(main.solver, 8) == mumps.SCALING
            assert factor_icntl(coarse.solver, 8) == 77
            assert factor_icntl(main.solver, 7) == mumps.ORDERING
            assert factor_icntl(coarse.solver, 7) == mumps.ORDERING
            assert not PETSc.Options().hasName("mat_mumps_icntl_8")
        finally:
            main.destroy()
            coarse.destroy()


def test_mumps_ordering_by_dimension_and_ranks():
    """AMF in 2D on any number of ranks and in 3D on more than one; MUMPS' own choice (no
    ICNTL(7)) for 3D on one rank, where PORD's factor of the tetrahedra has less fill."""
    for ranks in (1, 2, 4):
        assert mumps.mumps_defaults(ranks, False, dim=2)["mat_mumps_icntl_7"] == mumps.ORDERING
        assert mumps.mumps_defaults(ranks, True, dim=2)["mat_mumps_icntl_8"] == mumps.SCALING
    assert "mat_mumps_icntl_7" not in mumps.mumps_defaults(1, False, dim=3)
    assert mumps.mumps_defaults(2, False, dim=3)["mat_mumps_icntl_7"] == mumps.ORDERING

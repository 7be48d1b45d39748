"""Performance accounting: the factorization events of both air models are counted and timed."""
import pytest

from maepetsc.cli.commands import run_solve
from tests.solve.helpers import PETSc, cfg


@pytest.mark.parametrize("air", ["extension", "paper"])
def test_factorization_times_are_read_for_lu_and_cholesky(air):
    """LU (extension air) and LDL^T (paper air: PETSc's Cholesky events) both reach timings_s."""
    result = run_solve(cfg(air=air, H0=-5e3, h_beam=1.25, box=[20.0, 20.0, 30.0], path_h_beam=0.0),
                       PETSc, lambda s: None)
    result.case.destroy()
    res = result.data
    tm, counts = res["timings_s"], res["counts"]
    assert counts["numeric_factorization"] >= res["newton_iterations"] > 0
    assert counts["symbolic_factorization"] >= 1
    assert tm["numeric_factorization_s"] > 0.0 and tm["symbolic_factorization_s"] > 0.0
    assert tm["triangular_solve_s"] > 0.0

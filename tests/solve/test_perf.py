"""Performance accounting: the factorization events of both air models are counted and timed."""
import pytest

from maepetsc.solve import driver
from tests.solve.helpers import PETSc, cfg


@pytest.mark.parametrize("air", ["extension", "paper"])
def test_factorization_times_are_read_for_lu_and_cholesky(air):
    """LU (extension air) and LDL^T (paper air: PETSc's Cholesky events) both reach timings_s."""
    result = driver.solve(cfg(air=air, H0=-5e3, h_beam=1.25, box=[20.0, 20.0, 30.0], path_h_beam=0.0),
                           PETSc, lambda s: None)
    result.case.destroy()
    res = result.result.to_json()
    tm, counts = res["timings_s"], res["counts"]
    # this solve's own: at most one per Newton iteration and tangent (fewer where Newton's fast
    # phase keeps the factor), whatever ran before in the process
    assert 0 < counts["numeric_factorization"] <= res["newton_iterations"] + counts["tangent_solves"]
    assert counts["symbolic_factorization"] >= 1
    assert tm["numeric_factorization_s"] > 0.0 and tm["symbolic_factorization_s"] > 0.0
    assert tm["triangular_solve_s"] > 0.0

"""bench scaling3d's fits and table (synthetic rows: the solves themselves are the benchmark)."""
import pytest

from maepetsc.bench import scaling3d


def _row(solver, ranks, dofs, t, rss):
    return {"solver": solver, "h_beam_mm": 1.0, "ranks": ranks, "dofs": dofs, "load_steps": 8, "newton_iterations": 43,
            "tip_uz_mm": -25.0, "tip_ux_mm": -4.0, "krylov_per_newton_mean": 25.0 if solver == "fieldsplit" else None,
            "krylov_per_newton_max": 31 if solver == "fieldsplit" else None, "total_s": t, "cpu_s_per_rank": [t] * ranks,
            "linear_solve_s": 0.5 * t, "assembly_s": 1.0, "numeric_factorization_s": 0.0,
            "peak_rss_MB_per_rank": [rss] * ranks, "load_average_before": [5.0, 5.0, 5.0],
            "load_average_after": [6.0, 6.0, 6.0], "command": "python -m maepetsc solve --dim 3"}


def test_fits_recover_power_laws_per_solver_and_ranks():
    rows = [_row("lu", 1, n, 1e-6 * n ** 2, 1e-3 * n ** 1.5) for n in (5e4, 1e5, 2e5)]
    rows += [_row("fieldsplit", 2, n, 1e-3 * n ** 1.1, 1e-2 * n) for n in (5e4, 2e5)]
    f = scaling3d.fits(rows)
    assert f["lu/1"]["total_s"] == pytest.approx(2.0) and f["lu/1"]["peak_rss_MB"] == pytest.approx(1.5)
    assert f["fieldsplit/2"]["linear_solve_s"] == pytest.approx(1.1) and f["fieldsplit/2"]["points"] == 2
    md = scaling3d.scaling3d_markdown({"runs": rows, "fits": f})
    assert md.count("\n| lu | 1 |") == 3 and "| fieldsplit/2 | 2 | 1.1 | 1.1 | 1.0 |" in md
    assert "25.0 (31)" in md and "| - |" in md          # Krylov its only for the iterative solver

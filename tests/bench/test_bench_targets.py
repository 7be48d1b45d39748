"""`python -m maepetsc bench kernels / solve / orderings / step3d` at small sizes: what they
report is what they measured (the solve's tip is the API's, the orderings the same state, the
3D step's linear system solved). No timed assertions."""
import json

import pytest

from maepetsc.bench.solve import SOLVE_CASE
from tests.helpers import run_cli, serial_only


@serial_only
def test_bench_kernels_small():
    p, _ = run_cli(["bench", "kernels", "--n-elements", "2000"])
    assert p.returncode == 0, p.stderr
    r = json.loads(p.stdout)
    assert r["n_elements"] == 2000
    for k in ("elements_per_second", "residual_only_elements_per_second", "energy_only_elements_per_second"):
        assert r[k] > 0, (k, r)
    assert r["compile_s"] >= 0 and r["quadrature_points"] > 0 and r["kinds"]


@serial_only
def test_bench_solve_small():
    """One run (h_beam 2.5 mm, 1 rank, the whole load path on the mesh): its dofs and tip are those
    of the same case solved by the API (1e-10); the time fractions lie in (0, 1)."""
    import maepetsc
    from maepetsc.bench.solve import bench_solve

    res = bench_solve(h_beam_mm=(2.5,), ranks=(1,), modes=(("path", 0.0),), log=lambda s: None)
    (row,) = res["runs"]
    r = maepetsc.solve_case(**SOLVE_CASE, h_beam=2.5, path_h_beam=0.0)
    assert (row["mode"], row["h_beam_mm"], row["ranks"], row["dofs"]) == ("path", 2.5, 1, r.dofs)
    assert row["tip_uz_mm"] == pytest.approx(r.tip_uz_mm, rel=1e-10) and row["tip_uz_mm"] < -1.0
    assert row["load_steps"] == r.load_steps and row["newton_iterations"] == r.newton_iterations
    assert 0 < row["assembly_fraction"] < 1 and 0 < row["linear_solve_fraction"] < 1


ORDERINGS = """
output = "unused"
timeout_s = 300.0
[case]
sample = 4
params = "fitted"
H0 = -20000.0
box = [20.0, 20.0, 30.0]
path_h_beam = 0.0
[orderings]
h_beam = 2.5
ranks = [1]
icntl_7 = [0, 2]
parallel = []
"""


@serial_only
def test_bench_orderings_small(tmp_path):
    """Two MUMPS orderings (AMD, AMF) on 1 rank: the report names them as used, and both solve to
    the same tip (an ordering changes the factors' fill, not the state: 1e-8)."""
    cfg = tmp_path / "orderings.toml"
    cfg.write_text(ORDERINGS)
    out = tmp_path / "out"
    p, _ = run_cli(["bench", "orderings", str(cfg), "-o", str(out)], timeout=600)
    assert p.returncode == 0, p.stderr[-3000:] + p.stdout[-3000:]
    res = json.loads((out / "orderings.json").read_text())
    assert not res["failed"] and len(res["runs"]) == 2, res["failed"]
    a, b = res["runs"]
    assert [r["option"] for r in res["runs"]] == ["ICNTL(7)=0 (AMD)", "ICNTL(7)=2 (AMF)"]
    assert [r["mumps"]["ordering"] for r in res["runs"]] == ["AMD", "AMF"]
    assert a["dofs"] == b["dofs"] and a["tip_uz_mm"] == pytest.approx(b["tip_uz_mm"], rel=1e-8)
    assert a["numeric_factorization_each_s"] > 0 and a["mumps"]["factor_entries"] > 0
    md = (out / "orderings.md").read_text()
    assert "| 1 | ICNTL(7)=0 (AMD) | AMD |" in md and "| 1 | ICNTL(7)=2 (AMF) | AMF |" in md


@serial_only
def test_bench_step3d_small():
    """The first Newton step of the 3D case at h_beam 5 mm on 1 rank with LU: the linear system is
    solved (relative residual below 1e-10) and the row carries its dofs and time."""
    from maepetsc.bench.scaling3d import bench_step3d

    res = bench_step3d(h_beam_mm=(5.0,), ranks=(1,), solvers=("lu",), log=lambda s: None)
    (row,) = res["runs"]
    assert (row["solver"], row["h_beam_mm"], row["ranks"]) == ("lu", 5.0, 1)
    assert row["dofs"] > 1000 and row["solve_s"] > 0 and row["krylov_iterations"] is None
    assert row["relative_residual"] < 1e-10, row
    assert len(row["peak_rss_MB_per_rank"]) == 1

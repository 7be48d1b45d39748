"""`python -m maepetsc bench scaling` on a tiny configuration: JSON content, table, plot.

No timed assertions: the speed targets of the issue are benchmarks, not tests.
"""
import json
import math
import os
import subprocess
import sys

import pytest
from mpi4py import MPI
from maepetsc.solve import petsc
from tests.helpers import ROOT

serial_only = pytest.mark.skipif(MPI.COMM_WORLD.size > 1, reason="the benchmark launches mpirun itself")

TINY = """
output = "unused"
h_beam = [1.25, 0.8]
ranks = [1, 2]
write_fields = true
timeout_s = 300.0
[case]
sample = 4
params = "fitted"
H0 = -20000.0
box = [20.0, 20.0, 30.0]
path_h_beam = 2.0
"""

PHASES = ("mesh", "distribution", "compile", "coarse_path", "transfer", "residual", "symbolic_factorization",
          "numeric_factorization", "triangular_solve", "output", "total")


def _run_bench(what: str, text: str, d):
    """``python -m maepetsc bench WHAT FILE -o d/out`` with the config ``text``: (out dir, stdout)."""
    cfg = d / f"{what}.toml"
    cfg.write_text(text)
    out = d / "out"
    p = subprocess.run([sys.executable, "-m", "maepetsc", "bench", what, str(cfg), "-o", str(out)], cwd=ROOT,
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr[-3000:] + p.stdout[-3000:]
    return out, p.stdout


@pytest.fixture(scope="module")
def bench(tmp_path_factory):
    out, stdout = _run_bench("scaling", TINY, tmp_path_factory.mktemp("bench"))
    return out, json.loads((out / "bench.json").read_text()), stdout


@serial_only
def test_bench_scaling_json(bench):
    out, res, stdout = bench
    assert not res["failed"], res["failed"]
    runs = res["runs"]
    assert sorted((r["h_beam_mm"], r["ranks"]) for r in runs) == [(0.8, 1), (0.8, 2), (1.25, 1), (1.25, 2)]
    for n in (1, 2):
        rows = sorted((r for r in runs if r["ranks"] == n), key=lambda r: -r["h_beam_mm"])
        assert rows[0]["dofs"] < rows[1]["dofs"]                       # finer mesh, more dofs
    for r in runs:
        for k in PHASES:
            assert r["phases_s"][k] > 0, (k, r["phases_s"])
        assert r["phases_s"]["jacobian"] >= 0 and r["phases_s"]["other"] >= 0
        assert r["newton_iterations"] >= 1
        # one MUMPS analysis on the real mesh; Newton from the coarse guess keeps its first factor
        # as GMRES' preconditioner (refactoring only when GMRES slows down)
        assert r["counts"]["symbolic_factorization"] == 1
        assert 1 <= r["counts"]["numeric_factorization"] < r["newton_iterations"], r["counts"]
        assert r["counts"]["krylov_iterations"] >= r["newton_iterations"], r["counts"]
        # with full Newton steps every Jacobian comes from the preceding residual's element loop
        assert r["counts"]["jacobians_from_the_residual_loop"] == r["counts"]["jacobian_evaluations"]
        assert len(r["peak_rss_MB_per_rank"]) == r["ranks"] and min(r["peak_rss_MB_per_rank"]) > 0
        assert r["mumps"]["factor_entries"] > 0
        assert r["load_average_before"]
    # the same answer on 1 and 2 ranks
    for h in (1.25, 0.8):
        a, b = (next(r for r in runs if r["h_beam_mm"] == h and r["ranks"] == n) for n in (1, 2))
        assert a["dofs"] == b["dofs"]
        assert a["tip_uz_mm"] == pytest.approx(b["tip_uz_mm"], rel=1e-6)
    for n in ("1", "2"):
        e = res["fits"][n]["total"]["exponent"]
        assert math.isfinite(e)
    assert res["speedups"] and res["speedups"][0]["ranks"] == 2
    assert set(res["targets"]) >= {"solve_within_2x_of_mumps_1rank_1e5", "peak_memory_under_4GB_per_rank_at_largest"}
    assert "[4/4]" in stdout


@serial_only
def test_bench_scaling_table_and_plot(bench):
    out, res, _ = bench
    md = (out / "bench.md").read_text()
    table = [line for line in md.splitlines() if line.startswith("| ") and "," in line.split("|")[1]]
    assert len([line for line in table if line.count("|") == 20]) == 4      # one row per run
    assert "Fitted exponent" in md and "Targets" in md
    assert res["machine"]["blas"] == petsc.blas_library() and f"BLAS {res['machine']['blas']}," in md
    png = (out / "bench.png").read_bytes()
    assert png[:8] == b"\x89PNG\r\n\x1a\n" and len(png) > 10_000
    assert not list((out / "runs").glob("*-fields/fields.vtu"))         # fields timed, then removed


@serial_only
def test_bench_config_errors(tmp_path):
    from maepetsc.bench import schema as bench_schema
    from maepetsc.model.config import ConfigError

    for text, what in (("h_beam = 0.5", "h_beam"), ("color = 1", "unknown"), ("ranks = [0]", "ranks"),
                       ("[case]\nh_beam = 0.3", "case.h_beam"), ("[case]\nsample = 9", "sample")):
        f = tmp_path / "b.toml"
        f.write_text(text)
        with pytest.raises(ConfigError, match=what):
            bench_schema.load_scaling_config(str(f))
    cfg = bench_schema.load_scaling_config(os.path.join(ROOT, "runs", "bench.toml"))
    assert cfg["ranks"] == [1, 2] and len(cfg["h_beam"]) >= 4
    assert bench_schema.load_scaling_config(os.path.join(ROOT, "runs", "bench-quick.toml"))["output"] == "out/bench-quick"


ROWS_TINY = """
output = "unused"
[rows]
repeats = 1
paper = { h_beam = 2.0, box = [20.0, 20.0, 30.0], H0 = -10000.0 }
extension = { h_beam = 0.45, box = [20.0, 20.0, 30.0], H0 = -20000.0 }
"""


@serial_only
def test_bench_rows(tmp_path):
    """``bench rows`` on coarse meshes: three rows with their solver work; the extension model's two
    solve modes reach the same tip, the paper model factors at every Newton iteration."""
    out, stdout = _run_bench("rows", ROWS_TINY, tmp_path)
    res = json.loads((out / "rows.json").read_text())
    paper, two, path = res["rows"]
    assert [r["row"] for r in res["rows"]] == ["paper", "extension (two-level)", "extension (path on the mesh)"]
    for r in res["rows"]:
        assert r["runs"] == 1 and r["process_wall_s"]["min"] == r["process_wall_s"]["median"] > 0
        assert r["load_steps"] >= 1 and r["jacobian_evaluations"] >= r["newton_iterations"] > 0, r
        assert r["triangular_solves"] >= r["jacobian_evaluations"] and "--mesh=FILE" in r["command"]
    assert paper["numeric_factorizations"] == paper["jacobian_evaluations"] and paper["krylov_iterations"] == 0
    assert paper["coarse_path_factorizations"] == 0 and "--air=paper" in paper["command"]
    assert two["coarse_path_factorizations"] > 0 and two["dofs"] == path["dofs"] != paper["dofs"]
    assert path["coarse_path_factorizations"] == 0 and "--path-h-beam=0" in path["command"]
    assert 0 < path["numeric_factorizations"] <= path["jacobian_evaluations"]
    assert two["tip_uz_mm"] == pytest.approx(path["tip_uz_mm"], rel=1e-7)
    table = (out / "rows.md").read_text()
    assert table.count("\n| extension") == 2 and "| paper |" in table and table in stdout
    assert f"BLAS {petsc.blas_library()};" in table


@serial_only
def test_bench_rows_config_errors(tmp_path):
    from maepetsc.bench import schema as bench_schema
    from maepetsc.model.config import ConfigError

    for text, what in (("[rows]\nrepeats = 0", "rows.repeats"), ("[rows]\ncolour = 1", "unknown"),
                       ("[rows]\npaper = { h_beam = -1.0 }", "rows.paper"),
                       ("[rows]\nextension = { H0 = 1, mesh = 2 }", "rows.extension: unknown")):
        f = tmp_path / "b.toml"
        f.write_text(text)
        with pytest.raises(ConfigError, match=what):
            bench_schema.load_scaling_config(str(f))
    # the file of `bench scaling|orderings|rows` without one
    assert bench_schema.default_config_file() == os.path.join(ROOT, "runs", "bench.toml")
    rows = bench_schema.load_scaling_config(bench_schema.default_config_file())["rows"]
    assert rows["paper"] == {"h_beam": 0.625, "box": [60.0, 60.0, 90.0], "H0": -20000.0} and rows["repeats"] == 3


STUDY_TINY = """title = "bench study (test)"
H0 = [0.0, 20e3]
air = ["extension"]
cases = [{ sample = 4, params = "fitted" }, { sample = 1, params = "formula" }]

[solve]
h_beam = 1.25
box = [30.0, 30.0, 45.0]
"""


@serial_only
def test_bench_study(tmp_path):
    """``bench study`` on a two-case study on 2 ranks: one warm-up and two counted whole processes,
    each with its fields and the solver work summed over the cases' branch files, the same results
    in both; the table printed and written."""
    st = tmp_path / "tiny_study.toml"
    st.write_text(STUDY_TINY)
    text = f'output = "unused"\n[study]\nfile = "{st}"\nranks = 2\nwarmup = 1\nrepeats = 2\n'
    out, stdout = _run_bench("study", text, tmp_path)
    res = json.loads((out / "study.json").read_text())
    assert res["study_file"] == str(st) and res["ranks"] == 2 and len(res["runs"]) == 2
    assert res["results_identical"] and res["machine"]["blas"] == petsc.blas_library()
    for r in res["runs"]:
        assert r["fields"] == r["converged"] == 4, r
        assert r["cpu_s"] > 0 and r["process_wall_s"] > r["study_wall_s"] > 0, r
        w = r["work"]
        assert w["newton_iterations"] >= w["numeric_factorization"] > 0 and w["coarse_path_numeric_factorization"] == 0
        assert w["triangular_solve"] >= w["newton_iterations"] and w["modal_numeric_factorization"] >= r["fields"], w
    assert res["runs"][0]["work"] == res["runs"][1]["work"]
    assert stdout.count("warm-up 1/3") == 1 and "run 3/3" in stdout
    table = (out / "study.md").read_text()
    assert table.count("\n| 1 |") == table.count("\n| 2 |") == 1 and "identical in every run" in table
    assert table in stdout and f"mpirun -n 2 python -m maepetsc study {st} -o DIR" in table


@serial_only
def test_bench_study_config_errors(tmp_path):
    from maepetsc.bench import schema as bench_schema
    from maepetsc.model.config import ConfigError

    for text, what in (("[study]\nranks = 0", "study.ranks"), ("[study]\nwarmup = -1", "study.warmup"),
                       ("[study]\nrepeats = 1.5", "study.repeats"), ("[study]\nsize = 1", "study: unknown"),
                       ("[study]\nfile = 3", "study.file"), ("[study]\npetsc_options = '-x'", "study.petsc_options")):
        f = tmp_path / "b.toml"
        f.write_text(text)
        with pytest.raises(ConfigError, match=what):
            bench_schema.load_scaling_config(str(f))
    st = bench_schema.load_scaling_config(bench_schema.default_config_file())["study"]
    assert st == {"file": "", "ranks": 2, "warmup": 1, "repeats": 3, "petsc_options": []}
    # a missing study file: one line, exit 2, before any run
    f = tmp_path / "b.toml"
    f.write_text(f'[study]\nfile = "{tmp_path / "nothing.toml"}"\n')
    p = subprocess.run([sys.executable, "-m", "maepetsc", "bench", "study", str(f), "-o", str(tmp_path / "o")],
                       cwd=ROOT, capture_output=True, text=True, timeout=120)
    assert p.returncode == 2 and "nothing.toml" in p.stderr and not (tmp_path / "o" / "study.json").exists(), p.stderr


def test_fit_exponent():
    from maepetsc.bench.harness import fit_exponent

    f = fit_exponent([1e4, 1e5, 1e6], [0.1 * x ** 1.5 for x in (1e4, 1e5, 1e6)])
    assert f["exponent"] == pytest.approx(1.5) and f["prefactor"] == pytest.approx(0.1)
    assert fit_exponent([1e4], [1.0]) is None


@serial_only
def test_two_ranks_overlap_mesh_and_coarse_path(tmp_path):
    """h_beam <= 0.07 mm on 2 ranks: rank 0 meshes while the last rank follows the coarse path;
    the same answer as the 1-rank solve (which does one after the other)."""
    from maepetsc.bench.harness import env

    res = {}
    for n in (1, 2):
        f = tmp_path / f"r{n}.json"
        p = subprocess.run(["mpirun", "-n", str(n), sys.executable, "-m", "maepetsc", "solve", "--h-beam", "0.07",
                            "--box", "20", "20", "30", "--path-h-beam", "1.0", "--H0=-20000", "--json", str(f)],
                           cwd=ROOT, env=env(), capture_output=True, text=True, timeout=300)
        assert p.returncode == 0, p.stderr[-3000:]
        res[n] = json.loads(f.read_text())
    assert not res[1]["coarse_path_overlapped_with_mesh"] and res[2]["coarse_path_overlapped_with_mesh"]
    assert res[2]["timings_s"]["coarse_path_s"] > 0 and res[2]["timings_s"]["coarse_mumps_s"] > 0
    assert res[1]["dofs"] == res[2]["dofs"]
    assert res[2]["tip_uz_mm"] == pytest.approx(res[1]["tip_uz_mm"], rel=1e-8)

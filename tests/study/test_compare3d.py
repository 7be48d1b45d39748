"""``compare3d`` (maepetsc.study.compare3d, docs/3d-vs-2d.md) on a tiny study with one case in 2D and
3D (20 x 2 x 4 mm beam, small box): the table equals the study's results.csv, the causes equal
direct solves of the solve driver."""
import csv

import pytest

from maepetsc.solve import driver
from maepetsc.study import compare3d, spec as study_spec
from tests.helpers import run_cli, serial_only

TINY = """title = "tiny 3D"
output = "out/tiny3d"
H0 = [0.0, 10000.0]
cases = [{ sample = 4, params = "fitted" }, { sample = 4, params = "fitted", dim = 3 }]

[solve]
length = 20.0
thickness = 2.0
box = [8.0, 8.0, 10.0]
h_far = 5.0
dH0 = 10000.0
dH0_max = 10000.0

[solve.2d]
h_beam = 0.5

[solve.3d]
width = 4.0
corner_radius = 0.5
h_beam = 1.5
u_degree = 1
"""


def _csv(path):
    with open(path) as f:
        return list(csv.DictReader(f))


@serial_only
@pytest.mark.slow
def test_compare3d_table_and_causes_equal_the_study_and_direct_solves(tmp_path):
    from petsc4py import PETSc

    path = tmp_path / "tiny3d.toml"
    path.write_text(TINY)
    res = tmp_path / "out"
    p, _ = run_cli(["study", str(path), "-o", str(res)], timeout=900)
    assert p.returncode == 0, p.stderr[-2000:]
    p, _ = run_cli(["compare3d", str(path), "--results", str(res), "--sharp", "4-fitted", "--rigid-h", "1.0"],
                   timeout=900)
    assert p.returncode == 0, p.stderr[-2000:]
    out = res / "compare"
    assert (out / "compare_2d_3d.png").is_file() and "python -m maepetsc compare3d" in (
        out / "compare_2d_3d.md").read_text()
    study = {(r["dim"], float(r["H0_A_per_m"])): float(r["tip_uz_mm"]) for r in _csv(res / "results.csv")}
    tab = _csv(out / "compare_2d_3d.csv")
    assert [float(r["H0_A_per_m"]) for r in tab] == [0.0, 10000.0]
    for r in tab:
        h = float(r["H0_A_per_m"])
        # results.csv holds 8 significant digits, the collected branches all of them
        assert float(r["tip_2d_mm"]) == pytest.approx(study["2", h], rel=1e-7)
        assert float(r["tip_3d_mm"]) == pytest.approx(study["3", h], rel=1e-7)
        assert float(r["ratio_3d_2d"]) == pytest.approx(float(r["tip_3d_mm"]) / float(r["tip_2d_mm"]), rel=1e-12)
    f = tab[1]
    assert float(f["field_part_ratio"]) == pytest.approx(
        (study["3", 1e4] - study["3", 0.0]) / (study["2", 1e4] - study["2", 0.0]), rel=1e-5)
    cs = _csv(out / "causes.csv")
    assert [r["kind"] for r in cs] == ["gravity", "rigid", "rigid"]
    assert [float(r["h_beam_mm"]) for r in cs[1:]] == [1.5, 1.0]
    st = study_spec.load(str(path))
    c2, c3 = st.cases
    sol = driver.solve(c3.cfg.replace(corner_radius=0.0, H0=0.0), PETSc)
    sol.case.destroy()
    assert float(cs[0]["tip_3d_sharp_mm"]) == pytest.approx(sol.result.tip_uz_mm, rel=1e-9)
    assert float(cs[0]["tip_3d_rounded_mm"]) == pytest.approx(study["3", 0.0], rel=1e-7)
    r3 = compare3d.rigid_means(c3.cfg.replace(h_beam=1.0), 1e4, PETSc)
    r2 = compare3d.rigid_means(c2.cfg, 1e4, PETSc)
    assert float(cs[2]["H_z_ratio"]) == pytest.approx(r3["H_z"] / r2["H_z"], rel=1e-9)
    assert float(cs[2]["dofs_3d"]) == r3["dofs"] and float(cs[2]["dofs_3d"]) > float(cs[1]["dofs_3d"])
    # the 3D beam (width 2 a) is less demagnetised across its thickness than the infinitely wide plate
    assert float(cs[2]["H_z_ratio"]) > 1

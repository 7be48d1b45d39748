"""``clamp3d`` (maepetsc.study.clamp3d, runs/clamp3d.toml, docs/3d-vs-2d.md) on a reduced case: one
coarse 3D mesh, sharp edges, kappa 150 and 2/3, a coarse 2D strip."""
import csv
import os
import re

import pytest

from maepetsc.model import config as cfgmod
from maepetsc.model.config import ConfigError
from maepetsc.solve import driver
from maepetsc.study import clamp3d
from tests.helpers import ROOT, one_line, run_cli, serial_only


def test_shipped_clamp_file_loads_and_bad_lists_are_refused(tmp_path):
    spec = clamp3d.load(os.path.join(ROOT, "runs", "clamp3d.toml"))
    assert spec["h_beam"] == [2.0, 1.4142136, 1.0] and spec["corner_radius"] == [0.0, 2.0]
    cfg = cfgmod.validate(clamp3d.config_3d(spec, 60.0, 150.0, 2.0, 1.0))
    assert cfg.dim == 3 and cfg.u_degree == 2 and cfg.h_far == 2.0 and cfg.Mr == 0.0
    bad = tmp_path / "bad.toml"
    bad.write_text("h_beam = [2.0, -1.0]\n")
    with pytest.raises(ConfigError, match="h_beam"):
        clamp3d.load(str(bad))
    p, _ = run_cli(["clamp3d", str(bad)])
    assert p.returncode == 2 and "h_beam" in one_line(p.stderr)


def test_formula_of_a_rectangle():
    """Euler-Bernoulli plus shear on b x a: the shear part is (E I / (kappa_s G A L^2)) * 4 of the bending one."""
    mat = {"G": 1.0e6, "kappa": 2.0 / 3.0, "rho": 1000.0}
    L, b, a = 0.06, 0.01, 0.005
    A, I = a * b, b * a ** 3 / 12
    E = 2 * mat["G"]          # Poisson's ratio 0
    bend = mat["rho"] * 9.81 * A * L ** 4 / (8 * E * I)
    assert clamp3d.formula_m(mat, L, A, I) == pytest.approx(bend * (1 + 4 * E * I / ((5 / 6) * mat["G"] * A * L ** 2)))


@serial_only
@pytest.mark.slow
def test_clamp_rows_equal_direct_solves_and_follow_beam_theory_without_poisson(tmp_path):
    from petsc4py import PETSc

    text = open(os.path.join(ROOT, "runs", "clamp3d.toml")).read()
    text = re.sub(r"^h_beam = .*$", "h_beam = [3.0]", text, flags=re.M)
    text = re.sub(r"^corner_radius = .*$", "corner_radius = [0.0]", text, flags=re.M)
    text = re.sub(r"^h_beam_2d = .*$", "h_beam_2d = 1.0", text, flags=re.M)
    path = tmp_path / "clamp.toml"
    path.write_text(text)
    out = tmp_path / "out"
    p, _ = run_cli(["clamp3d", str(path), "-o", str(out)], timeout=900)
    assert p.returncode == 0, p.stderr[-2000:]
    with open(out / "clamp3d.csv") as f:
        rows = {float(r["kappa"]): {k: float(v) for k, v in r.items()} for r in csv.DictReader(f)}
    assert sorted(rows) == [0.66666667, 150.0] and "clamp3d" in (out / "clamp3d.md").read_text()
    spec = clamp3d.load(str(path))
    sol = driver.solve(cfgmod.validate(clamp3d.config_3d(spec, 60.0, 150.0, 0.0, 3.0)), PETSc)
    A, I = clamp3d.mesh_section(sol.case.mesh)
    sol.case.destroy()
    assert rows[150.0]["tip_3d_mm"] == pytest.approx(-sol.result.tip_uz_mm, rel=1e-9)
    assert A == pytest.approx(0.005 * 0.010 / 2, rel=1e-9)     # the half model's sharp section
    # Poisson's ratio 0: beam theory on the same section (measured 0.99994 at h_beam 2 mm)
    assert rows[0.66666667]["tip_3d_over_formula"] == pytest.approx(1.0, abs=2e-3)
    assert rows[0.66666667]["tip_2d_over_formula"] == pytest.approx(1.0, abs=2e-3)
    # nearly incompressible: the clamp holds the lateral contraction (measured 4.2-4.8 % below the formula)
    assert 0.92 < rows[150.0]["tip_3d_over_formula"] < 0.98

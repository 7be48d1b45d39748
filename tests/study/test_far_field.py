"""The far-field convergence files (runs/far-field.toml, runs/far-field-rigid.toml, docs/far-field.md) on
a reduced case: their far-field table against direct solves of the same levels, and the rigid
beam's mean H_x against the exact value of its end faces' charges."""
import csv
import os
import re

import pytest

from maepetsc.model.config import ConfigError
from maepetsc.post.exact import rectangle_mean_Hx
from maepetsc.solve import driver
from maepetsc.study import convergence as conv
from tests.helpers import ROOT, run_cli, serial_only


def reduced(tmp_path, name, radii, scales, h_beam=2.0):
    """The shipped file ``name`` with a coarse mesh and few levels."""
    text = open(os.path.join(ROOT, "runs", name)).read()
    text = re.sub(r"h_beam = [0-9.]+", f"h_beam = {h_beam}", text)
    text = re.sub(r"radius = \[.*\]", f"radius = {radii!r}", text)
    text = re.sub(r"scale = \[.*\]", f"scale = {scales!r}", text)
    p = tmp_path / name
    p.write_text(text)
    return str(p)


def run_table(tmp_path, path):
    out = tmp_path / "out"
    p, _ = run_cli(["convergence", path, "-o", str(out)], timeout=900)
    assert p.returncode == 0, p.stderr[-2000:]
    with open(out / "far_field.csv") as f:
        rows = list(csv.DictReader(f))
    assert (out / "far_field.png").is_file() and "## Far field" in (out / "report.md").read_text()
    return rows


def direct(spec, row, PETSc, value):
    kind, v = (("kelvin", float(row["level"].split("=")[1].split()[0])) if row["series"] == "kelvin"
               else ("box", float(row["level"].rsplit("x", 1)[1])))
    sol = driver.solve(conv.level_config(spec, kind, v).replace(H0=float(row["H0_A_per_m"])), PETSc)
    sol.case.destroy()
    return value(sol.result)


def test_shipped_far_field_files_load():
    for name in ("far-field.toml", "far-field-rigid.toml"):
        spec = conv.load(os.path.join(ROOT, "runs", name))
        assert spec["series"]["kelvin"]["values"] == [40.0, 60.0, 90.0, 120.0, 180.0, 240.0, 480.0]
        assert spec["series"]["kelvin"]["mean_from"] == 60.0
        cfg = conv.level_config(spec, "kelvin", 90.0)
        assert cfg.far_field == "kelvin" and cfg.radius == 90.0
        assert conv.level_config(spec, "box", 4.0)["box"] == [240.0, 240.0, 360.0]


@serial_only
@pytest.mark.slow
def test_rigid_far_field_table_equals_direct_solves_and_the_exact_field(tmp_path):
    from petsc4py import PETSc

    path = reduced(tmp_path, "far-field-rigid.toml", [60.0, 120.0], [1.0, 2.0])
    rows = run_table(tmp_path, path)
    assert [r["level"] for r in rows] == ["kelvin R = 60 mm", "kelvin R = 120 mm", "box x1", "box x2"]
    spec = conv.load(path)
    ex = rectangle_mean_Hx(35e3)
    for r in (rows[1], rows[3]):
        h = direct(spec, r, PETSc, lambda res: res.state_extra["H_mean_body_A_per_m"][0])
        assert float(r["value"]) == pytest.approx(h, rel=1e-9)
        assert float(r["vs_exact"]) == pytest.approx(h / ex - 1, abs=1e-9)
    err = [abs(float(r["vs_exact"])) for r in rows]
    # measured at h_beam 2 mm: kelvin 0.26 %, 0.27 % (the beam's discretisation), box x1 5.2 %, x2 2.0 %
    assert max(err[:2]) < 0.01 and err[2] > err[3] > 2 * max(err[:2])


@serial_only
@pytest.mark.slow
def test_tip_far_field_table_equals_direct_solves(tmp_path):
    from petsc4py import PETSc

    path = reduced(tmp_path, "far-field.toml", [60.0, 90.0], [1.0, 2.0])
    rows = run_table(tmp_path, path)
    spec = conv.load(path)
    mean = sum(float(r["value"]) for r in rows[:2]) / 2
    for r in rows:
        assert float(r["vs_mean"]) == pytest.approx(float(r["value"]) / mean - 1, abs=1e-12)
    for r in (rows[0], rows[2]):      # the solve driver's default two-level path reaches the same state
        tip = direct(spec, r, PETSc, lambda res: res.tip_uz_mm)
        assert float(r["value"]) == pytest.approx(tip, rel=1e-5)


def test_bad_kelvin_series_is_one_line(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text('[case]\nH0 = [0.0]\n\n[kelvin]\nradius = [60.0, 120.0]\nmean_from = "all"\n')
    with pytest.raises(ConfigError, match="kelvin.mean_from"):
        conv.load(str(p))
    p.write_text('[case]\nH0 = [0.0]\n\n[kelvin]\nradius = [60.0]\n')
    with pytest.raises(ConfigError, match="kelvin.radius"):
        conv.load(str(p))

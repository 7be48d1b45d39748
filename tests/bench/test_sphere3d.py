"""``bench sphere3d`` (maepetsc.bench.sphere3d, the [sphere3d] table of runs/bench.toml, docs/3d-mesh.md)
on two coarse meshes: the rigid magnetostatics of a ball through the solve driver against the exact
interior fields, and its table against a direct solve."""
import json

import pytest

from maepetsc.bench import schema, sphere3d
from maepetsc.fem import generate3d, meshio_io
from tests.helpers import one_line, run_cli, serial_only


def test_shipped_sphere3d_table_and_bad_entries(tmp_path):
    t = schema.load_scaling_config(schema.default_config_file())["sphere3d"]
    assert t == {"h": [0.5, 0.33, 0.25, 0.167, 0.125], "box": [8.0, 16.0], "R_mm": 5.0}
    bad = tmp_path / "bad.toml"
    bad.write_text("[sphere3d]\nbox = [0.5]\n")
    p, _ = run_cli(["bench", "sphere3d", str(bad)])
    assert p.returncode == 2 and "sphere3d.box" in one_line(p.stderr)


@serial_only
@pytest.mark.slow
def test_bench_sphere3d_converges_to_the_exact_fields(tmp_path):
    from petsc4py import PETSc

    f = tmp_path / "b.toml"
    f.write_text("[sphere3d]\nh = [0.5, 0.25]\nbox = [8.0]\nR_mm = 5.0\n")
    p, _ = run_cli(["bench", "sphere3d", str(f), "-o", str(tmp_path / "out")], timeout=900)
    assert p.returncode == 0, p.stderr[-2000:]
    coarse, fine = json.loads((tmp_path / "out" / "sphere3d.json").read_text())["rows"]
    # measured: permeable RMS 8.8e-3 -> 2.9e-3, remanent 3.5e-2 -> 1.2e-2; mean H_z within 1.3 %
    for k in ("permeable", "remanent"):
        assert fine[k][0] < coarse[k][0] / 2 and fine[k][0] < 0.02 and abs(fine[k][1]) < abs(coarse[k][1])
        assert abs(coarse[k][1]) < 0.02
    # the table's row is the solve driver's on the same mesh file
    path = tmp_path / "s.msh"
    R = 5e-3
    meshio_io.write_mesh(generate3d.sphere_mesh3d(R=R, half_box=8 * R, h_sphere=0.5 * R, h_far=2 * R), path)
    r = sphere3d.solve_sphere(str(path), PETSc)
    assert r["tets"] == coarse["tets"] and r["dofs"] == coarse["dofs"]
    for k in ("permeable", "remanent"):
        assert r[k] == pytest.approx(coarse[k], rel=1e-8)

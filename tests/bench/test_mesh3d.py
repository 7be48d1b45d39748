"""``bench mesh3d`` (maepetsc.bench.mesh3d, the [mesh3d] table of runs/bench.toml, docs/3d-mesh.md) on
one coarse mesh: its sizes against the mesh and the 3D case the solver builds from the same keys."""
import json
import math

import pytest

from maepetsc.bench import schema
from maepetsc.model import config as cfgmod
from maepetsc.solve.problem import Cantilever
from tests.helpers import one_line, run_cli, serial_only


def test_shipped_mesh3d_table_and_bad_entries(tmp_path):
    t = schema.load_scaling_config(schema.default_config_file())["mesh3d"]
    assert t == {"h_beam": [2.0, 1.0, 0.5], "symmetry": ["y0", "none"], "corner_radius": 2.0}
    bad = tmp_path / "bad.toml"
    bad.write_text('[mesh3d]\nsymmetry = ["half"]\n')
    p, _ = run_cli(["bench", "mesh3d", str(bad)])
    assert p.returncode == 2 and "mesh3d.symmetry" in one_line(p.stderr)


@serial_only
@pytest.mark.slow
def test_bench_mesh3d_sizes_equal_the_solvers_case(tmp_path):
    from petsc4py import PETSc

    f = tmp_path / "b.toml"
    f.write_text('[mesh3d]\nh_beam = [4.0]\nsymmetry = ["y0", "none"]\ncorner_radius = 2.0\n')
    p, _ = run_cli(["bench", "mesh3d", str(f), "-o", str(tmp_path / "out")], timeout=600)
    assert p.returncode == 0, p.stderr[-2000:]
    assert "| 4 | half |" in p.stdout and (tmp_path / "out" / "mesh3d.md").read_text() in p.stdout + "\n"
    half, whole = json.loads((tmp_path / "out" / "mesh3d.json").read_text())["rows"]
    for k in (1, 2):                 # the half model (the 3D default) as the solver builds it
        c = Cantilever(cfgmod.validate({"dim": 3, "h_beam": 4.0, "symmetry": "y0", "corner_radius": 2.0,
                                        "u_degree": k}), PETSc)
        assert (c.mesh.n_vertices, c.mesh.n_cells) == (half["vertices"], half["tets"])
        assert c.dofs == half[f"dofs_P{k}"]
        c.destroy()
    for r in (half, whole):
        # the inscribed polygon of the 2 mm rounded edges loses volume; the sharp section's share is exact
        assert -0.1 < r["vol_err"] < 0 and 0 < r["q_min"] <= r["q_p1"] <= r["q_mean"] <= 1
    # the half model: the same section, about half the beam's cells
    assert half["vol_err"] == pytest.approx(whole["vol_err"], abs=2e-3)
    assert 0.3 < half["beam_tets"] / whole["beam_tets"] < 0.95 and half["dofs_P2"] < whole["dofs_P2"]
    assert not math.isnan(half["mesh_s"])

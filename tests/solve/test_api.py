"""The Python API: maepetsc.solve, Model sweeps reusing the state, results as numpy arrays."""
import json

import meshio
import numpy as np

import maepetsc
from maepetsc.cli import parser

SMALL = dict(sample=1, h_beam=2.5, box=[20.0, 20.0, 30.0])


def test_solve_equals_the_command_line(tmp_path):
    r = maepetsc.solve_case(H0=20e3, **SMALL)
    assert parser.main(["solve", "--sample", "1", "--h-beam", "2.5", "--box", "20", "20", "30", "--H0", "20e3",
                        "--path-h-beam", "0", "--json", str(tmp_path / "r.json")]) == 0
    d = json.load(open(tmp_path / "r.json"))
    assert r.tip_ux_mm == d["tip_ux_mm"] and r.tip_uz_mm == d["tip_uz_mm"]
    assert np.array_equal(r.top_surface_mm, np.array(d["top_surface_mm"]))
    assert (r.load_steps, r.newton_iterations) == (d["load_steps"], d["newton_iterations"])
    # the load path: every accepted step, monotone in H0, ending at the result
    h = [p["H0_A_per_m"] for p in r.load_path]
    assert h == sorted(h) and h[-1] == 20e3 and r.load_path[-1]["tip_uz_mm"] == r.tip_uz_mm
    nv = r.mesh.n_vertices
    assert r.point_data["u_mm"].shape == (nv, 2) and r.cell_data["B_T"].shape == (r.mesh.n_cells, 2)
    r.write_vtu(str(tmp_path / "f.vtu"))
    m = meshio.read(tmp_path / "f.vtu")
    assert np.allclose(m.point_data["u_mm"][:, :2], r.point_data["u_mm"])


def test_model_sweep_reuses_the_state():
    """One path through 10, 20 kA/m (and one for -10) gives the states of separate solves to the
    Newton tolerance; another H0_angle on the same model."""
    with maepetsc.Model(**SMALL) as m:
        rs = m.sweep([20e3, -10e3, 10e3])
        assert [r.H0_A_per_m for r in rs] == [20e3, -10e3, 10e3]
        single = maepetsc.solve_case(H0=20e3, **SMALL)
        assert abs(rs[0].tip_uz_mm / single.tip_uz_mm - 1) < 1e-7
        path = [p["H0_A_per_m"] for p in rs[0].load_path]      # one path: 20 kA/m through 10 kA/m
        assert 10e3 in path and len(rs[2].load_path) < len(path)
        assert all(p["H0_A_per_m"] < 0 for p in rs[1].load_path)
        turned = m.solve(20e3, H0_angle=60.0)
        assert turned.H0_angle_deg == 60.0 and turned.config["H0_angle"] == 60.0
        assert abs(turned.tip_uz_mm - rs[0].tip_uz_mm) > 0.1
        again = m.solve(20e3, H0_angle=90.0)                  # back: the first state again
        assert abs(again.tip_uz_mm / rs[0].tip_uz_mm - 1) < 1e-7

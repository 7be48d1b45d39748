"""`python -m maepetsc solve --dim 3`: JSON keys (the 2D ones and width_profile), the 3D VTU,
bad input and MUMPS out of memory (one line each)."""
import json
import os

import numpy as np
import pytest

from tests.helpers import one_line, run_cli, serial_only

SMALL3D = ["solve", "--dim", "3", "--u-degree", "1", "--h-beam", "2.5", "--box", "20", "20", "30", "--h-far", "10"]


@pytest.fixture(scope="module")
def solved3d(tmp_path_factory):
    d = tmp_path_factory.mktemp("solve3d")
    # no gravity: at this coarse P1 mesh the sign of the tip under gravity and field is the mesh's
    p, _ = run_cli(SMALL3D + ["--H0", "20000", "--gravity", "false", "--json", str(d / "r.json"), "-o", str(d / "out")], timeout=600)
    assert p.returncode == 0, p.stderr
    return d, json.load(open(d / "r.json"))


@serial_only
def test_3d_json_and_vtu(solved3d):
    d, res = solved3d
    for k in ("tip_ux_mm", "tip_uz_mm", "top_surface_mm", "energy_J_per_m", "energy_J", "dofs", "ranks",
              "load_steps", "newton_iterations", "min_J2", "params", "timings_s", "width_profile"):
        assert k in res, k
    p = res["params"]
    assert (p["dim"], p["width_mm"], p["corner_radius_mm"], p["symmetry"]) == (3, 10.0, 2.0, "y0")
    assert res["tip_uz_mm"] > 0                      # remanence along +x, H0 up: bends up (as 2D)
    top = np.array(res["top_surface_mm"])
    assert top.shape[1] == 2 and top[0] == pytest.approx([0.0, 2.5], abs=1e-9)   # clamped, z = a/2
    assert top[-1, 1] - 2.5 == pytest.approx(res["tip_uz_mm"], rel=0.05)   # the top follows the tip
    w = np.array(res["width_profile"])
    assert w[0].tolist() == [0.0, res["tip_uz_mm"]] and w[-1, 0] == pytest.approx(5.0)
    assert np.all(w[:, 1] > 0)
    import meshio

    m = meshio.read(d / "out" / "fields.vtu")
    assert m.cells[0].type == "tetra" and m.point_data["u_mm"].shape == (len(m.points), 3)
    assert m.points[:, 1].min() >= -1e-9 and m.points[:, 0].max() == pytest.approx(80.0)   # mm, half model
    for k in ("H_A_per_m", "B_T", "J", "E_xx", "E_xz", "region"):
        assert k in m.cell_data, k
    assert set(os.listdir(d / "out")) == {"fields.vtu", "result.json", "top_surface.csv", "shape.png", "shape.pdf"}


@serial_only
def test_3d_json_equals_the_api_solve(solved3d):
    """The JSON's tip, energy and top surface are those of the same case solved in this process by
    ``maepetsc.solve_case`` (the solve driver; same mesh generator, same load path): 1e-10."""
    import maepetsc

    _, res = solved3d
    r = maepetsc.solve_case(dim=3, u_degree=1, h_beam=2.5, box=[20.0, 20.0, 30.0], h_far=10.0, H0=20e3,
                            gravity=False)
    ref = {"tip_ux_mm": r.tip_ux_mm, "tip_uz_mm": r.tip_uz_mm, "energy_J": r.state_extra["energy_J"]}
    assert r.dofs == res["dofs"] and abs(ref["tip_uz_mm"]) > 0.1
    for k, v in ref.items():
        assert res[k] == pytest.approx(v, rel=1e-10), (k, res[k], v)
    np.testing.assert_allclose(np.array(res["top_surface_mm"]), r.top_surface_mm, rtol=0, atol=1e-10)


@serial_only
def test_3d_modes_run(tmp_path):
    """``modes --dim 3`` runs: the half model's lowest modes about the 3D equilibrium, labelled by
    their motion (the first two bending, nearly all transverse), with the 3D files (mode VTU and
    animations, the mid-plane figures)."""
    out = tmp_path / "out"
    p, _ = run_cli(["modes"] + SMALL3D[1:] + ["--H0", "0", "--n-modes", "2", "--json", str(tmp_path / "m.json"),
                                              "-o", str(out)], timeout=900)
    assert p.returncode == 0, p.stderr
    res = json.load(open(tmp_path / "m.json"))
    f = res["frequencies_Hz"]
    assert len(f) == 2 and 0 < f[0] < f[1]
    assert [m["kind"] for m in res["modes"]] == ["bending 1", "bending 2"]
    assert all(m["motion"]["transverse"] > 0.9 for m in res["modes"])
    import meshio

    m1 = meshio.read(out / "modes.vtu").point_data["mode_1"]
    assert m1.shape[1] == 3 and np.linalg.norm(m1, axis=1).max() == pytest.approx(1.0, rel=1e-12)
    for name in ("modes/mode_1.pvd", "modes/mode_2.pvd", "modes.png", "shape.png"):
        assert (out / name).is_file(), name


@serial_only
def test_3d_mumps_out_of_memory(tmp_path):
    """1 MB of MUMPS working memory: one line naming INFOG(1) and what to do; exit 3."""
    p, _ = run_cli(SMALL3D + ["-mat_mumps_icntl_23", "1", "--json", str(tmp_path / "r.json")], timeout=300)
    assert p.returncode == 3, p.stdout + p.stderr
    line = one_line(p.stderr)
    assert "out of memory (INFOG(1) = -19" in line and "coarser mesh" in line, line
    assert "--linear-solver fieldsplit" in line, line
    assert not (tmp_path / "r.json").exists()

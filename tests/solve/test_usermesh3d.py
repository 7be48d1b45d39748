"""3D user meshes (``solve --dim 3 --mesh FILE``): a gmsh file written by gmsh itself, the rigid
sphere's exact interior fields on it (issue 18: H = 3 H0 / (3 + chi0) for a permeable sphere,
H = -Mr / 3 for a remanent one), 1 vs 2 ranks, the reader's errors, and a generated cantilever
mesh written (``--write-mesh``) and read back."""
import json

import pytest

from tests.helpers import one_line, run_cli

R_MM, H0, MR = 10.0, 20e3, 30e3


def sphere_msh(path, half_box_mm=80.0, h_mm=2.5, symmetry=True, groups=("beam", "air", "outer", "symmetry")):
    """A half ball of radius R_MM (group 'beam') in the air cube |x_i| <= half_box_mm, y >= 0 (mm),
    meshed and written by gmsh (format 4.1); ``groups`` renames or drops the physical groups."""
    import gmsh

    s = half_box_mm
    gmsh.initialize()
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        occ = gmsh.model.occ
        ball = occ.addSphere(0, 0, 0, R_MM)
        (_, ball), = occ.intersect([(3, ball)], [(3, occ.addBox(-2 * R_MM, 0, -2 * R_MM, 4 * R_MM, 2 * R_MM,
                                                                4 * R_MM))])[0]
        occ.fragment([(3, occ.addBox(-s, 0, -s, 2 * s, s, 2 * s))], [(3, ball)])
        occ.synchronize()
        vols = [t for _, t in gmsh.model.getEntities(3)]
        small = [t for t in vols if gmsh.model.getBoundingBox(3, t)[3] < 2 * R_MM]
        air = [t for t in vols if t not in small]
        sym, outer = set(), []
        for _, t in gmsh.model.getBoundary([(3, v) for v in vols], combined=False, oriented=False):
            b = gmsh.model.getBoundingBox(2, abs(t))
            if max(abs(b[1]), abs(b[4])) < 1e-6:
                sym.add(abs(t))
            elif any(abs(b[i] - b[i + 3]) < 1e-6 and abs(abs(b[i]) - s) < 1e-6 for i in range(3)):
                outer.append(abs(t))
        names = dict(zip(("beam", "air", "outer", "symmetry"), groups))
        for name, d, tags in (("beam", 3, small), ("air", 3, air), ("outer", 2, sorted(set(outer))),
                              ("symmetry", 2, sorted(sym))):
            if names.get(name) and (symmetry or name != "symmetry"):
                gmsh.model.addPhysicalGroup(d, tags, name=names[name])
        f = gmsh.model.mesh.field.add("MathEval")
        gmsh.model.mesh.field.setString(f, "F", f"Min({s / 5}, {h_mm} + 0.25 * Max(0, Sqrt(x*x+y*y+z*z) - {R_MM}))")
        gmsh.model.mesh.field.setAsBackgroundMesh(f)
        for k in ("Mesh.MeshSizeExtendFromBoundary", "Mesh.MeshSizeFromPoints", "Mesh.MeshSizeFromCurvature"):
            gmsh.option.setNumber(k, 0)
        gmsh.option.setNumber("Mesh.MaxNumThreads3D", 1)
        gmsh.model.mesh.generate(3)
        gmsh.write(str(path))
    finally:
        gmsh.finalize()
    return path


@pytest.fixture(scope="module")
def sphere(tmp_path_factory):
    return sphere_msh(tmp_path_factory.mktemp("sphere3d") / "sphere.msh")


RIGID = ["solve", "--dim", "3", "--rigid", "--mesh-unit", "mm", "--gravity", "false", "--u-degree", "1"]
CASES = {   # args, exact interior H_z (A/m)
    "permeable": (["--chi0", "1", "--Mr", "0", "--H0", str(H0)], 3 * H0 / (3 + 1.0)),
    "remanent": (["--chi0", "0", "--Mr", str(MR), "--Mr-angle", "90", "--H0", "0"], -MR / 3),
    # negative control: the permeable sphere's value does not hold for another chi0
    "chi0 = 2": (["--chi0", "2", "--Mr", "0", "--H0", str(H0)], 3 * H0 / (3 + 1.0)),
}
# measured errors of the mean interior H_z at h = R/4 in the cube of half width 8R: +0.09 %
# (permeable), -0.34 % (remanent); the negative control is off by -17 %
TOL = {"permeable": 3e-3, "remanent": 1e-2}


@pytest.mark.parametrize("name", list(CASES))
def test_rigid_sphere_on_a_user_mesh(sphere, tmp_path, name):
    args, Hz = CASES[name]
    out = tmp_path / "r.json"
    p, _ = run_cli([*RIGID, "--mesh", str(sphere), *args, "--json", str(out)], timeout=300)
    assert p.returncode == 0, p.stderr
    r = json.load(open(out))
    H = r["H_mean_body_A_per_m"]
    assert len(H) == 3 and r["params"]["symmetry"] == "y0"
    err = H[2] / Hz - 1
    if name in TOL:
        assert abs(err) < TOL[name] and abs(H[0]) < 1e-3 * abs(Hz), (H, Hz)
    else:
        assert abs(err) > 0.1, (H, Hz)


@pytest.mark.mpi
def test_sphere_on_one_and_two_ranks_agree(comm, sphere):
    """The permeable sphere on all ranks and on each rank alone: the same raw solution to 1e-8
    (the launcher runs this on 2 ranks: the user mesh partitioned)."""
    import numpy as np

    from maepetsc.model import config
    from maepetsc.solve import quantities
    from maepetsc.solve import petsc
    from maepetsc.solve.problem import Cantilever
    from tests.helpers import assert_partitioned

    PETSc = petsc.init()
    c = config.validate({"dim": 3, "rigid": True, "mesh": str(sphere), "mesh_unit": "mm", "gravity": False,
                         "u_degree": 1, "chi0": 1.0, "Mr": 0.0, "H0": H0})
    raws = []
    for pc in (PETSc.COMM_WORLD, PETSc.COMM_SELF):
        case = Cantilever(c, PETSc, comm=pc)
        if pc is PETSc.COMM_WORLD:
            assert_partitioned(case.asm.cell_part, comm)
        case.set_load(1.0, H0)
        ok, _, reason = case.solver.solve(case.X)
        assert ok, reason
        raws.append(quantities.gather_raw(case, case.X))
        case.destroy()
    scale = np.abs(raws[1]).max()
    assert scale > 0 and np.abs(raws[0] - raws[1]).max() < 1e-8 * scale


@pytest.mark.parametrize("groups, message", [
    (("beam", "air", None, "symmetry"), "missing physical group(s) ['outer']"),
    (("body", "air", "outer", "symmetry"), "missing physical group(s) ['beam']"),
    (("beam", "air", "outer", None), "boundary faces in no group"),
])
def test_bad_user_mesh_3d(tmp_path, groups, message):
    f = sphere_msh(tmp_path / "bad.msh", h_mm=5.0, groups=groups)
    p, _ = run_cli([*RIGID, "--mesh", str(f), "--H0", str(H0)])
    assert p.returncode == 2 and message in one_line(p.stderr), p.stderr


def test_mesh_file_fixes_section_and_symmetry(sphere):
    p, _ = run_cli([*RIGID, "--mesh", str(sphere), "--corner-radius", "1"])
    assert p.returncode == 2 and "corner_radius with mesh" in one_line(p.stderr), p.stderr


def test_written_cantilever_mesh_reads_back(tmp_path):
    """--write-mesh in 3D, then --mesh of that file: the same tip to round-off (P1, coarse)."""
    base = ["solve", "--dim", "3", "--u-degree", "1", "--H0", "-20000", "--gravity", "false"]
    gen = ["--h-beam", "2.5", "--box", "30", "30", "30", "--h-far", "15", "--corner-radius", "0"]
    msh, a, b = tmp_path / "c.msh", tmp_path / "a.json", tmp_path / "b.json"
    p, _ = run_cli([*base, *gen, "--write-mesh", str(msh), "--json", str(a)], timeout=600)
    assert p.returncode == 0, p.stderr
    p, _ = run_cli([*base, "--mesh", str(msh), "--json", str(b)], timeout=600)
    assert p.returncode == 0, p.stderr
    ra, rb = json.load(open(a)), json.load(open(b))
    assert ra["tip_uz_mm"] < -0.1 and rb["tip_uz_mm"] == pytest.approx(ra["tip_uz_mm"], rel=1e-10)
    assert rb["mesh"]["file"] == str(msh) and rb["params"]["symmetry"] == "y0"

"""``bench sphere3d``: the uniform field inside a sphere on 3D meshes (docs/3d-mesh.md): the 3D mesh
file reader, dof maps, assembly and MUMPS solving the rigid magnetostatic problem through the solve
driver (``rigid = true`` on a mesh file: any body), against the exact interior fields.

The ``[sphere3d]`` table of the benchmark file (``runs/bench.toml``): ``h`` (h_sphere / R), ``box``
(the half side of the air cube / R), ``R_mm``. Each mesh is :func:`maepetsc.fem.generate3d.sphere_mesh3d`
(half model y >= 0, h_far 2 R) written to a ``.msh`` file and solved with ``dim = 3, mesh = FILE,
rigid = true``: the permeable ball (chi0 = 1, H0 along z: H = 3 H0 / (3 + chi0)) and the remanent
one (chi0 = 0, Mr along z: H = -Mr / 3); psi = 0 on the cube (model.md's box condition). Per mesh:
the volume-weighted RMS error of H over the ball's cells and the error of its mean H_z (relative).
Collective: the same numbers on any number of ranks. Written with ``-o DIR``: ``sphere3d.json``,
``sphere3d.md``.
"""
from __future__ import annotations

import os
import tempfile

import numpy as np

from maepetsc.bench.harness import machine, write_result
from maepetsc.fem import generate3d, meshio_io
from maepetsc.model import config as cfgmod
from maepetsc.solve import driver, quantities

FIELD = 1.0e4      # A/m: H0 of the permeable ball, Mr of the remanent one
CASES = {"permeable": ({"chi0": 1.0, "Mr": 0.0, "H0": FIELD}, 3 * FIELD / (3 + 1.0)),
         "remanent": ({"chi0": 0.0, "Mr": FIELD, "Mr_angle": 90.0, "H0": 0.0}, -FIELD / 3)}


def errors(sol, Hz) -> tuple[float, float]:
    """(RMS error of H over the ball / |Hz|, mean H_z / Hz - 1) of a solved sphere."""
    _, cell = quantities.fields(sol.case, sol.raw)
    b = sol.case.mesh.region == 0
    vol = sol.case.mesh.cell_measures()[b]
    err = cell["H_A_per_m"][b] - np.array([0.0, 0.0, Hz])
    rms = float(np.sqrt((vol * (err ** 2).sum(1)).sum() / vol.sum()) / abs(Hz))
    mean = float((vol * cell["H_A_per_m"][b, 2]).sum() / vol.sum())
    return rms, mean / Hz - 1


def solve_sphere(path: str, PETSc) -> dict:
    out = {}
    for name, (keys, Hz) in CASES.items():
        cfg = cfgmod.validate({"dim": 3, "mesh": path, "mesh_unit": "m", "rigid": True, "gravity": False,
                               "far_field": "box", **keys})
        sol = driver.solve(cfg, PETSc)
        out[name] = errors(sol, Hz)
        out["tets"], out["dofs"] = int(sol.case.mesh.n_cells), int(sol.result.dofs)
        sol.case.destroy()
    return out


def bench_sphere3d(table: dict, PETSc, output: str | None = None, log=print) -> dict:
    comm = PETSc.COMM_WORLD.tompi4py()
    R = table["R_mm"] * 1e-3
    rows = []
    with tempfile.TemporaryDirectory() as d:
        path = comm.bcast(os.path.join(d, "sphere.msh"), root=0)
        for box in table["box"]:
            for h in table["h"]:
                if comm.rank == 0:
                    meshio_io.write_mesh(generate3d.sphere_mesh3d(R=R, half_box=box * R, h_sphere=h * R, h_far=2 * R),
                                        path)
                comm.Barrier()
                r = solve_sphere(path, PETSc)
                rows.append({"h_over_R": h, "box_over_R": box, **r})
                log(f"h/R {h:g}, box/R {box:g}: {r['tets']} tets, {r['dofs']} dofs, permeable RMS "
                    f"{r['permeable'][0]:.2e}, remanent RMS {r['remanent'][0]:.2e}")
    res = {"machine": machine(), "ranks": comm.size, "R_mm": table["R_mm"], "rows": rows}
    if output and comm.rank == 0:
        write_result(output, "sphere3d", res, sphere3d_markdown(res))
    return res


def sphere3d_markdown(res) -> str:
    L = ["| h / R | box / R | tets | dofs | permeable: RMS | mean H_z | remanent: RMS | mean H_z |",
         "|---|---|---|---|---|---|---|---|"]
    for r in res["rows"]:
        p, m = r["permeable"], r["remanent"]
        L.append(f"| {r['h_over_R']:g} | {r['box_over_R']:g} | {r['tets']} | {r['dofs']} | {p[0]:.2e} | {p[1]:+.2e} "
                 f"| {m[0]:.2e} | {m[1]:+.2e} |")
    return "\n".join(L) + "\n"

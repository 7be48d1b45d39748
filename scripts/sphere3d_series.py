"""The uniform field inside a sphere on 3D meshes (docs/3d-mesh.md): the 3D mesh, dof maps,
sparsity and distributed assembly solving the rigid magnetostatic problem at F = I.

    python scripts/sphere3d_series.py [--h 0.5 0.33 0.25 0.167] [--box 8 16]
    mpirun -n 2 python scripts/sphere3d_series.py ...        # the same numbers

The energy is that of model.md at u = 0 (-1/2 (1 + chi0) |H|^2 - m0.H in the sphere,
-1/2 |H|^2 in the air), assembled by the stand-in family of tests/fem/tet_loops.py (P2 psi on
straight tetrahedra); psi = 0 on the cube |x_i| = box R, half model y >= 0. Exact interior
fields: H = 3 H0 / (3 + chi0) (permeable, chi0 = 1, H0 = e_z) and H = -Mr / 3 (remanent,
Mr = e_z). Prints the volume-weighted RMS error of H over the sphere's cells (relative) and
the error of the mean H_z.
"""
from __future__ import annotations

import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from maepetsc.solve import petsc as petsc_init  # noqa: E402

petsc_init.init([])
from petsc4py import PETSc  # noqa: E402

from kernels.constants import param_row  # noqa: E402
from maepetsc.fem import generate3d  # noqa: E402
from maepetsc.fem.assembly import Assembler  # noqa: E402
from maepetsc.fem.spaces import build_spaces  # noqa: E402
from tests.fem import tet_loops  # noqa: E402

CASES = {"permeable": (1.0, 0.0, (0.0, 0.0, 1.0), 0.75), "remanent": (0.0, 1.0, (0.0, 0.0, 0.0), -1.0 / 3.0)}


def solve(h: float, box: float):
    m = generate3d.sphere_mesh3d(R=1.0, half_box=box, h_sphere=h, h_far=2.0)
    sp = build_spaces(m, clamp_x_m=-np.inf, air="paper")
    sp.fixed[:sp.n_u] = True
    asm = Assembler(m, sp, 1.0, PETSc.COMM_WORLD, PETSc, air="paper", family=tet_loops.family(sp.u_degree))
    mpi = PETSc.COMM_WORLD.tompi4py()
    out = {"cells": m.n_cells, "dofs": asm.N}
    for name, (chi0, Mr, H0, Hz) in CASES.items():
        X = tet_loops.solve_linear(asm, PETSc, param_row(150, chi0, 0, 0, 0, Mr), np.array(H0))
        _, pe = asm.gather(X)
        H = tet_loops.cell_H(asm.xe, pe, asm.H0)
        b = asm.own_cell_mask & (asm.kind == 0)
        vol = m.cell_measures()[asm.cells][b]
        err = H[b] - np.array([0.0, 0.0, Hz])
        V = mpi.allreduce(float(vol.sum()))
        rms = np.sqrt(mpi.allreduce(float((vol * (err ** 2).sum(1)).sum())) / V) / abs(Hz)
        mean = mpi.allreduce(float((vol * H[b, 2]).sum())) / V
        out[name] = (rms, mean / Hz - 1)
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--h", type=float, nargs="+", default=[0.5, 0.33, 0.25, 0.167], help="h_sphere / R")
    ap.add_argument("--box", type=float, nargs="+", default=[8.0], help="box half side / R")
    args = ap.parse_args(argv)
    say = print if PETSc.COMM_WORLD.rank == 0 else (lambda *a, **k: None)
    say("| h / R | box / R | tets | dofs | permeable: RMS error of H | error of mean H_z "
        "| remanent: RMS error of H | error of mean H_z |")
    say("|---|---|---|---|---|---|---|---|")
    for box in args.box:
        for h in args.h:
            r = solve(h, box)
            say(f"| {h:g} | {box:g} | {r['cells']} | {r['dofs']} | {r['permeable'][0]:.2e} | {r['permeable'][1]:+.2e} "
                f"| {r['remanent'][0]:.2e} | {r['remanent'][1]:+.2e} |", flush=True)


if __name__ == "__main__":
    main()

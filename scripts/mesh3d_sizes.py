"""Sizes and quality of the 3D cantilever meshes (docs/3d-mesh.md).

    python scripts/mesh3d_sizes.py [--h-beam 1.0 2.0] [--symmetry y0 none] [--corner-radius 2]

For each h_beam (mm) and symmetry: vertices, tetrahedra (beam / air), edges, the radius-ratio
quality (min, 1st percentile, mean), the beam volume against the exact rounded bar, the mesh
time, and the free dofs of P1 and P2 displacement (P2 potential) with extension air; prints a
markdown table. The box and h_far are the 3D defaults of ``solve --dim 3``.
"""
from __future__ import annotations

import argparse
import math
import time

import numpy as np

from maepetsc.fem import mesh as meshmod, meshing
from maepetsc.fem.spaces import build_spaces
from maepetsc.fem.validate import validate
from maepetsc.model import config as cfgmod


def row(h_beam: float, symmetry: str, corner_radius: float) -> dict:
    cfg = cfgmod.validate({"dim": 3, "h_beam": h_beam, "symmetry": symmetry, "corner_radius": corner_radius})
    t0 = time.perf_counter()
    m, err = meshing.build_mesh(cfg.mesh_spec)
    if err:
        raise SystemExit(err)
    t = time.perf_counter() - t0
    validate(m)
    q = m.quality()
    beam = m.region == meshmod.BEAM
    g = m.geometry
    exact = g["L"] * (g["a"] * g["b"] - (4 - math.pi) * g["corner_radius"] ** 2) * (0.5 if symmetry == "y0" else 1)
    out = dict(h_beam=h_beam, symmetry=symmetry, vertices=m.n_vertices, tets=m.n_cells, beam_tets=int(beam.sum()),
               q_min=q.min(), q_p1=np.percentile(q, 1), q_mean=q.mean(),
               vol_err=m.cell_measures()[beam].sum() / exact - 1, mesh_s=t)
    for k in (1, 2):
        sp = build_spaces(m, u_degree=k)
        out["edges"] = sp.n_edges
        out[f"dofs_P{k}"] = int((~sp.fixed).sum())
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--h-beam", type=float, nargs="+", default=[2.0, 1.0])
    ap.add_argument("--symmetry", nargs="+", default=["y0", "none"])
    ap.add_argument("--corner-radius", type=float, default=cfgmod.CORNER_RADIUS_MM)
    args = ap.parse_args(argv)
    print("| h_beam mm | model | vertices | tets (beam) | edges | free dofs P1 u | free dofs P2 u "
          "| radius ratio min / 1 % / mean | beam volume error | mesh s |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for h in args.h_beam:
        for s in args.symmetry:
            r = row(h, s, args.corner_radius)
            print(f"| {h:g} | {'half' if s == 'y0' else 'whole'} | {r['vertices']} | {r['tets']} ({r['beam_tets']}) "
                  f"| {r['edges']} | {r['dofs_P1']} | {r['dofs_P2']} | {r['q_min']:.2f} / {r['q_p1']:.2f} / "
                  f"{r['q_mean']:.2f} | {100 * r['vol_err']:.2f} % | {r['mesh_s']:.1f} |", flush=True)


if __name__ == "__main__":
    main()

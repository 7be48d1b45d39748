"""``bench mesh3d``: sizes and quality of the 3D cantilever meshes (docs/3d-mesh.md).

The ``[mesh3d]`` table of the benchmark file (``runs/bench.toml``): for each ``h_beam`` (mm) and
``symmetry`` ('y0': the half model, 'none': the whole beam), at ``corner_radius`` (mm), the box and
h_far of a ``solve --dim 3``: vertices, tetrahedra (beam / air), edges, the radius-ratio quality
(min, 1st percentile, mean), the beam volume against the exact rounded bar, the mesh time, and the
free dofs of P1 and P2 displacement (P2 potential, extension air). Written with ``-o DIR``:
``mesh3d.json`` and ``mesh3d.md``.
"""
from __future__ import annotations

import math
import time

import numpy as np

from maepetsc.bench.harness import machine, write_result
from maepetsc.fem import mesh as meshmod, meshing
from maepetsc.fem.spaces import build_spaces
from maepetsc.fem.validate import validate
from maepetsc.model import config as cfgmod
from maepetsc.model.config import ConfigError


def row(h_beam: float, symmetry: str, corner_radius: float) -> dict:
    cfg = cfgmod.validate({"dim": 3, "h_beam": h_beam, "symmetry": symmetry, "corner_radius": corner_radius})
    t0 = time.perf_counter()
    m, err = meshing.build_mesh(cfg.mesh_spec)
    if err:
        raise ConfigError(err)
    t = time.perf_counter() - t0
    validate(m)
    q = m.quality()
    beam = m.region == meshmod.BEAM
    g = m.geometry
    exact = g["L"] * (g["a"] * g["b"] - (4 - math.pi) * g["corner_radius"] ** 2) * (0.5 if symmetry == "y0" else 1)
    out = {"h_beam": h_beam, "symmetry": symmetry, "vertices": int(m.n_vertices), "tets": int(m.n_cells),
           "beam_tets": int(beam.sum()), "q_min": float(q.min()), "q_p1": float(np.percentile(q, 1)),
           "q_mean": float(q.mean()), "vol_err": float(m.cell_measures()[beam].sum() / exact - 1), "mesh_s": t}
    for k in (1, 2):
        sp = build_spaces(m, u_degree=k)
        out["edges"] = int(sp.n_edges)
        out[f"dofs_P{k}"] = int((~sp.fixed).sum())
    return out


def bench_mesh3d(table: dict, output: str | None = None, log=print) -> dict:
    rows = []
    for h in table["h_beam"]:
        for s in table["symmetry"]:
            rows.append(row(float(h), s, float(table["corner_radius"])))
            log(f"h_beam {h:g} mm, symmetry {s}: {rows[-1]['tets']} tets, {rows[-1]['mesh_s']:.1f} s")
    res = {"machine": machine(), "corner_radius_mm": float(table["corner_radius"]), "rows": rows}
    if output:
        write_result(output, "mesh3d", res, mesh3d_markdown(res))
    return res


def mesh3d_markdown(res) -> str:
    L = ["| h_beam mm | model | vertices | tets (beam) | edges | free dofs P1 u | free dofs P2 u "
         "| radius ratio min / 1 % / mean | beam volume error | mesh s |", "|---|---|---|---|---|---|---|---|---|---|"]
    for r in res["rows"]:
        L.append(f"| {r['h_beam']:g} | {'half' if r['symmetry'] == 'y0' else 'whole'} | {r['vertices']} | {r['tets']} "
                 f"({r['beam_tets']}) | {r['edges']} | {r['dofs_P1']} | {r['dofs_P2']} | {r['q_min']:.2f} / "
                 f"{r['q_p1']:.2f} / {r['q_mean']:.2f} | {100 * r['vol_err']:.2f} % | {r['mesh_s']:.1f} |")
    return "\n".join(L) + "\n"

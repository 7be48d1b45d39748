"""The clamp's stiffening of the paper's beam (L/b = 6) under a small weight: 3D against beam
theory and the 2D plane-stress strip, on a series of meshes (docs/3d-vs-2d.md).

    python scripts/clamp3d_series.py [--h-beam 2 1.41 1] [--kappa 150 0.6667] [--corner-radius 0 2] [--length 60]

The beam L x a x b = 60 x 5 x 10 mm is clamped (u = 0) on its whole face x = 0, loaded by its
weight alone (rho of sample 4, G raised to 170 MPa: sag / L ~ 1e-3, a small load), no field
and no remanence, in a thin air box (the field is zero: the air only carries the mesh motion).
For each kappa = K/G (150: nearly incompressible, the model's; 2/3: Poisson's ratio 0), corner
radius and h_beam it prints the 3D tip u_z (P2), the clamped-beam formula with shear
``q L^4/(8 E I) + q L^2/(2 (5/6) G A)`` on the mesh's own section A, I (E = 9 K G/(3 K + G)),
and the 2D plane-stress strip (P2, h_beam 0.25 mm) over the formula; then the Richardson
extrapolation of the 3D tip over the h_beam series (constant ratio). ``--length`` (mm, several
allowed) changes L/b: the clamp's share of the tip falls like b/L. ``--csv FILE`` writes the rows.
"""
from __future__ import annotations

import argparse
import csv
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from maepetsc.solve import petsc as petsc_init  # noqa: E402

PETSc = petsc_init.init([])

from maepetsc.fem import mesh as meshmod  # noqa: E402
from maepetsc.model import config as cfgmod  # noqa: E402
from maepetsc.solve import quantities  # noqa: E402
from maepetsc.solve import loadpath  # noqa: E402
from maepetsc.solve.problem import Cantilever  # noqa: E402
from maepetsc.study.convergence.run import analyse  # noqa: E402

# the paper's beam under a small weight (no field, no remanence); G raised so that the sag is small
BASE = {"sample": 4, "params": "fitted", "G": 1.7e8, "Mr": 0.0, "H0": 0.0, "gravity_steps": 1}
BOX_3D = [1.5, 1.5, 6.5]      # d_z > b/2 = 5 mm
H_2D = 0.25


def formula_m(material, L, A, I) -> float:
    """Tip sag of a clamped beam under its weight, Timoshenko (shear coefficient 5/6), E and G of
    the small-strain law: E = 9 K G / (3 K + G), K = kappa G."""
    G, K = material["G"], material["kappa"] * material["G"]
    E = 9 * K * G / (3 * K + G)
    q = material["rho"] * 9.81 * A
    return q * L ** 4 / (8 * E * I) + q * L ** 2 / (2 * (5 / 6) * G * A)


def mesh_section(m) -> tuple[float, float]:
    """Area and second moment about y (z vertical) of the mesh's clamped face, the polygonal
    section the cells have (the half model's half, which gives the same A / I)."""
    P = m.points[m.facets[meshmod.CLAMP]]
    d1, d2 = P[:, 1, 1:] - P[:, 0, 1:], P[:, 2, 1:] - P[:, 0, 1:]
    area = 0.5 * np.abs(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0])
    z = P[:, :, 2]
    Iz = area / 6 * ((z ** 2).sum(1) + z[:, 0] * z[:, 1] + z[:, 1] * z[:, 2] + z[:, 2] * z[:, 0])
    return float(area.sum()), float(Iz.sum())


def gravity_tip(cfg, comm=None):
    """(tip u_z m, Cantilever) of the gravity state of ``cfg``; the caller destroys the case."""
    c = Cantilever(cfgmod.validate(cfg), PETSc, comm=comm)
    loadpath.run_branches(c, loadpath.branches_of([0.0]))
    s = quantities.state_summary(c, c.X)
    return -s.tip_uz_mm * 1e-3, c, s


def strip_2d_m(kappa: float, length: float, h_beam: float = H_2D) -> float:
    """The 2D plane-stress strip's gravity tip sag (m), same material."""
    tip, c, _ = gravity_tip({**BASE, "kappa": kappa, "h_beam": h_beam, "u_degree": 2, "path_h_beam": 0.0,
                             "box": [1.5, 1.5, 4.0], "length": length})
    c.destroy()
    return tip


def run(h_beams, kappas, radii, lengths=(60.0,), log=print) -> list:
    rows = []
    for length, kappa in ((x, k) for x in lengths for k in kappas):
        two = strip_2d_m(kappa, length)
        for r in radii:
            for h in h_beams:
                tip, c, s = gravity_tip({**BASE, "box": BOX_3D, "h_far": max(2.0, h), "kappa": kappa, "dim": 3,
                                         "corner_radius": r, "h_beam": h, "u_degree": 2, "length": length})
                A, I = mesh_section(c.mesh)
                f = formula_m(c.material, c.beam.L_m, A, I)
                two_f = formula_m(c.material, c.beam.L_m, c.beam.a_m, c.beam.a_m ** 3 / 12)   # per unit width
                wp = s.extra["width_profile"]
                row = {"length_mm": length, "kappa": kappa, "corner_radius_mm": r, "h_beam_mm": h, "dofs": c.dofs, "tip_3d_mm": tip * 1e3,
                       "formula_mm": f * 1e3, "tip_3d_over_formula": tip / f, "tip_2d_mm": two * 1e3,
                       "tip_2d_over_formula": two / two_f, "tip_3d_over_2d": tip / two,
                       "edge_centre_ratio": wp[-1][1] / wp[0][1]}
                rows.append(row)
                log(", ".join(f"{k} {v:.6g}" if isinstance(v, float) else f"{k} {v}" for k, v in row.items()))
                c.destroy()
    return rows


def extrapolate(rows) -> list:
    """Richardson extrapolation of the 3D tip / formula per (kappa, corner radius)."""
    out = []
    for key in dict.fromkeys((r["length_mm"], r["kappa"], r["corner_radius_mm"]) for r in rows):
        sel = [r for r in rows if (r["length_mm"], r["kappa"], r["corner_radius_mm"]) == key]
        sel.sort(key=lambda r: -r["h_beam_mm"])
        if len(sel) < 3:
            continue
        a = analyse([r["tip_3d_over_formula"] for r in sel], levels=[r["h_beam_mm"] for r in sel])
        out.append({"length_mm": key[0], "kappa": key[1], "corner_radius_mm": key[2], "orders": a["orders"],
                    "extrapolated": a["extrapolated"], "error_estimate": a["error_estimate"]})
    return out


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--h-beam", type=float, nargs="+", default=[2.0, 2.0 / math.sqrt(2), 1.0])
    ap.add_argument("--kappa", type=float, nargs="+", default=[150.0, 2.0 / 3.0])
    ap.add_argument("--corner-radius", type=float, nargs="+", default=[0.0, 2.0])
    ap.add_argument("--length", type=float, nargs="+", default=[60.0])
    ap.add_argument("--csv", default=None)
    a = ap.parse_args(argv)
    say = print if PETSc.COMM_WORLD.rank == 0 else (lambda *x, **k: None)
    rows = run(a.h_beam, a.kappa, a.corner_radius, a.length, log=lambda s: say(s, flush=True))
    for e in extrapolate(rows):
        say(f"L {e['length_mm']:g} mm, kappa {e['kappa']:g}, r {e['corner_radius_mm']:g} mm: 3D tip / formula extrapolated "
            f"{e['extrapolated']:.5f} (+- {e['error_estimate']:.1e}), observed orders "
            + ", ".join(f"{o:.2f}" for o in e["orders"] if np.isfinite(o)))
    if a.csv and PETSc.COMM_WORLD.rank == 0:
        with open(a.csv, "w", newline="") as f:
            w = csv.DictWriter(f, fieldnames=list(rows[0]))
            w.writeheader()
            w.writerows(rows)


if __name__ == "__main__":
    main()

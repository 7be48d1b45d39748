"""A study's stored branches collected: which are up to date, the rows of ``results.csv``, the
failures, the slopes d tip / d H0, and the beam outlines drawn in the figures.
"""
from __future__ import annotations

import csv
import os

import numpy as np

from maepetsc.fem.mesh import boundary_facets
from maepetsc.model import config as cfgmod
from maepetsc.post.output import atomic_path
from maepetsc.study.layout import field_dir, read_branch
from maepetsc.study.spec import Case, Study


GENERAL_COLUMNS = ["case", "H0_angle_deg", "tip_angle_deg"]   # studies of named cases or field angles


# studies with 3D cases: the u_z at the end face's edge (L, b/2, 0) over that at its centre (L, 0, 0)
DIM3_COLUMNS = ["dim", "width_mm", "corner_radius_mm", "h_beam_mm", "edge_centre_ratio"]


RESULT_COLUMNS = ["sample", "params", "air", "H0_A_per_m", "tip_ux_mm", "tip_uz_mm", "energy_J_per_m",
                  "load_steps", "newton_iterations", "dtip_uz_dH0_mm_per_kA_m", "converged", "min_J2",
                  "G_Pa", "Mr_A_per_m", "chi0", "rho", "f1_Hz", "f2_Hz"]


def branch_state(out: str, case: Case, kind: str) -> str:
    """'missing' (never computed, or its files are incomplete), 'current' (computed with these
    settings) or 'other' (computed with other settings: not overwritten without force)."""
    rec = read_branch(out, case, kind)
    if rec is None:
        return "missing"
    if rec.get("hash") != case.branch_hash(kind):
        return "other"
    # the field files must still be there
    ok = all(os.path.isfile(os.path.join(field_dir(out, case, p["H0_A_per_m"]), "fields.vtu")) and "f1_Hz" in p
             for p in rec.get("points", []))
    return "current" if ok else "missing"


def collect(study: Study, out: str) -> tuple[list, list]:
    """(rows of results.csv, failures) from the stored branches; rank 0."""
    rows, failures = [], []
    for case in study.cases:
        pts, mat = {}, None
        for kind in case.branches:
            rec = read_branch(out, case, kind)
            if rec is None:
                continue
            mat = rec["material"]
            for p in rec["points"]:
                pts[p["H0_A_per_m"]] = p
            if rec["failed"]:
                reached = [p["H0_A_per_m"] for p in rec["points"]]
                f = dict(rec["failed"], case=case.name, kind=kind, group=case.group, air=case.cfg.air,
                         missing=[t for t in rec["targets"] if t not in reached],
                         last_field_A_per_m=(reached[-1] if reached else
                                             None if rec["failed"]["last_H0_A_per_m"] is None else 0.0))
                failures.append(f)
        if mat is None:
            mat = cfgmod.material(case.cfg)
        ok = sorted(h for h, p in pts.items() if p["converged"])
        slope = _path_slopes(ok, [pts[h]["tip_uz_mm"] for h in ok])
        for h in study.H0:
            p = pts.get(h)
            conv = p is not None and p["converged"]
            rows.append({
                "sample": case.cfg.sample, "params": case.cfg.params, "air": case.cfg.air,
                "case": case.name, "group": case.group, "H0_A_per_m": h,
                "tip_ux_mm": p["tip_ux_mm"] if p else None, "tip_uz_mm": p["tip_uz_mm"] if p else None,
                "energy_J_per_m": p["energy_J_per_m"] if p else None,
                "load_steps": p["load_steps"] if p else None,
                "newton_iterations": p["newton_iterations"] if p else None,
                "dtip_uz_dH0_mm_per_kA_m": slope.get(h), "converged": conv,
                "min_J2": p["min_J2"] if p else None,
                "G_Pa": mat["G"], "Mr_A_per_m": mat["Mr"], "chi0": mat["chi0"], "rho": mat["rho"],
                "kappa": mat["kappa"], "field_model": str(case.cfg.field_model),
                "wall_s": p["wall_s"] if p else None, "outline_mm": p["outline_mm"] if p else None,
                "h_beam_mm": case.cfg.h_beam, "box_mm": case.cfg.box, "u_degree": case.cfg.u_degree,
                "length_mm": case.cfg.length, "thickness_mm": case.cfg.thickness,
                "coarse": p.get("coarse") if p else None,
                "f1_Hz": p.get("f1_Hz") if p else None, "f2_Hz": p.get("f2_Hz") if p else None,
                "family": case.family or case.group, "H0_angle_deg": case.cfg.H0_angle,
                "tip_angle_deg": p.get("tip_angle_deg") if p else None, "magnet_gap_mm": case.gap_mm,
                "dim": case.cfg.dim, "width_mm": case.cfg.width, "corner_radius_mm": case.cfg.corner_radius,
                "edge_centre_ratio": p.get("edge_centre_ratio") if p else None,
                "width_profile": p.get("width_profile") if p else None,
            })
    return rows, failures


def _path_slopes(H, tip) -> dict:
    """d tip / d H0 in mm per kA/m: central differences, one-sided at the ends."""
    n = len(H)
    if n < 2:
        return {}
    h = np.asarray(H) / 1e3
    f = np.asarray(tip)
    out = {}
    for i in range(n):
        lo, hi = max(i - 1, 0), min(i + 1, n - 1)
        out[H[i]] = float((f[hi] - f[lo]) / (h[hi] - h[lo]))
    return out


def write_results_csv(path: str, rows: list, columns=RESULT_COLUMNS) -> None:
    with atomic_path(path) as tmp:
        with open(tmp, "w", newline="") as f:
            w = csv.writer(f)
            w.writerow(columns)
            for r in rows:
                w.writerow(["" if r[k] is None else (f"{r[k]:.9g}" if isinstance(r[k], float) else r[k])
                            for k in columns])


def beam_outline_loop(mesh) -> np.ndarray:
    """Vertex indices of the beam's boundary (cells of region 0) as one closed loop."""
    return _triangles_loop(mesh.cells[mesh.region == 0])


def section_outline_loop(mesh3) -> np.ndarray | None:
    """3D: vertex indices of the outline of the beam's section y = 0 (its faces on the symmetry
    plane of a half model) as one closed loop; None for a whole model (no faces at y = 0)."""
    faces = boundary_facets(mesh3.cells[mesh3.region == 0])
    y = mesh3.points[:, 1]
    faces = faces[(np.abs(y[faces]) <= 1e-9 * np.ptp(mesh3.points[:, 0])).all(axis=1)]
    return _triangles_loop(faces) if mesh3.symmetry == "y0" and len(faces) else None


def _triangles_loop(cells) -> np.ndarray:
    """The boundary of a connected set of triangles (vertex triples) as one closed loop."""
    e = np.sort(np.concatenate([cells[:, [0, 1]], cells[:, [1, 2]], cells[:, [2, 0]]]), axis=1)
    uniq, count = np.unique(e, axis=0, return_counts=True)
    edges = uniq[count == 1]
    nbr = {}
    for a, b in edges:
        nbr.setdefault(int(a), []).append(int(b))
        nbr.setdefault(int(b), []).append(int(a))
    start = int(edges[0, 0])
    loop, prev, cur = [start], None, start
    while True:
        nxt = [v for v in nbr[cur] if v != prev]
        if not nxt:
            break
        prev, cur = cur, nxt[0]
        if cur == start:
            break
        loop.append(cur)
    loop.append(start)
    return np.asarray(loop)

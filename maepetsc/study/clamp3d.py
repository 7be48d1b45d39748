"""The clamp's stiffening of the paper's beam under a small weight (docs/3d-vs-2d.md): the 3D tip
against beam theory and the 2D plane-stress strip, on a series of meshes.

``python -m maepetsc clamp3d FILE.toml [-o DIR]`` (``runs/clamp3d.toml``; :func:`run`). The beam
L x a x b is clamped (u = 0) on its whole face x = 0 and loaded by its weight alone (the ``[case]``
keys: sample 4's rho, G raised so that sag / L ~ 1e-3, no remanence, no field), in a thin air box
(the field is zero: the air only carries the mesh motion). For each length, kappa = K/G and corner
radius of the file, and each 3D h_beam, every solve goes through the solve driver
(:func:`maepetsc.solve.driver.solve`): the 3D tip u_z, the clamped-beam formula with shear
``q L^4/(8 E I) + q L^2/(2 (5/6) G A)`` on the mesh's own section A, I (E = 9 K G/(3 K + G)), and
the 2D strip (h_beam ``h_beam_2d``) over its formula; then the Richardson extrapolation of the 3D
tip / formula over the h_beam series. Writes ``clamp3d.csv``, ``extrapolated.csv`` and
``clamp3d.md`` into the output directory.
"""
from __future__ import annotations

import csv
import math
import os

import numpy as np

from maepetsc.fem import mesh as meshmod
from maepetsc.model import config as cfgmod
from maepetsc.model.config import ConfigError, Key
from maepetsc.solve import driver
from maepetsc.study.convergence.run import analyse

KEYS = [Key("output", str, "out/clamp3d", "output directory"),
        Key("h_beam", list, None, "3D element sizes in the beam, mm, coarsest first"),
        Key("kappa", list, [150.0, 2.0 / 3.0], "K/G of each series (150: the model's; 2/3: Poisson's ratio 0)"),
        Key("corner_radius", list, [0.0, 2.0], "corner radii of the 3D beam, mm"),
        Key("length", list, [60.0], "beam lengths, mm"),
        Key("h_beam_2d", float, 0.25, "element size of the 2D strip, mm"),
        Key("box_3d", list, [1.5, 1.5, 6.5], "the 3D air box d_left d_right d_z, mm (d_z > b/2)"),
        Key("box_2d", list, [1.5, 1.5, 4.0], "the 2D air box, mm"),
        Key("case", dict, {}, "solve keys of every solve (material, gravity steps)")]
LISTS = ("h_beam", "kappa", "corner_radius", "length")


def load(path: str) -> dict:
    spec = cfgmod.check_table(KEYS, cfgmod.load_toml(path), source=path)
    for k in LISTS + ("box_3d", "box_2d"):
        v = spec[k]
        ok = isinstance(v, list) and v and all(isinstance(x, (int, float)) and not isinstance(x, bool)
                                              and math.isfinite(x) and x >= 0 for x in v)
        if not ok or (k != "corner_radius" and min(v) <= 0):
            raise ConfigError(f"{path}: {k} = {v!r}: expected a non-empty list of numbers > 0"
                              + (" (>= 0)" if k == "corner_radius" else ""))
        spec[k] = [float(x) for x in v]
    if spec["h_beam"] is None:
        raise ConfigError(f"{path}: h_beam: the 3D element sizes are missing")
    spec["path"] = path
    cfgmod.validate(config_3d(spec, spec["length"][0], spec["kappa"][0], spec["corner_radius"][0],
                              spec["h_beam"][0]))      # the case's keys checked before any solve
    return spec


def config_3d(spec, length, kappa, radius, h) -> dict:
    return {**spec["case"], "H0": 0.0, "box": spec["box_3d"], "h_far": max(2.0, h), "kappa": kappa, "dim": 3,
            "corner_radius": radius, "h_beam": h, "u_degree": 2, "length": length}


def config_2d(spec, length, kappa) -> dict:
    return {**spec["case"], "H0": 0.0, "kappa": kappa, "h_beam": spec["h_beam_2d"], "u_degree": 2,
            "path_h_beam": 0.0, "box": spec["box_2d"], "length": length}


def formula_m(material, L, A, I) -> float:
    """Tip sag of a clamped beam under its weight, Timoshenko (shear coefficient 5/6), E and G of
    the small-strain law: E = 9 K G / (3 K + G), K = kappa G."""
    G, K = material["G"], material["kappa"] * material["G"]
    E = 9 * K * G / (3 * K + G)
    q = material["rho"] * 9.81 * A
    return q * L ** 4 / (8 * E * I) + q * L ** 2 / (2 * (5 / 6) * G * A)


def mesh_section(m) -> tuple[float, float]:
    """Area and second moment about y (z vertical) of the mesh's clamped face, the polygonal
    section the cells have (a half model's half, which gives the same A / I)."""
    P = m.points[m.facets[meshmod.CLAMP]]
    d1, d2 = P[:, 1, 1:] - P[:, 0, 1:], P[:, 2, 1:] - P[:, 0, 1:]
    area = 0.5 * np.abs(d1[:, 0] * d2[:, 1] - d1[:, 1] * d2[:, 0])
    z = P[:, :, 2]
    Iz = area / 6 * ((z ** 2).sum(1) + z[:, 0] * z[:, 1] + z[:, 1] * z[:, 2] + z[:, 2] * z[:, 0])
    return float(area.sum()), float(Iz.sum())


def _sag(cfg, PETSc):
    """(tip sag m, Solution) of the gravity state; the caller destroys ``sol.case``."""
    sol = driver.solve(cfgmod.validate(cfg), PETSc)
    return -sol.result.tip_uz_mm * 1e-3, sol


def run(spec: dict, PETSc, output: str | None = None, log=print) -> dict:
    """The rows (one per length, kappa, corner radius, h_beam) and the extrapolations; written on rank 0."""
    rows = []
    for length in spec["length"]:
        for kappa in spec["kappa"]:
            two, sol = _sag(config_2d(spec, length, kappa), PETSc)
            beam = sol.case.beam
            two_f = formula_m(sol.case.material, beam.L_m, beam.a_m, beam.a_m ** 3 / 12)   # per unit width
            sol.case.destroy()
            for r in spec["corner_radius"]:
                for h in spec["h_beam"]:
                    tip, sol = _sag(config_3d(spec, length, kappa, r, h), PETSc)
                    c = sol.case
                    A, I = mesh_section(c.mesh)
                    f = formula_m(c.material, c.beam.L_m, A, I)
                    wp = sol.result.state_extra["width_profile"]
                    row = {"length_mm": length, "kappa": kappa, "corner_radius_mm": r, "h_beam_mm": h,
                           "dofs": sol.result.dofs, "tip_3d_mm": tip * 1e3, "formula_mm": f * 1e3,
                           "tip_3d_over_formula": tip / f, "tip_2d_mm": two * 1e3, "tip_2d_over_formula": two / two_f,
                           "tip_3d_over_2d": tip / two, "edge_centre_ratio": wp[-1][1] / wp[0][1]}
                    c.destroy()
                    rows.append(row)
                    log(", ".join(f"{k} {v:.6g}" if isinstance(v, float) else f"{k} {v}" for k, v in row.items()))
    ext = extrapolate(rows)
    for e in ext:
        log(f"L {e['length_mm']:g} mm, kappa {e['kappa']:g}, r {e['corner_radius_mm']:g} mm: 3D tip / formula "
            f"extrapolated {e['extrapolated']:.5f} (+- {e['error_estimate']:.1e}), observed order {e['order']:.2f}")
    out = output or spec["output"]
    if PETSc.COMM_WORLD.rank == 0:
        write(out, rows, ext, spec["path"])
        log(f"wrote {out}/clamp3d.csv, {'extrapolated.csv, ' if ext else ''}clamp3d.md")
    return {"rows": rows, "extrapolated": ext, "output": out}


def extrapolate(rows) -> list:
    """Richardson extrapolation of the 3D tip / formula per (length, kappa, corner radius): three
    levels or more (:func:`maepetsc.study.convergence.run.analyse`)."""
    out = []
    for key in dict.fromkeys((r["length_mm"], r["kappa"], r["corner_radius_mm"]) for r in rows):
        sel = sorted((r for r in rows if (r["length_mm"], r["kappa"], r["corner_radius_mm"]) == key),
                     key=lambda r: -r["h_beam_mm"])
        if len(sel) < 3:
            continue
        a = analyse([r["tip_3d_over_formula"] for r in sel], levels=[r["h_beam_mm"] for r in sel])
        out.append({"length_mm": key[0], "kappa": key[1], "corner_radius_mm": key[2], "order": a["order"],
                    "extrapolated": a["extrapolated"], "error_estimate": a["error_estimate"]})
    return out


def _csv(path, rows):
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows[0]))
        w.writeheader()
        w.writerows(rows)


def write(out, rows, ext, path) -> None:
    os.makedirs(out, exist_ok=True)
    _csv(os.path.join(out, "clamp3d.csv"), rows)
    if ext:
        _csv(os.path.join(out, "extrapolated.csv"), ext)
    L = ["# The clamp under a small weight: 3D against beam theory and the 2D strip", "",
         f"`python -m maepetsc clamp3d {path}`", "",
         "| L (mm) | kappa | r (mm) | h_beam (mm) | dofs | tip 3D (mm) | 3D / formula | 2D / formula | 3D / 2D |",
         "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        L.append(f"| {r['length_mm']:g} | {r['kappa']:.4g} | {r['corner_radius_mm']:g} | {r['h_beam_mm']:.3g} | "
                 f"{r['dofs']:,} | {r['tip_3d_mm']:.6f} | {r['tip_3d_over_formula']:.5f} | "
                 f"{r['tip_2d_over_formula']:.5f} | {r['tip_3d_over_2d']:.5f} |")
    if ext:
        L += ["", "| L (mm) | kappa | r (mm) | 3D / formula extrapolated | error estimate | observed order |",
              "|---|---|---|---|---|---|"]
        L += [f"| {e['length_mm']:g} | {e['kappa']:.4g} | {e['corner_radius_mm']:g} | {e['extrapolated']:.5f} | "
              f"{e['error_estimate']:.1e} | {e['order']:.2f} |" for e in ext]
    with open(os.path.join(out, "clamp3d.md"), "w") as f:
        f.write("\n".join(L) + "\n")

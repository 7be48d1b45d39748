"""A study's rows against the hard-magnetic elastica (study key ``elastica = true``,
docs/literature.md): the dimensionless load ``mu0 Mr H0 A L^2 / EI``, the FE and elastica tips
normalised by L, and the self-field effect (``full`` against ``applied`` on the same beam).

The elastica (:mod:`maepetsc.model.elastica`) is the slender, inextensible, unshearable limit of
the case's beam: E = 9 K G / (3 K + G) (the small-strain law, :func:`maepetsc.model.beam.plane_stress_E`),
A / I = 12 / t^2 for the 2D plate per unit width and for a sharp-edged 3D section alike.
"""
from __future__ import annotations

import math

import numpy as np

from maepetsc.model.beam import plane_stress_E
from maepetsc.model.elastica import MU0, elastica_at_loads


# results.csv columns of a study with elastica = true (tip_angle_deg is a column of every named study)
ELASTICA_COLUMNS = ["field_model", "kappa", "load", "tip_x_over_L", "tip_z_over_L", "elastica_x_over_L",
                    "elastica_z_over_L", "elastica_angle_deg", "elastica_error_over_L"]


def case_obstacle(cfg) -> str | None:
    """Why the case ``cfg`` (a validated SolveConfig) is not an elastica beam, or None."""
    if cfg.gravity:
        return "gravity = true (the elastica has no weight)"
    if cfg.Mr_angle != 0.0 or cfg.remanence or cfg.region or cfg.magnet:
        return "the remanence must be uniform along the axis (Mr_angle = 0, no remanence/region/magnet tables)"
    if cfg.dim == 3 and cfg.corner_radius:
        return f"corner_radius = {cfg.corner_radius:g} mm (the reference takes A / I = 12 / t^2: sharp edges)"
    return None


def load_number(Mr_A_per_m, H0_A_per_m, G_Pa, kappa, L_mm, t_mm) -> float:
    """|mu0 Mr H0| A L^2 / (E I) with A / I = 12 / t^2 and E = 9 kappa G / (3 kappa + 1)."""
    E = plane_stress_E(G_Pa, kappa)
    return abs(12.0 * MU0 * Mr_A_per_m * H0_A_per_m) * L_mm ** 2 / (E * t_mm ** 2)


def _direction(row):
    """(field angle in (0, 180) for the elastica, sign of z): the field of a negative Mr H0 points the
    other way; a field below the axis is the mirror image of one above. None along the axis."""
    ang = row["H0_angle_deg"] + (180.0 if row["Mr_A_per_m"] * row["H0_A_per_m"] < 0 else 0.0)
    ang = (ang + 180.0) % 360.0 - 180.0
    if ang in (0.0, -180.0):
        return None
    return (ang, 1.0) if ang > 0 else (-ang, -1.0)


def with_elastica(rows: list) -> list:
    """``rows`` (of :func:`maepetsc.study.collect.collect`) with the columns of ``ELASTICA_COLUMNS``;
    the elastica is computed once per distinct (load, angle)."""
    out, todo = [], {}
    for r in rows:
        L, t = r["length_mm"], r["thickness_mm"]
        lam = load_number(r["Mr_A_per_m"], r["H0_A_per_m"], r["G_Pa"], r["kappa"], L, t)
        d = _direction(r) if r["H0_A_per_m"] != 0.0 else (90.0, 1.0)
        r = dict(r, load=lam, **{k: None for k in ELASTICA_COLUMNS[3:]})
        if r["tip_ux_mm"] is not None and r["converged"]:
            r["tip_x_over_L"] = 1.0 + r["tip_ux_mm"] / L
            r["tip_z_over_L"] = r["tip_uz_mm"] / L
        if d is not None:
            todo.setdefault(d[0], set()).add(lam)
        out.append(dict(r, _dir=d))
    ref = {}
    for ang, lams in todo.items():
        lams = sorted(lams)
        th, x, z = elastica_at_loads(lams, ang)
        ref.update({(ang, lam): (a, xx, zz) for lam, a, xx, zz in zip(lams, th, x, z)})
    for r in out:
        d = r.pop("_dir")
        if d is None:
            continue
        th, x, z = ref[(d[0], r["load"])]
        r.update(elastica_x_over_L=x, elastica_z_over_L=d[1] * z, elastica_angle_deg=d[1] * math.degrees(th))
        if r.get("tip_x_over_L") is not None:
            r["elastica_error_over_L"] = math.hypot(r["tip_x_over_L"] - x, r["tip_z_over_L"] - d[1] * z)
    return out


def _pair_key(r):
    return (r.get("dim", 2), r["length_mm"], r["thickness_mm"], r.get("width_mm"), r["G_Pa"], r["Mr_A_per_m"],
            r["kappa"], r["H0_angle_deg"], r["H0_A_per_m"])


def self_field_pairs(rows: list) -> list:
    """(applied row, full row) of the same beam, mesh-free key (dimension, geometry, material, field)."""
    full = {_pair_key(r): r for r in rows if r.get("field_model") == "full"}
    return [(r, full[_pair_key(r)]) for r in rows if r.get("field_model") == "applied" and _pair_key(r) in full]


def _g(v, fmt="{:.4f}"):
    return "—" if v is None else fmt.format(v)


def section(rows: list) -> list:
    """Markdown lines of summary.md: every row against the elastica, then the self-field effect."""
    L = ["## Against the hard-magnetic elastica", "",
         "Tip position over L (x/L, z/L; x from the clamp), tip angle (degrees) of the FE case and of the "
         "elastica of its beam (slender limit, E = 9KG/(3K+G), A/I = 12/t^2), at the dimensionless load "
         "mu0 Mr H0 A L^2 / EI; |d|/L: distance of the two tips over L (columns `load`, `tip_x_over_L`, "
         "`elastica_z_over_L`, ... of results.csv; figure `figures/elastica.png`).", "",
         "| case | dim | field model | field angle | mu0 H0 (mT) | load | FE x/L | FE z/L | FE angle | elastica x/L "
         "| elastica z/L | elastica angle | \\|d\\|/L |", "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        conv = r["converged"]
        L.append(f"| {r['family']} | {r.get('dim', 2)} | {r.get('field_model')} | {r['H0_angle_deg']:g} | "
                 f"{1e3 * MU0 * r['H0_A_per_m']:.3g} | {r['load']:.4g} | "
                 + (" | ".join(_g(r.get(k), f) for k, f in (("tip_x_over_L", "{:.4f}"), ("tip_z_over_L", "{:.4f}"),
                                                             ("tip_angle_deg", "{:.2f}")))
                    if conv else "not converged | | ")
                 + f" | {_g(r.get('elastica_x_over_L'))} | {_g(r.get('elastica_z_over_L'))} | "
                 f"{_g(r.get('elastica_angle_deg'), '{:.2f}')} | {_g(r.get('elastica_error_over_L'), '{:.5f}')} |")
    pairs = self_field_pairs(rows)
    if pairs:
        L += ["", "The self-field effect: `full` (the beam's own field) against `applied` (H = H0) on the same "
              "beam and field; the difference of z/L relative to `applied`.", "",
              "| beam | dim | field angle | mu0 H0 (mT) | z/L applied | z/L full | full - applied | x/L applied "
              "| x/L full |", "|---|---|---|---|---|---|---|---|---|"]
        for a, f in pairs:
            za, zf = a.get("tip_z_over_L"), f.get("tip_z_over_L")
            rel = (zf - za) / abs(za) if za and zf is not None else None
            L.append(f"| {a['family']} / {f['family']} | {a.get('dim', 2)} | {a['H0_angle_deg']:g} | "
                     f"{1e3 * MU0 * a['H0_A_per_m']:.3g} | {_g(za)} | {_g(zf)} | {_g(rel, '{:+.2%}')} | "
                     f"{_g(a.get('tip_x_over_L'))} | {_g(f.get('tip_x_over_L'))} |")
    return L + [""]


def curve(phi_deg: float, load_max: float, n: int = 120):
    """The elastica from load 0 to ``load_max`` at the field angle ``phi_deg``: arrays (load, x/L, z/L)
    on ``n`` loads spaced more densely at small loads (where the tip moves fastest)."""
    lam = load_max * np.linspace(0.0, 1.0, n) ** 2
    _, x, z = elastica_at_loads(lam, phi_deg)
    return lam, x, z

"""The far field in a convergence study: the levels of the ``kelvin`` (disc radius) and ``box``
(box scale) series side by side (:func:`compare`).

Each level's quantity (tip u_z; for a rigid case, ``rigid = true``, the body mean of H_x) is set
against the mean of the kelvin levels whose radius is at least ``[kelvin] mean_from`` (mm; default:
every kelvin level): the Kelvin disc has no truncation error, its levels differ by their meshes
only. A rigid remanent beam in 2D (chi0 = 0, Mr along x, no regions, magnets or remanence
function) is also set against the exact mean H_x of its end faces' charges
(:func:`maepetsc.post.exact.rectangle_mean_Hx`). Written by :func:`write`: a section of
``report.md``, ``far_field.csv`` and ``far_field.png`` (|relative difference| against the disc
radius or the box margin d_left).
"""
from __future__ import annotations

import os

import numpy as np

from maepetsc.model import config as cfgmod, geometry
from maepetsc.post import plotting
from maepetsc.post.exact import rectangle_mean_Hx
from maepetsc.study.convergence.spec import level_config

COLUMNS = ("H0_A_per_m", "series", "level", "size_mm", "dofs", "value", "vs_mean", "vs_exact")


def _exact(cfg):
    """The exact body mean H_x of a rigid remanent rectangle, where it applies (else None)."""
    mat = cfgmod.material(cfg)
    plain = not (cfg.get("region") or cfg.get("magnet") or cfg.get("remanence"))
    if not (cfg.rigid and cfg.dim == 2 and mat["chi0"] == 0 and (cfg.Mr_angle or 0.0) == 0 and plain):
        return None
    beam = geometry.beam_of(cfg)
    return rectangle_mean_Hx(mat["Mr"], beam.L_m, beam.a_m)


def _rel(x, ref):
    return float(x / ref - 1) if ref else float("nan")


def compare(report: dict, spec: dict) -> dict | None:
    """{"quantity", "mean_from", "exact", "fields": {H0: {"mean", "levels": [...]}}} of a
    convergence study with a ``kelvin`` series (else None)."""
    if "kelvin" not in report["series"]:
        return None
    kel = spec["series"]["kelvin"]
    cfg = level_config(spec, "kelvin", kel["values"][0])
    qty = "H_mean_x_A_per_m" if cfg.rigid else "tip_uz_mm"
    exact = _exact(cfg)
    mean_from = kel.get("mean_from", 0.0)
    fields = {}
    for H0 in spec["H0"]:
        rows = {n: [r for r in report["series"][n]["rows"] if r["H0_A_per_m"] == H0 and r["converged"]]
                for n in ("kelvin", "box") if n in report["series"]}
        ref = [r[qty] for r in rows["kelvin"] if r["radius"] >= mean_from]
        mean = float(np.mean(ref)) if ref else float("nan")
        levels = []
        for n, rr in rows.items():
            for r in rr:
                if n == "kelvin":
                    size, name = r["radius"], f"kelvin R = {r['radius']:g} mm"
                else:
                    size = level_config(spec, "box", r["scale"])["box"][0]
                    name = f"box x{r['scale']:g}"
                levels.append({"H0_A_per_m": H0, "series": n, "level": name, "size_mm": size, "dofs": r["dofs"],
                               "value": r[qty], "vs_mean": _rel(r[qty], mean),
                               "vs_exact": _rel(r[qty], exact) if exact is not None else None})
        fields[H0] = {"mean": mean, "n_mean": len(ref), "levels": levels}
    return {"quantity": qty, "mean_from": mean_from, "exact": exact, "fields": fields}


def markdown(ff: dict) -> list:
    q, ex = ff["quantity"], ff["exact"]
    md = [f"## Far field: the kelvin and box levels, {q}", ""]
    for H0, f in ff["fields"].items():
        md += [f"H0 = {H0:+g} A/m: the kelvin mean (the {f['n_mean']} kelvin level(s) of radius >= "
               f"{ff['mean_from']:g} mm) is {f['mean']:.6g}"
               + (f"; the exact rigid mean H_x {ex:.2f} A/m (kelvin mean {100 * _rel(f['mean'], ex):+.3f} %)"
                  if ex is not None else "") + ".", "",
               f"| far field | dofs | {q} | vs the kelvin mean |" + (" vs exact |" if ex is not None else ""),
               "|---|---|---|---|" + ("---|" if ex is not None else "")]
        for lv in f["levels"]:
            md.append(f"| {lv['level']} | {lv['dofs']:,} | {lv['value']:.6g} | {100 * lv['vs_mean']:+.3f} % |"
                      + (f" {100 * lv['vs_exact']:+.3f} % |" if ex is not None else ""))
        md.append("")
    return md


def write(ff: dict, out_dir: str) -> None:
    """far_field.csv and far_field.png (rank 0)."""
    lines = [",".join(COLUMNS)]
    for f in ff["fields"].values():
        for lv in f["levels"]:
            lines.append(",".join("" if lv[k] is None else str(lv[k]) for k in COLUMNS))
    with open(os.path.join(out_dir, "far_field.csv"), "w") as fh:
        fh.write("\n".join(lines) + "\n")
    plt = plotting.pyplot()
    refs = [("vs_mean", "the kelvin mean")] + ([("vs_exact", "exact")] if ff["exact"] is not None else [])
    fig, axes = plt.subplots(1, len(refs), figsize=(4.6 * len(refs), 3.6), squeeze=False)
    for ax, (key, what) in zip(axes[0], refs):
        for H0, f in ff["fields"].items():
            for n, label in (("kelvin", "kelvin, radius"), ("box", "box, margin d_left")):
                lv = [x for x in f["levels"] if x["series"] == n]
                if lv:
                    ax.semilogx([x["size_mm"] for x in lv], [100 * abs(x[key]) for x in lv], "o-",
                                label=f"{label}, H0 = {H0 / 1e3:+g} kA/m")
        ax.set(xlabel="radius or box margin d_left (mm)", ylabel=f"|{ff['quantity']} / {what} - 1| (%)")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=7)
    fig.tight_layout()
    plotting.save(fig, os.path.join(out_dir, "far_field.png"))

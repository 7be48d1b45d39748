"""A convergence study's tables: ``report.md``, the CSV files of the degree comparison, the air
models' summaries.
"""
from __future__ import annotations

import os

import numpy as np

from maepetsc.post import output
from maepetsc.study.convergence import far_field
from maepetsc.study.convergence.plots import plot, plot_comparison
from maepetsc.study.convergence.spec import QUANTITIES, RIGID_QUANTITIES, WORK_COLUMNS


def write_report(report: dict, out_dir: str) -> None:
    os.makedirs(out_dir, exist_ok=True)
    keys = ["series", "param_value", "u_degree", "H0_A_per_m", "converged", "dofs", "load_steps",
            "newton_iterations", *WORK_COLUMNS, "min_J2", "reused", "wall_s", "setup_s", "solve_s", "compile_s",
            *QUANTITIES, *RIGID_QUANTITIES, "last_converged_H0"]
    lines = [",".join(keys)]
    for name, s in report["series"].items():
        for r in s["rows"]:
            r = dict(r, param_value=r[s["param"]], **{k: r["counts"][k] for k in WORK_COLUMNS if "counts" in r})
            lines.append(",".join("" if r.get(k) is None else str(r.get(k, "")) for k in keys))
    _write_text(os.path.join(out_dir, "results.csv"), "\n".join(lines) + "\n")
    output.write_json(os.path.join(out_dir, "convergence.json"), _json_keys(report))
    md = [f"# Convergence study ({report['spec']}, {report['ranks']} rank(s), {report['wall_s']:.0f} s)", ""]
    if report.get("comparison"):
        md += _comparison_md(report)
    if report.get("far_field"):
        md += far_field.markdown(report["far_field"])
    for name, s in report["series"].items():
        p = s["param"]
        md += [f"## Series `{name}`: {s['label']}", ""]
        md += [f"| {p} | H0 (A/m) | dofs | tip_uz (mm) | tip_ux (mm) | energy (J/m) | its | factorizations "
               "| min J2 | wall (s) | note |",
               "|---|---|---|---|---|---|---|---|---|---|---|"]
        for r in s["rows"]:
            if r["converged"]:
                md.append(f"| {r[p]:g} | {r['H0_A_per_m']:+g} | {r['dofs']} | {r['tip_uz_mm']:.5f} | "
                          f"{r['tip_ux_mm']:.5f} | {r['energy_J_per_m']:.6g} | {r['newton_iterations']} | "
                          f"{r['counts']['numeric_factorization']} | "
                          f"{r['min_J2']:.3f} | {r['wall_s']:.1f} | {'reused' if r['reused'] else 'path'} |")
            else:
                last = r.get("last_converged_H0")
                md.append(f"| {r[p]:g} | {r['H0_A_per_m']:+g} | | | | | | | | | path stopped at "
                          f"{'?' if last is None else f'{last:.0f}'} A/m |")
        md.append("")
        for H0, a in s["analysis"].items():
            md += [f"### {name}, H0 = {H0:+g} A/m", "",
                   "| quantity | values | differences | observed orders | extrapolated | error estimate | "
                   "rel. error of finest |", "|---|---|---|---|---|---|---|"]
            for q in [k for k in a if k not in ("levels", "dofs")]:
                x = a[q]
                md.append(f"| {q} | {_fmt(x['values'])} | {_fmt(x['differences'])} | {_fmt(x['orders'], 2)} | "
                          f"{x['extrapolated']:.6g} | {x['error_estimate']:.3g} | {x['relative_error_finest']:.2e} |")
            md.append("")
        if name in ("extension", "paper"):
            ref = report["series"].get("extension") if name == "paper" else None
            md += _air_summary(s, ref)
    _write_text(os.path.join(out_dir, "report.md"), "\n".join(md) + "\n")
    if report.get("far_field"):
        far_field.write(report["far_field"], out_dir)
    if report.get("comparison"):
        _write_comparison_csv(report["comparison"], out_dir)
        plot_comparison(report["comparison"], report["ranks"], out_dir)
    plot(report, out_dir)


def _write_text(path, text):
    with output.atomic_path(path) as tmp:
        with open(tmp, "w") as f:
            f.write(text)


WALL_NOTE = (
    "Wall time of a level (`level wall`): the wall clock (maximum over the ranks) from the start of "
    "the level to its result for this field: gmsh meshing, dof maps, partition and assembler set-up, "
    "loading the Numba kernels (cached after the first run; a cold compile shows in `compile_s` of "
    "degree_comparison.csv), then, on the coarsest level of a series, the whole load path from the "
    "unloaded beam (gravity, then H0 by continuation), and on every finer level the interpolation of "
    "the previous level's converged state and Newton at the target field, plus the tip post-processing "
    "(with several fields of one sign, also the solves of the smaller fields of that path). "
    "`cumulative` adds the levels of the series up to this one (failed levels included): the cost of "
    "reaching this level from scratch with this sequence of meshes. Timings are of this run on {ranks} rank(s) and depend on the load of the "
    "machine; compare them within one run.")


def _pct(x, nd=2):
    return "n/a" if x is None or not np.isfinite(x) else f"{100 * x:+.{nd}f} %"


def _cost_cells(c):
    """(first level, dofs, level wall, cumulative, estimate, note) of a cost entry."""
    thr = f"{100 * c['threshold']:g} %"
    if c["status"] == "no reference":
        return ["no reference", "", "", "", "", ""]
    if c["status"] == "not reached":
        f = c["finest"]
        return ["not reached", "", "", "", "",
                f"finest level h_beam {f['h_beam']:g} mm ({f['dofs']:,} dofs) has |error| "
                f"{100 * f['error']:.3g} %; not extrapolated beyond it"]
    lv, est = c["level"], c["estimate"]
    note = []
    if est is None:
        e = "already at the coarsest level"
    else:
        e = (f"{est['dofs']:,.0f} dofs, {est['wall_s']:.1f} s (cumulative {est['cumulative_wall_s']:.1f} s), "
             f"between h_beam {est['between_h_beam'][0]:g} and {est['between_h_beam'][1]:g} mm")
    if c["rises_again"]:
        note.append(f"|error| is above {thr} again at a finer level")
    return [f"h_beam {lv['h_beam']:g} mm (|error| {100 * lv['error']:.3g} %)", f"{lv['dofs']:,}",
            f"{lv['wall_s']:.1f}", f"{lv['cumulative_wall_s']:.1f}", e, "; ".join(note)]


def _comparison_md(report) -> list:
    comp = report["comparison"]
    degs = comp["degrees"]
    base = comp["base_degree"]
    names = ", ".join(f"`mesh_p{d}`" for d in degs)
    md = [f"## Displacement degree: {' vs '.join(f'P{d}' for d in degs)}, tip u_z (series {names})", ""]
    first = next(iter(comp["fields"].values()))
    if first["user_reference"]:
        md += ["Errors are relative to ONE common reference per field: **the value set in the TOML file "
               "(`mesh.reference`)**. `own`: against the series' own Richardson extrapolation (its finest "
               "three levels). Errors are signed, (value - reference) / |reference|.", ""]
    else:
        md += [f"Errors are relative to ONE common reference per field: **the Richardson extrapolation of "
               f"the finest three P{base} levels** (set `mesh.reference` in the TOML file to use another "
               f"value). `own`: against the series' own Richardson extrapolation (its finest three levels). "
               f"Errors are signed, (value - reference) / |reference|. "
               f"The P{base} errors of the finest levels are therefore estimates by construction (the "
               f"finest one is the Richardson error estimate).", ""]
    md += [WALL_NOTE.format(ranks=report["ranks"]), ""]
    for H0, f in comp["fields"].items():
        ref = f["reference_mm"]
        if f["user_reference"]:
            what = "set in the TOML file"
        else:
            hs = ", ".join(f"{h:g}" for h in f["reference_h_beam"])
            what = (f"Richardson extrapolation of P{base} at h_beam {hs} mm, observed order "
                    f"{f['reference_order']:.2f}" if np.isfinite(ref) else
                    f"no Richardson extrapolation of P{base} (fewer than three converged levels or "
                    "no consistent order): errors and costs are not available")
        md += [f"### H0 = {H0 / 1e3:+g} kA/m: reference tip u_z = {ref:.5g} mm ({what})", ""]
        parts = []
        for d in degs:
            s = f["series"][d]
            if np.isfinite(s["own_extrapolated_mm"]):
                parts.append(f"P{d} {s['own_extrapolated_mm']:.5g} mm (observed orders {_fmt(s['own_orders'], 2)}; "
                             f"{_pct(s['own_vs_reference'])} from the reference)")
            else:
                parts.append(f"P{d} none (observed orders {_fmt(s['own_orders'], 2)}: no consistent order "
                             "from its finest three levels)")
        md.append("Own extrapolations: " + "; ".join(parts) + ".")
        spread = [abs(f["series"][d]["own_vs_reference"]) for d in degs
                  if np.isfinite(f["series"][d]["own_vs_reference"])]
        if len(spread) > 1 or (f["user_reference"] and spread):
            md.append(f"They differ from the reference by up to {100 * max(spread):.2g} %: errors below about "
                      "that are not resolved by this reference.")
        failed = [(d, h) for d in degs for h in f["series"][d]["failed_h_beam"]]
        if failed:
            md.append("Not converged (no value): " + ", ".join(f"P{d} at h_beam {h:g} mm" for d, h in failed) + ".")
        md += ["", "| degree | h_beam (mm) | dofs | tip u_z (mm) | error vs reference | error vs own | "
               "level wall (s) | cumulative (s) | solved by |", "|---|---|---|---|---|---|---|---|---|"]
        for d in degs:
            for x in f["series"][d]["levels"]:
                how = "previous level + Newton" if x["reused"] else "load path"
                if x["compile_s"] > 1.0:
                    how += f" (incl. {x['compile_s']:.0f} s kernel compile)"
                md.append(f"| P{d} | {x['h_beam']:g} | {x['dofs']:,} | {x['tip_uz_mm']:.5f} | "
                          f"{_pct(x['error_vs_reference'])} | {_pct(x['error_vs_own'])} | {x['wall_s']:.1f} | "
                          f"{x['cumulative_wall_s']:.1f} | {how} |")
        md.append("")
    md += ["### Cost of reaching the thresholds", "",
           "The first level whose |error| against the common reference is below the threshold, its dofs and "
           "wall times; the estimate interpolates log(dofs) and log(time) linearly in log(error) between that "
           "level and the one before (never beyond the finest level: `not reached` then).", "",
           "| H0 (kA/m) | degree | threshold | first level below | dofs | level wall (s) | cumulative (s) | "
           "estimate (log-log) | note |", "|---|---|---|---|---|---|---|---|---|"]
    for H0, f in comp["fields"].items():
        for d in degs:
            for c in f["series"][d]["costs"]:
                md.append(f"| {H0 / 1e3:+g} | P{d} | {100 * c['threshold']:g} % | " + " | ".join(_cost_cells(c)) + " |")
    md += ["", "Figure: `degree_comparison.png`; tables: `degree_comparison.csv`, `degree_costs.csv`.", ""]
    return md


def _write_comparison_csv(comp, out_dir) -> None:
    keys = ["H0_A_per_m", "u_degree", "h_beam", "dofs", "tip_uz_mm", "reference_mm", "reference",
            "rel_error_vs_reference", "own_extrapolated_mm", "rel_error_vs_own", "wall_s", "cumulative_wall_s",
            "setup_s", "solve_s", "compile_s", "solved_by", "newton_iterations", "load_steps"]
    lines = [",".join(keys)]
    for H0, f in comp["fields"].items():
        for d, s in f["series"].items():
            for x in s["levels"]:
                v = [H0, d, x["h_beam"], x["dofs"], x["tip_uz_mm"], f["reference_mm"],
                     "user" if f["user_reference"] else f"richardson_p{comp['base_degree']}",
                     x["error_vs_reference"], s["own_extrapolated_mm"], x["error_vs_own"], x["wall_s"],
                     x["cumulative_wall_s"], x["setup_s"], x["solve_s"], x["compile_s"],
                     "reused" if x["reused"] else "path", x["newton_iterations"], x["load_steps"]]
                lines.append(",".join(str(a) for a in v))
    _write_text(os.path.join(out_dir, "degree_comparison.csv"), "\n".join(lines) + "\n")
    keys = ["H0_A_per_m", "u_degree", "threshold", "status", "h_beam", "dofs", "wall_s", "cumulative_wall_s",
            "rel_error", "estimate_dofs", "estimate_wall_s", "estimate_cumulative_wall_s", "rises_again"]
    lines = [",".join(keys)]
    for H0, f in comp["fields"].items():
        for d, s in f["series"].items():
            for c in s["costs"]:
                lv, est = c["level"] or {}, c["estimate"] or {}
                v = [H0, d, c["threshold"], c["status"].replace(" ", "_"), lv.get("h_beam"), lv.get("dofs"),
                     lv.get("wall_s"), lv.get("cumulative_wall_s"), lv.get("error"), est.get("dofs"),
                     est.get("wall_s"), est.get("cumulative_wall_s"), c["rises_again"]]
                lines.append(",".join("" if a is None else str(a) for a in v))
    _write_text(os.path.join(out_dir, "degree_costs.csv"), "\n".join(lines) + "\n")


def _air_summary(s, ref=None) -> list:
    """Relative change of tip_uz against the extension model's first level (or the series' first)."""
    p = s["param"]
    what = "the extension model (first stiffening of its series)" if ref else "the first value of the series"
    out = [f"Relative change of tip_uz against {what}:", ""]
    by_h = {}
    for r in s["rows"]:
        by_h.setdefault(r["H0_A_per_m"], []).append(r)
    for H0, rows in by_h.items():
        pool = ref["rows"] if ref else rows
        base = next((r for r in pool if r["converged"] and r["H0_A_per_m"] == H0), None)
        if base is None:
            continue
        parts = []
        for r in rows:
            if r["converged"]:
                parts.append(f"{p} = {r[p]:g}: {r['tip_uz_mm'] / base['tip_uz_mm'] - 1:+.2e}")
            else:
                last = r.get("last_converged_H0")
                parts.append(f"{p} = {r[p]:g}: path stopped at {last:.0f} A/m" if last is not None
                             else f"{p} = {r[p]:g}: not converged")
        out.append(f"- H0 = {H0:+g} A/m: " + "; ".join(parts))
    return out + [""]


def _fmt(v, nd=5):
    return ", ".join("nan" if not np.isfinite(x) else f"{x:.{nd}g}" for x in v)


def _json_keys(report):
    def keys(o):
        if isinstance(o, dict):
            return {str(k): keys(v) for k, v in o.items()}
        if isinstance(o, list):
            return [keys(v) for v in o]
        return o
    return keys(report)

"""The study's report: ``summary.md`` and the terminal table (rank 0)."""
from __future__ import annotations

import datetime
import os

import numpy as np

from maepetsc.post.output import atomic_path
from maepetsc.solve.perf import versions
from maepetsc.study import reference
from maepetsc.study.layout import read_branch

# thresholds for the plain-language checks of the paper's qualitative findings (stated in the report)
FILLER_SPREAD_SMALL = 0.10     # "almost no effect": spread of tip_uz at +-40 kA/m below 10 % of its mean
SLOPE_GROWTH = 0.10            # "grows": slope at |H0| = max above the slope at 0 by more than 10 %


def _f(v, fmt="{:+.3f}", scale=1.0):
    return "—" if v is None else fmt.format(v if scale == 1.0 else v * scale)


def _key(r):
    return (r["group"], r["H0_A_per_m"])


def terminal_table(study, rows, failures) -> list:
    """tip_uz (mm) per case (rows) and field (columns)."""
    Hs = study.H0
    head = f"{'case':26s}" + "".join(f"{h / 1e3:>+10.0f}" for h in Hs) + "   (tip u_z in mm; H0 in kA/m)"
    out = ["", head, "-" * len(head)]
    for c in study.cases:
        rr = {r["H0_A_per_m"]: r for r in rows if r["case"] == c.name}
        out.append(f"{c.name:26s}" + "".join(
            f"{rr[h]['tip_uz_mm']:>10.3f}" if rr[h]["converged"] else f"{'n.c.':>10s}" for h in Hs))
    for f in failures:
        last = f["last_H0_A_per_m"]
        lf = f.get("last_field_A_per_m")
        out.append(f"not converged: {f['case']} branch {f['kind']}: last converged H0 "
                   f"{'none' if last is None else f'{last / 1e3:+.2f} kA/m'}, last requested field reached "
                   f"{'none' if lf is None else f'{lf / 1e3:+g} kA/m'}; missing "
                   + ", ".join(f"{t / 1e3:+g}" for t in f["missing"]) + " kA/m")
    out.append("")
    return out


def _paper_vs_extension(rows):
    ext = {_key(r): r for r in rows if r["air"] == "extension"}
    out = []
    for r in rows:
        if r["air"] != "paper":
            continue
        e = ext.get(_key(r))
        if e is None:
            continue
        # compare on the same mesh when the extension case's coarse load path used the paper's mesh
        co = e.get("coarse")
        if (co and co.get("h_beam_mm") == r.get("h_beam_mm") and e.get("box_mm") == r.get("box_mm")
                and co.get("u_degree", 1) == r.get("u_degree", 1)):
            e = dict(e, tip_uz_mm=co["tip_uz_mm"], tip_ux_mm=co["tip_ux_mm"], same_mesh=True)
        rel = None
        if r["converged"] and e["converged"] and e["tip_uz_mm"]:
            rel = (r["tip_uz_mm"] - e["tip_uz_mm"]) / abs(e["tip_uz_mm"])
        out.append((r, e, rel))
    return out


def _filler_effect(rows, Hmax):
    """Lines about tip_uz at +-Hmax across the formula samples (extension air)."""
    lines = []
    for air in ("extension", "paper"):
        for h in (Hmax, -Hmax):
            rr = [r for r in rows if r["air"] == air and r["params"] == "formula" and r["H0_A_per_m"] == h
                  and r["converged"]]
            z0 = {r["group"]: r for r in rows if r["air"] == air and r["H0_A_per_m"] == 0.0 and r["converged"]}
            if len(rr) < 2:
                if air == "extension":
                    lines.append(f"- {air} air, H0 = {h / 1e3:+g} kA/m: fewer than two samples converged.")
                continue
            rr.sort(key=lambda r: r["sample"])
            missing = sorted({r["sample"] for r in rows if r["params"] == "formula"} - {r["sample"] for r in rr})
            tips = np.array([r["tip_uz_mm"] for r in rr])
            spread = tips.max() - tips.min()
            rel = spread / abs(tips.mean())
            mag = np.array([r["tip_uz_mm"] - z0[r["group"]]["tip_uz_mm"] for r in rr if r["group"] in z0])
            vals = ", ".join(f"s{r['sample']} {r['tip_uz_mm']:+.2f}" for r in rr)

            def verdict(x):
                if missing:
                    return "no verdict: not all samples converged"
                return ("'almost no effect' holds" if x < FILLER_SPREAD_SMALL else "'almost no effect' does NOT hold")
            txt = (f"- {air} air, H0 = {h / 1e3:+g} kA/m: tip u_z = {vals} mm; spread {spread:.2f} mm = "
                   f"{100 * rel:.1f} % of the mean ({verdict(rel)}).")
            if len(mag) == len(rr):
                mrel = (mag.max() - mag.min()) / abs(mag.mean())
                txt += (" Field-induced part tip(H0) - tip(0): " + ", ".join(f"{m:+.2f}" for m in mag)
                        + f" mm; spread {mag.max() - mag.min():.2f} mm = {100 * mrel:.1f} % of its mean "
                        f"({verdict(mrel)}).")
            if missing:
                txt += f" Samples {', '.join(map(str, missing))} did not converge at this field."
            lines.append(txt)
    return lines


def _slope_check(rows, Hmax):
    lines = []
    for g in dict.fromkeys(r["group"] for r in rows):
        if not (g.startswith("s1-") or g.startswith("s4-")):
            continue
        for air in ("extension", "paper"):
            rr = {r["H0_A_per_m"]: r for r in rows if r["group"] == g and r["air"] == air and r["converged"]}
            if not rr:
                continue
            s = {h: r["dtip_uz_dH0_mm_per_kA_m"] for h, r in sorted(rr.items())}
            txt = ", ".join(f"{h / 1e3:+g}: {v:.4f}" for h, v in s.items() if v is not None)
            if 0.0 in s and Hmax in s and -Hmax in s and s[0.0]:
                rp, rn = s[Hmax] / s[0.0], s[-Hmax] / s[0.0]
                grows = rp > 1 + SLOPE_GROWTH and rn > 1 + SLOPE_GROWTH
                const = abs(rp - 1) <= SLOPE_GROWTH and abs(rn - 1) <= SLOPE_GROWTH
                verdict = ("grows with |H0| at both ends" if grows else
                           "nearly constant (within {:.0f} %)".format(100 * SLOPE_GROWTH) if const else
                           "changes with H0, but not 'grows at both ends' nor 'nearly constant'")
                lines.append(f"- {g}, {air} air: d tip/dH0 (mm per kA/m) at H0 = {txt}; slope at "
                             f"+{Hmax / 1e3:g} / slope at 0 = {rp:.2f}, at -{Hmax / 1e3:g}: {rn:.2f} -> {verdict}.")
            else:
                lines.append(f"- {g}, {air} air: d tip/dH0 (mm per kA/m) at H0 = {txt}; path incomplete, "
                             "no verdict.")
    return lines


def write_summary(path, study, out, rows, failures, info, t_fig) -> None:
    c0 = study.cases[0].cfg
    v = versions()
    Hmax = max(abs(h) for h in study.H0)
    dofs, meshinfo = {}, None
    degrees = {c.cfg.air: c.cfg.u_degree for c in study.cases}
    for c in study.cases:
        for k in c.branches:
            rec = read_branch(out, c, k)
            if rec:
                dofs[c.cfg.air] = rec.get("dofs")
                meshinfo = rec.get("mesh")
    L = [f"# {study.title}", "",
         f"Generated {datetime.datetime.now().isoformat(timespec='seconds')} from "
         f"`{study.source or '(dict)'}` into `{out}`.", ""]
    L += ["## Run", "",
          f"- Wall time of this run: **{info['wall_s']:.1f} s** on {_ranks()} MPI rank(s) "
          f"(solving {info['solve_wall_s']:.1f} s, figures and report {t_fig:.1f} s; Python/PETSc start-up "
          "before the study is not included).",
          f"- Branches computed in this run: {len(info['computed'])}; up to date and skipped: "
          f"{len(info['skipped'])}.",
          f"- Stored compute time of all branches: {sum(r['wall_s'] or 0 for r in rows):.1f} s "
          "(per-field path segments, excluding set-up).", ""]
    L += ["## Settings", "",
          f"- Cases: {', '.join(dict.fromkeys(c.group for c in study.cases))}; air models: "
          f"{', '.join(study.air)}; H0 = {', '.join(f'{h / 1e3:+g}' for h in study.H0)} kA/m "
          "(0 = gravity only).",
          "- Paths: gravity in load steps, then two continuation branches from the gravity state, "
          f"0 -> {max(study.H0) / 1e3:+g} and 0 -> {min(study.H0) / 1e3:+g} kA/m, keeping every field "
          "on the way. `load_steps` and `newton_iterations` in results.csv count from the unloaded state "
          "(gravity included) along the branch.",
          f"- Mesh: h_beam = {c0['h_beam']} mm, h_far = {c0['h_far'] or 'default'}, air: {c0.air_domain}" + (f"; {meshinfo['vertices']} vertices, {meshinfo['cells']} cells" if meshinfo else "")
          + "; dofs: " + ", ".join(f"{a} {n}" for a, n in dofs.items())
          + "; displacement " + ", ".join(f"P{d} ({a})" for a, d in degrees.items()) + " (potential P2).",
          f"- Paper air model: A = {c0['A']:g}. Extension air: mesh-motion exponent {c0['motion_exponent']:g}.",
          f"- Continuation (all cases unless overridden below): dH0 = {c0['dH0']:g}, "
          f"dH0_max = {c0['dH0_max']:g}, dH0_min = {c0['dH0_min']:g} A/m; "
          f"gravity_steps = {c0['gravity_steps']}; kappa = K/G = {c0['kappa']:g}.",
          "- Study [solve] keys: " + (", ".join(f"{k} = {v!r}" for k, v in study.solve.items()) or "none") + "."]
    for a, t in study.solve_air.items():
        L.append(f"- [solve.{a}] keys (this air model only): " + ", ".join(f"{k} = {v!r}" for k, v in t.items()) + ".")
    L += _dim3_settings(study, out)
    L += ["- Versions: " + ", ".join(f"{k} {val}" for k, val in v.items()) + ".", ""]
    L += ["## Results", "",
          "tip = displacement of the end point (L, 0); d tip/dH0 by central differences along the path "
          "(one-sided at the ends), mm per kA/m.", "",
          "| sample | params | air | H0 (kA/m) | tip u_x (mm) | tip u_z (mm) | energy (J/m) | steps | Newton its "
          "| d tip/dH0 | converged | min J2 |",
          "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        L.append(f"| {r['sample']} | {r['params']}{' (3D)' if r.get('dim') == 3 else ''} | {r['air']} | "
                 f"{r['H0_A_per_m'] / 1e3:+g} | "
                 f"{_f(r['tip_ux_mm'])} | {_f(r['tip_uz_mm'])} | {_f(r['energy_J_per_m'], '{:.4e}')} | "
                 f"{_f(r['load_steps'], '{}')} | {_f(r['newton_iterations'], '{}')} | "
                 f"{_f(r['dtip_uz_dH0_mm_per_kA_m'], '{:.4f}')} | {'yes' if r['converged'] else '**no**'} | "
                 f"{_f(r['min_J2'], '{:.3f}')} |")
    L.append("")
    L += ["Materials used:", "", "| case | G (kPa) | Mr (kA/m) | chi0 | rho (kg/m^3) |", "|---|---|---|---|---|"]
    for g in dict.fromkeys(r["group"] for r in rows):
        r = next(r for r in rows if r["group"] == g)
        L.append(f"| {g} | {r['G_Pa'] / 1e3:.1f} | {r['Mr_A_per_m'] / 1e3:.2f} | {r['chi0']:.4f} | {r['rho']:.1f} |")
    L.append("")
    if "paper" in study.air and "extension" in study.air:
        L += ["## The paper's air model against the default (extension) model", "",
              "Relative difference of the tip deflection, (tip_paper - tip_extension) / |tip_extension|, "
              "both on the same mesh and displacement degree (where the paper model runs on a coarser mesh "
              "or a lower degree than the study's, the extension tip is the one its two-level solve's P1 "
              "load path computed on that mesh, marked *).", "",
              "| case | H0 (kA/m) | tip u_z extension (mm) | tip u_z paper (mm) | difference | change of |tip u_z| |",
              "|---|---|---|---|---|---|"]
        rels, mags = [], []
        for r, e, rel in _paper_vs_extension(rows):
            mag = None
            if rel is not None:
                rels.append(rel)
                mag = (abs(r["tip_uz_mm"]) - abs(e["tip_uz_mm"])) / abs(e["tip_uz_mm"])
                mags.append(mag)
            L.append(f"| {r['group']} | {r['H0_A_per_m'] / 1e3:+g} | {_f(e['tip_uz_mm'])}{'*' if e.get('same_mesh') else ''} | "
                     f"{_f(r['tip_uz_mm']) if r['converged'] else 'not converged'} | "
                     f"{'—' if rel is None else f'{100 * rel:+.2f} %'} | "
                     f"{'—' if mag is None else f'{100 * mag:+.2f} %'} |")
        L.append("")
        if rels:
            L.append(f"Over the {len(rels)} fields where both converged the paper model changes tip u_z by "
                     f"{100 * min(rels):+.2f} % to {100 * max(rels):+.2f} % (median {100 * np.median(rels):+.2f} %); "
                     f"the magnitude |tip u_z| changes by {100 * min(mags):+.2f} % "
                     f"to {100 * max(mags):+.2f} % (negative: the paper's elastic air makes the beam deflect less).")
            L.append("")
    L += _dim3_section(rows)
    if study.elastica:
        L += reference.section(rows)
    L += _frequency_section(rows)
    L += _magnet_gap_section(rows)
    L += ["## Cases that did not converge", ""]
    if failures:
        L += ["| case | branch | last requested field reached (kA/m) | last converged H0 (kA/m) | tip u_z there (mm) "
              "| min J2 there | fields missing (kA/m) |", "|---|---|---|---|---|---|---|"]
        for f in failures:
            last = f["last_H0_A_per_m"]
            L.append(f"| {f['case']} | {f['kind']} | {_f(f.get('last_field_A_per_m'), '{:+g}', 1e-3)} | "
                     f"{'none' if last is None else f'{last / 1e3:+.3f}'} | "
                     f"{_f(f.get('tip_uz_mm'))} | {_f(f.get('min_J2'), '{:.3f}')} | "
                     f"{', '.join(f'{t / 1e3:+g}' for t in f['missing'])} |")
        L += ["", "Failure messages:", ""] + [f"- {f['case']}/{f['kind']}: {f['message']}" for f in failures]
    else:
        L.append("None: every case reached every field.")
    L.append("")
    L += ["## The paper's qualitative findings, checked", "",
          f"1. Adding soft filler changes the tip deflection at ±{Hmax / 1e3:g} kA/m almost not at all "
          "(paper, section 6). Samples 1-4 with the interpolation laws (params formula):", ""]
    dims = sorted({r.get("dim", 2) for r in rows})
    filler = []
    for d in dims:       # 2D and 3D cases apart
        part = _filler_effect([r for r in rows if r.get("dim", 2) == d], Hmax)
        filler += [ln.replace("- ", f"- {d}D, ", 1) for ln in part] if len(dims) > 1 else part
    L += filler or ["- not enough samples in this study."]
    L += ["", f"Criterion: a spread below {100 * FILLER_SPREAD_SMALL:.0f} % of the mean counts as 'almost no "
          "effect'.", "",
          "2. d(tip)/dH0 grows with |H0| for sample 4 but stays nearly constant for sample 1 (paper figs 8b, "
          f"11b). The slope at ±{Hmax / 1e3:g} kA/m is one-sided (over the last interval), the one at 0 central; "
          f"criterion for 'grows': both end slopes above the slope at 0 by more than {100 * SLOPE_GROWTH:.0f} %.", ""]
    L += _slope_check(rows, Hmax) or ["- samples 1 and 4 are not both in this study."]
    L += [""] + _work_section(study, out)
    L += ["## Files", "",
          "- `results.csv`: one row per sample, params, air model and field.",
          "- `cases/<case>/H0_<A/m>/top_surface.csv` (deformed top face, mm) and `fields.vtu` (reference mesh in mm "
          "with u_mm: warp by vector in ParaView); `cases/<case>/branch_*.json`: stored results with the "
          "settings hash.",
          "- `figures/`: " + ", ".join(os.path.basename(p) for p in info.get("figures", [])) + ".", ""]
    with atomic_path(path) as tmp:
        with open(tmp, "w") as fh:
            fh.write("\n".join(L))


def case_work(out, case) -> dict | None:
    """The solver work of one case from its branch files in ``out`` (None without any): ``dofs``,
    ``compute_s`` (the branches' wall times), the sums over the branches of ``newton_iterations``
    (Jacobian evaluations), ``numeric_factorization``, ``triangular_solve``, ``krylov_iterations``,
    ``modal_numeric_factorization`` and ``modal_triangular_solve`` (None when a branch was stored
    without its counts), and ``coarse_path_numeric_factorization`` (None without a coarse path)."""
    recs = [r for r in (read_branch(out, case, k) for k in case.branches) if r]
    if not recs:
        return None
    done = all("counts" in r for r in recs)

    def tot(*key):
        if not done:
            return None
        vals = [r["counts"] for r in recs]
        for k in key:
            vals = [v[k] for v in vals]
        return sum(vals)
    # the branches computed in one run share one coarse path (each record holds it)
    coarse = [r["two_level"]["coarse_path"]["numeric_factorization"] for r in recs
              if "coarse_path" in (r.get("two_level") or {})]
    return {"dofs": recs[0].get("dofs"), "newton_iterations": tot("jacobian_evaluations"),
            "numeric_factorization": tot("numeric_factorization"), "triangular_solve": tot("triangular_solve"),
            "krylov_iterations": tot("krylov_iterations"),
            "modal_numeric_factorization": tot("modal", "numeric_factorization"),
            "modal_triangular_solve": tot("modal", "triangular_solve"),
            "coarse_path_numeric_factorization": max(coarse) if coarse else None,
            "compute_s": sum(r.get("wall_s") or 0.0 for r in recs)}


def _work_section(study, out) -> list:
    """The solver work per case (:func:`case_work`)."""
    L = ["## Solver work", "",
         "Per case, summed over its branches: Newton iterations (Jacobian evaluations, those of rejected "
         "load steps included), MUMPS numeric factorizations and triangular solves on the case's mesh "
         "(Newton steps, tangents, GMRES on a reused factor) and in the modal analyses, GMRES iterations, "
         "and the factorizations of a two-level case's coarse load path (P1). From `counts` in "
         "`cases/<case>/branch_*.json`; — for branches stored without them.", "",
         "| case | dofs | Newton its | factorizations | triangular solves | GMRES its | modal factorizations "
         "| modal triangular solves | coarse path factorizations | compute (s) |",
         "|---|---|---|---|---|---|---|---|---|---|"]
    for c in study.cases:
        w = case_work(out, c)
        if w is None:
            continue
        cells = [_f(w[k], "{}") for k in ("newton_iterations", "numeric_factorization", "triangular_solve",
                                          "krylov_iterations", "modal_numeric_factorization",
                                          "modal_triangular_solve", "coarse_path_numeric_factorization")]
        L.append(f"| {c.name} | {w['dofs']} | " + " | ".join(cells) + f" | {w['compute_s']:.1f} |")
    return L + [""]


def _dim3_settings(study, out) -> list:
    """Settings lines of the 3D cases (their mesh and beam), or nothing."""
    L = []
    for c in study.cases:
        if c.cfg.dim != 3 or any(ln.startswith(f"- 3D case {c.group}") for ln in L):
            continue
        rec = next((read_branch(out, c, k) for k in c.branches if read_branch(out, c, k)), None)
        g = c.cfg
        L.append(f"- 3D case {c.group}: width {g['width']:g} mm, corner radius {g['corner_radius']:g} mm, "
                 f"symmetry {g['symmetry']}, h_beam = {g['h_beam']} mm, box {g['box']} mm, P{g['u_degree']} "
                 "displacement" + (f", {rec['dofs']} dofs" if rec else "") + ".")
    for d in (2, 3):
        t = getattr(study, "solve_dim", {}).get(d)
        if t:
            L.append(f"- [solve.{d}d] keys (the {d}D cases only): " + ", ".join(f"{k} = {v!r}" for k, v in t.items())
                     + ".")
    return L


def _dim3_section(rows) -> list:
    """Markdown: the 3D cases' width profiles and, for cases solved in 2D and 3D, the tips side by side."""
    r3 = [r for r in rows if r.get("dim") == 3]
    if not r3:
        return []
    L = ["## 3D cases", "",
         "`edge/centre`: u_z at the end face's edge (L, b/2, 0) over u_z at its centre (L, 0, 0) (column "
         "`edge_centre_ratio`). `3D / 2D`: tip u_z of the 3D case over that of the 2D case of the same sample, "
         "params and air model in this study.", "",
         "| case | H0 (kA/m) | tip u_z 3D (mm) | tip u_z 2D (mm) | 3D / 2D | edge/centre |", "|---|---|---|---|---|---|"]
    two = {(r["sample"], r["params"], r["air"], r["H0_A_per_m"]): r for r in rows
           if r.get("dim", 2) == 2 and r["converged"] and r["group"] == f"s{r['sample']}-{r['params']}"}
    for r in r3:
        t = two.get((r["sample"], r["params"], r["air"], r["H0_A_per_m"]))
        ratio = (r["tip_uz_mm"] / t["tip_uz_mm"] if t and r["converged"] and t["tip_uz_mm"] else None)
        L.append(f"| {r['case']} | {r['H0_A_per_m'] / 1e3:+g} | {_f(r['tip_uz_mm']) if r['converged'] else 'n.c.'} | "
                 f"{_f(t['tip_uz_mm']) if t else '—'} | {_f(ratio, '{:.4f}')} | "
                 f"{_f(r.get('edge_centre_ratio'), '{:.4f}')} |")
    return L + [""]


def _magnet_gap_section(rows) -> list:
    """Tip against the magnet gap (studies with a ``magnet_gap_mm`` list), or nothing."""
    rr = [r for r in rows if r.get("magnet_gap_mm") is not None]
    if not rr:
        return []
    L = ["## Tip against the magnet gap", "",
         "The gap is the distance from the beam's bottom face z = -a/2 to the top of its magnet "
         "(figures/magnet_gap.png).", "",
         "| case | H0 (kA/m) | gap (mm) | tip u_x (mm) | tip u_z (mm) | f1 (Hz) | min J2 | converged |",
         "|---|---|---|---|---|---|---|---|"]
    for r in sorted(rr, key=lambda r: (r["family"], r["H0_angle_deg"], r["H0_A_per_m"], r["magnet_gap_mm"])):
        L.append(f"| {r['family']} | {r['H0_A_per_m'] / 1e3:+g} | {r['magnet_gap_mm']:g} | "
                 f"{_f(r['tip_ux_mm'], '{:+.4f}')} | "
                 f"{_f(r['tip_uz_mm'], '{:+.4f}')} | {_f(r.get('f1_Hz'), '{:.3f}')} | {_f(r['min_J2'], '{:.3f}')} | "
                 f"{'yes' if r['converged'] else '**no**'} |")
    return L + [""]


def _frequency_section(rows) -> list:
    """Markdown: the first two bending frequencies per case and field, and the tuning range of f1."""
    rr = [r for r in rows if r.get("f1_Hz") is not None]
    if not rr:
        return []
    Hs = sorted({r["H0_A_per_m"] for r in rows})
    L = ["## Natural frequencies", "",
         "First two bending frequencies f1 / f2 (Hz) of the modal analysis about each converged equilibrium "
         "(gravity and field; `python -m maepetsc modes` for one case, docs/modes.md); columns `f1_Hz`, "
         "`f2_Hz` of results.csv; figures `f1_vs_H0.png`, `tuning_<case>.png`.", "",
         "| case | air | " + " | ".join(f"{h / 1e3:+g} kA/m" for h in Hs) + " | f1 range over H0 |",
         "|---|---|" + "---|" * len(Hs) + "---|"]
    for key in dict.fromkeys((r["group"], r["air"]) for r in rows if r.get("dim", 2) == 2):   # no modes in 3D
        by = {r["H0_A_per_m"]: r for r in rows if (r["group"], r["air"]) == key}
        cells = [f"{by[h]['f1_Hz']:.3f} / {by[h]['f2_Hz']:.2f}" if by.get(h) and by[h].get("f1_Hz") is not None
                 and by[h].get("f2_Hz") is not None else "—" for h in Hs]
        f1 = [by[h]["f1_Hz"] for h in Hs if by.get(h) and by[h].get("f1_Hz") is not None]
        zero = by.get(0.0, {}).get("f1_Hz")
        rng = (f"{min(f1):.3f} - {max(f1):.3f} Hz" + (f" ({100 * (max(f1) - min(f1)) / zero:.1f} % of f1(0))"
                                                      if zero else "")) if f1 else "—"
        L.append(f"| {key[0]} | {key[1]} | " + " | ".join(cells) + f" | {rng} |")
    return L + [""]


def _ranks():
    from mpi4py import MPI

    return MPI.COMM_WORLD.size

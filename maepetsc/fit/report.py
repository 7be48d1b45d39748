"""Figures and the markdown report of a fit (:mod:`maepetsc.fit.fitting`).

1. ``shapes_s<N>.png`` per sample: measured points and the model's top surface per field
   (in the model's frame: the points rotated by -alpha0 of the fit, or as compared), the
   smoothed shape of eq. 23 with alpha0 = 0 (dotted, as in the paper's figs 8-11), and the
   residuals against x;
2. ``laws.png`` with several samples: G against phi_MS, Mr against phi_MS, chi0 against phi_MS
   (markers with 1-std bars, the laws fitted to them, the paper's laws; figs 6-7).

Each as PNG (200 dpi) with a PDF of the same name beside it.
"""
from __future__ import annotations

import math
import os

import numpy as np

from maepetsc.fit import elastic
from maepetsc.fit.forward import model_z
from maepetsc.fit.names import hkey, JSON_NAMES
from maepetsc.fit.smoothing import rotate
from maepetsc.model import materials
from maepetsc.post import plotting
from maepetsc.post.output import atomic_path


FIGURE_PATTERNS = ("shapes_s*.png", "shapes_s*.pdf", "laws.png", "laws.pdf")   # what figures() writes


def _plt():
    return plotting.pyplot()


FIELD_COLOURS = {-40000: "tab:blue", -20000: "tab:cyan", 0: "black", 20000: "tab:orange", 40000: "tab:red"}


def _colour(h, i):
    return FIELD_COLOURS.get(int(round(h)), f"C{i % 10}")


def figures(result, d: str) -> list:
    """The figures of a :class:`~maepetsc.fit.fitting.FitResult` in ``d``: shapes per sample, laws."""
    os.makedirs(d, exist_ok=True)
    paths = [shapes(s, os.path.join(d, f"shapes_s{s.record['sample']}.png"), result.data.get("truth"))
             for s in result.samples.values()]
    if len(result.samples) >= 2:
        paths.append(laws(result.data, os.path.join(d, "laws.png")))
    return paths


def shapes(fit, path: str, truth=None) -> str:
    """Measured and fitted top surfaces of one :class:`~maepetsc.fit.fitting.SampleFit`, residuals below."""
    plt = _plt()
    fig, (ax, axr) = plt.subplots(2, 1, figsize=(8.5, 8.0), height_ratios=[3, 1.3], sharex=True)
    rec = fit.record
    for i, f in enumerate(fit.fields):
        c = _colour(f.H0, i)
        a0 = fit.alpha0.get(f.H0, 0.0)
        xm, zm = rotate(f.x, f.z, -a0)                   # points in the model's frame
        ax.plot(xm, zm, "o", ms=2.6, color=c, alpha=0.55, mew=0, zorder=3)
        P = fit.tops[f.H0]
        ax.plot(P[:, 0], P[:, 1], "-", color=c, lw=1.2, zorder=2, label=f"{f.H0 / 1e3:+g} kA/m: rms "
                f"{rec['misfit_mm'][hkey(f.H0)]:.3f} mm")
        xs, zs = f.smooth.top_surface(corrected=True)
        ax.plot(xs, zs, ":", color=c, lw=1.4)

        r = model_z(P, f.x, a0)[0] - f.z
        axr.plot(f.x, r, ".", ms=2.5, color=c, alpha=0.6)
    ax.plot([], [], "k-", label="model (FE, fitted)")
    ax.plot([], [], "k.", label="measured points")
    ax.plot([], [], "k:", label="eq. 23 smoothing, alpha0 = 0")
    est = ", ".join(_fmt(rec, p) for p in ("G", "Mr", "chi0"))
    ttl = f"sample {rec['sample']} (phi_MS = {rec['phi_MS']:g}): {est}"
    if truth is not None and str(rec["sample"]) in truth.get("samples", {}):
        t = truth["samples"][str(rec["sample"])]
        ttl += (f"\ntrue: G = {t['G_Pa'] / 1e3:.1f} kPa, Mr = {t['Mr_A_per_m'] / 1e3:.2f} kA/m, "
                f"chi0 = {t['chi0']:.3f}; noise {truth['sigma_mm']:g} mm")
    ax.set_title(ttl, fontsize=9.5)
    ax.set_ylabel("z_top (mm)")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8, loc="best", ncol=2)
    axr.axhline(0.0, color="k", lw=0.8)
    axr.set_xlabel("x (mm)")
    axr.set_ylabel("model - measured (mm)")
    axr.grid(alpha=0.3)
    fig.tight_layout()
    return plotting.save(fig, path)


def _fmt(rec, p):
    v, s = rec[JSON_NAMES[p]], rec[JSON_NAMES[p] + "_std"]
    if p == "G":
        return f"G = {v / 1e3:.1f}" + (f" ± {s / 1e3:.1f}" if s is not None else " (fixed)") + " kPa"
    if p == "Mr":
        return f"Mr = {v / 1e3:.2f}" + (f" ± {s / 1e3:.2f}" if s is not None else " (fixed)") + " kA/m"
    return f"chi0 = {v:.3f}" + (f" ± {s:.3f}" if s is not None else " (fixed)")


def laws(result: dict, path: str) -> str:
    plt = _plt()
    recs = list(result["samples"].values())
    L = result.get("laws", {})
    truth = (result.get("truth") or {}).get("samples", {})
    fig, axs = plt.subplots(1, 3, figsize=(13.5, 4.3))
    phi_ms = np.linspace(0.0, 0.32, 100)
    phi_mh = 0.1
    specs = [("G_Pa", 1e-3, "G (kPa)", "G"), ("Mr_A_per_m", 1e-3, "Mr (kA/m)", "Mr"), ("chi0", 1.0, "chi0", "chi0")]
    for ax, (key, sc, lab, law) in zip(axs, specs):
        for r in recs:
            s = r.get(key + "_std")
            ax.errorbar([r["phi_MS"]], [r[key] * sc], yerr=None if s is None else [s * sc], fmt="o" if s else "s",
                        color="tab:blue" if s else "0.5", ms=6, capsize=4, mfc="tab:blue" if s else "white")
            ax.annotate(f" {r['sample']}", (r["phi_MS"], r[key] * sc), fontsize=9, xytext=(4, 4),
                        textcoords="offset points")
            t = truth.get(str(r["sample"]))
            if t is not None:
                ax.plot([r["phi_MS"]], [t[key] * sc], "x", color="tab:red", ms=8, mew=2)
        if law == "G":
            paper = [materials.shear_modulus_Pa(phi_mh + p) * sc for p in phi_ms]
            ax.plot(phi_ms, paper, "--", color="0.5", label="paper: G0 310 kPa, q 5.2")
            if "G" in L:
                g = L["G"]
                y = g["G0_Pa"] * (1 + 2.8333333 * (phi_mh + phi_ms) + 2.5 * g["q"] * (phi_mh + phi_ms) ** 2) * sc
                ax.plot(phi_ms, y, "-", color="tab:blue", label=f"fit: G0 {g['G0_Pa'] / 1e3:.0f} ± "
                        f"{g['G0_Pa_std'] / 1e3:.0f} kPa, q {g['q']:.2f} ± {g['q_std']:.2f}")
        elif law == "Mr":
            ax.plot(phi_ms, (21e3 + 49e3 * phi_ms) * sc, "--", color="0.5", label="paper: 21 + 49 phi_MS kA/m")
            if "Mr" in L:
                m = L["Mr"]
                ax.plot(phi_ms, (m["Mr0_A_per_m"] + m["dMr_dphi_MS_A_per_m"] * phi_ms) * sc, "-", color="tab:blue",
                        label=f"fit: {m['Mr0_A_per_m'] / 1e3:.1f} ± {m['Mr0_A_per_m_std'] / 1e3:.1f} + "
                        f"({m['dMr_dphi_MS_A_per_m'] / 1e3:.0f} ± {m['dMr_dphi_MS_A_per_m_std'] / 1e3:.0f}) phi_MS")
        else:
            ax.plot(phi_ms, [materials.susceptibility(phi_mh, p) for p in phi_ms], "--", color="0.5",
                    label="paper: mu_e = 70")
            if "chi0" in L:
                c = L["chi0"]
                ax.plot(phi_ms, materials.CHI_MH + c["mu_e"] ** (phi_ms / (1 - phi_mh)) - 1, "-", color="tab:blue",
                        label=f"fit: mu_e = {c['mu_e']:.1f} ± {c['mu_e_std']:.1f}")
        ax.plot([], [], "o", color="tab:blue", label="estimates ± 1 std")
        if truth:
            ax.plot([], [], "x", color="tab:red", mew=2, label="true (synthetic)")
        ax.set_xlabel("phi_MS")
        ax.set_ylabel(lab)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7.5, loc="upper left")
    fig.suptitle("material laws from the per-sample estimates (paper figs 6-7)", fontsize=10)
    fig.tight_layout()
    return plotting.save(fig, path)


def write_report(result: dict, path: str, figure_paths=()) -> None:
    lines = ["# Fit of material parameters to measured shapes", ""]
    st = result["settings"]
    f = st["fit"]
    lines += [f"Measurements: `{result['measurements']}`. Scheme `{f['scheme']}`, alpha0 `{f['alpha0']}`, "
              f"estimated: {', '.join(f['estimate'])}. Model: {st['model']['dofs']} dofs, h_beam "
              f"{st['model']['h_beam']} mm, box {st['model']['box']} mm, air {st['model']['air']}, u_degree "
              f"{st['model']['u_degree']}; {st['ranks']} rank(s); {result['timings_s']['total_s']:.1f} s.", ""]
    truth = (result.get("truth") or {}).get("samples", {})
    lines += ["## Estimates (± 1 standard deviation from the least-squares Jacobian)", ""]
    head = "| sample | phi_MS | G (kPa) | Mr (kA/m) | chi0 | sigma (mm) | iterations | Newton its | wall (s) |"
    lines += [head, "|---|---|---|---|---|---|---|---|---|"]
    for r in result["samples"].values():
        cells = []
        for p, sc, fmt in (("G", 1e-3, "{:.2f}"), ("Mr", 1e-3, "{:.3f}"), ("chi0", 1.0, "{:.4f}")):
            v, s = r[JSON_NAMES[p]], r[JSON_NAMES[p] + "_std"]
            cells.append(fmt.format(v * sc) + (" ± " + fmt.format(s * sc) if s is not None else " (fixed)"))
        lines.append(f"| {r['sample']} | {r['phi_MS']:g} | {' | '.join(cells)} | {r['sigma_mm']:.3f} | "
                     f"{r['iterations']}{'' if r['converged'] else ' (not converged)'} | {r['newton_iterations']} | "
                     f"{r['wall_s']:.1f} |")
    if truth:
        lines += ["", f"Synthetic data: noise sigma = {result['truth']['sigma_mm']:g} mm, seed "
                  f"{result['truth']['seed']}, {result['truth']['repeats']} repeat(s), clamp rotation std "
                  f"{result['truth']['alpha0_deg_std']:g} deg. Estimated minus true, in standard deviations:", "",
                  "| sample | G true (kPa) | (G - true)/std | Mr true (kA/m) | (Mr - true)/std | chi0 true | "
                  "(chi0 - true)/std |", "|---|---|---|---|---|---|---|"]
        for r in result["samples"].values():
            t = truth.get(str(r["sample"]))
            if t is None:
                continue
            cells = []
            for p, sc in (("G", 1e-3), ("Mr", 1e-3), ("chi0", 1.0)):
                k = JSON_NAMES[p]
                z = "" if r[k + "_std"] is None else f"{(r[k] - t[k]) / r[k + '_std']:+.2f}"
                cells += [f"{t[k] * sc:.4g}", z]
            lines.append(f"| {r['sample']} | " + " | ".join(cells) + " |")
    rows = result.get("elastic_law_comparison") or []
    if len({r["law"] for r in rows}) > 1 or any(r["law"] != "peng-landel" for r in rows):
        lines += ["", "## Elastic laws side by side (one fit per law; the sections above and below: "
                  f"{rows[0]['law']})", ""] + elastic.table_lines(rows)
    lines += ["", "## Misfit per field (rms of model - measured, mm) and clamp angles", ""]
    for r in result["samples"].values():
        lines += [f"Sample {r['sample']}:", "", "| H0 (kA/m) | points | rms (mm) | max (mm) | alpha0 fit (deg) | "
                  "eq. 23: alpha0 (deg), k1..k4, residual norm (mm) |", "|---|---|---|---|---|---|"]
        for h, rms in r["misfit_mm"].items():
            a = r["alpha0_rad"].get(h)
            sa = r["alpha0_std_rad"].get(h)
            sm = r["smoothing"][h]
            a_txt = "" if a is None else f"{math.degrees(a):+.3f} ± {math.degrees(sa or 0):.3f}"
            lines.append(f"| {float(h) / 1e3:+g} | {r['n_points'][h]} | {rms:.4f} | {r['misfit_max_mm'][h]:.4f} | "
                         f"{a_txt} | {math.degrees(sm['alpha0_rad']):+.3f}; "
                         f"{', '.join(f'{k:+.4f}' for k in sm['k'])}; {sm['residual_norm_mm']:.3f} |")
        if r["correlation"]["names"]:
            names = r["correlation"]["names"]
            M = np.array(r["correlation"]["matrix"])
            phys = [i for i, n in enumerate(names) if not n.startswith("alpha0")]
            if len(phys) > 1:
                lines += ["", "Correlations of the estimates: " + ", ".join(
                    f"{names[i]}-{names[j]} {M[i, j]:+.3f}" for a, i in enumerate(phys) for j in phys[a + 1:])]
        lines.append("")
    L = result.get("laws") or {}
    if L:
        lines += ["## Material laws across the samples (weighted by the estimates' std)", ""]
        if "G" in L:
            g = L["G"]
            lines.append(f"* eq. 2: G0 = {g['G0_Pa'] / 1e3:.1f} ± {g['G0_Pa_std'] / 1e3:.1f} kPa, q = {g['q']:.2f} ± "
                         f"{g['q_std']:.2f} (paper 310 kPa, 5.2); samples {g['samples']}, reduced chi^2 "
                         f"{_f(g['chi2_red'])}")
        if "Mr" in L:
            m = L["Mr"]
            lines.append(f"* Mr = ({m['Mr0_A_per_m'] / 1e3:.2f} ± {m['Mr0_A_per_m_std'] / 1e3:.2f}) + "
                         f"({m['dMr_dphi_MS_A_per_m'] / 1e3:.1f} ± {m['dMr_dphi_MS_A_per_m_std'] / 1e3:.1f}) "
                         f"phi_MS kA/m (paper 21 + 49 phi_MS); samples {m['samples']}, reduced chi^2 {_f(m['chi2_red'])}")
        if "chi0" in L:
            c = L["chi0"]
            lines.append(f"* eq. 24: mu_e = {c['mu_e']:.2f} ± {c['mu_e_std']:.2f} (paper 70); samples {c['samples']}, "
                         f"reduced chi^2 {_f(c['chi2_red'])}")
        lines.append("")
    if figure_paths:
        lines += ["## Figures", ""] + [f"* `{os.path.relpath(p, os.path.dirname(path))}`" for p in figure_paths] + [""]
    c = result["counts"]
    t = result["timings_s"]
    lines += ["## Cost", "", f"{c['newton_iterations']} Newton iterations in {c['warm_solves']} warm-started solves "
              f"and {c['load_paths']} load paths ({c['homotopies']} parameter homotopies); solves "
              f"{t['solves_s']:.1f} s, sensitivities {t['sensitivities_s']:.1f} s, model set-up "
              f"{t['model_build_s']:.1f} s, total {t['total_s']:.1f} s.", ""]
    with atomic_path(path) as tmp:
        with open(tmp, "w") as fh:
            fh.write("\n".join(lines))


def _f(v):
    return "n/a (as many samples as parameters)" if v is None else f"{v:.2f}"

"""A convergence study's figures: error against dofs and h per series, and the degree comparison."""
from __future__ import annotations

import os

import numpy as np

from maepetsc.post import plotting


def plot(report, out_dir) -> None:
    plt = plotting.pyplot()

    for name, s in report["series"].items():
        if s.get("kind", name) not in ("mesh", "box") or not s["analysis"]:
            continue
        fig, axes = plt.subplots(1, 2, figsize=(10, 4))
        drawn = 0
        for H0, a in s["analysis"].items():
            x = a["tip_uz_mm"]
            if not np.isfinite(x["extrapolated"]):
                continue
            drawn += 1
            err = np.abs(np.array(x["values"]) - x["extrapolated"]) / abs(x["extrapolated"])
            ok = err > 0
            axes[0].loglog(np.array(a["dofs"])[ok], err[ok], "o-", label=f"H0 = {H0 / 1e3:+g} kA/m")
            axes[1].loglog(np.array(a["levels"])[ok], err[ok], "o-", label=f"H0 = {H0 / 1e3:+g} kA/m")
        axes[0].set_xlabel("dofs")
        axes[1].set_xlabel(s["label"])
        axes[0].set_ylabel("relative error of tip u_z\n(vs Richardson extrapolation)")
        for ax in axes:
            ax.grid(True, which="both", alpha=0.3)
            if drawn:
                ax.legend()
        fig.suptitle(f"convergence: {name} series")
        fig.tight_layout()
        plotting.save(fig, os.path.join(out_dir, f"{name}_convergence.png"))


def plot_comparison(comp, ranks, out_dir) -> None:
    """|error| of tip u_z against the common reference vs dofs and vs the level's wall time."""
    plt = plotting.pyplot()

    colours = {1: "tab:blue", 2: "tab:red"}
    styles = [("o", "-"), ("s", "--"), ("^", ":"), ("D", "-."), ("v", "-")]
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.8))
    for j, (H0, f) in enumerate(comp["fields"].items()):
        mk, ls = styles[j % len(styles)]
        for d, s in f["series"].items():
            e = np.array([abs(x["error_vs_reference"]) for x in s["levels"]], dtype=float)
            ok = np.isfinite(e) & (e > 0)
            if not ok.any():
                continue
            lab = f"P{d}, H0 = {H0 / 1e3:+g} kA/m"
            col = colours.get(d, "k")
            xv = {k: np.array([x[k] for x in s["levels"]], dtype=float)
                  for k in ("dofs", "wall_s", "cumulative_wall_s")}
            axes[0].loglog(xv["dofs"][ok], 100 * e[ok], marker=mk, ls=ls, color=col, label=lab)
            axes[1].loglog(xv["cumulative_wall_s"][ok], 100 * e[ok], marker=mk, ls=ls, color=col, label=lab)
            axes[1].loglog(xv["wall_s"][ok], 100 * e[ok], marker=mk, ls="none", color=col, mfc="none", alpha=0.8)
    axes[1].plot([], [], marker="o", ls="-", color="0.3", label="cumulative over the series' levels")
    axes[1].plot([], [], marker="o", ls="none", mfc="none", color="0.3", label="the level alone (from the previous)")
    for ax in axes:
        for thr in comp["thresholds"]:
            ax.axhline(100 * thr, color="0.4", lw=0.9, ls=(0, (4, 3)))
            ax.annotate(f"{100 * thr:g} %", xy=(1.0, 100 * thr), xycoords=("axes fraction", "data"),
                        xytext=(-3, 2), textcoords="offset points", ha="right", va="bottom", fontsize=8,
                        color="0.3")
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8)
    from matplotlib import ticker

    def g(v, _):
        return f"{v:g}"

    for ax, xfmt in zip(axes, (lambda v, _: f"{v / 1e3:g}k", g)):
        for axis, fmt in ((ax.xaxis, xfmt), (ax.yaxis, g)):
            axis.set_major_locator(ticker.LogLocator(subs=(1.0, 2.0, 5.0)))
            axis.set_major_formatter(ticker.FuncFormatter(fmt))
            axis.set_minor_formatter(ticker.NullFormatter())
    axes[0].set_xlabel("dofs")
    axes[0].set_ylabel("|relative error of tip u_z| (%)")
    axes[1].set_xlabel(f"wall time (s, {ranks} rank(s))")
    first = next(iter(comp["fields"].values()))
    ref = ("reference: mesh.reference of the TOML file" if first["user_reference"] else
           f"reference: Richardson extrapolation of the finest three P{comp['base_degree']} levels")
    fig.suptitle(f"tip deflection: {' vs '.join(f'P{d}' for d in comp['degrees'])} displacement; {ref}")
    fig.tight_layout()
    plotting.save(fig, os.path.join(out_dir, "degree_comparison.png"))

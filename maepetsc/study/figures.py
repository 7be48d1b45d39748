"""Figures of a study (matplotlib, Agg; PNG at 200 dpi and PDF), made from the files the study wrote.

1. ``contours.png``: deformed beam outline per sample for every field (paper figs 8-11 a);
2. ``tip_vs_H0.png``: tip deflection and d(tip)/dH0 against H0, all samples, both air models
   (figs 8-11 b);
3. ``strain_<case>.png``: E_xx, E_zz, E_xz on the deformed beam (fig 2);
4. ``B_<case>.png``: |B| in mT with field lines around the beam (fig 3);
5. ``material_laws.png``: G, Mr, chi0 against phi_MS with the samples (figs 6-7);
6. ``f1_vs_H0.png``: the first two bending frequencies against H0, every case (``f1_Hz``,
   ``f2_Hz`` of results.csv, :func:`maepetsc.solve.modes.bending_frequencies`);
7. ``tuning_<sample>-<params>.png``: one sample's tuning curve f1(H0), both air models, with
   its zero-field value and the field-free Euler-Bernoulli frequency marked.
8. ``angle_sweep.png`` (studies with an ``H0_angle`` list): per case the outlines at the largest
   field for every field angle, and the tip angle against the field angle.
9. ``magnet_gap.png`` (studies with a ``magnet_gap_mm`` list): tip u_z and the first bending
   frequency (u_x without frequencies) against the gap between the beam and its magnet.
10. ``elastica.png`` (studies with ``elastica = true``): the normalised tip deflection against
   the load mu0 Mr H0 A L^2 / EI over the elastica (:mod:`maepetsc.study.elastica_figure`).

Each ``.png`` has a ``.pdf`` (vector) of the same name beside it.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Callable

import numpy as np

from maepetsc.model import beam, config, materials
from maepetsc.model.geometry import LENGTH_MM, THICKNESS_MM
from maepetsc.post import plotting
from maepetsc.study.elastica_figure import normalised_tips
from maepetsc.study.layout import field_dir
SAMPLE_COLOURS = {"s1-formula": "tab:blue", "s2-formula": "tab:orange", "s3-formula": "tab:green",
                  "s4-formula": "tab:red", "s4-fitted": "tab:purple"}


def _plt():
    return plotting.pyplot()


def _colour(group, i):
    return SAMPLE_COLOURS.get(group, f"C{i % 10}")


def _label(group):
    s, _, p = group.partition("-")
    if not (s[:1] == "s" and s[1:].isdigit() and p):
        return group                          # a named case
    p, _, ang = p.partition("-a")
    return f"sample {s[1:]} ({p})" + (f", field at {ang} deg" if ang else "")


@dataclass(frozen=True)
class Job:
    """One figure to draw: ``draw()`` writes it and returns its path; ``cost_s`` is a rough
    drawing time (PNG + PDF, measured in the default study on 2 ranks) used to share the figures
    over ranks."""
    name: str
    cost_s: float
    draw: Callable[[], str] = field(repr=False)


def jobs(study, out, rows, failures=()) -> list:
    """The study's figures, in their order, each as a :class:`Job` writing into ``out/figures``."""
    d = os.path.join(out, "figures")
    os.makedirs(d, exist_ok=True)

    def job(name, cost_s, fn, *args):
        return Job(name, cost_s, lambda: fn(*args))

    todo = [job("contours", 0.8, contours, rows, os.path.join(d, "contours.png")),
            job("tip_vs_H0", 0.35, tip_vs_H0, rows, os.path.join(d, "tip_vs_H0.png"), failures)]
    fm = field_map_inputs(study, out)
    if fm is not None:
        vtu, tag, title = fm
        todo += [job(FIELD_MAPS[0], 1.1, strain_maps, vtu, os.path.join(d, f"strain_{tag}.png"), title),
                 job(FIELD_MAPS[1], 0.5, induction_map, vtu, os.path.join(d, f"B_{tag}.png"), title)]
    todo.append(job("material_laws", 0.4, material_laws, os.path.join(d, "material_laws.png")))
    if any(r.get("f1_Hz") is not None for r in rows):
        todo.append(job("f1_vs_H0", 0.35, frequencies_vs_H0, rows, os.path.join(d, "f1_vs_H0.png")))
        todo += [job(f"tuning_{g}", 0.15, tuning_curve, study, rows, g, i, os.path.join(d, f"tuning_{g}.png"))
                 for i, g in enumerate(dict.fromkeys(r["group"] for r in rows if r.get("f1_Hz") is not None))]
    if len({r["H0_angle_deg"] for r in rows}) > 1:
        todo.append(job("angle_sweep", 0.45, angle_sweep, rows, os.path.join(d, "angle_sweep.png")))
    if any(r.get("magnet_gap_mm") is not None for r in rows):
        todo.append(job("magnet_gap", 0.35, magnet_gap, rows, os.path.join(d, "magnet_gap.png")))
    if getattr(study, "elastica", False) and any(r.get("elastica_z_over_L") is not None for r in rows):
        todo.append(job("elastica", 0.5, normalised_tips, rows, os.path.join(d, "elastica.png")))
    return todo


# figures that read neither the results table nor the failures: the field case's fields file (the
# field maps) and the configuration only (drawn early by an idle rank, see runner.draw_figures)
FIELD_MAPS = ("strain", "B")
ROW_FREE = FIELD_MAPS + ("material_laws",)


def row_free_jobs(study, out, since: float | None = None) -> list:
    """The jobs of ``ROW_FREE`` that can be drawn now: the field maps once their fields file exists,
    and, with ``since`` (a time.time()), only if it was written since then (this run's)."""
    fm = field_map_inputs(study, out)
    stale = fm is not None and since is not None and os.path.getmtime(fm[0]) < since
    return [j for j in jobs(study, out, []) if j.name in ROW_FREE and not (stale and j.name in FIELD_MAPS)]


def make_all(study, out, rows, failures=()) -> list:
    """Write every figure into ``out/figures`` (one process); returns the paths written."""
    return [j.draw() for j in jobs(study, out, rows, failures)]


def magnet_gap(rows, path):
    """Tip u_z (left) and f1 (right; tip u_x if no frequencies) against the magnet gap (log scale),
    one line per case family and field; cases that did not converge are left out."""
    plt = _plt()
    right = "f1_Hz" if any(r.get("f1_Hz") is not None for r in rows) else "tip_ux_mm"
    gaps = sorted({r["magnet_gap_mm"] for r in rows})
    fig, axes = plt.subplots(1, 2, figsize=(10.4, 4.2))
    lines = list(dict.fromkeys((r["family"], r["H0_angle_deg"], r["H0_A_per_m"]) for r in rows))
    angles = {a for _, a, _ in lines}
    fields = {h for _, _, h in lines}
    for i, (fam, ang, h) in enumerate(lines):
        rr = sorted((r for r in rows if (r["family"], r["H0_angle_deg"], r["H0_A_per_m"]) == (fam, ang, h)
                     and r["converged"]), key=lambda r: r["magnet_gap_mm"])
        label = _label(fam) + (f", H0 = {h / 1e3:+g} kA/m" if len(fields) > 1 else "") + \
            (f", field at {ang:g} deg" if len(angles) > 1 else "")
        for ax, k in zip(axes, ("tip_uz_mm", right)):
            rk = [r for r in rr if r.get(k) is not None]
            ax.plot([r["magnet_gap_mm"] for r in rk], [r[k] for r in rk], "o-", color=f"C{i % 10}", label=label)
    for ax, k in zip(axes, ("tip u_z (mm)", "first bending frequency f1 (Hz)" if right == "f1_Hz" else "tip u_x (mm)")):
        ax.set_xscale("log", base=2)
        ax.set_xticks(gaps, [f"{g:g}" for g in gaps])
        ax.set_xlabel("gap between the beam and the magnet (mm)")
        ax.set_ylabel(k)
        ax.grid(alpha=0.3, which="both")
    axes[0].axhline(0.0, color="0.5", lw=0.8)
    axes[0].legend(fontsize=7)
    axes[0].set_title("tip deflection against the magnet gap")
    fig.tight_layout()
    return _save(fig, path)


def angle_sweep(rows, path):
    """Outlines at the largest |H0| per field angle (one panel per case), and the tip angle
    (slope of the top surface at the free end) against the field angle."""
    plt = _plt()
    fams = list(dict.fromkeys(r["family"] for r in rows))
    hmax = max(rows, key=lambda r: abs(r["H0_A_per_m"]))["H0_A_per_m"]
    angles = sorted({r["H0_angle_deg"] for r in rows})
    cmap = plt.get_cmap("viridis")
    n = len(fams) + 1
    ncol = min(n, 3)
    nrow = (n + ncol - 1) // ncol
    fig, axes = plt.subplots(nrow, ncol, figsize=(5.2 * ncol, 4.2 * nrow), squeeze=False)
    for ax, fam in zip(axes.flat, fams):
        for r in rows:
            if r["family"] != fam or r["H0_A_per_m"] != hmax or not r["outline_mm"]:
                continue
            o = np.asarray(r["outline_mm"])
            k = angles.index(r["H0_angle_deg"]) / max(1, len(angles) - 1)
            ax.plot(o[:, 0], o[:, 1], color=cmap(k), lw=1.2, ls="-" if r["converged"] else ":",
                    label=f"{r['H0_angle_deg']:g} deg")
        ax.set_title(f"{_label(fam)}, H0 = {hmax / 1e3:+g} kA/m")
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("z (mm)")
        ax.set_aspect("equal")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=6, title="field angle", title_fontsize=7, loc="best")
    ax = list(axes.flat)[len(fams)]
    for i, fam in enumerate(fams):
        rr = sorted((r for r in rows if r["family"] == fam and r["H0_A_per_m"] == hmax and r["converged"]
                     and r["tip_angle_deg"] is not None), key=lambda r: r["H0_angle_deg"])
        ax.plot([r["H0_angle_deg"] for r in rr], [r["tip_angle_deg"] for r in rr], "o-", color=f"C{i % 10}",
                label=_label(fam))
    ax.set_xlabel("field angle (deg from +x towards +z)")
    ax.set_ylabel("tip angle (deg)")
    ax.set_title(f"tip rotation at H0 = {hmax / 1e3:+g} kA/m")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    for ax in list(axes.flat)[n:]:
        ax.axis("off")
    fig.tight_layout()
    return _save(fig, path)


def field_case_of(study):
    """The study case of ``[figures] field_case`` (or None); a 2D case (the maps are drawn on triangles)."""
    fc = study.field_case
    if fc is None:
        return None
    return next((c for c in study.cases if c.cfg.sample == fc["sample"] and c.cfg.params == fc["params"]
                 and c.cfg.air == fc["air"] and c.cfg.dim == 2), None)


def field_map_inputs(study, out):
    """(fields.vtu, file tag, title) of the ``[figures] field_case`` if its fields file exists, else None."""
    case, fc = field_case_of(study), study.field_case
    vtu = None if case is None else os.path.join(field_dir(out, case, fc["H0"]), "fields.vtu")
    if not (vtu and os.path.isfile(vtu)):
        return None
    tag = f"{case.name}_H0_{fc['H0']:.0f}"
    title = f"{_label(case.group)}, {fc['air']} air, H0 = {fc['H0'] / 1e3:+g} kA/m"
    return vtu, tag, title


def _save(fig, path):
    return plotting.save(fig, path)


def _draw_support(ax, zlo, zhi):
    ax.axvspan(-8, 0, color="0.85", zorder=0)
    ax.text(-4, zhi - 0.06 * (zhi - zlo), "support", rotation=90, ha="center", va="top", fontsize=7, color="0.4")


def contours(rows, path):
    """Deformed outlines per sample, every field; gravity-only shape black, paper air dashed."""
    plt = _plt()
    groups = list(dict.fromkeys(r["group"] for r in rows))
    Hs = sorted({r["H0_A_per_m"] for r in rows})
    hmax = max(abs(h) for h in Hs) or 1.0
    cmap = plt.get_cmap("coolwarm")
    n = len(groups)
    ncol = min(n, 3)
    nrow = (n + ncol - 1) // ncol
    zs = [p[1] for r in rows if r["outline_mm"] for p in r["outline_mm"]]
    zlo, zhi = (min(zs) - 3, max(zs) + 3) if zs else (-40, 40)
    # panels as tall as the equal-aspect data window (axes about 0.9 in narrower than the
    # panel: tick labels, z label), plus its title and x label; the suptitle on top
    width = 5.2
    L_max = max(r.get("length_mm") or LENGTH_MM for r in rows)
    height = (width - 0.9) * (zhi - zlo) / (L_max + 16) + 0.9
    fig, axes = plt.subplots(nrow, ncol, figsize=(width * ncol, height * nrow + 0.4), squeeze=False)
    for ax, g in zip(axes.flat, groups):
        first = next(r for r in rows if r["group"] == g)
        L_b, a_b = first.get("length_mm", LENGTH_MM), first.get("thickness_mm", THICKNESS_MM)
        _draw_support(ax, zlo, zhi)
        ax.plot([0, L_b, L_b, 0, 0], [-a_b / 2, -a_b / 2, a_b / 2, a_b / 2, -a_b / 2], color="0.6",
                lw=0.8, ls=":", label="undeformed")
        for r in rows:
            if r["group"] != g or not r["outline_mm"]:
                continue
            o = np.asarray(r["outline_mm"])
            paper = r["air"] == "paper"
            h = r["H0_A_per_m"]
            if h == 0:
                kw = dict(color="k", lw=1.0 if paper else 2.0)
            else:
                kw = dict(color=cmap(0.5 + 0.5 * h / hmax), lw=0.9 if paper else 1.6)
            lab = None if paper else ("gravity only (H0 = 0)" if h == 0 else f"H0 = {h / 1e3:+g} kA/m")
            ax.plot(o[:, 0], o[:, 1], ls="--" if paper else "-", label=lab, **kw)
        if any(r["air"] == "paper" for r in rows if r["group"] == g):
            ax.plot([], [], color="0.3", ls="--", lw=0.9, label="paper air model (dashed)")
        nc = [r for r in rows if r["group"] == g and not r["converged"]]
        if nc:
            txt = ", ".join(f"{r['air']} {r['H0_A_per_m'] / 1e3:+g} kA/m" for r in nc)
            ax.text(0.98, 0.02, "not converged: " + txt,
                    transform=ax.transAxes, ha="right", va="bottom", fontsize=7, color="tab:red")
        ax.set_title(_label(g))
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("z (mm)")
        ax.set_xlim(-8, L_b + 8)
        ax.set_ylim(zlo, zhi)
        ax.set_aspect("equal")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, loc="lower left")
    for ax in list(axes.flat)[n:]:
        ax.axis("off")
    fig.suptitle("Deformed cantilever outlines (remanence along +x, H0 along +z, gravity along -z)")
    fig.tight_layout()
    return _save(fig, path)


def _frequency_rows(rows, group, air, key="f1_Hz"):
    rr = sorted((r for r in rows if r["group"] == group and r["air"] == air and r["converged"]
                 and r.get(key) is not None), key=lambda r: r["H0_A_per_m"])
    return [r["H0_A_per_m"] / 1e3 for r in rr], [r[key] for r in rr]


def frequencies_vs_H0(rows, path):
    """(a) f1 and (b) f2 (first two bending frequencies) against H0, every case and air model."""
    plt = _plt()
    fig, axes = plt.subplots(1, 2, figsize=(12, 4.6))
    groups = list(dict.fromkeys(r["group"] for r in rows))
    for ax, key, title in zip(axes, ("f1_Hz", "f2_Hz"), ("(a) first bending mode", "(b) second bending mode")):
        for i, g in enumerate(groups):
            for air in ("extension", "paper"):
                H, f = _frequency_rows(rows, g, air, key)
                if H:
                    ext = air == "extension"
                    ax.plot(H, f, color=_colour(g, i), marker="o", ls="-" if ext else "--",
                            mfc=_colour(g, i) if ext else "none", lw=1.6 if ext else 1.0,
                            label=f"{_label(g)}, {air} air")
        ax.set_xlabel("H0 (kA/m)")
        ax.set_ylabel("frequency (Hz)")
        ax.set_title(title)
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=7)
    fig.text(0.5, 0.005, "modal analysis about each equilibrium (gravity and field); solid/filled: extension "
             "air, dashed/open: paper air model", ha="center", fontsize=8)
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    return _save(fig, path)


def tuning_curve(study, rows, g, i, path):
    """Case group ``g``'s (colour ``i``) f1(H0) for each air model, the zero-field f1 (gravity only)
    and the field-free, gravity-free Euler-Bernoulli frequency (E of the small-strain law) as lines."""
    plt = _plt()
    case = next(c for c in study.cases if c.group == g)
    m = config.material(case.cfg)
    f_eb = beam.euler_bernoulli_Hz(beam.plane_stress_E(m["G"], m["kappa"]), m["rho"], case.cfg.length * 1e-3,
                                   case.cfg.thickness * 1e-3, n=1)[0]
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for air in ("extension", "paper"):
        H, f = _frequency_rows(rows, g, air)
        if not H:
            continue
        ext = air == "extension"
        ax.plot(H, f, color=_colour(g, i), marker="o", ls="-" if ext else "--", mfc=_colour(g, i) if ext else "none",
                label=f"{air} air")
        if 0.0 in H:
            f0 = f[H.index(0.0)]
            ax.axhline(f0, color=_colour(g, i), lw=0.7, ls=":" if ext else "-.",
                       label=f"zero field, {air} air: {f0:.3f} Hz")
    ax.axhline(f_eb, color="k", lw=0.8, ls="--", label=f"Euler-Bernoulli, no field, no gravity: {f_eb:.3f} Hz")
    ax.set_xlabel("H0 (kA/m)")
    ax.set_ylabel("first bending frequency f1 (Hz)")
    ax.set_title(f"{_label(g)}: field tuning of the first mode", fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    fig.tight_layout()
    return _save(fig, path)


def tip_vs_H0(rows, path, failures=()):
    """Tip deflection u_z(L, 0) and its slope against H0, every sample, both air models."""
    plt = _plt()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(12, 4.8))
    groups = list(dict.fromkeys(r["group"] for r in rows))
    markers = "osD^v<>"
    for i, g in enumerate(groups):
        for air in ("extension", "paper"):
            rr = [r for r in rows if r["group"] == g and r["air"] == air and r["converged"]]
            if not rr:
                continue
            rr.sort(key=lambda r: r["H0_A_per_m"])
            H = [r["H0_A_per_m"] / 1e3 for r in rr]
            ext = air == "extension"
            kw = dict(color=_colour(g, i), marker=markers[i % len(markers)], ls="-" if ext else "--",
                      mfc=_colour(g, i) if ext else "none", lw=1.6 if ext else 1.0)
            lab = f"{_label(g)}, {air} air"
            a1.plot(H, [r["tip_uz_mm"] for r in rr], label=lab, **kw)
            a2.plot(H, [r["dtip_uz_dH0_mm_per_kA_m"] for r in rr], label=lab, **kw)
    broke = [f for f in failures if f.get("tip_uz_mm") is not None]
    for j, f in enumerate(broke):
        i = groups.index(f["group"]) if f["group"] in groups else 0
        a1.plot(f["last_H0_A_per_m"] / 1e3, f["tip_uz_mm"], "x", ms=9, mew=2, color=_colour(f["group"], i),
                label="last converged state before a continuation breakdown" if j == 0 else None)
    a1.axhline(0, color="0.5", lw=0.6)
    a1.set_xlabel("H0 (kA/m)")
    a1.set_ylabel("tip deflection u_z(L, 0) (mm)")
    a1.set_title("(a) deflection of the end point")
    a2.set_xlabel("H0 (kA/m)")
    a2.set_ylabel("d u_z(L, 0) / d H0 (mm per kA/m)")
    a2.set_title("(b) differential susceptibility (central differences)")
    for a in (a1, a2):
        a.grid(alpha=0.3)
    a1.legend(fontsize=7)
    airs = {r["air"] for r in rows}
    note = "solid/filled: extension air (default)" + ("; dashed/open: paper air model" if "paper" in airs else "")
    if broke:
        note += "; curves end where the continuation failed (x: last converged state)"
    fig.text(0.5, 0.005, note, ha="center", fontsize=8)
    fig.tight_layout(rect=(0, 0.03, 1, 1))
    return _save(fig, path)


def _read_vtu(vtu):
    import meshio

    m = meshio.read(vtu)
    cells = m.cells_dict["triangle"]
    u = m.point_data["u_mm"][:, :2]
    xy = m.points[:, :2] + u
    cd = {k: v[0] for k, v in m.cell_data.items()}
    return xy, cells, cd


def _window(xy, cells, beam, margin):
    b = np.unique(cells[beam])
    lo, hi = xy[b].min(axis=0) - margin, xy[b].max(axis=0) + margin
    return lo, hi


def _outline(ax, xy, cells, beam, **kw):
    from matplotlib.collections import LineCollection

    c = cells[beam]
    e = np.sort(np.concatenate([c[:, [0, 1]], c[:, [1, 2]], c[:, [2, 0]]]), axis=1)
    u, n = np.unique(e, axis=0, return_counts=True)
    ax.add_collection(LineCollection(xy[u[n == 1]], **kw))


def strain_maps(vtu, path, title):
    """E_xx, E_zz, E_xz (Green-Lagrange, reference axes) on the deformed beam."""
    plt = _plt()
    import matplotlib.tri as mtri

    xy, cells, cd = _read_vtu(vtu)
    beam = cd["region"] == 0
    lo, hi = _window(xy, cells, beam, 4.0)
    tri = mtri.Triangulation(xy[:, 0], xy[:, 1], cells, mask=~beam)
    air = mtri.Triangulation(xy[:, 0], xy[:, 1], cells, mask=beam)
    panel = 6.4 * (hi[1] - lo[1]) / (hi[0] - lo[0]) + 0.9      # equal aspect, 6.4 in wide plus labels
    fig, axes = plt.subplots(3, 1, figsize=(8, 3 * panel))
    for ax, k in zip(axes, ("E_xx", "E_zz", "E_xz")):
        v = cd[k]
        vmax = float(np.abs(v[beam]).max()) or 1.0
        # mesh-sized artists as images in the PDF too (tens of thousands of paths otherwise)
        ax.triplot(air, color="0.8", lw=0.2, rasterized=True)
        pc = ax.tripcolor(tri, facecolors=v, cmap="RdBu_r", vmin=-vmax, vmax=vmax, rasterized=True)
        _outline(ax, xy, cells, beam, colors="k", linewidths=0.6)
        fig.colorbar(pc, ax=ax, label=f"{k} (-)", shrink=0.9)
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        ax.set_aspect("equal")
        ax.set_xlabel("x (mm)")
        ax.set_ylabel("z (mm)")
        ax.set_title(f"{k} on the deformed beam (air mesh in grey)", fontsize=9)
    fig.suptitle(f"Green-Lagrange strain: {title}", fontsize=10)
    fig.tight_layout()
    return _save(fig, path)


def _vertex_average(xy, cells, v):
    """Area-weighted average of cell values at the vertices (for interpolation)."""
    p = xy[cells]
    area = 0.5 * np.abs((p[:, 1, 0] - p[:, 0, 0]) * (p[:, 2, 1] - p[:, 0, 1])
                        - (p[:, 2, 0] - p[:, 0, 0]) * (p[:, 1, 1] - p[:, 0, 1]))
    nv = xy.shape[0]
    w = np.zeros(nv)
    s = np.zeros((nv,) + v.shape[1:])
    for j in range(3):
        np.add.at(w, cells[:, j], area)
        np.add.at(s, cells[:, j], area[:, None] * v if v.ndim > 1 else area * v)
    return s / (w[:, None] if v.ndim > 1 else w)


def induction_map(vtu, path, title):
    """|B| in mT on the deformed mesh, with field lines of B (streamplot of vertex averages)."""
    plt = _plt()
    import matplotlib.tri as mtri

    xy, cells, cd = _read_vtu(vtu)
    beam = cd["region"] == 0
    B = cd["B_T"][:, :2] * 1e3
    Bn = np.hypot(B[:, 0], B[:, 1])
    lo, hi = _window(xy, cells, beam, 20.0)
    lo = np.maximum(lo, xy.min(axis=0))
    hi = np.minimum(hi, xy.max(axis=0))
    tri = mtri.Triangulation(xy[:, 0], xy[:, 1], cells)
    fig, ax = plt.subplots(figsize=(9, 9 * (hi[1] - lo[1]) / (hi[0] - lo[0]) + 1.2))
    inside = np.all((xy[cells] >= lo) & (xy[cells] <= hi), axis=(1, 2))
    pc = ax.tripcolor(tri, facecolors=Bn, cmap="viridis", vmin=float(np.percentile(Bn[inside], 0.5)),
                      vmax=float(np.percentile(Bn[inside], 99.5)), rasterized=True)
    Bv = _vertex_average(xy, cells, B)
    gx = np.linspace(lo[0], hi[0], 220)
    gz = np.linspace(lo[1], hi[1], 220)
    GX, GZ = np.meshgrid(gx, gz)
    try:
        bx = mtri.LinearTriInterpolator(tri, Bv[:, 0])(GX, GZ)
        bz = mtri.LinearTriInterpolator(tri, Bv[:, 1])(GX, GZ)
    except RuntimeError:
        # overlapping triangles: curved P2 air cells drawn straight can (docs/saturation.md, high
        # fields); the map without field lines
        bx = bz = None
    if bx is not None:
        ax.streamplot(gx, gz, np.ma.filled(bx, np.nan), np.ma.filled(bz, np.nan), color="w", linewidth=0.6,
                      density=1.6, arrowsize=0.7)
    _outline(ax, xy, cells, beam, colors="r", linewidths=1.0)
    fig.colorbar(pc, ax=ax, label="|B| (mT)", shrink=0.9, pad=0.02)
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_aspect("equal")
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("z (mm)")
    ax.set_title(f"Magnetic induction and field lines: {title}\n(beam outline red; support x < 0 is "
                 "magnetically air)", fontsize=9)
    fig.tight_layout()
    return _save(fig, path)


def material_laws(path):
    """G (eq. 2), Mr (linear), chi0 (eq. 24) against phi_MS; samples 1-4 and the sample-4 fit marked."""
    plt = _plt()
    phi_MH = 0.1
    x = np.linspace(0.0, 0.35, 200)
    G = [materials.shear_modulus_Pa(phi_MH + p) / 1e3 for p in x]
    Mr = [materials.remanence_A_per_m(p) / 1e3 for p in x]
    chi = [materials.susceptibility(phi_MH, p) for p in x]
    fig, axes = plt.subplots(1, 3, figsize=(13, 4))
    sm = [materials.sample_params(s) for s in sorted(materials.SAMPLES)]
    fit = materials.sample_params(4, "fitted")
    for ax, y, key, scale, lab, src in (
            (axes[0], G, "G", 1e3, "shear modulus G (kPa)", "eq. 2, G0 = 310 kPa, q = 5.2"),
            (axes[1], Mr, "Mr", 1e3, "remanent magnetisation Mr (kA/m)", "Mr = 21 + 49 phi_MS kA/m"),
            (axes[2], chi, "chi0", 1.0, "initial susceptibility chi0 (-)", "eq. 24, mu_e = 70")):
        ax.plot(x, y, "k-", label=src)
        for s in sm:
            ax.plot(s["phi_MS"], s[key] / scale, "o", ms=7, color=_colour(f"s{s['sample']}-formula", 0))
            ax.annotate(f"{s['sample']}", (s["phi_MS"], s[key] / scale), textcoords="offset points",
                        xytext=(-10, 6), fontsize=8)
        ax.plot(fit["phi_MS"], fit[key] / scale, "*", ms=12, color="tab:purple", label="sample 4, paper's fit")
        ax.set_xlabel("phi_MS (volume fraction of soft filler; phi_MH = 0.1)")
        ax.set_ylabel(lab)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="upper left")
    fig.suptitle("Material laws of the paper (section 5) with samples 1-4 (circles)")
    fig.tight_layout()
    return _save(fig, path)

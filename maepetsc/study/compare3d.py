"""The 3D beam against the 2D plate (docs/3d-vs-2d.md): the table of a study with 2D and 3D cases,
built from its collected results, and the solves that separate the causes of the difference.

``python -m maepetsc compare3d STUDY.toml [--results DIR] [-o DIR] [--sharp 4-fitted ...]
[--rigid-h 2.0 1.5]`` (:func:`run`) reads the branches the study has stored
(:func:`maepetsc.study.collect.collect`) and adds, through the solve driver
(:func:`maepetsc.solve.driver.solve`):

- the rounded edges: the 3D gravity sag with ``corner_radius = 0`` (same mesh settings) of the
  ``--sharp`` cases (SAMPLE-PARAMS), against the study's rounded beam and the 2D plate;
- the finite width's magnetostatics: the rigid (undeformed, ``rigid = true``) beam in 3D and 2D
  at each |H0| of the study: the body means of H_z and of M = B/mu0 - H, and the magnetic torque
  per unit volume about y from the applied field, ``-mu0 <M_x> H0`` (H0 along z), 3D over 2D,
  on the study's 3D mesh and the finer ``--rigid-h`` ones.

Writes ``compare_2d_3d.csv`` (tips per case and field: 2D, 3D, 3D/2D, the field-induced part
tip(H0) - tip(0) and its ratio), ``causes.csv``, ``compare_2d_3d.md`` and ``compare_2d_3d.png``.
"""
from __future__ import annotations

import csv
import math
import os

import numpy as np

from maepetsc.post import plotting
from maepetsc.solve import driver
from maepetsc.study import collect as study_collect, spec as study_spec

MU0 = 4e-7 * math.pi
COMPONENTS = ("H_z", "M_x", "M_z", "torque_y")


def tips(rows) -> dict:
    """{(sample, params, dim): {H0: tip u_z mm}} of the study's converged rows."""
    out = {}
    for r in rows:
        if r["converged"]:
            out.setdefault((r["sample"], r["params"], r["dim"]), {})[r["H0_A_per_m"]] = r["tip_uz_mm"]
    return out


def table(T: dict, H0s) -> list:
    """The rows of compare_2d_3d.csv: every (case, field) solved in 2D and in 3D."""
    out = []
    for (s, p, d), t3 in sorted(T.items()):
        if d != 3 or (s, p, 2) not in T:
            continue
        t2 = T[s, p, 2]
        for h in H0s:
            if h not in t3 or h not in t2:
                continue
            row = {"sample": s, "params": p, "H0_A_per_m": h, "tip_2d_mm": t2[h], "tip_3d_mm": t3[h],
                   "ratio_3d_2d": t3[h] / t2[h]}
            if h != 0 and 0.0 in t3 and 0.0 in t2:
                f2, f3 = t2[h] - t2[0.0], t3[h] - t3[0.0]
                row.update(field_part_2d_mm=f2, field_part_3d_mm=f3, field_part_ratio=f3 / f2)
            out.append(row)
    return out


def rigid_means(cfg, H0, PETSc) -> dict:
    """Body means of the rigid beam of ``cfg`` at ``H0`` (A/m): H_z, M_x, M_z (A/m), the torque per
    volume about y from the applied field (N m / m^3), dofs; 3D and 2D alike (x and z components)."""
    sol = driver.solve(cfg.replace(rigid=True, H0=H0, gravity=False), PETSc)
    m = sol.result.state_extra
    H, B = np.array(m["H_mean_body_A_per_m"])[[0, -1]], np.array(m["B_mean_body_T"])[[0, -1]]
    M = B / MU0 - H
    sol.case.destroy()
    return {"H_z": float(H[1]), "M_x": float(M[0]), "M_z": float(M[1]), "torque_y": float(-MU0 * M[0] * H0),
            "dofs": sol.result.dofs}


def gravity_tip_mm(cfg, PETSc) -> float:
    sol = driver.solve(cfg.replace(H0=0.0), PETSc)
    sol.case.destroy()
    return sol.result.tip_uz_mm


def causes(st, T, PETSc, sharp=(), rigid_h=(), log=print) -> list:
    """The rows of causes.csv: gravity with sharp edges (``sharp``: SAMPLE-PARAMS), and the rigid
    beam in 3D (on the study's mesh and at each h_beam of ``rigid_h``) against 2D at each |H0|."""
    case_of = {(c.cfg["sample"], c.cfg["params"], c.cfg["dim"]): c for c in st.cases}
    out = []
    for key in sharp:
        s, _, p = key.partition("-")
        c3 = case_of.get((int(s), p, 3))
        if c3 is None:
            continue
        tip = gravity_tip_mm(c3.cfg.replace(corner_radius=0.0), PETSc)
        rounded, two = T.get((int(s), p, 3), {}).get(0.0), T.get((int(s), p, 2), {}).get(0.0)
        out.append({"kind": "gravity", "sample": int(s), "params": p, "h_beam_mm": c3.cfg["h_beam"],
                    "tip_3d_sharp_mm": tip, "tip_3d_rounded_mm": rounded, "tip_2d_mm": two,
                    "sharp_over_2d": tip / two if two else None,
                    "rounded_over_sharp": rounded / tip if rounded else None})
        log(f"gravity {key}: 3D sharp {tip:.4f} mm, 3D rounded {rounded}, 2D {two}")
    for (s, p, d), c in sorted(case_of.items()):
        if d != 3 or (s, p, 2) not in case_of:
            continue
        for h in sorted({abs(x) for x in st.H0 if x != 0}):
            r2 = rigid_means(case_of[s, p, 2].cfg, h, PETSc)
            for hb in [c.cfg["h_beam"], *rigid_h]:
                r3 = rigid_means(c.cfg.replace(h_beam=hb), h, PETSc)
                out.append({"kind": "rigid", "sample": s, "params": p, "H0_A_per_m": h, "h_beam_mm": hb,
                            "dofs_3d": r3["dofs"], **{f"{k}_3d": r3[k] for k in COMPONENTS},
                            **{f"{k}_2d": r2[k] for k in COMPONENTS},
                            "H_z_ratio": r3["H_z"] / r2["H_z"], "torque_ratio": r3["torque_y"] / r2["torque_y"]})
                log(f"rigid s{s}-{p} H0 {h:g} h_beam {hb:g}: H_z 3D/2D {r3['H_z'] / r2['H_z']:.4f}, "
                    f"torque 3D/2D {r3['torque_y'] / r2['torque_y']:.4f}")
    return out


def _value(v):
    """A CSV cell back as a number where it is one ('' as None)."""
    if v == "":
        return None
    try:
        return int(v) if v.lstrip("-").isdigit() else float(v)
    except ValueError:
        return v


def read_csv(path) -> list:
    with open(path, newline="") as f:
        return [{k: _value(v) for k, v in r.items()} for r in csv.DictReader(f)]


def _write_csv(path, rows):
    keys = list(dict.fromkeys(k for r in rows for k in r))
    with open(path, "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=keys)
        w.writeheader()
        w.writerows(rows)


def run(study_path, PETSc, results=None, output=None, sharp=(), rigid_h=(), reuse_causes=False, log=print) -> dict:
    """The comparison of the study ``study_path`` whose results are in ``results`` (default: its
    output), written into ``output`` (default RESULTS/compare); ``reuse_causes``: the gravity and
    rigid rows from an earlier run's causes.csv there. Returns {"table", "causes", "output"}."""
    st = study_spec.load(study_path)
    results = results or st.output
    out = output or os.path.join(results, "compare")
    rank0 = PETSc.COMM_WORLD.rank == 0
    T = tips(study_collect.collect(st, results)[0]) if rank0 else None
    T = PETSc.COMM_WORLD.tompi4py().bcast(T, root=0)
    tab = table(T, st.H0)
    old = os.path.join(out, "causes.csv")
    if reuse_causes and os.path.isfile(old):
        cs = read_csv(old)
    else:
        cs = causes(st, T, PETSc, sharp, rigid_h, log=log if rank0 else (lambda s: None))
    if rank0:
        os.makedirs(out, exist_ok=True)
        for name, rows in (("compare_2d_3d.csv", tab), ("causes.csv", cs)):
            if rows:
                _write_csv(os.path.join(out, name), rows)
        write_md(os.path.join(out, "compare_2d_3d.md"), tab, cs, study_path, results)
        plot(os.path.join(out, "compare_2d_3d.png"), tab, cs)
        log(f"wrote {out}/compare_2d_3d.csv, causes.csv, compare_2d_3d.md, compare_2d_3d.png")
    return {"table": tab, "causes": cs, "output": out}


def _g(v, fmt="{:.4f}"):
    return "—" if v is None else fmt.format(v)


def write_md(path, tab, cs, study_path, results) -> None:
    L = ["# 3D beam against the 2D plate", "", f"`python -m maepetsc compare3d {study_path} --results {results}`", "",
         "| case | H0 (kA/m) | tip 2D (mm) | tip 3D (mm) | 3D / 2D | field part 2D (mm) | field part 3D (mm) | "
         "field part 3D / 2D |", "|---|---|---|---|---|---|---|---|"]
    for r in tab:
        L.append(f"| s{r['sample']}-{r['params']} | {r['H0_A_per_m'] / 1e3:+g} | {r['tip_2d_mm']:+.3f} | "
                 f"{r['tip_3d_mm']:+.3f} | {r['ratio_3d_2d']:.4f} | {_g(r.get('field_part_2d_mm'), '{:+.3f}')} | "
                 f"{_g(r.get('field_part_3d_mm'), '{:+.3f}')} | {_g(r.get('field_part_ratio'))} |")
    L += ["", "Gravity alone (3D sharp edges, 3D rounded, 2D):", "",
          "| case | h_beam 3D (mm) | 3D sharp (mm) | 3D rounded (mm) | 2D (mm) | sharp / 2D | rounded / sharp |",
          "|---|---|---|---|---|---|---|"]
    for r in (c for c in cs if c["kind"] == "gravity"):
        L.append(f"| s{r['sample']}-{r['params']} | {r['h_beam_mm']:g} | {r['tip_3d_sharp_mm']:+.4f} | "
                 f"{_g(r['tip_3d_rounded_mm'], '{:+.4f}')} | {_g(r['tip_2d_mm'], '{:+.4f}')} | "
                 f"{_g(r['sharp_over_2d'])} | {_g(r['rounded_over_sharp'])} |")
    L += ["", "Rigid magnetostatics of the undeformed beam (body means; torque per volume -mu0 <M_x> H0):", "",
          "| case | H0 (kA/m) | h_beam 3D (mm) | <H_z> 3D / H0 | <H_z> 2D / H0 | <H_z> 3D / 2D | <M_x> 3D (kA/m) | "
          "<M_x> 2D (kA/m) | torque 3D / 2D |", "|---|---|---|---|---|---|---|---|---|"]
    for r in (c for c in cs if c["kind"] == "rigid"):
        h = r["H0_A_per_m"]
        L.append(f"| s{r['sample']}-{r['params']} | {h / 1e3:+g} | {r['h_beam_mm']:g} | {r['H_z_3d'] / h:.4f} | "
                 f"{r['H_z_2d'] / h:.4f} | {r['H_z_ratio']:.4f} | {r['M_x_3d'] / 1e3:.3f} | {r['M_x_2d'] / 1e3:.3f} | "
                 f"{r['torque_ratio']:.4f} |")
    with open(path, "w") as f:
        f.write("\n".join(L) + "\n")


def plot(path, tab, cs) -> None:
    plt = plotting.pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    groups = list(dict.fromkeys((r["sample"], r["params"]) for r in tab))
    for i, g in enumerate(groups):
        rr = [r for r in tab if (r["sample"], r["params"]) == g]
        axes[0].plot([r["H0_A_per_m"] / 1e3 for r in rr], [r["ratio_3d_2d"] for r in rr], "o-", color=f"C{i}",
                     label=f"s{g[0]}-{g[1]}")
        fp = [r for r in rr if r.get("field_part_ratio") is not None]
        axes[1].plot([r["H0_A_per_m"] / 1e3 for r in fp], [r["field_part_ratio"] for r in fp], "o-", color=f"C{i}",
                     label=f"s{g[0]}-{g[1]}")
    for c in (c for c in cs if c["kind"] == "gravity" and c["sharp_over_2d"]):
        axes[0].axhline(c["sharp_over_2d"], color="k", ls=":", lw=1)
        axes[0].annotate(f"gravity, sharp 3D / 2D (s{c['sample']}-{c['params']})", (0.02, c["sharp_over_2d"]),
                         xycoords=("axes fraction", "data"), fontsize=7, va="bottom")
    rig = [c for c in cs if c["kind"] == "rigid"]
    if rig:
        hb = min(c["h_beam_mm"] for c in rig)
        for i, g in enumerate(groups):
            for c in (c for c in rig if (c["sample"], c["params"]) == g and c["h_beam_mm"] == hb):
                axes[1].plot([c["H0_A_per_m"] / 1e3, -c["H0_A_per_m"] / 1e3], [c["torque_ratio"]] * 2, "x",
                             color=f"C{i}", ms=9)
        axes[1].plot([], [], "x", color="0.3", label="rigid beam: magnetic torque 3D / 2D")
    axes[0].set_ylabel("tip u_z 3D / 2D")
    axes[1].set_ylabel("field-induced tip, (tip(H0) - tip(0)) 3D / 2D")
    for ax in axes:
        ax.set_xlabel("H0 (kA/m)")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle("3D beam against the 2D plate")
    fig.tight_layout()
    plotting.save(fig, path)

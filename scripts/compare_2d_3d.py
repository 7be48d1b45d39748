"""The 3D beam against the paper's 2D plate, with the causes of the difference separated
(docs/3d-vs-2d.md). Reads the branches a ``runs/3d.toml`` study has stored (all of them once it has finished) and adds
two kinds of solves:

    mpirun -n 2 python -m maepetsc study runs/3d.toml -o out/3d
    python scripts/compare_2d_3d.py [--study runs/3d.toml] [--results out/3d] [-o out/3d/compare]
        [--sharp 4-fitted ...] [--rigid-h 2.5 2.0]

- the rounded edges: the 3D gravity sag with ``corner_radius = 0`` (same mesh settings) of the
  ``--sharp`` cases, against the study's rounded (2 mm) beam;
- the finite width's magnetostatics: the rigid (undeformed, ``rigid = true``) beam in 3D and 2D
  at each |H0| of the study: the body means of H_z and of M = B/mu0 - H, and the magnetic torque
  per unit volume about y from the applied field, ``-mu0 <M_x> H0`` (H0 along z), 3D over 2D,
  for the study's 3D mesh and the finer ``--rigid-h`` ones (their convergence).

Writes ``compare_2d_3d.csv`` (tips per case and field: 2D, 3D, 3D/2D, the field-induced part
tip(H0) - tip(0) and its ratio), ``causes.csv`` (gravity and rigid-magnetostatics rows),
``compare_2d_3d.md`` and ``compare_2d_3d.png``.
"""
from __future__ import annotations

import argparse
import csv
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
from maepetsc.solve import petsc as petsc_init  # noqa: E402

PETSc = petsc_init.init([])

from maepetsc.model import config as cfgmod  # noqa: E402
from maepetsc.post import plotting  # noqa: E402
from maepetsc.solve import quantities  # noqa: E402
from maepetsc.solve import loadpath  # noqa: E402
from maepetsc.solve.problem import Cantilever  # noqa: E402
from maepetsc.study import collect as study_collect, spec as study_spec  # noqa: E402

MU0 = 4e-7 * math.pi


def tips(rows) -> dict:
    """{(sample, params, dim): {H0: tip u_z mm}} of the study's converged rows
    (:func:`maepetsc.study.collect.collect`: the branches stored so far)."""
    out = {}
    for r in rows:
        if r["converged"]:
            out.setdefault((r["sample"], r["params"], r["dim"]), {})[r["H0_A_per_m"]] = r["tip_uz_mm"]
    return out


def _read(path):
    with open(path) as f:
        return list(csv.DictReader(f))


def _value(v):
    """A CSV cell back as a number where it is one ('' as None)."""
    if v == "":
        return None
    try:
        return int(v) if v.lstrip("-").isdigit() else float(v)
    except ValueError:
        return v


def rigid_means(cfg, H0) -> dict:
    """Body means of the rigid beam of ``cfg`` at ``H0`` (A/m): H_z, M_x, M_z (A/m), torque per
    volume about y from the applied field (N m / m^3); 3D and 2D alike (x and z components)."""
    c = Cantilever(cfgmod.validate({**cfg.to_dict(), "rigid": True, "H0": H0, "gravity": False}), PETSc)
    c.set_load(1.0, H0)
    ok, _, reason = c.solver.solve(c.X)
    if not ok:
        raise RuntimeError(f"rigid solve failed: {reason}")
    m = quantities.body_means(c, quantities.gather_raw(c, c.X))
    H, B = np.array(m["H_mean_body_A_per_m"]), np.array(m["B_mean_body_T"])
    H, B = H[[0, -1]], B[[0, -1]]                    # x, z
    M = B / MU0 - H
    dofs = c.dofs
    c.destroy()
    return {"H_z": float(H[1]), "M_x": float(M[0]), "M_z": float(M[1]), "torque_y": float(-MU0 * M[0] * H0),
            "dofs": dofs}


def gravity_tip_mm(cfg) -> float:
    c = Cantilever(cfgmod.validate({**cfg.to_dict(), "H0": 0.0}), PETSc)
    loadpath.run_branches(c, loadpath.branches_of([0.0]))
    t = quantities.state_summary(c, c.X).tip_uz_mm
    c.destroy()
    return t


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--study", default="runs/3d.toml")
    ap.add_argument("--results", default="out/3d")
    ap.add_argument("-o", "--output", default=None)
    ap.add_argument("--sharp", nargs="*", default=["4-fitted"], help="SAMPLE-PARAMS of the sharp-edged gravity solves")
    ap.add_argument("--rigid-h", type=float, nargs="*", default=[], help="finer h_beam (mm) of the rigid 3D solves")
    ap.add_argument("--reuse-causes", action="store_true",
                    help="take the gravity and rigid rows from the output's causes.csv of an earlier run")
    a = ap.parse_args(argv)
    out = a.output or os.path.join(a.results, "compare")
    rank0 = PETSc.COMM_WORLD.rank == 0
    say = print if rank0 else (lambda *x, **k: None)
    st = study_spec.load(a.study)
    T = tips(study_collect.collect(st, a.results)[0])
    case_of = {(c.cfg["sample"], c.cfg["params"], c.cfg["dim"]): c for c in st.cases}
    Hs = [h for h in st.H0 if h != 0]

    table = []
    for (s, p, d), t3 in sorted(T.items()):
        if d != 3 or (s, p, 2) not in T:
            continue
        t2 = T[s, p, 2]
        for h in st.H0:
            if h not in t3 or h not in t2:
                continue
            row = {"sample": s, "params": p, "H0_A_per_m": h, "tip_2d_mm": t2[h], "tip_3d_mm": t3[h],
                   "ratio_3d_2d": t3[h] / t2[h]}
            if h != 0 and 0.0 in t3 and 0.0 in t2:
                f2, f3 = t2[h] - t2[0.0], t3[h] - t3[0.0]
                row.update(field_part_2d_mm=f2, field_part_3d_mm=f3, field_part_ratio=f3 / f2)
            table.append(row)

    causes = []
    old = os.path.join(out, "causes.csv")
    if a.reuse_causes and os.path.isfile(old):
        causes = [{k: _value(v) for k, v in r.items()} for r in _read(old)]
        a.sharp, case_items = [], []
    else:
        case_items = sorted(case_of.items())
    for key in a.sharp:
        s, _, p = key.partition("-")
        c3 = case_of.get((int(s), p, 3))
        if c3 is None:
            continue
        sharp = gravity_tip_mm(c3.cfg.replace(corner_radius=0.0))
        rounded = T.get((int(s), p, 3), {}).get(0.0)
        two = T.get((int(s), p, 2), {}).get(0.0)
        causes.append({"kind": "gravity", "sample": int(s), "params": p, "h_beam_mm": c3.cfg["h_beam"],
                       "tip_3d_sharp_mm": sharp, "tip_3d_rounded_mm": rounded, "tip_2d_mm": two,
                       "sharp_over_2d": sharp / two if two else None,
                       "rounded_over_sharp": rounded / sharp if rounded else None})
        say(f"gravity {key}: 3D sharp {sharp:.4f} mm, 3D rounded {rounded}, 2D {two}")
    for (s, p, d), c in case_items:
        if d != 3 or (s, p, 2) not in case_of:
            continue
        for h in sorted({abs(x) for x in Hs}):
            r2 = rigid_means(case_of[s, p, 2].cfg, h)
            for hb in [c.cfg["h_beam"]] + list(a.rigid_h):
                r3 = rigid_means(c.cfg.replace(h_beam=hb), h)
                causes.append({"kind": "rigid", "sample": s, "params": p, "H0_A_per_m": h, "h_beam_mm": hb,
                               "dofs_3d": r3["dofs"], **{f"{k}_3d": r3[k] for k in ("H_z", "M_x", "M_z", "torque_y")},
                               **{f"{k}_2d": r2[k] for k in ("H_z", "M_x", "M_z", "torque_y")},
                               "H_z_ratio": r3["H_z"] / r2["H_z"], "torque_ratio": r3["torque_y"] / r2["torque_y"]})
                say(f"rigid s{s}-{p} H0 {h:g} h_beam {hb:g}: H_z 3D/2D {r3['H_z'] / r2['H_z']:.4f}, "
                    f"torque 3D/2D {r3['torque_y'] / r2['torque_y']:.4f}")
    if not rank0:
        return
    os.makedirs(out, exist_ok=True)
    for name, rows in (("compare_2d_3d.csv", table), ("causes.csv", causes)):
        if rows:
            keys = list(dict.fromkeys(k for r in rows for k in r))
            with open(os.path.join(out, name), "w", newline="") as f:
                w = csv.DictWriter(f, fieldnames=keys)
                w.writeheader()
                w.writerows(rows)
    write_md(os.path.join(out, "compare_2d_3d.md"), table, causes, a)
    plot(os.path.join(out, "compare_2d_3d.png"), table, causes)
    say(f"wrote {out}/compare_2d_3d.csv, causes.csv, compare_2d_3d.md, compare_2d_3d.png")


def _g(v, fmt="{:.4f}"):
    return "—" if v is None else fmt.format(v)


def write_md(path, table, causes, a) -> None:
    L = ["# 3D beam against the 2D plate", "",
         f"`python scripts/compare_2d_3d.py --study {a.study} --results {a.results}`", "",
         "| case | H0 (kA/m) | tip 2D (mm) | tip 3D (mm) | 3D / 2D | field part 2D (mm) | field part 3D (mm) | "
         "field part 3D / 2D |", "|---|---|---|---|---|---|---|---|"]
    for r in table:
        L.append(f"| s{r['sample']}-{r['params']} | {r['H0_A_per_m'] / 1e3:+g} | {r['tip_2d_mm']:+.3f} | "
                 f"{r['tip_3d_mm']:+.3f} | {r['ratio_3d_2d']:.4f} | {_g(r.get('field_part_2d_mm'), '{:+.3f}')} | "
                 f"{_g(r.get('field_part_3d_mm'), '{:+.3f}')} | {_g(r.get('field_part_ratio'))} |")
    L += ["", "Gravity alone (3D sharp edges, 3D rounded 2 mm, 2D):", "",
          "| case | h_beam 3D (mm) | 3D sharp (mm) | 3D rounded (mm) | 2D (mm) | sharp / 2D | rounded / sharp |",
          "|---|---|---|---|---|---|---|"]
    for r in (c for c in causes if c["kind"] == "gravity"):
        L.append(f"| s{r['sample']}-{r['params']} | {r['h_beam_mm']:g} | {r['tip_3d_sharp_mm']:+.4f} | "
                 f"{_g(r['tip_3d_rounded_mm'], '{:+.4f}')} | {_g(r['tip_2d_mm'], '{:+.4f}')} | "
                 f"{_g(r['sharp_over_2d'])} | {_g(r['rounded_over_sharp'])} |")
    L += ["", "Rigid magnetostatics of the undeformed beam (body means; torque per volume -mu0 <M_x> H0):", "",
          "| case | H0 (kA/m) | h_beam 3D (mm) | <H_z> 3D / H0 | <H_z> 2D / H0 | <H_z> 3D / 2D | <M_x> 3D (kA/m) | "
          "<M_x> 2D (kA/m) | torque 3D / 2D |", "|---|---|---|---|---|---|---|---|---|"]
    for r in (c for c in causes if c["kind"] == "rigid"):
        h = r["H0_A_per_m"]
        L.append(f"| s{r['sample']}-{r['params']} | {h / 1e3:+g} | {r['h_beam_mm']:g} | {r['H_z_3d'] / h:.4f} | "
                 f"{r['H_z_2d'] / h:.4f} | {r['H_z_ratio']:.4f} | {r['M_x_3d'] / 1e3:.3f} | {r['M_x_2d'] / 1e3:.3f} | "
                 f"{r['torque_ratio']:.4f} |")
    with open(path, "w") as f:
        f.write("\n".join(L) + "\n")


def plot(path, table, causes) -> None:
    plt = plotting.pyplot()
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.2))
    groups = list(dict.fromkeys((r["sample"], r["params"]) for r in table))
    for i, g in enumerate(groups):
        rr = [r for r in table if (r["sample"], r["params"]) == g]
        H = [r["H0_A_per_m"] / 1e3 for r in rr]
        axes[0].plot(H, [r["ratio_3d_2d"] for r in rr], "o-", color=f"C{i}", label=f"s{g[0]}-{g[1]}")
        fp = [r for r in rr if r.get("field_part_ratio") is not None]
        axes[1].plot([r["H0_A_per_m"] / 1e3 for r in fp], [r["field_part_ratio"] for r in fp], "o-", color=f"C{i}",
                     label=f"s{g[0]}-{g[1]}")
    grav = [c for c in causes if c["kind"] == "gravity" and c["sharp_over_2d"]]
    for c in grav:
        axes[0].axhline(c["sharp_over_2d"], color="k", ls=":", lw=1)
        axes[0].annotate(f"gravity, sharp 3D / 2D (s{c['sample']}-{c['params']})", (0.02, c["sharp_over_2d"]),
                         xycoords=("axes fraction", "data"), fontsize=7, va="bottom")
    rig = [c for c in causes if c["kind"] == "rigid"]
    if rig:
        hb = min(c["h_beam_mm"] for c in rig)
        for i, g in enumerate(groups):
            rr = [c for c in rig if (c["sample"], c["params"]) == g and c["h_beam_mm"] == hb]
            for c in rr:
                axes[1].plot([c["H0_A_per_m"] / 1e3, -c["H0_A_per_m"] / 1e3], [c["torque_ratio"]] * 2, "x",
                             color=f"C{i}", ms=9)
        axes[1].plot([], [], "x", color="0.3", label="rigid beam: magnetic torque 3D / 2D")
    axes[0].set_ylabel("tip u_z 3D / 2D")
    axes[1].set_ylabel("field-induced tip, (tip(H0) - tip(0)) 3D / 2D")
    for ax in axes:
        ax.set_xlabel("H0 (kA/m)")
        ax.grid(True, alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle("3D beam (60 x 5 x 10 mm, rounded edges) against the 2D plate")
    fig.tight_layout()
    plotting.save(fig, path)


if __name__ == "__main__":
    main()

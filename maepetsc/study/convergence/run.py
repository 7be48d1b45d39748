"""A convergence study run: every series level by level, the states reused across levels, the
observed orders and Richardson estimates (:func:`analyse`), the comparison of displacement degrees
(:func:`compare`) and the cost of reaching a tolerance (:func:`cost`).
"""
from __future__ import annotations

import math
import time

import numpy as np

from maepetsc.model.options import Air
from maepetsc.solve import driver, perf, quantities
from maepetsc.solve.problem import Cantilever
from maepetsc.study.convergence import far_field
from maepetsc.study.convergence.report import write_report
from maepetsc.study.convergence.spec import QUANTITIES, RIGID_QUANTITIES, SERIES, THRESHOLDS, level_config


def _solve_level(cfg, PETSc, H0_targets, guess, log):
    """Solve one level for the targets (one sign); returns {H0: summary}, failure info, new guesses.

    Timings (wall clock, the maximum over the ranks): ``setup_s`` builds the level (mesh,
    dof maps, partition, assembler, loading the Numba kernels: ``compile_s``); ``solve_s``
    is this target's own solve (interpolation of the previous level's state and Newton, or
    the load path) and its post-processing; ``wall_s`` runs from the start of the level to
    this target's result (set-up plus the solves of this path up to this target). A failed
    level's time is ``failure["wall_s"]``.
    """
    from mpi4py import MPI

    mpi = PETSc.COMM_WORLD.tompi4py()

    def tmax(t):
        return float(mpi.allreduce(t, op=MPI.MAX))

    t0 = time.perf_counter()
    case = Cantilever(cfg, PETSc)
    setup_s = tmax(time.perf_counter() - t0)
    compile_s = tmax(case.timings.get("compile_s", 0.0))
    results, failure, states = {}, None, {}
    targets = targets_sorted(H0_targets)
    last = {"t": time.perf_counter(), "counts": perf.work_counts(PETSc, mpi, case.solver)}

    def keep(kind, p):
        s = quantities.state_summary(case, p.X)
        raw = s.raw
        summ = s.as_dict()
        summ.pop("top_surface_mm")
        if cfg.rigid:
            summ["H_mean_x_A_per_m"] = quantities.body_means(case, raw)["H_mean_body_A_per_m"][0]
        now = time.perf_counter()
        summ.update(dofs=case.dofs, load_steps=p.segment[0], newton_iterations=p.segment[1],
                    reused=p.from_guess, u_degree=cfg.u_degree, wall_s=tmax(now - t0),
                    setup_s=setup_s, solve_s=tmax(now - last["t"]), compile_s=compile_s)
        counts = perf.work_counts(PETSc, mpi, case.solver)
        summ["counts"] = perf.work_since(last["counts"], counts)     # this target's solve
        results[p.H0] = summ
        states[p.H0] = (case.mesh, raw, case.spaces.n_vertices)
        last.update(t=time.perf_counter(), counts=counts)

    def failed(f):
        nonlocal failure
        target = next(h for h in targets if h not in results)
        failure = {"H0_target": target, "last_converged_H0": f.error.last_t, "message": f.message,
                   "wall_s": tmax(time.perf_counter() - t0)}
        log(f"    {f.message}")

    # 3D: every level follows the load path (the state transfer interpolates between triangle meshes only)
    use = guess if (guess is not None and cfg.air != Air.PAPER and cfg.dim == 2) else {}
    driver.follow(case, {"path": targets}, on_point=keep, on_failure=failed, guesses=use, increments=False,
                  coarse=False, log=lambda s: log(f"    {s}"))
    case.destroy()
    return results, failure, states


def _plural(n: int, word: str) -> str:
    return f"{n} {word}{'' if n == 1 else 's'}"


def targets_sorted(targets):
    """A path's targets in the order of increasing |H0| (one sign per path)."""
    return sorted(targets, key=abs)


def analyse(values: list, ratio: float = 2.0, levels: list | None = None) -> dict:
    """Differences, observed orders and a Richardson estimate of a sequence refined by ``ratio``.

    With ``levels`` (the h or the scale of each value) the ratio of every step comes from
    them, and an order needs two consecutive steps of the same ratio.
    """
    q = np.asarray(values, dtype=float)
    d = np.diff(q)
    if levels is not None and len(levels) == len(q) and len(q) > 1:
        lv = np.asarray(levels, dtype=float)
        r = np.maximum(lv[:-1] / lv[1:], lv[1:] / lv[:-1])
    else:
        r = np.full(len(d), float(ratio))
    orders = [float("nan")]
    for k in range(1, len(d)):
        if (d[k - 1] != 0 and d[k] != 0 and np.sign(d[k]) == np.sign(d[k - 1]) and r[k] > 1
                and abs(r[k] / r[k - 1] - 1) < 1e-6):
            orders.append(math.log(abs(d[k - 1] / d[k])) / math.log(r[k]))
        else:
            orders.append(float("nan"))
    p = orders[-1] if len(orders) > 1 else float("nan")
    if np.isfinite(p) and p > 0.3:
        ext = q[-1] + d[-1] / (r[-1] ** p - 1)
        err = abs(ext - q[-1])
    else:
        ext, err = float("nan"), float("nan")
    return {"values": q.tolist(), "differences": d.tolist(), "orders": orders, "order": p,
            "extrapolated": float(ext), "error_estimate": float(err),
            "relative_error_finest": float(err / abs(ext)) if np.isfinite(ext) and ext != 0 else float("nan")}


def run(spec: dict, PETSc, output_dir: str | None = None, log=print) -> dict:
    comm = PETSc.COMM_WORLD.tompi4py()
    perf.begin(PETSc)                # PETSc's event counts: the solver work of every level
    out_dir = output_dir or spec["output"]
    t_start = time.perf_counter()
    report = {"spec": spec["path"], "ranks": comm.size, "series": {}}
    for name, s in spec["series"].items():
        kind = s.get("kind", name)
        param, label = SERIES[kind]
        if s.get("degree"):
            label = f"{label}, P{s['degree']} displacement"
        log(f"series {name}: {param} = {s['values']}")
        rows = []
        paths = [sorted([h for h in spec["H0"] if h < 0], reverse=True), sorted([h for h in spec["H0"] if h > 0])]
        if 0.0 in spec["H0"]:
            paths.append([0.0])
        for targets in [p for p in paths if p]:
            guess = None
            for v in s["values"]:
                cfg = level_config(spec, name, v)
                res, failure, states = _solve_level(cfg, PETSc, targets, guess, log)
                guess = states if kind in ("mesh", "box", "extension") else None
                for H0 in targets:
                    r = res.get(H0)
                    row = {"series": name, param: v, "u_degree": cfg.u_degree, "H0_A_per_m": H0,
                           "converged": r is not None}
                    if r:
                        row.update({k: r[k] for k in ("dofs", "load_steps", "newton_iterations", "min_J2",
                                                      "reused", "wall_s", "setup_s", "solve_s", "compile_s",
                                                      "counts", *QUANTITIES)})
                        row.update({k: r[k] for k in RIGID_QUANTITIES if k in r})
                        log(f"  {param} = {v:g}, H0 = {H0:+g}: {r['dofs']} dofs, tip_uz = {r['tip_uz_mm']:.5f} mm, "
                            f"{r['newton_iterations']} its, {_plural(r['counts']['numeric_factorization'], 'factorization')}, "
                            f"{r['wall_s']:.1f} s{' (reused)' if r['reused'] else ''}")
                    else:
                        row.update({"last_converged_H0": failure["last_converged_H0"] if failure else None,
                                    "wall_s": failure["wall_s"] if failure and failure["H0_target"] == H0 else None})
                        last = row["last_converged_H0"]
                        log(f"  {param} = {v:g}, H0 = {H0:+g}: NOT converged (path stopped at "
                            f"{'?' if last is None else f'{last:.0f}'} A/m)")
                    rows.append(row)
        analysis = {}
        if kind in ("mesh", "box", "kelvin"):
            for H0 in spec["H0"]:
                sel = [r for r in rows if r["H0_A_per_m"] == H0 and r["converged"]]
                sel.sort(key=lambda r: -r[param] if kind == "mesh" else r[param])
                if len(sel) < 2:
                    continue
                lv = [r[param] for r in sel]
                qs = [*QUANTITIES, *(q for q in RIGID_QUANTITIES if all(q in r for r in sel))]
                analysis[H0] = {q: analyse([r[q] for r in sel], levels=lv) for q in qs}
                analysis[H0]["levels"] = lv
                analysis[H0]["dofs"] = [r["dofs"] for r in sel]
        report["series"][name] = {"kind": kind, "param": param, "label": label, "degree": s.get("degree"),
                                  "rows": rows, "analysis": analysis}
    if spec.get("comparison"):
        report["comparison"] = compare(report, spec)
    report["far_field"] = far_field.compare(report, spec)
    report["wall_s"] = time.perf_counter() - t_start
    if comm.rank == 0:
        write_report(report, out_dir)
        log(f"wrote {out_dir}/report.md, results.csv, convergence.json and plots ({report['wall_s']:.1f} s)")
    return report


def compare(report: dict, spec: dict) -> dict:
    """The displacement degrees against each other: tip u_z errors, per field, against one
    common reference and against each series' own extrapolation, with the cost of the
    thresholds (see :func:`cost`)."""
    comp = spec["comparison"]
    degrees = comp["degrees"]
    base = 1 if 1 in degrees else min(degrees)
    fields = {}
    for i, H0 in enumerate(spec["H0"]):
        per = {}
        for d in degrees:
            s = report["series"][f"mesh_p{d}"]
            rows = sorted([r for r in s["rows"] if r["H0_A_per_m"] == H0], key=lambda r: -r["h_beam"])
            levels, cum = [], 0.0
            for r in rows:
                cum += r.get("wall_s") or 0.0
                if r["converged"]:
                    levels.append({k: r[k] for k in ("h_beam", "dofs", "tip_uz_mm", "wall_s", "setup_s", "solve_s",
                                                     "compile_s", "reused", "newton_iterations", "load_steps")}
                                  | {"cumulative_wall_s": cum})
            a = s["analysis"].get(H0, {}).get("tip_uz_mm")
            per[d] = {"levels": levels, "failed_h_beam": [r["h_beam"] for r in rows if not r["converged"]],
                      "own_extrapolated_mm": a["extrapolated"] if a else float("nan"),
                      "own_orders": a["orders"] if a else []}
        if comp["reference"] is not None:
            ref, source = comp["reference"][i], "the value set in the TOML file (mesh.reference)"
            ref_h, ref_order = [], float("nan")
        else:
            lv = per[base]["levels"][-3:]
            ref, ref_order, ref_h = float("nan"), float("nan"), [x["h_beam"] for x in lv]
            if len(lv) == 3:
                a3 = analyse([x["tip_uz_mm"] for x in lv], levels=ref_h)
                ref, ref_order = a3["extrapolated"], a3["order"]
            source = f"the Richardson extrapolation of the finest three P{base} levels"
        for d in degrees:
            own = per[d]["own_extrapolated_mm"]
            for x in per[d]["levels"]:
                x["error_vs_reference"] = _rel(x["tip_uz_mm"], ref)
                x["error_vs_own"] = _rel(x["tip_uz_mm"], own)
            per[d]["own_vs_reference"] = _rel(own, ref)
            per[d]["costs"] = [cost(per[d]["levels"], thr) for thr in THRESHOLDS]
        fields[H0] = {"reference_mm": ref, "reference_source": source, "reference_h_beam": ref_h,
                      "reference_order": ref_order, "user_reference": comp["reference"] is not None,
                      "series": per}
    return {"degrees": degrees, "base_degree": base, "thresholds": list(THRESHOLDS), "fields": fields}


def _rel(x, ref):
    return float((x - ref) / abs(ref)) if np.isfinite(ref) and ref != 0 and np.isfinite(x) else float("nan")


def cost(levels: list, thr: float) -> dict:
    """The first level whose |error vs the reference| is below ``thr``, and a log-log
    interpolation of dofs and wall times between it and the level before (never beyond the
    finest level: ``status`` is then 'not reached')."""
    out = {"threshold": thr, "status": "no reference", "level": None, "estimate": None, "rises_again": False,
           "finest": None}
    e = np.array([abs(x["error_vs_reference"]) for x in levels], dtype=float)
    if not len(levels) or not np.all(np.isfinite(e)):
        return out
    f = levels[-1]
    out["finest"] = {"h_beam": f["h_beam"], "dofs": f["dofs"], "error": float(e[-1])}
    below = np.flatnonzero(e < thr)
    if not len(below):
        out["status"] = "not reached"
        return out
    k = int(below[0])
    x = levels[k]
    out["status"] = "reached"
    out["level"] = {"h_beam": x["h_beam"], "dofs": x["dofs"], "wall_s": x["wall_s"],
                    "cumulative_wall_s": x["cumulative_wall_s"], "error": float(e[k])}
    out["rises_again"] = bool(np.any(e[k + 1:] >= thr))
    if k > 0:
        x0 = levels[k - 1]
        e0, e1 = math.log(e[k - 1]), math.log(max(e[k], 1e-12))
        t = (math.log(thr) - e0) / (e1 - e0)
        est = {}
        for key in ("dofs", "wall_s", "cumulative_wall_s"):
            a_, b_ = x0[key], x[key]
            est[key] = float(math.exp(math.log(a_) + t * (math.log(b_) - math.log(a_)))) if a_ > 0 and b_ > 0 \
                else float("nan")
        est["between_h_beam"] = [x0["h_beam"], x["h_beam"]]
        out["estimate"] = est
    return out

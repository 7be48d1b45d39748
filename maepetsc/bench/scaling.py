"""``bench scaling``: time per phase and peak memory against dofs on 1 and 2 ranks, the fitted
exponents, the speed-up, and their table and figure (bench.json, bench.md, bench.png)."""
from __future__ import annotations

import time

import numpy as np

from maepetsc.bench.harness import fit_exponent, load_average, machine, run_solve, write_result
from maepetsc.post import plotting


# phase -> (meaning, value from a solve's timings_s); "total" is the solve's wall time plus output
PHASES = {
    "mesh": ("mesh generation (gmsh on rank 0) and broadcast", lambda t: t["mesh_s"]),
    "distribution": ("dof maps, partition, numbering, CSR pattern, matrices",
                     lambda t: t.get("spaces_s", 0.0) + t["distribution_s"]),
    "compile": ("first element-loop call (loads Numba's cache)", lambda t: t["compile_s"]),
    "coarse_path": ("two-level: the whole load path on the path_h_beam mesh", lambda t: t.get("coarse_path_s", 0.0)),
    "transfer": ("two-level: interpolation onto the real mesh", lambda t: t.get("transfer_s", 0.0)),
    "residual": ("residual assembly (with full Newton steps it fills the Jacobian in the same loop)",
                 lambda t: t["residual_s"]),
    "jacobian": ("Jacobian callback (with full Newton steps: only marks the matrix assembled)",
                 lambda t: t["jacobian_s"]),
    "precheck": ("Newton-step admissibility check (det F)", lambda t: t["precheck_s"]),
    "symbolic_factorization": ("MUMPS analysis: ordering + symbolic factorization (MatLUFactorSym)",
                               lambda t: t["symbolic_factorization_s"]),
    "numeric_factorization": ("MUMPS numeric factorizations (MatLUFactorNum)", lambda t: t["numeric_factorization_s"]),
    "triangular_solve": ("MUMPS triangular solves (MatSolve)", lambda t: t["triangular_solve_s"]),
    "postprocess": ("tip, top surface, energy, min J2", lambda t: t.get("postprocess_s", 0.0)),
    "output": ("fields.vtu, top_surface.csv (rank 0)", lambda t: t.get("output_s", 0.0)),
}


PLOT_PHASES = ("total", "mesh", "distribution", "coarse_path", "assembly", "symbolic_factorization",
               "numeric_factorization", "triangular_solve", "output")


def _phases(t: dict) -> dict:
    ph = {k: float(f(t)) for k, (_, f) in PHASES.items()}
    total = float(t["total_s"]) + ph["output"]
    ph["assembly"] = ph["residual"] + ph["jacobian"]
    ph["newton"] = float(t["newton_s"])
    ph["other"] = max(0.0, total - sum(ph[k] for k in PHASES))
    ph["total"] = total
    return ph


def run_row(r: dict, h, n) -> dict:
    t = r["timings_s"]
    ph = _phases(t)
    its = max(1, r["newton_iterations"])
    return {
        "h_beam_mm": h, "ranks": n, "dofs": r["dofs"], "load_steps": r["load_steps"],
        "newton_iterations": r["newton_iterations"], "tip_uz_mm": r["tip_uz_mm"], "phases_s": ph,
        "counts": r.get("counts", {}), "mumps": r.get("mumps"),
        "peak_rss_MB_per_rank": r.get("peak_rss_MB_per_rank"),
        "peak_rss_MB_max": max(r.get("peak_rss_MB_per_rank") or [0.0]),
        "threads_per_rank": r.get("threads_per_rank"),
        # per Newton step on the real mesh: the time of a step, the share of assembly in it
        "newton_step_s": ph["newton"] / its,
        "assembly_fraction_of_newton": ph["assembly"] / ph["newton"] if ph["newton"] > 0 else None,
        # MUMPS alone on the real mesh (analysis, factorizations, solves) and the solve's ratio to it
        "mumps_s": ph["symbolic_factorization"] + ph["numeric_factorization"] + ph["triangular_solve"],
        "process_wall_s": r["process_wall_s"], "load_average_before": r["load_average_before"],
        "load_average_after": r["load_average_after"], "command": r["command"],
        "path_h_beam_mm": r.get("params", {}).get("path_h_beam_mm"),
        "coarse_mumps_s": t.get("coarse_mumps_s"),
    }


def bench_scaling(cfg: dict, output=None, log=print) -> dict:
    """Solve the case at every h_beam on every rank count; phases, memory, fits, speedups.

    Writes ``bench.json``, ``bench.md`` and ``bench.png`` into ``output`` (default: the config's)
    and returns the JSON-able result.
    """
    import os
    import shutil

    out = output or cfg["output"]
    os.makedirs(out, exist_ok=True)
    work = os.path.join(out, "runs")
    t_start = time.perf_counter()
    res = {"benchmark": "scaling", "config": {k: v for k, v in cfg.items() if k != "orderings"},
           "machine": machine(), "runs": [], "failed": []}
    todo = [(h, n) for h in cfg["h_beam"] for n in cfg["ranks"]]
    for i, (h, n) in enumerate(todo, 1):
        best = None
        for _ in range(cfg["repeats"]):
            try:
                r = run_solve(cfg["case"], h, n, work, cfg["petsc_options"], output=cfg["write_fields"],
                              timeout_s=cfg["timeout_s"], threads=cfg["threads"], mpirun=cfg["mpirun"])
            except RuntimeError as e:
                res["failed"].append({"h_beam_mm": h, "ranks": n, "error": str(e)})
                log(f"[{i}/{len(todo)}] h_beam {h:g} mm, {n} rank(s): FAILED: {str(e)[:300]}")
                best = None
                break
            row = run_row(r, h, n)
            if best is None or row["phases_s"]["total"] < best["phases_s"]["total"]:
                best = row
        fields = os.path.join(work, f"h{h:g}-n{n}-fields")
        if not cfg["keep_fields"] and os.path.isdir(fields):
            shutil.rmtree(fields, ignore_errors=True)
        if best is None:
            continue
        res["runs"].append(best)
        p = best["phases_s"]
        log(f"[{i}/{len(todo)}] h_beam {h:g} mm, {n} rank(s): {best['dofs']:,} dofs, {best['newton_iterations']} its, "
            f"total {p['total']:.2f} s (mesh {p['mesh']:.2f}, distribution {p['distribution']:.2f}, coarse path "
            f"{p['coarse_path']:.2f}, assembly {p['assembly']:.2f}, LU analysis {p['symbolic_factorization']:.2f}, "
            f"factorizations {p['numeric_factorization']:.2f} x{best['counts'].get('numeric_factorization')}, "
            f"solves {p['triangular_solve']:.2f}, output {p['output']:.2f}); peak RSS "
            f"{best['peak_rss_MB_max']:.0f} MB/rank; load {best['load_average_before'][:1]}")
    res["fits"] = {}
    for n in cfg["ranks"]:
        rows = sorted((r for r in res["runs"] if r["ranks"] == n), key=lambda r: r["dofs"])
        x = [r["dofs"] for r in rows]
        fits = {k: fit_exponent(x, [r["phases_s"][k] for r in rows])
                for k in ("total", "newton", *PLOT_PHASES[1:])}
        fits["total_without_coarse_path"] = fit_exponent(
            x, [r["phases_s"]["total"] - r["phases_s"]["coarse_path"] for r in rows])
        big = [r for r in rows if r["dofs"] >= 0.9e5]
        fits["total_from_1e5"] = fit_exponent([r["dofs"] for r in big], [r["phases_s"]["total"] for r in big])
        fits["peak_rss_MB_max"] = fit_exponent(x, [r["peak_rss_MB_max"] for r in rows])
        res["fits"][str(n)] = fits
    res["speedups"] = []
    by = {(r["h_beam_mm"], r["ranks"]): r for r in res["runs"]}
    base = min(cfg["ranks"])
    for h in cfg["h_beam"]:
        for n in cfg["ranks"]:
            if n == base or (h, n) not in by or (h, base) not in by:
                continue
            a, b = by[(h, base)]["phases_s"], by[(h, n)]["phases_s"]
            res["speedups"].append({"h_beam_mm": h, "dofs": by[(h, n)]["dofs"], "ranks": n, "base_ranks": base,
                                    "total": a["total"] / b["total"],
                                    "newton": a["newton"] / b["newton"] if b["newton"] > 0 else None,
                                    "numeric_factorization": (a["numeric_factorization"] / b["numeric_factorization"]
                                                              if b["numeric_factorization"] > 0 else None)})
    res["targets"] = _targets(res)
    res["machine"]["load_average_at_end"] = load_average()
    res["wall_s"] = time.perf_counter() - t_start

    write_result(out, "bench", res, scaling_markdown(res))
    plot_scaling(res, os.path.join(out, "bench.png"))
    log(f"wrote {out}/bench.json, bench.md, bench.png ({res['wall_s']:.0f} s)")
    return res


def _nearest(rows, dofs):
    import math

    return min(rows, key=lambda r: abs(math.log(r["dofs"] / dofs))) if rows else None


def _targets(res) -> dict:
    """The issue's targets (benchmarks, not tests): measured value and whether it is met."""
    one = [r for r in res["runs"] if r["ranks"] == 1]
    two = [r for r in res["runs"] if r["ranks"] == 2]
    t = {}
    r = _nearest(one, 1e5)
    if r:
        af = r["assembly_fraction_of_newton"]
        mumps_all = r["mumps_s"] + (r.get("coarse_mumps_s") or 0.0)
        ratio = r["phases_s"]["total"] / mumps_all if mumps_all > 0 else None
        t["assembly_under_10pct_of_newton_step_1rank_1e5"] = {
            "dofs": r["dofs"], "value": af, "met": af is not None and af < 0.10}
        t["solve_within_2x_of_mumps_1rank_1e5"] = {
            "dofs": r["dofs"], "value": ratio, "mumps_s": mumps_all, "total_s": r["phases_s"]["total"],
            "met": ratio is not None and ratio <= 2.0,
            "note": "total wall time of the solve / time in MUMPS (analysis, factorizations, solves; "
                    "the coarse path's included)"}
    big = max((r["dofs"] for r in one + two), default=None)
    if big:
        a = [r for r in one if r["dofs"] == big]
        b = [r for r in two if r["dofs"] == big]
        if a and b:
            s = a[0]["phases_s"]["total"] / b[0]["phases_s"]["total"]
            t["speedup_2_ranks_at_largest"] = {"dofs": big, "value": s, "met": s >= 1.6}
        mem = max(r["peak_rss_MB_max"] for r in one + two if r["dofs"] == big)
        t["peak_memory_under_4GB_per_rank_at_largest"] = {"dofs": big, "value_MB": mem, "met": mem < 4096}
    return t


def scaling_markdown(res) -> str:
    c = res["config"]
    m = res["machine"]
    lines = [f"# bench scaling: {case_text(c['case'])}", "",
             f"{m['cores']} cores, {m['memory_GB']} GB, PETSc {m['petsc']}, BLAS {m.get('blas', 'not recorded')}, "
             f"maepetsc {m['maepetsc']}; "
             f"load average at start {m['load_average_at_start']}, at end {m.get('load_average_at_end')}; "
             f"{c['threads']} thread(s) per rank; command: `python -m maepetsc bench scaling "
             f"{c.get('path') or ''}`; {res.get('wall_s', 0):.0f} s.", "",
             "Times in seconds (the maximum over the ranks); phases on the real mesh unless noted. "
             "`assembly`: residual + Jacobian (one fused element loop with full Newton steps); "
             "`LU an.`: MUMPS analysis (count); `LU num.`: numeric factorizations (count); "
             "`coarse`: the two-level solve's load path on the coarse mesh; `step`: one Newton step on the "
             "real mesh; RSS: peak resident memory of the most loaded rank.", "",
             "| dofs | ranks | its | mesh | distrib. | compile | coarse | assembly | LU an. | LU num. | solves | "
             "output | other | total | step | asm/step | RSS MB | MUMPS MB | load |",
             "|" + "---|" * 19]
    for r in sorted(res["runs"], key=lambda r: (r["dofs"], r["ranks"])):
        p, k = r["phases_s"], r["counts"]
        mm = (r.get("mumps") or {}).get("memory_MB_max_rank")
        af = r["assembly_fraction_of_newton"]
        lines.append(
            f"| {r['dofs']:,} | {r['ranks']} | {r['newton_iterations']} | {p['mesh']:.2f} | {p['distribution']:.2f} | "
            f"{p['compile']:.2f} | {p['coarse_path']:.2f} | {p['assembly']:.2f} | "
            f"{p['symbolic_factorization']:.2f} ({k.get('symbolic_factorization')}) | "
            f"{p['numeric_factorization']:.2f} ({k.get('numeric_factorization')}) | {p['triangular_solve']:.3f} | "
            f"{p['output']:.2f} | {p['other']:.2f} | **{p['total']:.2f}** | {r['newton_step_s']:.2f} | "
            f"{'' if af is None else f'{100 * af:.1f} %'} | {r['peak_rss_MB_max']:.0f} | "
            f"{mm if mm is not None else ''} | "
            f"{r['load_average_before'][0] if r['load_average_before'] else ''} |")
    lines += ["", "Fitted exponent b of time ~ dofs^b (least squares over all sizes; `total >= 1e5`: over the "
              "sizes from 1e5 dofs):", "", "| ranks | total | total >= 1e5 | total - coarse path | newton | "
              "numeric factorization | assembly | distribution | mesh | peak RSS |", "|" + "---|" * 10]
    for n, f in res["fits"].items():
        def e(k):
            return "" if not f.get(k) else f"{f[k]['exponent']:.2f}"
        lines.append(f"| {n} | {e('total')} | {e('total_from_1e5')} | {e('total_without_coarse_path')} | "
                     f"{e('newton')} | "
                     f"{e('numeric_factorization')} | {e('assembly')} | {e('distribution')} | {e('mesh')} | "
                     f"{e('peak_rss_MB_max')} |")
    if res["speedups"]:
        lines += ["", "| dofs | speedup total | Newton | numeric factorization |", "|---|---|---|---|"]
        for s in res["speedups"]:
            lines.append(f"| {s['dofs']:,} ({s['base_ranks']} -> {s['ranks']} ranks) | {s['total']:.2f} | "
                         f"{_f(s['newton'])} | {_f(s['numeric_factorization'])} |")
    if res["targets"]:
        lines += ["", "Targets (benchmarks):", ""]
        for k, v in res["targets"].items():
            val = v.get("value", v.get("value_MB"))
            lines.append(f"* {k}: {_f(val, 3)} at {v['dofs']:,} dofs: {'met' if v['met'] else 'NOT met'}")
    if res["failed"]:
        lines += ["", "Failed runs:", ""] + [f"* h_beam {f['h_beam_mm']} mm, {f['ranks']} ranks: {f['error']}"
                                              for f in res["failed"]]
    return "\n".join(lines) + "\n"


def _f(v, nd=2):
    return "" if v is None else f"{v:.{nd}f}"


def case_text(case) -> str:
    return ", ".join(f"{k} {v}" for k, v in case.items())


def plot_scaling(res, path) -> None:
    """Log-log time per phase vs dofs (solid: the smallest rank count, dashed: the others) and peak RSS."""
    plt = plotting.pyplot()
    fig, (ax, ax2) = plt.subplots(1, 2, figsize=(13, 5.5), gridspec_kw={"width_ratios": [2.2, 1]})
    ranks = sorted({r["ranks"] for r in res["runs"]})
    styles = ["-", "--", ":", "-."]
    colors = dict(zip(PLOT_PHASES, plt.rcParams["axes.prop_cycle"].by_key()["color"] * 2))
    for j, n in enumerate(ranks):
        rows = sorted((r for r in res["runs"] if r["ranks"] == n), key=lambda r: r["dofs"])
        x = np.array([r["dofs"] for r in rows], dtype=float)
        for k in PLOT_PHASES:
            y = np.array([r["phases_s"][k] for r in rows])
            ok = y > 0
            if not ok.any():
                continue
            lab = k.replace("_", " ")
            if k == "total":
                f = res["fits"].get(str(n), {}).get("total")
                lab += f" (fit b = {f['exponent']:.2f})" if f else ""
            ax.loglog(x[ok], y[ok], styles[j % 4], marker="o", ms=3, color=colors[k],
                      lw=2.2 if k == "total" else 1.2, label=f"{lab}, {n} rank{'s' if n > 1 else ''}")
        f = res["fits"].get(str(n), {}).get("total")
        if f and len(x) > 1:
            xx = np.geomspace(x.min(), x.max(), 20)
            ax.loglog(xx, f["prefactor"] * xx ** f["exponent"], ":", color="k", lw=0.8)
        ax2.loglog(x, [r["peak_rss_MB_max"] for r in rows], styles[j % 4], marker="o",
                   label=f"{n} rank{'s' if n > 1 else ''}")
    ax.set_xlabel("dofs")
    ax.set_ylabel("time (s)")
    ax.set_title("time per phase (dotted black: power-law fit of the total)")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=6.5, ncol=2)
    ax2.axhline(4096, color="r", lw=0.8, ls=":", label="4 GB")
    ax2.set_xlabel("dofs")
    ax2.set_ylabel("peak RSS per rank, max over ranks (MB)")
    ax2.grid(True, which="both", alpha=0.3)
    ax2.legend(fontsize=8)
    fig.suptitle(f"bench scaling: {case_text(res['config']['case'])}", fontsize=9)
    fig.tight_layout()
    plotting.save(fig, path)

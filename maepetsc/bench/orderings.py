"""``bench orderings``: MUMPS' fill-reducing orderings compared on one mesh (orderings.json, orderings.md)."""
from __future__ import annotations

from maepetsc.bench.harness import machine, run_solve, write_result
from maepetsc.bench.scaling import case_text, run_row
from maepetsc.solve.perf import ORDERINGS, PARALLEL_ORDERINGS


def bench_orderings(cfg: dict, output=None, log=print) -> dict:
    """MUMPS orderings at one size: analysis and factorization times, fill and memory per option.

    Sequential orderings ICNTL(7) = each of ``orderings.icntl_7`` on every rank count, and the
    parallel analysis ICNTL(28) = 2 with ICNTL(29) = each of ``orderings.parallel`` on more than
    one rank. Writes ``orderings.json`` and ``orderings.md``.
    """
    import os

    o = cfg["orderings"]
    out = output or cfg["output"]
    work = os.path.join(out, "orderings-runs")
    h = float(o["h_beam"])
    variants = []
    for n in o["ranks"]:
        for v in o["icntl_7"]:
            variants.append((n, f"ICNTL(7)={v} ({_ordering_name(v)})", ["-mat_mumps_icntl_7", str(v)]))
        for v in o["petsc_orderings"]:
            variants.append((n, f"PETSc ordering {v} (ICNTL(7)=1)", ["-pc_factor_mat_ordering_type", str(v)]))
        if n > 1:
            for v in o["parallel"]:
                variants.append((n, f"ICNTL(28)=2, ICNTL(29)={v} ({PARALLEL_ORDERINGS.get(v, v)})",
                                 ["-mat_mumps_icntl_28", "2", "-mat_mumps_icntl_29", str(v)]))
    res = {"benchmark": "orderings", "h_beam_mm": h, "case": cfg["case"], "machine": machine(), "runs": [],
           "failed": []}
    for i, (n, name, opts) in enumerate(variants, 1):
        try:
            r = run_solve(cfg["case"], h, n, os.path.join(work, f"variant{i}"),
                          list(cfg["petsc_options"]) + opts, output=False, timeout_s=cfg["timeout_s"],
                          threads=cfg["threads"], mpirun=cfg["mpirun"])
        except RuntimeError as e:
            res["failed"].append({"ranks": n, "option": name, "error": str(e)})
            log(f"[{i}/{len(variants)}] {n} rank(s), {name}: FAILED {str(e)[:200]}")
            continue
        row = run_row(r, h, n)
        row.update(option=name, petsc_options=opts)
        k, p = row["counts"], row["phases_s"]
        nn = max(1, k.get("numeric_factorization") or 1)
        mu = row["mumps"] or {}
        row["numeric_factorization_each_s"] = p["numeric_factorization"] / nn
        res["runs"].append(row)
        log(f"[{i}/{len(variants)}] {n} rank(s), {name}: used {mu.get('ordering')}, analysis "
            f"{p['symbolic_factorization']:.2f} s, factorization {row['numeric_factorization_each_s']:.3f} s each "
            f"(x{nn}), factor entries {mu.get('factor_entries', 0):,}, MUMPS {mu.get('memory_MB_max_rank')} MB/rank, "
            f"total {p['total']:.2f} s; load {row['load_average_before'][:1]}")

    lines = [f"# bench orderings: {case_text(cfg['case'])}, h_beam {h} mm", "",
             "Real mesh only (the coarse path's factorizations excluded); times: maximum over the ranks.", "",
             "| ranks | option | ordering used | dofs | analysis (s) | factorization, each (s) | "
             "solve, each (ms) | factor entries | MUMPS MB/rank | peak RSS MB | total (s) |",
             "|---|---|---|---|---|---|---|---|---|---|---|"]
    for r in res["runs"]:
        p, k, mu = r["phases_s"], r["counts"], r["mumps"] or {}
        ns = max(1, k.get("triangular_solve") or 1)
        used = mu.get("ordering", "") + (" (parallel)" if mu.get("parallel_analysis") else "")
        lines.append(f"| {r['ranks']} | {r['option']} | {used} | "
                     f"{r['dofs']:,} | {p['symbolic_factorization']:.3f} | {r['numeric_factorization_each_s']:.3f} | "
                     f"{1e3 * p['triangular_solve'] / ns:.1f} | {mu.get('factor_entries', 0):,} | "
                     f"{mu.get('memory_MB_max_rank', '')} | {r['peak_rss_MB_max']:.0f} | {p['total']:.2f} |")
    if res["failed"]:
        lines += ["", "Failed:", ""]
        for f in res["failed"]:
            why = ("MUMPS INFOG(1) = -38: this MUMPS build has no PT-SCOTCH/ParMETIS for the parallel analysis"
                   if "INFOG(1) = -38" in f["error"] else f["error"][-300:])
            lines.append(f"* {f['ranks']} ranks, {f['option']}: {why}")
    write_result(out, "orderings", res, "\n".join(lines) + "\n")
    log(f"wrote {out}/orderings.json, orderings.md")
    return res


def _ordering_name(v):
    return ORDERINGS.get(int(v), str(v))
